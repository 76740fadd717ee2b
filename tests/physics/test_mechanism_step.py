"""One rigid-body step of the chain, driven kinematically (no MuJoCo)."""

import math

import numpy as np
import pytest

from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.physics.step import mechanism_step, reversal_kick, rotor_substep_cap, weight_band


def _wind(load_ohm, rate=0.5, t_end=20.0, dt=5e-4):
    """Turn the weight steadily at ``rate`` [rad/s]; return (S, jlog, vlog)."""
    p = Params.nominal()
    P = layout.pack_params(p, load_ohm, 2.5e-5)
    S = layout.initial_state(0.0)
    jlog = np.zeros((64, layout.J_SIZE))
    vlog = np.zeros(int(t_end / 5e-5) + 10)
    phi = 0.0
    for _ in range(int(t_end / dt)):
        phi += rate * dt
        mechanism_step(S, P, phi, rate, 0.0, 0.0, dt, vlog, jlog)
    return S, jlog[: int(S[layout.S_NJ])], vlog[: int(S[layout.S_NEXTV])], P


def test_first_release_when_the_spring_beats_the_detent():
    """Quasi-static winding: the rotor breaks away once eta2 tau_s ~ T_D (eq. (9), (11))."""
    S, jumps, _, P = _wind(1200.0)
    assert len(jumps) >= 2
    beta_break = P[layout.P_TD] / (P[layout.P_ETA2] * P[layout.P_K])          # spring end at break-away
    phi_break = math.radians(5.0) + P[layout.P_ETA1] * beta_break    # half the deadband, then wind
    assert jumps[0, layout.J_T0] == pytest.approx(phi_break / 0.5, rel=0.02)


@pytest.mark.parametrize("load_ohm", [550.0, 1200.0])
def test_energy_per_spring_jump_is_about_90_uJ(load_ohm):
    """Section III A: ~90 uJ per spring jump over 500-1500 ohm (here +-15 %)."""
    _, jumps, _, _ = _wind(load_ohm)
    e = jumps[:, layout.J_E]
    assert np.all(np.abs(e / 90e-6 - 1) < 0.15), e


def test_step_energy_books_close_and_voltage_is_logged_at_20_kHz():
    S, jumps, vlog, P = _wind(1200.0, t_end=10.0)
    # the spring's input equals what went to load, coil, rotor loss, and storage
    from mgs_mj.physics.generator import rotor_energy
    from mgs_mj.physics.spring import spring_energy
    stored = spring_energy(S[layout.S_BETA], S[layout.S_ALPHA], P[layout.P_K], P[layout.P_ETA2]) + rotor_energy(
        S[layout.S_ALPHA], S[layout.S_ALPHAD], S[layout.S_I], P)
    out = S[layout.S_ELOAD] + S[layout.S_ECOIL] + S[layout.S_ERV] + stored
    assert abs(S[layout.S_WSPR] - out) < 1e-6 * S[layout.S_WSPR]
    assert len(vlog) == int(round(10.0 / 5e-5)) + 1
    assert np.max(np.abs(vlog)) > 1.0  # volts during a jump (docs/model.md: 1.7-3.7 V peak)
    # the voltage samples carry the load energy: sum(v^2/R) dt ~ E_load
    assert np.sum(vlog**2) / 1200.0 * 5e-5 == pytest.approx(S[layout.S_ELOAD], rel=0.02)


def test_weight_band_is_free_inside_the_window():
    P = layout.pack_params(Params.nominal(), 1200.0, 2.5e-5)
    S = layout.initial_state(0.0)
    assert weight_band(S, P) == (0.0, P[layout.P_TC])


def test_weight_speed_squared_drag_rides_on_the_band_and_is_booked_as_its_own_loss():
    """b_m2 phid |phid| at the last step's rate is added to the band's bias, and the step books
    it as the weight's speed-squared loss (force x MuJoCo's mean step motion), not ratchet work."""
    c = 2e-7
    P = layout.pack_params(Params.nominal().replace(b_m2_Nms2=c), 1200.0, 2.5e-5)
    S = layout.initial_state(0.0)
    S[layout.S_PHID], S[layout.S_DPHI] = -8.0, -8.0 * 1e-3
    bias, fl = weight_band(S, P)
    assert bias == pytest.approx(c * 64.0) and fl == P[layout.P_TC]
    tau_mech = bias - 1e-5  # the drag plus a friction constraint torque
    mechanism_step(S, P, -9e-3, -9.0, 0.0, tau_mech, 1e-3, np.zeros(100), np.zeros((4, layout.J_SIZE)))
    dmean = 0.5 * (-9e-3 - 8e-3)
    assert S[layout.S_EWQ] == pytest.approx(c * 64.0 * -dmean)
    assert S[layout.S_WRAT] == pytest.approx(1e-5 * dmean - P[layout.P_TC] * abs(dmean))
    assert weight_band(S, P)[0] == pytest.approx(c * 81.0)  # the new rate is the next step's


