"""The limited stepper motor on its own (no MuJoCo): driver limits, torque law, slips."""

import math

import numpy as np
import pytest

from mgs_mj.control.stepper_motor import X_CMD, X_MISSED, X_RATE, X_SLIP, X_TH, X_THD, ArmLoad, StepperMotor

DT, N = 5e-4, 20  # physics step and steps per control interval of the environment
NO_GRAVITY = ArmLoad(inertia_kg_m2=0.02, gravity_moment_Nm=0.0)


def _drive(motor, load, targets, state=None):
    """Shaft rows and driver rate after each control interval for a target sequence."""
    x = motor.initial_state() if state is None else state
    rows, rates = [], []
    for target in targets:
        rows.append(motor.advance(x, target, N, DT, load))
        rates.append(x[X_RATE])
    return np.concatenate(rows), np.array(rates), x


def _ramped_sine(freq_hz, amp_deg, duration_s, ramp_s=2.0):
    t = N * DT * np.arange(1, int(round(duration_s / (N * DT))) + 1)
    env = np.where(t < ramp_s, 0.5 * (1 - np.cos(np.pi * np.minimum(t, ramp_s) / ramp_s)), 1.0)
    return t, math.radians(amp_deg) * env * np.sin(2 * math.pi * freq_hz * t)


def test_small_oscillation_about_a_held_microstep_has_the_tooth_stiffness_frequency():
    """J th'' = -T_hold N_r th for small lags: f = sqrt(T_hold N_r / J) / 2 pi, decaying at zeta."""
    motor = StepperMotor(damping_ratio=0.05, substep_s=2.5e-5)
    x = motor.initial_state()
    x[X_TH] = 0.2 * motor.pull_out_lag_rad  # small lag, field at 0
    rows = motor.advance(x, 0.0, 4000, DT, NO_GRAVITY)
    th = rows[:, 0]
    up = np.flatnonzero((th[:-1] < 0) & (th[1:] >= 0))
    f_meas = 1 / (np.diff(up).mean() * DT)
    J = motor.rotor_inertia_kg_m2 + NO_GRAVITY.inertia_kg_m2
    wn = math.sqrt(motor.holding_torque_Nm * motor.rotor_teeth / J)
    assert f_meas == pytest.approx(wn * math.sqrt(1 - 0.05**2) / (2 * math.pi), rel=0.01)
    peaks = [np.max(np.abs(th[a:b])) for a, b in zip(up[:-1], up[1:], strict=True)]
    zeta = np.log(peaks[0] / peaks[4]) / (4 * 2 * math.pi)
    assert zeta == pytest.approx(0.05, rel=0.15)
    assert x[X_MISSED] == 0


def test_shaft_settles_on_the_microstep_nearest_the_target():
    motor = StepperMotor(microsteps=8, max_accel_rad_s2=20.0)
    mu = motor.microstep_rad
    target = 17.4 * mu
    rows, _, x = _drive(motor, NO_GRAVITY, [target] * 300)
    assert motor.field_rad(x) == pytest.approx(17 * mu)
    assert rows[-1, 0] == pytest.approx(17 * mu, abs=1e-3 * mu)


def test_static_lag_under_gravity_is_the_tooth_torque_law():
    """At rest at th the motor supplies G sin th = T_hold sin(N_r lag)."""
    motor, load = StepperMotor(max_accel_rad_s2=20.0), ArmLoad()
    target = math.radians(20.0)
    rows, _, x = _drive(motor, load, [target] * 400)
    lag = motor.field_rad(x) - rows[-1, 0]
    expected = math.asin(load.gravity_moment_Nm * math.sin(rows[-1, 0]) / motor.holding_torque_Nm) / motor.rotor_teeth
    assert lag == pytest.approx(expected, rel=1e-3)
    assert x[X_MISSED] == 0


def test_driver_respects_its_rate_and_acceleration_limits_and_stops_at_the_target():
    motor = StepperMotor(max_rate_rad_s=3.0, max_accel_rad_s2=40.0, holding_torque_Nm=20.0)
    target = 1.0
    rows, rates, x = _drive(motor, NO_GRAVITY, [target] * 200)
    assert np.max(np.abs(rates)) <= 3.0 + 1e-12
    assert np.max(np.abs(np.diff(rates))) <= 40.0 * N * DT + 1e-9
    assert np.max(np.abs(rates)) == pytest.approx(3.0)  # the move is long enough to reach top speed
    assert x[X_CMD] == pytest.approx(target, abs=motor.microstep_rad)
    # a streamed target carries no rate, so a long move overshoots, but only a little
    assert np.max(rows[:, 0]) < target + 0.05
    # the rows are a consistent trajectory: rate[k+1] = rate[k] + dt * mean acceleration[k]
    np.testing.assert_allclose(rows[1:, 1], rows[:-1, 1] + DT * rows[:-1, 2], atol=1e-9)


