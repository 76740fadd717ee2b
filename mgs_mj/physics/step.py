"""One rigid-body step of the MGS chain: rectifier -> spring -> rotor -> load.

The rigid-body integrator (MuJoCo, or anything else) moves the weight over a step
of dt; :func:`mechanism_step` then

1. books the step's work: the inertial load's work on the weight, the weight's
   viscous and Coulomb losses, and the work the weight did on the ratchet (and the
   ratchet's own friction loss while it winds, an extension);
2. moves the backlash window and winds the spring by the motion beyond an edge
   (:func:`~mgs_mj.physics.rectifier.advance_window`);
3. integrates the rotor, eq. (12), over the same dt in RK4 sub-steps of at most
   P[P_H] with the spring end beta moving linearly (the stiff rotor is resolved at
   ~40 kHz while the weight needs ~2 kHz), integrating load, coil and rotor losses
   and the spring's input work alongside;
4. runs the jump detector each sub-step and samples the load voltage on a fixed
   grid (linear between sub-steps);
5. trips a guard (S[S_FAIL]) when the state goes non-finite or the rotor passes
   MAX_ROTOR_RAD_S, so the caller can stop with the time and the state.

Outside a jump, with the rotor below QUIET_ROTOR_RAD_S, it takes RK4 steps of at most
QUIET_SUBSTEP_S (one per rigid step up to 5e-4 s): the rotor then only creeps in its
detent well (the well's ~266 Hz is still 7 steps a period), and a break-away starts
slowly enough that the next rigid step is already fine. In a jump's ring-down, once the
rotor's swing in its well is that slow, it takes steps of RINGDOWN_SUBSTEP_S
(:func:`rotor_substep_cap`). A coil inductance or a rotor dry friction (whose smoothed
law is a stiff damper at rest) asks for more steps: h stays within their time constants.

:func:`weight_band` gives the torque law the weight must see during the next step.
"""

import math

from numba import njit

from mgs_mj.physics.generator import (
    COULOMB_SMOOTH_RAD_S,
    detent_stiffness_sc,
    detent_torque_sc,
    load_voltage,
    rotor_rk4,
)
from mgs_mj.physics.jumps import update_jump
from mgs_mj.physics.layout import (
    FAIL_NONFINITE,
    FAIL_OVERSPEED,
    MAX_ROTOR_RAD_S,
    P_BGT,
    P_BM,
    P_BM2,
    P_DASYM,
    P_DB,
    P_ETA1,
    P_ETA2,
    P_H,
    P_IGT,
    P_K,
    P_LC,
    P_POLES,
    P_RC,
    P_RL,
    P_TC,
    P_TCGT,
    P_TD,
    P_TR,
    P_VDT,
    QUIET_ROTOR_RAD_S,
    QUIET_SUBSTEP_S,
    RINGDOWN_SUBSTEP_S,
    S_ALPHA,
    S_ALPHAD,
    S_BETA,
    S_C,
    S_DPHI,
    S_ECOIL,
    S_EDGE,
    S_ELOAD,
    S_ERF,
    S_ERV,
    S_EWC,
    S_EWQ,
    S_EWV,
    S_FAIL,
    S_FAIL_T,
    S_I,
    S_INJ,
    S_NEXTV,
    S_PHI,
    S_PHID,
    S_T,
    S_VBASE,
    S_WIN,
    S_WRAT,
    S_WSPR,
)
from mgs_mj.physics.rectifier import advance_window, ratchet_band, ratchet_friction_loss
from mgs_mj.physics.spring import spring_torque


@njit(cache=True)
def weight_drag(S, P) -> float:
    """The speed-squared drag on the weight over the next step, -b_m2 phid |phid| at the rate
    of the last step [N m] (explicit, as MuJoCo applies ``qfrc_applied``; 0 without it)."""
    return -P[P_BM2] * S[S_PHID] * abs(S[S_PHID])


