"""The accuracy oracle: the MGS equations as a plain scipy ODE with restarts.

This is the paper's own method (Section II B: "integrations are restarted at the
instances of discontinuity ... two ODE events and a switch-case loop"), written
from ``shared/model-notes.md`` alone. It does not import MuJoCo or the main
simulator, so it can be used to check both.

Model (model-notes.md; the paper's eqs. (5)-(14)):

* Weight, angle ``phi`` relative to the housing, inertia ``J = I + m L^2``::

      J phidd = A - b_m phid - T_c sgn(phid) - [engaged] sgn(phid) tau_s / eta1
      A = m L (f_x sin phi - f_y cos phi) - J wd_z

* Rectifier: a backlash window of width ``D`` with centre ``c``; ``u = phi - c`` in
  ``[-D/2, D/2]``. Four weight modes::

      FREE     inside the window, sliding with sign s (Coulomb T_c s, viscous b_m)
      STUCK    inside the window at rest, kept while -T_c <= A <= T_c
      ENGAGED  at the edge s moving with sign s; beta advances by |dphi| / eta1,
               the window travels with the weight
      HELD     at the edge s at rest; at the + edge kept while
               -T_c <= A <= T_c + tau_s / eta1 (mirror at the - edge)

  Leaving a rest mode goes where the torque balance is broken; a reversal at an
  edge (or leaving a held edge backwards) enters the free window.
* Spring ``tau_s = k (beta - eta2 alpha)``; beta never decreases.
* Rotor (eq. (12))::

      I_gt alphadd = eta2 tau_s - T_D sin(2 p alpha) - b_gt alphad + T_em
      e = p Phi sin(p alpha) alphad,  i = e / (R_c + R_l),  T_em = -p Phi sin(p alpha) i

  load voltage ``R_l i``, load power ``R_l i^2`` (eq. (14)).

Numerics. One ``solve_ivp`` call per smooth segment; every rectifier / stiction
transition is a terminal event, located by scipy's root finder on the dense output,
after which the integration restarts in the new mode. The spring twist
``beta - eta2 alpha`` is a state of its own (so the spring torque is not the small
difference of two large angles), the rotor angle is kept near zero by shifting it
by whole electrical periods ``2 pi / p`` at each restart (every term is periodic in
that), and the energy flows are integrated as extra states so the energy audit
closes to the integrator's tolerance. Events are written so that a restarted
segment cannot re-trigger the event that started it (each event has a direction,
the rest-mode balances a tiny torque margin), and a counter of restarts that make
no progress raises :class:`ReferenceSolverError` instead of looping.

Only the paper's model: the Params extensions (coil inductance, extra rotor drag,
detent imbalance) must be 0, or a ValueError says so. A BenchExcitation is evaluated
in closed form (checked against the object at construction); any other excitation
through its ``inertial(t)``.

Spring jumps use the project's shared definition (so they compare one to one with the
main simulator's): a jump starts when
``|alpha - alpha_well| > pi / (2 p)`` (half a detent period; detent wells, the
stable equilibria of ``-T_D sin(2 p alpha)``, are at ``alpha = n pi / p``), and ends
when ``|alphad|`` has stayed below 5 rad/s for 10 ms; then ``alpha_well`` becomes
the well nearest to alpha. These are terminal events too, so the jump energy is
the integrated load energy between two exact times.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from mgs_mj.motion.excitation import BenchExcitation, rest_angle
from mgs_mj.params import Params

__all__ = ["ReferenceResult", "ReferenceSolverError", "simulate_reference",
           "JUMP_END_SPEED_RAD_S", "JUMP_END_HOLD_S"]

JUMP_END_SPEED_RAD_S = 5.0   # a jump ends when |alphad| stays below this ...
JUMP_END_HOLD_S = 0.010      # ... for this long
REARM_MARGIN = 1e-6          # relative: a slow rotor counts as fast again only above v (1 + this)

# weight modes
FREE, STUCK, ENGAGED, HELD = "free", "stuck", "engaged", "held"
# jump monitor states
IDLE, FAST, SLOW = "idle", "fast", "slow"

# state vector layout
I_PHI, I_PHID, I_TW, I_AL, I_ALD, I_BETA = 0, 1, 2, 3, 4, 5
I_ELOAD, I_ECOIL, I_EROT, I_EWV, I_EWC, I_WIN = 6, 7, 8, 9, 10, 11
N_STATE = 12

# Params fields beyond the paper's model (0 = the paper); the reference does not model them
_EXTENSIONS = ("L_coil_H", "b_gt2_Nms2", "T_cgt_Nm", "detent_asym")

# atol = rtol * scale, per component (rad, rad/s, J)
_ATOL_SCALE = np.array([1.0, 1.0, 1.0, 0.1, 10.0, 1.0] + [1e-6] * 6)


class ReferenceSolverError(RuntimeError):
    """The reference integration failed (solver error or chattering transitions)."""


@dataclasses.dataclass
class ReferenceResult:
    """What :func:`simulate_reference` measured.

    Attributes:
        load_energy_J: energy delivered to R_l over the run [J].
        mean_power_W: load_energy_J / duration_s [W].
        duration_s: simulated time [s].
        jumps: (start time [s], energy to the load [J]) of every completed spring jump.
        audit: energy bookkeeping [J]: work_in_J (integral of A phid), load_J, coil_J,
            weight_viscous_J, weight_coulomb_J, rotor_viscous_J, stored_change_J
            (weight kinetic + spring + rotor kinetic + detent potential, end minus
            start), residual_J and closure_rel = |residual| / max(work_in, initial
            stored energy) (the latter only matters for a pre-wound spring).
        trace: arrays t, phi, beta, alpha, alphad, v_load, tau_s, load_J (cumulative)
            and mode (0 stuck, +-1 free, +-2 engaged, +-3 held; sign = direction or
            edge) on the trace_dt grid plus the end time, or None.
        wall_s: wall-clock time of the run [s].
        stats: segments, restarts per cause, RHS evaluations, solver settings, cpu_s, an
            unfinished jump at the end (start, energy so far) and the time spent
            engaged with a negative spring torque (a corner the model notes leave
            open; reported so it can be seen to be negligible).
    """

    load_energy_J: float
    mean_power_W: float
    duration_s: float
    jumps: list[tuple[float, float]]
    audit: dict
    trace: dict | None
    wall_s: float
    stats: dict = dataclasses.field(default_factory=dict)

    @property
    def mean_jump_energy_J(self) -> float:
        """Mean load energy of the completed jumps [J] (nan if none)."""
        return float(np.mean([e for _, e in self.jumps])) if self.jumps else float("nan")


class _Model:
    """Constants, the inertial load and the right-hand sides for every mode."""

    def __init__(self, p: Params, excitation: Any, load_ohm: float):
        self.m_L = p.m_kg * p.L_m
        self.J = p.J_w
        self.b_m = p.b_m_Nms
        self.T_c = p.T_c_Nm
        self.D = p.deadband_rad
        self.eta1 = p.eta1
        self.eta2 = p.eta2
        self.k = p.k_Nm_per_rad
        self.I_gt = p.I_gt_kg_m2
        self.pp = int(p.pole_pairs)
        self.pPhi = p.pole_pairs * p.Phi_max_Vs
        self.T_D = p.T_D_Nm
        self.R_c = p.R_c_ohm
        self.R_l = float(load_ohm)
        self.R_sum = p.R_c_ohm + self.R_l
        self.b_gt = p.b_gt_Nms
        # torque margin for the rest-mode balances: far below any physical torque,
        # large enough that an event function is never identically zero
        self.eps_A = 1e-12 * max(self.m_L * p.g_m_s2, self.T_c, self.T_D)
        self.excitation = excitation
        self.inertial = self._make_inertial(excitation, p)
        self.n_rhs = 0
        self._rhs_cache: dict[tuple[str, int], Any] = {}

    @staticmethod
    def _make_inertial(exc: Any, rig: Params):
        """(f_x, f_y, wd_z) at t as floats: closed form for the bench, else the object."""
        if type(exc) is BenchExcitation:
            w = 2 * math.pi * exc.freq_hz
            a = math.radians(exc.amp_deg)
            r, g = rig.arm_length_m, rig.g_m_s2
            sin, cos = math.sin, math.cos

            def bench(t: float) -> tuple[float, float, float]:
                st, ct = sin(w * t), cos(w * t)
                th, thd, thdd = a * st, a * w * ct, -a * w * w * st
                return r * thdd + g * sin(th), r * thd * thd + g * cos(th), thdd

            for t in (0.0, 0.123, 1.7, 13.9):  # the fast path must be the same function
                ref = exc.inertial(t, rig)
                got = bench(t)
                if not all(math.isclose(got[i], float(ref[j]), rel_tol=1e-12, abs_tol=1e-12)
                           for i, j in ((0, 0), (1, 1), (2, 3))):
                    raise ReferenceSolverError("closed-form bench excitation disagrees with BenchExcitation")
            return bench

        def generic(t: float) -> tuple[float, float, float]:
            fx, fy, _, wdz = exc.inertial(t, rig)
            return float(fx), float(fy), float(wdz)

        return generic

    def A(self, t: float, phi: float) -> float:
        fx, fy, wdz = self.inertial(t)
        return self.m_L * (fx * math.sin(phi) - fy * math.cos(phi)) - self.J * wdz

    def rhs(self, mode: str, s: int):
        key = (mode, s)
        if key in self._rhs_cache:
            return self._rhs_cache[key]
        m_L, J, b_m, T_c, eta1, eta2, k = self.m_L, self.J, self.b_m, self.T_c, self.eta1, self.eta2, self.k
        I_gt, pp, pPhi, T_D, R_c, R_l, R_sum, b_gt = (self.I_gt, self.pp, self.pPhi, self.T_D, self.R_c,
                                                      self.R_l, self.R_sum, self.b_gt)
        inertial = self.inertial
        sin, cos = math.sin, math.cos
        moving = mode in (FREE, ENGAGED)
        engaged = mode == ENGAGED
        sTc = s * T_c
        model = self

        def f(t, y):
            model.n_rhs += 1
            phi, phid, tw, al, ald = y[0], y[1], y[2], y[3], y[4]
            fx, fy, wdz = inertial(t)
            A = m_L * (fx * sin(phi) - fy * cos(phi)) - J * wdz
            tau = k * tw
            sa = sin(pp * al)
            cur = pPhi * sa * ald / R_sum
            aldd = (eta2 * tau - T_D * sin(2 * pp * al) - b_gt * ald - pPhi * sa * cur) / I_gt
            if moving:
                torque = A - b_m * phid - sTc
                if engaged:
                    betad = s * phid / eta1
                    torque -= s * tau / eta1
                else:
                    betad = 0.0
                phidd = torque / J
            else:
                phid = phidd = betad = 0.0
            return [phid, phidd, betad - eta2 * ald, ald, aldd, betad,
                    R_l * cur * cur, R_c * cur * cur, b_gt * ald * ald,
                    b_m * phid * phid, sTc * phid, A * phid]

        self._rhs_cache[key] = f
        return f

    # ---- energies ---------------------------------------------------------------
    def stored(self, y: np.ndarray) -> float:
        """Weight kinetic + spring + rotor kinetic + detent potential [J]."""
        return (0.5 * self.J * y[I_PHID] ** 2 + 0.5 * self.k * y[I_TW] ** 2
                + 0.5 * self.I_gt * y[I_ALD] ** 2
                + self.T_D * (1.0 - math.cos(2 * self.pp * y[I_AL])) / (2 * self.pp))

    def v_load(self, al, ald):
        return self.R_l * self.pPhi * np.sin(self.pp * al) * ald / self.R_sum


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


def _mode_events(model: _Model, mode: str, s: int, centre: float, phi: float, t0: float) -> list:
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


def _monitor_events(monitor: str, well: float, half_well: float, t_end: float, t0: float) -> list:
    """The jump-monitor events; ``well`` is the current well centre in integrated alpha."""
    v = JUMP_END_SPEED_RAD_S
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


def _decide_at_rest(model: _Model, where: int, A: float, tau: float) -> tuple[str, int]:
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


def simulate_reference(params: Params, excitation, load_ohm: float, duration_s: float,
                       rtol: float = 1e-8, trace_dt: float | None = None, *,
                       method: str = "DOP853", max_step: float | None = None,
                       phi0: float | None = None, beta0: float = 0.0, alpha0: float = 0.0,
                       max_events: int = 2_000_000) -> ReferenceResult:
    """Integrate the MGS model from the notes' start state with scipy and restarts.

    Args:
        params: model parameters.
        excitation: anything with ``inertial(t, rig) -> (f_x, f_y, w_z, wd_z)``; the rig is
            ``params`` (arm length and gravity).
        load_ohm: load resistance R_l [ohm].
        duration_s: simulated time [s].
        rtol: relative tolerance; absolute tolerances are ``rtol`` times a per-state scale.
        trace_dt: if given, also return the trajectory on this time grid.
        method: solve_ivp method (DOP853 by default; Radau/LSODA work too).
        max_step: largest step [s]; default one tenth of the detent ringing period.
        phi0: start angle of the weight (default: rest_angle(excitation)); the weight
            starts at rest in the middle of its window.
        beta0, alpha0: initial spring end and rotor angle (default 0: spring relaxed,
            rotor in the well at 0); used to release a pre-wound spring.
        max_events: restarts allowed before giving up.

    Returns:
        ReferenceResult.
    """
    wall0, cpu0 = time.perf_counter(), time.process_time()
    duration_s = float(duration_s)
    if not duration_s > 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    if not load_ohm > 0:
        raise ValueError(f"load_ohm must be > 0, got {load_ohm}")
    unsupported = {name: getattr(params, name) for name in _EXTENSIONS if getattr(params, name, 0.0)}
    if unsupported:
        raise ValueError(f"the reference integrates the paper's model (model-notes.md); "
                         f"extension parameters must be 0, got {unsupported}")
    model = _Model(params, excitation, load_ohm)
    pp = model.pp
    well_step = math.pi / pp          # detent period in alpha
    half_well = 0.5 * well_step       # the barrier top
    elec_period = 2 * math.pi / pp    # every term is periodic in this
    if max_step is None:
        w_detent = math.sqrt(2 * pp * model.T_D / model.I_gt) if model.T_D > 0 else 0.0
        w_spring = model.eta2 * math.sqrt(model.k / model.I_gt)
        max_step = 0.1 * 2 * math.pi / max(w_detent, w_spring)
    slow_step = max_step / 4
    atol = rtol * _ATOL_SCALE

    # start state: weight at rest in the middle of its window, spring relaxed, rotor at rest
    y = np.zeros(N_STATE)
    y[I_PHI] = rest_angle(excitation, params) if phi0 is None else float(phi0)
    y[I_BETA] = float(beta0)
    y[I_TW] = float(beta0) - model.eta2 * float(alpha0)
    y[I_AL] = float(alpha0)
    centre = y[I_PHI]
    alpha_off = 0.0                   # alpha = alpha_off + y[I_AL]
    t = 0.0
    mode, s = _decide_at_rest(model, 0, model.A(0.0, y[I_PHI]), model.k * y[I_TW])
    stored0 = model.stored(y)

    alpha_well = round(float(alpha0) / well_step) * well_step
    monitor, t_below, jump_start, e_start = IDLE, 0.0, 0.0, 0.0
    jumps: list[tuple[float, float]] = []

    grid = None
    if trace_dt is not None:
        grid = np.arange(0.0, duration_s + 0.5 * trace_dt, trace_dt)
        grid = grid[grid < duration_s]   # the end time is appended to every segment's t_eval
        tr_t, tr_y, tr_off, tr_mode = [], [], [], []
    mode_code = {(FREE, 1): 1, (FREE, -1): -1, (STUCK, 0): 0, (ENGAGED, 1): 2, (ENGAGED, -1): -2,
                 (HELD, 1): 3, (HELD, -1): -3}

    causes: dict[str, int] = {}
    n_seg = 0
    stalled = 0
    neg_tau_engaged_s = 0.0
    k, D, A_of = model.k, model.D, model.A

    while t < duration_s:
        n_seg += 1
        if n_seg > max_events:
            raise ReferenceSolverError(f"more than {max_events} restarts by t = {t:.6g} s (mode {mode} {s})")
        # keep the integrated rotor angle small: shift by whole electrical periods
        n_shift = round(y[I_AL] / elec_period)
        if n_shift:
            alpha_off += n_shift * elec_period
            y[I_AL] -= n_shift * elec_period
        off = alpha_off
        events = _mode_events(model, mode, s, centre, y[I_PHI], t)
        events += _monitor_events(monitor, alpha_well - off, half_well, t_below + JUMP_END_HOLD_S, t)

        t_eval = None
        if grid is not None:  # the trace grid, plus the end time so the last state is returned
            t_eval = np.append(grid[(grid >= t)] if n_seg == 1 else grid[grid > t], duration_s)
        # while waiting for a jump to end, small steps so that a ringing peak just above the
        # threshold (shorter than a step) is not stepped over
        h_max = max_step if monitor != SLOW else min(max_step, slow_step)
        res = solve_ivp(model.rhs(mode, s), (t, duration_s), y, method=method, rtol=rtol, atol=atol,
                        max_step=h_max, events=events, t_eval=t_eval)
        if res.status < 0:
            raise ReferenceSolverError(f"solve_ivp failed at t = {t:.6g} s in mode {mode} {s}: {res.message}")
        if grid is not None:
            n_keep = len(res.t)  # the trace ends with the state at duration_s
            if n_keep > 0:
                tr_t.append(np.asarray(res.t))
                tr_y.append(np.asarray(res.y).reshape(N_STATE, n_keep))
                tr_off.append(np.full(n_keep, off))
                tr_mode.append(np.full(n_keep, mode_code[(mode, s)]))

        if res.status == 0:
            t_new = duration_s
            y_new = res.y[:, -1].copy()
            fired = None
        else:
            fired = next(i for i, te in enumerate(res.t_events) if te.size)
            t_new = float(res.t_events[fired][0])
            y_new = np.array(res.y_events[fired][0], dtype=float)
        if mode == ENGAGED and k * min(y[I_TW], y_new[I_TW]) < 0:
            neg_tau_engaged_s += t_new - t
        stalled = stalled + 1 if t_new - t <= 1e-12 * max(1.0, t) else 0
        if stalled > 50:
            raise ReferenceSolverError(f"chattering: 50 restarts without progress at t = {t:.9g} s "
                                 f"(mode {mode} {s}, monitor {monitor})")
        t, y = t_new, y_new
        if fired is None:
            break
        tag = events[fired].tag
        causes[tag] = causes.get(tag, 0) + 1

        if tag == "stop":
            y[I_PHID] = 0.0
            where = 0 if mode == FREE else s
            if where:
                centre = y[I_PHI] - s * 0.5 * D
            mode, s = _decide_at_rest(model, where, A_of(t, y[I_PHI]), k * y[I_TW])
        elif tag == "edge":
            mode = ENGAGED
        elif tag in ("slide+", "slide-"):
            mode, s = FREE, (1 if tag == "slide+" else -1)
        elif tag == "wind":
            mode = ENGAGED
        elif tag == "leave":
            centre = y[I_PHI] - s * 0.5 * D
            mode, s = FREE, -s
        elif tag in ("jump+", "jump-"):
            jump_start, e_start = t, y[I_ELOAD]
            if abs(y[I_ALD]) >= JUMP_END_SPEED_RAD_S:
                monitor = FAST
            else:
                monitor, t_below = SLOW, t
        elif tag == "slow":
            monitor, t_below = SLOW, t
        elif tag == "fast":
            monitor = FAST
        elif tag == "timer":
            jumps.append((float(jump_start), float(y[I_ELOAD] - e_start)))
            alpha_well = round((alpha_off + y[I_AL]) / well_step) * well_step
            monitor = IDLE
        if mode == ENGAGED:
            centre = float("nan")  # the window travels with the weight

    # ---- results ------------------------------------------------------------------
    stored_change = model.stored(y) - stored0
    work = y[I_WIN]
    losses = y[I_EWV] + y[I_EWC] + y[I_EROT] + y[I_ECOIL] + y[I_ELOAD]
    residual = work - losses - stored_change
    # relative to the work done (the notes' start state stores nothing); a pre-wound spring
    # counts its initial energy as input too
    denom = max(work, stored0)
    if not denom > 0:
        denom = max(abs(stored_change), losses, 1e-300)
    audit = {
        "work_in_J": float(work), "load_J": float(y[I_ELOAD]), "coil_J": float(y[I_ECOIL]),
        "weight_viscous_J": float(y[I_EWV]), "weight_coulomb_J": float(y[I_EWC]),
        "rotor_viscous_J": float(y[I_EROT]), "stored_change_J": float(stored_change),
        "residual_J": float(residual), "closure_rel": float(abs(residual) / denom),
    }
    trace = None
    if grid is not None:
        if tr_t:
            tt = np.concatenate(tr_t)
            yy = np.concatenate(tr_y, axis=1)
            offs = np.concatenate(tr_off)
            modes = np.concatenate(tr_mode)
        else:
            tt, yy, offs, modes = np.zeros(0), np.zeros((N_STATE, 0)), np.zeros(0), np.zeros(0)
        al = yy[I_AL] + offs
        trace = {"t": tt, "phi": yy[I_PHI], "beta": yy[I_BETA], "alpha": al, "alphad": yy[I_ALD],
                 "v_load": model.v_load(yy[I_AL], yy[I_ALD]), "tau_s": k * yy[I_TW], "mode": modes,
                 "load_J": yy[I_ELOAD]}
    stats = {
        "segments": n_seg, "restarts": causes, "n_rhs": model.n_rhs, "method": method, "rtol": rtol,
        "max_step_s": max_step, "neg_tau_engaged_s": neg_tau_engaged_s,
        "final_mode": f"{mode}{'+' if s > 0 else '-' if s < 0 else ''}",
        "beta_final": float(y[I_BETA]), "alpha_final": float(alpha_off + y[I_AL]),
        "incomplete_jump": (jump_start, float(y[I_ELOAD] - e_start)) if monitor != IDLE else None,
        "cpu_s": time.process_time() - cpu0,
    }
    load = float(y[I_ELOAD])
    return ReferenceResult(load_energy_J=load, mean_power_W=load / duration_s, duration_s=duration_s,
                           jumps=jumps, audit=audit, trace=trace, wall_s=time.perf_counter() - wall0,
                           stats=stats)