def _ringing(alpha, alphad, beta=None, h=5e-5):
    """A state inside a jump with the rotor at (alpha, alphad) and the spring end at beta
    (default: relaxed against the rotor), and the packed parameters at rotor sub-step h."""
    P = layout.pack_params(Params.nominal(), 1200.0, h)
    S = layout.initial_state(0.0)
    S[layout.S_INJ], S[layout.S_ALPHA], S[layout.S_ALPHAD] = 1.0, alpha, alphad
    S[layout.S_BETA] = P[layout.P_ETA2] * alpha if beta is None else beta
    return S, P


def test_the_rotor_sub_step_cap_lets_only_a_slow_swing_in_its_well_take_ring_down_steps():
    """Outside a jump a slow rotor takes the quiet step; inside one only a swing whose speed
    amplitude (kinetic plus the well's potential above its bottom, eqs. (9), (11)) stays below
    QUIET_ROTOR_RAD_S takes the ring-down step, never finer than the run's own sub-step."""
    S, P = _ringing(0.0, 10.0)
    assert rotor_substep_cap(S, P) == layout.RINGDOWN_SUBSTEP_S  # 10 rad/s at the bottom of a well
    S[layout.S_INJ] = 0.0
    assert rotor_substep_cap(S, P) == layout.QUIET_SUBSTEP_S     # the same, outside a jump
    S, P = _ringing(0.1, 5.0)  # slow, but at the turning point of a swing ~290 rad/s at the bottom
    assert rotor_substep_cap(S, P) == P[layout.P_H]
    S, P = _ringing(0.0, 30.0)
    assert rotor_substep_cap(S, P) == P[layout.P_H]
    # at rest where a wound spring holds the rotor up the flank of its well: nothing swings
    a_eq, k, eta2 = 0.05, P[layout.P_K], P[layout.P_ETA2]
    beta = eta2 * a_eq + P[layout.P_TD] * math.sin(2 * P[layout.P_POLES] * a_eq) / (eta2 * k)
    S, P = _ringing(a_eq, 0.0, beta)
    assert rotor_substep_cap(S, P) == layout.RINGDOWN_SUBSTEP_S
    S, P = _ringing(0.0, 10.0, h=2e-4)
    assert rotor_substep_cap(S, P) == 2e-4


# ---- reversal_kick: the friction of a step in which the weight turns ----------------------------
J, FL, DT = 4.34e-7, 7.5e-5, 1e-3  # the nominal weight's inertia about its hinge [kg m^2], T_c [N m], step [s]


def test_a_stop_and_a_start_from_rest_stay_mujocos():
    # a slow weight the smooth torque cannot turn: MuJoCo stopped it (v1 = 0, |f_c| < fl)
    assert reversal_kick(0.01, 0.0, -J * 0.01 / DT, FL, J, 0.0, DT) == (0.0, -J * 0.01 / DT)
    assert reversal_kick(0.0, 0.3, -FL, FL, J, 0.0, DT) == (0.3, -FL)  # from rest: nothing turned


def test_a_weight_that_turns_late_in_the_step_keeps_the_old_directions_friction():
    """A smooth torque of -5 T_c on a weight turning forward: MuJoCo ends the step at a negative
    rate with the new direction's friction, +T_c. With the old direction's (-T_c) the step's rate
    change is dv1 = -6 T_c dt / J = -1.04 rad/s. From v0 = 0.1 rad/s the rate at the step's start
    time, v0 + dv1 / 2, is already negative: MuJoCo's friction stands. From v0 = 0.6 rad/s
    (MuJoCo's end rate still negative, -0.09 rad/s) the weight has not turned by then: the old
    direction's friction acts over the whole step, the end rate 2 T_c dt / J lower than MuJoCo's."""
    tau = -5 * FL
    for v0, switched in ((0.1, True), (0.6, False)):
        v1 = v0 + DT * (tau + FL) / J  # MuJoCo's end rate, friction +T_c
        assert v1 < 0.0
        v, f = reversal_kick(v0, v1, FL, FL, J, 0.0, DT)
        assert f == (FL if switched else -FL)
        assert v == pytest.approx(v1 if switched else v1 - 2 * FL * DT / J, rel=1e-12)