@njit(cache=True)
def reversal_kick(v0: float, v1: float, f_c: float, fl: float, J: float, b: float, dt: float):
    """(end rate [rad/s], friction torque [N m]) of a rigid step in which the weight may turn.

    MuJoCo's implicit friction takes the sign of the step's end rate v1, so in a step where the
    weight turns it applies the new direction's friction for the whole step, though the weight
    turns only during it: an O(dt) error at every reversal (the jogging run's jump count at
    1e-3 s; docs/model.md section 12). Here the friction (the band +-fl about the bias) switches
    only if the weight has turned by the step's start time (its rate there, v0 + dv1 / 2 with the
    old direction's friction acting, dv1, past zero); else the old direction's acts over the whole
    step. A stop (the smooth torque inside the band) stays MuJoCo's.

    v0, v1: the step's start and end rate [rad/s]; f_c: the friction torque MuJoCo applied
    [N m]; fl: the band's half-width [N m]; J: the weight's inertia about its hinge [kg m^2];
    b: the viscous damping MuJoCo applied implicitly [N m s]; dt: the step [s].
    """
    if v0 == 0.0:
        return v1, f_c
    sg = 1.0 if v0 > 0.0 else -1.0
    jh = (J + dt * b) / dt       # the implicit step's inertia over dt
    free = v1 - f_c / jh         # the end rate without the friction constraint
    dv_s, dv_f = free - v0, fl / jh
    if abs(dv_s) <= dv_f:        # the smooth torque cannot turn the weight: MuJoCo's stop stands
        return v1, f_c
    dv1 = dv_s - sg * dv_f       # the rate change with the old direction's friction
    if sg * dv1 >= 0.0:          # not slowing down: no turn
        return v1, f_c
    f = -sg * fl if sg * (v0 + 0.5 * dv1) > 0.0 else sg * fl
    return free + f / jh, f


@njit(cache=True)
def weight_band(S, P):
    """(bias torque, friction loss) [N m] the weight's hinge needs for the next step: the
    ratchet band's bias plus the weight's speed-squared drag, and the band's friction."""
    tau_s = spring_torque(S[S_BETA], S[S_ALPHA], P[P_K], P[P_ETA2])
    bias, fl = ratchet_band(S[S_EDGE], tau_s, P[P_TC], P[P_ETA1], P[P_TR])
    return bias + weight_drag(S, P), fl


@njit(cache=True)
def rotor_substep_cap(S, P) -> float:
    """The largest rotor sub-step [s] over the next rigid step: QUIET_SUBSTEP_S outside a jump
    with the rotor slower than QUIET_ROTOR_RAD_S, RINGDOWN_SUBSTEP_S inside one while it swings in
    its well with too little energy to pass that speed anywhere, else the run's P[P_H].

    The swing's energy is the kinetic energy plus the potential above the bottom of the well
    as the spring tilts it, F^2 / (2 K) for the net conservative torque F = eta2 tau_s + T_d
    (eqs. (9), (11)) and the well's stiffness K = -dF/dalpha (a harmonic well's energy above its
    minimum); its speed amplitude is sqrt(alphad^2 + F^2 / (I_gt K)). The test lets a jump's
    ring-down (about 40 % of the time a jump is open on the bench run) take the ring-down steps,
    while a swing passing a turning point (slow there, hundreds of rad/s at the bottom) or a
    rotor on a well's flank (K <= 0) keeps the fine ones.
    """
    alphad = S[S_ALPHAD]
    if abs(alphad) >= QUIET_ROTOR_RAD_S:
        return P[P_H]
    if S[S_INJ] == 0.0:
        return QUIET_SUBSTEP_S
    p, T_D, asym, alpha, eta2 = P[P_POLES], P[P_TD], P[P_DASYM], S[S_ALPHA], P[P_ETA2]
    s, c = math.sin(p * alpha), math.cos(p * alpha)  # one pair for the torque and its slope
    force = eta2 * spring_torque(S[S_BETA], alpha, P[P_K], eta2) + detent_torque_sc(s, c, T_D, asym)
    stiffness = detent_stiffness_sc(s, c, T_D, p, asym) + eta2 * eta2 * P[P_K]
    if stiffness <= 0.0 or alphad * alphad + force * force / (P[P_IGT] * stiffness) >= QUIET_ROTOR_RAD_S ** 2:
        return P[P_H]
    return max(P[P_H], RINGDOWN_SUBSTEP_S)


