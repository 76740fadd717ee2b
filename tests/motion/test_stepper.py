import math

import numpy as np

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.motion.stepper import Stepper


def _follow(stepper, seconds=4.0, dt=5e-4):
    exc = BenchExcitation(1.1, 25.0)
    state = np.array([0.0, exc.arm(0.0)[1]])
    out = stepper.follow(0.0, dt, int(seconds / dt), exc.arm, state)
    t = dt * np.arange(out.shape[0])
    return t, out, exc.arm(t)[0]


def test_exact_drive_is_the_sinusoid():
    t, out, th = _follow(Stepper(microsteps=None))
    np.testing.assert_array_equal(out[:, 0], th)


def test_fine_microstepping_follows_closely_and_consistently():
    """The 10 Hz follower keeps the amplitude (to 0.5 %) and lags by a few degrees of
    phase (2 zeta f / f_n ~ 9 deg at 1.1 Hz), which leaves steady swinging unchanged."""
    t, out, th = _follow(Stepper(microsteps=256))
    late = t > 1.0
    amp = math.radians(25.0)
    assert abs(np.max(np.abs(out[late, 0])) / amp - 1) < 0.005
    lag = np.degrees(np.arcsin(np.max(np.abs(out[late, 0] - th[late])) / amp))
    assert 2.0 < lag < 10.0
    # the handed-over rate is consistent with the mean acceleration (semi-implicit rule)
    np.testing.assert_allclose(out[1:, 1], out[:-1, 1] + 5e-4 * out[:-1, 2], atol=1e-9)


def test_full_steps_show_stepping_ripple():
    _, fine, _ = _follow(Stepper(microsteps=256))
    _, coarse, _ = _follow(Stepper(microsteps=1))
    ripple = lambda a: np.std(np.diff(a[:, 2]))  # noqa: E731
    assert ripple(coarse) > 10 * ripple(fine)
    assert math.isclose(Stepper(microsteps=1).microstep_rad, math.radians(1.8))
