"""Named slots of the mechanism's parameter vector ``P`` and state vector ``S``.

The compiled step functions take flat float64 arrays (numba needs no objects), so
each slot has one name here; :func:`pack_params` fills ``P`` from
:class:`mgs_mj.params.Params`. Units are SI.
"""

from __future__ import annotations

import math

import numpy as np

from mgs_mj.params import Params


def slots(names: tuple[str, ...], wanted: str) -> tuple[int, ...]:
    """The indices of the space-separated ``wanted`` names in ``names``, which must name
    every slot exactly once (so a layout is kept in one tuple, never numbered by hand)."""
    order = wanted.split()
    if sorted(order) != sorted(names) or len(set(names)) != len(names):
        raise ValueError(f"slot names {order} do not cover the layout {names} once each")
    return tuple(names.index(n) for n in order)


# ---- parameter vector P (SI) ----------------------------------------------------------
PARAM_SLOTS = (
    "m_kg", "L_m", "J_kg_m2",                 # weight mass, eccentricity, I + m L^2, eq. (5)
    "b_m_Nms", "T_c_Nm",                      # weight viscous and Coulomb losses, eq. (5)
    "deadband_rad", "eta1",                   # rectifier deadband, weight-to-spring ratio
    "k_Nm_per_rad",                           # spring stiffness, eq. (9)
    "I_gt_kg_m2", "pole_pairs", "Phi_max_Vs",  # rotor inertia, pole pairs, flux, eqs. (7), (12)
    "T_D_Nm", "R_c_ohm", "eta2", "b_gt_Nms",  # detent, coil resistance, spring-to-rotor ratio, rotor viscous
    "R_l_ohm",                                # load, eq. (14)
    "rotor_substep_s", "voltage_dt_s",        # rotor sub-step while it runs, load-voltage sample interval
    "L_coil_H", "b_gt2_Nms2", "T_cgt_Nm", "detent_asym",  # extensions: coil L, quadratic and Coulomb
    "b_m2_Nms2", "T_r_Nm",                    # rotor drag, detent imbalance, quadratic weight drag,
                                              # the ratchet's dry friction while it winds
)
(P_M, P_L, P_J, P_BM, P_TC, P_DB, P_ETA1, P_K, P_IGT, P_POLES, P_PHI, P_TD, P_RC, P_ETA2, P_BGT, P_RL, P_H,
 P_VDT, P_LC, P_BGT2, P_TCGT, P_DASYM, P_BM2, P_TR) = slots(PARAM_SLOTS, """m_kg L_m J_kg_m2 b_m_Nms T_c_Nm deadband_rad
    eta1 k_Nm_per_rad I_gt_kg_m2 pole_pairs Phi_max_Vs T_D_Nm R_c_ohm eta2 b_gt_Nms R_l_ohm rotor_substep_s
    voltage_dt_s L_coil_H b_gt2_Nms2 T_cgt_Nm detent_asym b_m2_Nms2 T_r_Nm""")
P_SIZE = len(PARAM_SLOTS)

# ---- state vector S (SI) --------------------------------------------------------------
STATE_SLOTS = (
    "t_s", "phi_rad", "window_c_rad",         # time, weight angle at the last step, backlash window centre
    "edge",                                   # -1, 0, +1: which ratchet edge the weight is against
    "beta_rad",                               # spring's rectifier-side end (never decreases)
    "alpha_rad", "alphad_rad_s",              # rotor angle and rate
    # energy audit accumulators [J]: work of the inertial load on the weight, electrical energy
    # in R_l and R_c, rotor viscous loss, weight viscous, Coulomb and speed-squared losses, the
    # ratchet's friction loss, work the weight does on the ratchet, work the rectifier does on the
    # spring (integral of tau_s dbeta)
    "work_in_J", "load_J", "coil_J", "rotor_viscous_J", "weight_viscous_J", "weight_coulomb_J",
    "weight_quadratic_J", "ratchet_friction_J", "ratchet_J", "spring_in_J",
    # jump detector: 1 while a jump runs, the detent well the rotor rests in [rad], the jump's
    # start time [s], load energy and spring work then [J], time the rotor has been quiet
    # during it [s], its peak |alphad| [rad/s], jumps logged
    "in_jump", "well_rad", "jump_t0_s", "jump_load0_J", "jump_spring0_J", "quiet_s", "jump_peak_rad_s",
    "n_jumps",
    "next_v", "v_base",                       # next voltage sample index (at next_v * P_VDT); the index
                                              # at the start of the caller's buffer
    "phid_rad_s",                             # weight rate at the last step
    "dphi_rad",                               # the weight's motion over the last step (dt times its
                                              # rate at the start of this one, in MuJoCo's semi-implicit step)
    "coil_A",                                 # coil current (a state only with coil inductance)
    "fail", "fail_t_s",                       # guard tripped (FAIL_*) and when
    "stored0_J",                              # energy stored at the start (a pre-wound spring) [J]
)
(S_T, S_PHI, S_C, S_EDGE, S_BETA, S_ALPHA, S_ALPHAD, S_WIN, S_ELOAD, S_ECOIL, S_ERV, S_EWV, S_EWC, S_EWQ, S_ERF, S_WRAT,
 S_WSPR, S_INJ, S_WELL, S_JT0, S_JE0, S_JW0, S_QUIET, S_JPEAK, S_NJ, S_NEXTV, S_VBASE, S_PHID, S_DPHI, S_I, S_FAIL,
 S_FAIL_T, S_STORED0) = slots(STATE_SLOTS, """t_s phi_rad window_c_rad edge beta_rad alpha_rad alphad_rad_s
    work_in_J load_J coil_J rotor_viscous_J weight_viscous_J weight_coulomb_J weight_quadratic_J ratchet_friction_J
    ratchet_J spring_in_J in_jump
    well_rad jump_t0_s
    jump_load0_J jump_spring0_J quiet_s jump_peak_rad_s n_jumps next_v v_base phid_rad_s dphi_rad coil_A fail
    fail_t_s stored0_J""")
