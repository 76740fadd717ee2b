"""The reference's terminal events: the transitions of the weight's modes and the jump monitor."""

from __future__ import annotations

from mgs_mj.physics.layout import JUMP_QUIET_RAD_S
from mgs_mj.sim.reference.model import ENGAGED, FREE, HELD, STUCK, RefModel

REARM_MARGIN = 1e-6          # relative: a slow rotor counts as fast again only above v (1 + this)
# jump monitor states
IDLE, FAST, SLOW = "idle", "fast", "slow"


def _event(fun, direction: int, tag: str, t0: float, tol: float = 0.0):
    """A terminal event, crossing zero in ``direction``.

    With ``tol > 0``, at the segment's own start time t0 a value within ``tol`` of zero on
    the already-crossed side is reported on the side not crossed yet. A segment that
    starts on a root-finder-accurate (so marginal) crossing of the same threshold then
    still sees a crossing back that completes inside its first step.
    """
    if tol > 0:
        def g(t, y):
            v = fun(t, y)
            return -direction * abs(v) if t == t0 and abs(v) <= tol else v
    else:
        g = fun

    g.terminal = True
    g.direction = direction
    g.tag = tag
    return g


def mode_events(model: RefModel, mode: str, s: int, centre: float, phi: float, t0: float) -> list:
    """The terminal events that end a segment of the weight in ``mode`` (sign ``s``)."""
    A_of, T_c, eps_A, k, eta1 = model.A, model.T_c, model.eps_A, model.k, model.eta1
    if mode in (FREE, ENGAGED):
        events = [_event(lambda t, y: y[1], -s, "stop", t0)]          # phid reaches 0
        if mode == FREE:
            edge = centre + s * 0.5 * model.D                           # the window edge ahead
            events.append(_event(lambda t, y: y[0] - edge, s, "edge", t0))
        return events
    if mode == STUCK:  # phi fixed: leave when |A| exceeds T_c
        return [_event(lambda t, y: A_of(t, phi) - T_c - eps_A, 1, "slide+", t0),
                _event(lambda t, y: A_of(t, phi) + T_c + eps_A, -1, "slide-", t0)]
    # HELD at edge s: wind when the push beats friction and spring, leave when A pulls back
    return [_event(lambda t, y: s * A_of(t, phi) - T_c - k * y[2] / eta1 - eps_A, 1, "wind", t0),
            _event(lambda t, y: -s * A_of(t, phi) - T_c - eps_A, 1, "leave", t0)]


def monitor_events(monitor: str, well: float, half_well: float, t_end: float, t0: float) -> list:
    """The jump-monitor events; ``well`` is the current well centre in integrated alpha."""
    v = JUMP_QUIET_RAD_S
    if monitor == IDLE:  # the rotor leaves its well over a barrier top
        hi, lo = well + half_well, well - half_well
        return [_event(lambda t, y: y[3] - hi, 1, "jump+", t0, 1e-9),
                _event(lambda t, y: y[3] - lo, -1, "jump-", t0, 1e-9)]
    if monitor == FAST:  # |alphad| falls below the threshold (two smooth crossings)
        return [_event(lambda t, y: y[4] - v, -1, "slow", t0, 1e-6),
                _event(lambda t, y: y[4] + v, 1, "slow", t0, 1e-6)]
    # SLOW: |alphad| rises above it again, or has stayed below it long enough. The re-arm
    # threshold sits a hair above v (REARM_MARGIN): a speed maximum that just touches v would
    # otherwise cross it twice within 1e-12 s, and every restart would find the same pair of
    # roots again (chattering, seen at 1.5 Hz / 18 deg / 550 ohm, t = 19.347 s). The margin is
    # far below what the discrete detector of mgs_mj.physics.jumps resolves.
    v_up = v * (1.0 + REARM_MARGIN)
    return [_event(lambda t, y: y[4] - v_up, 1, "fast", t0, 1e-6),
            _event(lambda t, y: y[4] + v_up, -1, "fast", t0, 1e-6),
            _event(lambda t, y: t - t_end, 1, "timer", t0)]


def decide_at_rest(model: RefModel, where: int, A: float, tau: float) -> tuple[str, int]:
    """Mode of a weight at rest: where = 0 inside the window, +1/-1 at that edge.

    A balance must be broken by more than the margin eps_A to set the weight moving, the
    same margin the rest-mode events use, so a decision at a zero of the balance (e.g.
    A = 0 at t = 0 with T_c = 0) cannot flip back and forth."""
    T_c, eta1, eps = model.T_c, model.eta1, model.eps_A
    if where == 0:
        if A > T_c + eps:
            return FREE, 1
        if A < -T_c - eps:
            return FREE, -1
        return STUCK, 0
    s = where
    wind = s * A - T_c - tau / eta1 - eps    # > 0: pushes on into the ratchet, winds the spring
    back = -s * A - T_c - eps                # > 0: leaves the edge into the window
    if wind > 0 and (back <= 0 or wind >= back):
        return ENGAGED, s
    if back > 0:
        return FREE, -s
    return HELD, s
