"""Spring-jump detector: one release of the spring through the generator.

A jump starts when the rotor leaves the detent well it rests in, i.e. moves more
than half a detent period (pi / (2 p)) from the well's centre, and ends when
|alphad| has stayed below JUMP_QUIET_RAD_S for JUMP_QUIET_S; its energy is the load
energy in between. A jump is *extended* (paper Fig. 7) when the weight rewinds the
spring during the release by more than EXTENDED_WIND_FRACTION of the energy the
spring holds at break-away, (T_D / eta2)^2 / (2 k), so the first release is
overlaid with a second, degenerate one.
"""

import math

from numba import njit

from mgs_mj.physics.layout import (
    EXTENDED_WIND_FRACTION,
    J_E,
    J_EXT,
    J_PEAK,
    J_T0,
    J_T1,
    J_WIND,
    JUMP_QUIET_RAD_S,
    JUMP_QUIET_S,
    P_ETA2,
    P_K,
    P_POLES,
    P_TD,
    S_ELOAD,
    S_INJ,
    S_JE0,
    S_JPEAK,
    S_JT0,
    S_JW0,
    S_NJ,
    S_QUIET,
    S_WELL,
    S_WSPR,
)


@njit(cache=True, inline="always")  # at its one call: see mgs_mj.sim.coupling.hook
def update_jump(S, P, t: float, alpha: float, alphad: float, h: float, jlog) -> None:
    """Advance the detector by one rotor sub-step ending at time t [s]."""
    p = P[P_POLES]
    period = math.pi / p
    if S[S_INJ] == 0.0:
        if abs(alpha - S[S_WELL]) > 0.5 * period:
            S[S_INJ] = 1.0
            S[S_JT0], S[S_JE0], S[S_JW0] = t, S[S_ELOAD], S[S_WSPR]
            S[S_QUIET] = 0.0
            S[S_JPEAK] = abs(alphad)
        return
    S[S_JPEAK] = max(S[S_JPEAK], abs(alphad))
    if abs(alphad) < JUMP_QUIET_RAD_S:
        S[S_QUIET] += h
    else:
        S[S_QUIET] = 0.0
    if S[S_QUIET] >= JUMP_QUIET_S:
        n = int(S[S_NJ])
        if n < jlog.shape[0]:
            energy = S[S_ELOAD] - S[S_JE0]
            wind = S[S_WSPR] - S[S_JW0]
            jlog[n, J_T0], jlog[n, J_T1] = S[S_JT0], t
            jlog[n, J_E], jlog[n, J_PEAK], jlog[n, J_WIND] = energy, S[S_JPEAK], wind
            e_break = 0.5 * (P[P_TD] / P[P_ETA2]) ** 2 / P[P_K]
            jlog[n, J_EXT] = 1.0 if wind > EXTENDED_WIND_FRACTION * e_break else 0.0
        S[S_NJ] = n + 1
        S[S_INJ] = 0.0
        S[S_WELL] = period * round(alpha / period)