S_SIZE = len(STATE_SLOTS)

# guard codes
FAIL_NONFINITE, FAIL_OVERSPEED = 1.0, 2.0
MAX_ROTOR_RAD_S = 6000.0     # ~57,000 rpm: 6x the nominal peak; beyond it the run is unphysical

# ---- jump log: one row per completed spring jump ------------------------------------
JUMP_COLUMNS = ("start_s", "end_s", "energy_J", "peak_rotor_rad_s", "spring_work_J", "extended")
"""start and end time [s], energy to the load [J], peak |rotor rate| [rad/s], net work the
rectifier did on the spring during the jump [J] (negative: the weight rewound it less
than the jump released), extended jump 0/1."""
J_T0, J_T1, J_E, J_PEAK, J_WIND, J_EXT = (JUMP_COLUMNS.index(c) for c in (
    "start_s", "end_s", "energy_J", "peak_rotor_rad_s", "spring_work_J", "extended"))
J_SIZE = len(JUMP_COLUMNS)


class JumpLog(np.ndarray):
    """The jump log as an (n, J_SIZE) float array whose columns are also named
    attributes (``log.energy_J``, ``log.start_s``, ...: the names of JUMP_COLUMNS)."""

    def __new__(cls, rows: np.ndarray) -> JumpLog:
        return np.asarray(rows, dtype=float).reshape(-1, J_SIZE).view(cls)

    def __getattr__(self, name: str) -> np.ndarray:
        if name in JUMP_COLUMNS:
            return np.asarray(self)[:, JUMP_COLUMNS.index(name)]
        raise AttributeError(name)

# jump detector constants (shared with the reference integrator's definition)
JUMP_QUIET_RAD_S = 5.0       # rotor "quiet" below this speed [rad/s]
JUMP_QUIET_S = 0.010         # ... for this long ends a jump [s]
EXTENDED_WIND_FRACTION = 0.5  # spring rewound during a jump > this x its break-away energy: extended
QUIET_ROTOR_RAD_S = 20.0     # below this, outside a jump, the rotor takes sub-steps of at most ...
QUIET_SUBSTEP_S = 5e-4       # ... this [s]: the ~266 Hz detent well still 7 sub-steps a period
RINGDOWN_SUBSTEP_S = 1.25e-4  # ... and in a jump's ring-down below that speed amplitude, this [s] (30 a period:
#                             RK4 then loses ~1e-6 of the swing's energy a sub-step, unbooked; at 5e-4 s, 5e-3)


def pack_params(params: Params, load_ohm: float, rotor_substep_s: float,
                voltage_dt_s: float = 5e-5) -> np.ndarray:
    """The parameter vector P for a run with ``load_ohm``, rotor sub-step [s] and
    voltage sample interval [s]."""
    P = np.zeros(P_SIZE)
    P[P_M], P[P_L], P[P_J] = params.m_kg, params.L_m, params.J_w
    P[P_BM], P[P_TC] = params.b_m_Nms, params.T_c_Nm
    P[P_DB], P[P_ETA1] = math.radians(params.deadband_deg), params.eta1
    P[P_K] = params.k_Nm_per_rad
    P[P_IGT], P[P_POLES], P[P_PHI] = params.I_gt_kg_m2, params.pole_pairs, params.Phi_max_Vs
    P[P_TD], P[P_RC], P[P_ETA2], P[P_BGT] = params.T_D_Nm, params.R_c_ohm, params.eta2, params.b_gt_Nms
    P[P_RL] = load_ohm
    P[P_H] = rotor_substep_s
    P[P_VDT] = voltage_dt_s
    P[P_LC], P[P_BGT2], P[P_TCGT] = params.L_coil_H, params.b_gt2_Nms2, params.T_cgt_Nm
    P[P_DASYM], P[P_BM2], P[P_TR] = params.detent_asym, params.b_m2_Nms2, params.T_r_Nm
    return P


def initial_state(phi0: float, beta0: float = 0.0, k: float = 0.0) -> np.ndarray:
    """Start state (docs/model.md): weight at rest at ``phi0`` [rad] mid-window, rotor at rest
    in the detent well at alpha = 0, the spring relaxed or pre-wound by ``beta0`` [rad] (its
    twist beta - eta2 alpha; ``k`` [N m/rad] books its energy k beta0^2 / 2 as stored at the start)."""
    S = np.zeros(S_SIZE)
    S[S_PHI] = S[S_C] = phi0
    S[S_BETA] = beta0
    S[S_STORED0] = 0.5 * k * beta0 * beta0
    S[S_NEXTV] = S[S_VBASE] = 1.0  # sample 0 (t = 0, rotor at rest) is 0 V, not buffered
    return S
