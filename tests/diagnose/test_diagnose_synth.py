"""Synthetic recordings with hidden effects: valid mgs-recording/1, measurement errors as asked,
the IMU offset applied to the table only, other integrators agreeing with the default."""

import math

import numpy as np
import pytest

from mgs_mj.diagnose.effects import offset_table
from mgs_mj.diagnose.features import detect_pulses
from mgs_mj.diagnose.synth import Condition, arm_swing_table, make_recording
from mgs_mj.io.reader import read_recording
from mgs_mj.io.writer import write_recording
from mgs_mj.params import Params

BENCH = Condition("benchtop", 1.5, 25.0, 1200.0, 5.0)
IMU = Condition("imu", 1.4, 45.0, 550.0, 5.0, mount_deg=30.0)


def test_bench_recording_round_trips_through_the_format(tmp_path):
    rec = make_recording(BENCH, Params.nominal(), noise_v=0.01, rate_hz=25_000.0, seed=2)
    back = read_recording(write_recording(tmp_path / "r", rec))
    assert back.excitation == "benchtop" and back.benchtop.freq_hz == 1.5
    assert back.sample_rate_hz == pytest.approx(25_000.0, rel=1e-6)
    np.testing.assert_allclose(back.v_load_V, rec.v_load_V, atol=1e-6)


def test_noise_and_gain_are_applied_to_the_voltage():
    clean = make_recording(BENCH, Params.nominal())
    noisy = make_recording(BENCH, Params.nominal(), noise_v=0.02, gain=1.02, seed=5)
    resid = noisy.v_load_V - 1.02 * clean.v_load_V
    assert np.std(resid) == pytest.approx(0.02, rel=0.05)
    assert np.max(np.abs(noisy.v_load_V)) == pytest.approx(1.02 * np.max(np.abs(clean.v_load_V)), rel=0.03)


def test_imu_offset_changes_the_recorded_table_not_the_physics(tmp_path):
    at_axis = make_recording(IMU, Params.nominal())
    offset = make_recording(IMU, Params.nominal(), imu_offset_m=(0.05, -0.03))
    np.testing.assert_array_equal(offset.v_load_V, at_axis.v_load_V)
    np.testing.assert_allclose(offset.imu.acc, offset_table(at_axis.imu, (0.05, -0.03)).acc)
    assert read_recording(write_recording(tmp_path / "imu", offset)).excitation == "imu"


def test_mounting_angle_turns_the_specific_force_in_the_plane():
    a = arm_swing_table(Condition("imu", 1.3, 40.0, 550.0, 2.0))
    b = arm_swing_table(Condition("imu", 1.3, 40.0, 550.0, 2.0, mount_deg=90.0))
    np.testing.assert_allclose(np.hypot(a.acc[:, 0], a.acc[:, 1]), np.hypot(b.acc[:, 0], b.acc[:, 1]))
    np.testing.assert_allclose(b.acc[:, 0], a.acc[:, 1], atol=1e-9)
    thd0 = math.radians(40.0) * 2 * math.pi * 1.3  # at t = 0 the arm passes the bottom at full rate
    assert a.gyro[0, 2] == pytest.approx(thd0)
    assert a.acc[0, 1] == pytest.approx(9.81 + 0.35 * thd0**2)


@pytest.mark.parametrize("integrator", ["fine", "reference"])
def test_other_integrators_give_the_same_pulses(integrator):
    base = make_recording(BENCH, Params.nominal())
    other = make_recording(BENCH, Params.nominal(), integrator=integrator)
    ta = detect_pulses(base.v_load_V, 20_000.0, 0.25) / 20_000.0
    tb = detect_pulses(other.v_load_V, 20_000.0, 0.25) / 20_000.0
    assert ta.size == tb.size >= 4
    np.testing.assert_allclose(ta, tb, atol=0.05)  # the same engagement of the same drive cycle
    e = [float(np.sum(r.v_load_V**2)) for r in (base, other)]
    assert e[1] == pytest.approx(e[0], rel=0.03)


def test_reference_integrator_refuses_what_it_does_not_model():
    with pytest.raises(ValueError, match="bench-top"):
        make_recording(IMU, Params.nominal(), integrator="reference")
    with pytest.raises(ValueError, match="integrator"):
        make_recording(BENCH, Params.nominal(), integrator="euler")
    assert math.isfinite(make_recording(BENCH, Params.nominal().replace(L_coil_H=0.1)).v_load_V.max())
