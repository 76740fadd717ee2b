"""Claw-pole generator with detent and a resistive load, eqs. (7)-(12) and (14).

Flux linkage Phi_f = Phi_max cos(p alpha) (7); EMF e = -dPhi_f/dt =
p Phi_max sin(p alpha) alphad; current i = e / (R_c + R_l) (coil inductance
neglected, as in the paper); T_em = -p Phi_max sin(p alpha) i (8); detent
T_d = -T_D sin(2 p alpha) (11); rotor law (12):
    I_gt alphadd = eta2 tau_s + T_em + T_d - b_gt alphad.

Extensions (parameters default to 0, which is the paper's model): coil inductance
L di/dt = e - (R_c + R_l) i, a quadratic and a (smoothed) Coulomb rotor drag, and a
well-to-well detent imbalance T_d = -T_D (1 + e cos p alpha) sin 2 p alpha.
"""

import math

from numba import njit

from mgs_mj.physics.layout import (
    P_BGT,
    P_BGT2,
    P_DASYM,
    P_ETA2,
    P_IGT,
    P_K,
    P_LC,
    P_PHI,
    P_POLES,
    P_RC,
    P_RL,
    P_TCGT,
    P_TD,
)
from mgs_mj.physics.spring import spring_torque

COULOMB_SMOOTH_RAD_S = 1.0
"""Speed scale of the rotor Coulomb drag's tanh smoothing [rad/s]."""


@njit(cache=True)
def detent_torque(alpha: float, T_D: float, p: float, asym: float = 0.0) -> float:
    """Detent (cogging) torque on the rotor, eq. (11) [N m] (asym: well imbalance)."""
    return detent_torque_sc(math.sin(p * alpha), math.cos(p * alpha), T_D, asym)


@njit(cache=True)
def detent_torque_sc(s: float, c: float, T_D: float, asym: float = 0.0) -> float:
    """Eq. (11) from s = sin(p alpha) and c = cos(p alpha) [N m]: sin(2 p alpha) = 2 s c, so the
    rotor's inner loop, which needs s for the EMF anyway, takes one sine-cosine pair per
    evaluation instead of two sines (and a cosine with an imbalance)."""
    return -T_D * (1.0 + asym * c) * (2.0 * s * c)


@njit(cache=True)
def detent_stiffness_sc(s: float, c: float, T_D: float, p: float, asym: float = 0.0) -> float:
    """-dT_d/dalpha of eq. (11) [N m/rad] from s = sin(p alpha) and c = cos(p alpha): the detent
    well's stiffness (2 p T_D at a well's bottom)."""
    s2, c2 = 2.0 * s * c, c * c - s * s
    return T_D * (2.0 * p * (1.0 + asym * c) * c2 - asym * p * s * s2)


@njit(cache=True)
def detent_energy(alpha: float, T_D: float, p: float, asym: float = 0.0) -> float:
    """Detent potential, zero in the well at alpha = 0 [J]: the integral of -T_d."""
    base = (1.0 - math.cos(2.0 * p * alpha)) / (2.0 * p)
    extra = 0.5 * ((1.0 - math.cos(3.0 * p * alpha)) / (3.0 * p) + (1.0 - math.cos(p * alpha)) / p)
    return T_D * (base + asym * extra)


@njit(cache=True)
def emf(alpha: float, alphad: float, p: float, Phi: float) -> float:
    """Open-circuit EMF e = -dPhi_f/dt [V]."""
    return p * Phi * math.sin(p * alpha) * alphad


