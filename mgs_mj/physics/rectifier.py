"""Two-ratchet mechanical rectifier with backlash deadband and anti-return click.

docs/model.md, section 7 "The two-ratchet rectifier": a window of total width D = deadband
travels with the weight. Inside it the weight is free (eq. (5)). At the + edge
moving + (or the - edge moving -) a ratchet is engaged: the spring end beta
advances by |dphi| / eta1 and the weight feels tau_s / eta1 against its motion
(eq. (13)). A reversal leaves the edge, so the weight crosses the whole window
before the other ratchet engages. The click keeps beta from ever decreasing.

Against an edge the one-way ratchet makes the weight's friction band asymmetric:
at the + edge motion + is resisted by T_c + tau_s/eta1 (+ T_r, the ratchet's own dry
friction while it winds, an extension: 0 in the paper's model) and motion - by T_c alone.
:func:`ratchet_band` hands that band to MuJoCo's friction constraint as a bias
torque of half the spring term plus a symmetric friction loss, so the constraint
solver resolves stick, slip and hold at the edge in one implicit step.
"""

from numba import njit

EDGE_TOL_RAD = 1e-9
"""A weight within this of an edge [rad] counts as against it (round-off guard)."""


@njit(cache=True)
def ratchet_band(edge: float, tau_s: float, T_c: float, eta1: float, T_r: float = 0.0):
    """(bias torque [N m], friction loss [N m]) on the weight's hinge.

    edge: -1, 0 or +1 (which ratchet the weight is against); tau_s: spring moment [N m];
    T_r: the ratchet's dry friction while it winds [N m]. The resulting band is
    [-T_c, T_c + tau_s/eta1 + T_r] at the + edge, its mirror at the - edge and
    [-T_c, T_c] inside the window.
    """
    half = 0.5 * (max(tau_s, 0.0) / eta1 + T_r) if edge != 0.0 else 0.0
    return -edge * half, T_c + half


@njit(cache=True)
def advance_window(c: float, phi: float, deadband: float, eta1: float):
    """Move the window to the weight's new angle ``phi``.

    Returns (window centre [rad], edge -1/0/+1, dbeta [rad] >= 0): the part of the
    motion beyond an edge drags the window and winds the spring by |dphi|/eta1.
    """
    half = 0.5 * deadband
    u = phi - c
    if u >= half - EDGE_TOL_RAD:
        over = max(u - half, 0.0)
        return c + over, 1.0, over / eta1
    if u <= -half + EDGE_TOL_RAD:
        over = max(-half - u, 0.0)
        return c - over, -1.0, over / eta1
    return c, 0.0, 0.0


@njit(cache=True)
def ratchet_friction_loss(edge_before: float, edge: float, dbeta: float, eta1: float, T_r: float) -> float:
    """The ratchet's friction loss over a step [J]: T_r times the weight's motion beyond the
    edge (eta1 dbeta), when the weight was against that edge at the step's start (the band
    MuJoCo applied during the step carried T_r only then)."""
    return T_r * eta1 * dbeta if edge_before != 0.0 and edge == edge_before else 0.0