def test_gentle_profile_is_tracked_without_missed_steps():
    motor, load = StepperMotor(), ArmLoad()
    t, targets = _ramped_sine(1.1, 25.0, 8.0)
    rows, _, x = _drive(motor, load, targets)
    err = rows[N - 1::N, 0] - targets  # shaft at the end of each interval vs its target
    assert x[X_MISSED] == 0
    assert np.sqrt(np.mean(err[t > 2.0] ** 2)) < math.radians(0.3)


def test_gravity_beyond_the_pull_out_torque_makes_the_motor_slip_where_the_law_says():
    """With G > T_hold a slow move upward holds until G sin th reaches T_hold, then slips."""
    motor = StepperMotor(holding_torque_Nm=1.0, max_accel_rad_s2=5.0, max_rate_rad_s=0.1)
    load = ArmLoad(inertia_kg_m2=0.02, gravity_moment_Nm=1.5)
    rows, _, x = _drive(motor, load, [math.radians(80.0)] * 900)
    th_max = np.max(rows[:, 0])
    assert th_max < math.asin(1.0 / 1.5) + motor.pull_out_lag_rad
    assert th_max > math.asin(1.0 / 1.5) - 2 * motor.pull_out_lag_rad
    assert x[X_MISSED] > 0


def test_an_over_aggressive_step_misses_whole_tooth_pitches_and_stays_off():
    motor, load = StepperMotor(), ArmLoad()  # the driver's default acceleration is beyond the motor
    rows, _, x = _drive(motor, load, [math.radians(20.0)] * 300)
    assert x[X_MISSED] > 0 and x[X_MISSED] % 4 == 0
    assert x[X_SLIP] != 0
    pitch = 2 * math.pi / motor.rotor_teeth
    offset = motor.field_rad(x) - rows[-1, 0]  # the driver thinks it is at its field angle
    static = math.asin(load.gravity_moment_Nm * math.sin(rows[-1, 0]) / motor.holding_torque_Nm) / motor.rotor_teeth
    assert offset == pytest.approx(x[X_SLIP] * pitch + static, abs=1e-3)
    assert abs(x[X_THD]) < 1e-3  # settled, in another tooth
    # the same move within the motor's torque is fine
    gentle = StepperMotor(max_accel_rad_s2=40.0)
    _, _, xg = _drive(gentle, load, [math.radians(20.0)] * 300)
    assert xg[X_MISSED] == 0


def test_pull_out_torque_falls_above_the_corner_speed():
    """The shaft never gets more than T_pk(w) = T_hold / sqrt(1 + (w/w_c)^2): asked to
    accelerate at J a = 0.85 T_hold to 10 rad/s, a motor with a 5 rad/s corner falls
    behind above ~0.62 w_c and slips; without the corner it keeps up."""
    load = ArmLoad(inertia_kg_m2=0.02, gravity_moment_Nm=0.0)

    def run(corner):
        motor = StepperMotor(corner_rad_s=corner, max_rate_rad_s=10.0, damping_ratio=1.0,
                             max_accel_rad_s2=0.85 * 2.0 / (0.02 + 4.8e-5))
        x = motor.initial_state()
        return motor, motor.advance(x, 100.0, 1200, DT, load), x

    motor, rows, x = run(5.0)
    J = motor.rotor_inertia_kg_m2 + load.inertia_kg_m2
    t_pk = motor.holding_torque_Nm / np.sqrt(1 + (rows[:, 1] / 5.0) ** 2)
    assert np.all(J * rows[:, 2] <= t_pk * 1.01)
    assert x[X_MISSED] > 0
    fast = rows[:, 1] > 0.8 * 5.0
    assert np.all(J * rows[fast, 2] < 0.85 * motor.holding_torque_Nm)  # cannot keep the driver's pace
    _, rows, x = run(1e9)
    assert x[X_MISSED] == 0
    assert rows[-1, 1] == pytest.approx(10.0, rel=1e-2)


@pytest.mark.parametrize("field, value", [("microsteps", 0), ("microsteps", 2.5), ("full_steps_per_rev", 198),
                                          ("holding_torque_Nm", -1.0), ("max_accel_rad_s2", float("nan")),
                                          ("damping_ratio", -0.1)])
def test_bad_settings_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        StepperMotor(**{field: value})


def test_bad_load_raises():
    with pytest.raises(ValueError, match="inertia_kg_m2"):
        ArmLoad(inertia_kg_m2=0.0)