@njit(cache=True)
def rotor_derivs(alpha: float, alphad: float, i: float, beta: float, P):
    """Right side of eq. (12) (and of the coil current with inductance).

    ``i`` is the coil current [A], used only when P[P_LC] > 0; otherwise the current
    is e / (R_c + R_l). Returns (alphadd [rad/s^2], di/dt [A/s], load power [W],
    coil power [W], rotor mechanical loss [W], spring moment tau_s [N m], current [A]).
    """
    p = P[P_POLES]
    tau_s = spring_torque(beta, alpha, P[P_K], P[P_ETA2])
    s, c = math.sin(p * alpha), math.cos(p * alpha)
    kphi = p * P[P_PHI] * s
    r_tot = P[P_RC] + P[P_RL]
    didt = 0.0
    if P[P_LC] > 0.0:
        didt = (kphi * alphad - r_tot * i) / P[P_LC]
    else:
        i = kphi * alphad / r_tot
    t_em = -kphi * i
    drag = P[P_BGT] * alphad
    if P[P_BGT2] != 0.0:  # extensions off (the paper's model): the same sum bit for bit, no tanh
        drag += P[P_BGT2] * alphad * abs(alphad)
    if P[P_TCGT] != 0.0:
        drag += P[P_TCGT] * math.tanh(alphad / COULOMB_SMOOTH_RAD_S)
    t_d = detent_torque_sc(s, c, P[P_TD], P[P_DASYM])
    acc = (P[P_ETA2] * tau_s + t_em + t_d - drag) / P[P_IGT]
    return acc, didt, P[P_RL] * i * i, P[P_RC] * i * i, drag * alphad, tau_s, i


@njit(cache=True)
def load_voltage(alpha: float, alphad: float, i: float, P) -> float:
    """Voltage across the load resistor, R_l i [V] (eq. (14): P = v^2 / R_l)."""
    if P[P_LC] > 0.0:
        return P[P_RL] * i
    return P[P_RL] * emf(alpha, alphad, P[P_POLES], P[P_PHI]) / (P[P_RC] + P[P_RL])


@njit(cache=True)
def rotor_rk4(alpha: float, alphad: float, i: float, beta0: float, dbeta_dt: float, h: float, P):
    """One classical RK4 step of eq. (12) over h [s], the spring end moving linearly
    beta(t) = beta0 + dbeta_dt t, with the power terms integrated as extra states
    (so the energy audit is as accurate as the motion).

    Returns (alpha, alphad, i, load J, coil J, rotor mechanical loss J, spring work J),
    energies over the step; spring work is the integral of tau_s dbeta.
    """
    a1, d1, pl1, pc1, pv1, ts1, _ = rotor_derivs(alpha, alphad, i, beta0, P)
    x2, v2, i2 = alpha + 0.5 * h * alphad, alphad + 0.5 * h * a1, i + 0.5 * h * d1
    a2, d2, pl2, pc2, pv2, ts2, _ = rotor_derivs(x2, v2, i2, beta0 + 0.5 * h * dbeta_dt, P)
    x3, v3, i3 = alpha + 0.5 * h * v2, alphad + 0.5 * h * a2, i + 0.5 * h * d2
    a3, d3, pl3, pc3, pv3, ts3, _ = rotor_derivs(x3, v3, i3, beta0 + 0.5 * h * dbeta_dt, P)
    x4, v4, i4 = alpha + h * v3, alphad + h * a3, i + h * d3
    a4, d4, pl4, pc4, pv4, ts4, _ = rotor_derivs(x4, v4, i4, beta0 + h * dbeta_dt, P)
    w = h / 6.0
    alpha_n = alpha + w * (alphad + 2.0 * v2 + 2.0 * v3 + v4)
    alphad_n = alphad + w * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    i_n = i + w * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
    e_load = w * (pl1 + 2.0 * pl2 + 2.0 * pl3 + pl4)
    e_coil = w * (pc1 + 2.0 * pc2 + 2.0 * pc3 + pc4)
    e_visc = w * (pv1 + 2.0 * pv2 + 2.0 * pv3 + pv4)
    w_spring = w * dbeta_dt * (ts1 + 2.0 * ts2 + 2.0 * ts3 + ts4)
    return alpha_n, alphad_n, i_n, e_load, e_coil, e_visc, w_spring


@njit(cache=True)
def rotor_energy(alpha: float, alphad: float, i: float, P) -> float:
    """Rotor kinetic, detent potential and coil magnetic energy [J]."""
    return (0.5 * P[P_IGT] * alphad * alphad + detent_energy(alpha, P[P_TD], P[P_POLES], P[P_DASYM])
            + 0.5 * P[P_LC] * i * i)