@njit(cache=True, inline="always")  # into the step loop's hook: see mgs_mj.sim.coupling.hook
def mechanism_step(S, P, phi: float, phid: float, A: float, tau_mech: float, dt: float,
                   vlog, jlog) -> None:
    """Advance the mechanism state S over one rigid-body step of dt [s].

    phi, phid: the weight's angle [rad] and rate [rad/s] at the end of the step;
    A: inertial torque on the weight at the start of the step [N m];
    tau_mech: the torque the rectifier, bearing friction and speed-squared drag put on the
    weight during the step (bias plus friction constraint) [N m];
    vlog: voltage buffer; sample j (at j P[P_VDT]) goes to vlog[j - S[S_VBASE]]
    (the caller drains the buffer and moves S_VBASE); jlog: jump log (see layout.J_*).
    """
    dphi = phi - S[S_PHI]
    # A force acting over the step does dt (v0 + v1) / 2 of work on the weight's kinetic energy in
    # MuJoCo's semi-implicit Euler step (v1 = v0 + dt a, then phi1 = phi0 + dt v1; dt v0 is the
    # previous step's motion): booked so, the weight's own balance closes to round-off at any dt.
    # The Coulomb loss too: T_c |dphi| would leave T_c |dphi| / 2 unbooked at every start from
    # rest (v0 = 0), which early in a run, with little work in yet, tripped the 5 % guard.
    dmean = 0.5 * (dphi + S[S_DPHI])
    S[S_WIN] += A * dmean
    S[S_EWV] += P[P_BM] * phid * dmean
    coulomb = P[P_TC] * abs(dmean)
    S[S_EWC] += coulomb
    drag = weight_drag(S, P)  # the drag of this step (S_PHID is still its start rate)
    S[S_EWQ] += -drag * dmean
    S[S_WRAT] += -(tau_mech - drag) * dmean - coulomb
    S[S_PHI], S[S_PHID], S[S_DPHI] = phi, phid, dphi

    c, edge, dbeta = advance_window(S[S_C], phi, P[P_DB], P[P_ETA1])
    S[S_ERF] += ratchet_friction_loss(S[S_EDGE], edge, dbeta, P[P_ETA1], P[P_TR])
    S[S_C], S[S_EDGE] = c, edge

    n = max(1, int(math.ceil(dt / rotor_substep_cap(S, P) - 1e-9)))
    if P[P_LC] > 0.0:  # keep RK4 inside the coil's L/R time constant
        n = max(n, int(math.ceil(dt * (P[P_RC] + P[P_RL]) / P[P_LC] - 1e-9)))
    # ... and inside the rotor drag's time constant: near rest the smoothed Coulomb drag is a
    # damper T_cgt / COULOMB_SMOOTH_RAD_S (700 b_gt at T_cgt = 1.4e-6 N m), and one quiet step of
    # 5e-4 s across it (h lambda = 13) chatters and books spurious loss (audit 7 % off).
    n = max(n, int(math.ceil(dt * (P[P_BGT] + P[P_TCGT] / COULOMB_SMOOTH_RAD_S) / P[P_IGT] - 1e-9)))
    h = dt / n
    rate = dbeta / dt
    alpha, alphad, beta, cur = S[S_ALPHA], S[S_ALPHAD], S[S_BETA], S[S_I]
    v0 = load_voltage(alpha, alphad, cur, P)
    for i in range(n):
        t0 = S[S_T] + i * h
        b0 = beta + rate * i * h
        alpha, alphad, cur, e_l, e_c, e_v, w_s = rotor_rk4(alpha, alphad, cur, b0, rate, h, P)
        S[S_ELOAD] += e_l
        S[S_ECOIL] += e_c
        S[S_ERV] += e_v
        S[S_WSPR] += w_s
        update_jump(S, P, t0 + h, alpha, alphad, h, jlog)
        v1 = load_voltage(alpha, alphad, cur, P)
        _sample_voltage(S, P, t0, h, v0, v1, vlog)
        v0 = v1
    S[S_ALPHA], S[S_ALPHAD], S[S_BETA], S[S_I] = alpha, alphad, beta + dbeta, cur
    S[S_T] = S[S_T] + dt
    if not (math.isfinite(alpha) and math.isfinite(alphad) and math.isfinite(phi) and math.isfinite(phid)):
        S[S_FAIL], S[S_FAIL_T] = FAIL_NONFINITE, S[S_T]
    elif abs(alphad) > MAX_ROTOR_RAD_S:
        S[S_FAIL], S[S_FAIL_T] = FAIL_OVERSPEED, S[S_T]


@njit(cache=True, inline="always")  # at its one call: see mgs_mj.sim.coupling.hook
def _sample_voltage(S, P, t0: float, h: float, v0: float, v1: float, vlog) -> None:
    """Write the grid samples falling in (t0, t0 + h], interpolated from v0 to v1."""
    vdt = P[P_VDT]
    while True:
        j = int(S[S_NEXTV])
        ts = j * vdt
        if ts > t0 + h + 1e-6 * vdt:  # round-off guard; samples are vdt apart
            return
        k = j - int(S[S_VBASE])
        if k < vlog.shape[0]:
            vlog[k] = v0 + (v1 - v0) * min(1.0, max(0.0, (ts - t0) / h))
        S[S_NEXTV] = j + 1.0
