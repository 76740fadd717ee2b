import math

import numpy as np

from mgs_mj.motion.excitation import BenchExcitation, ImuTable, inertial_torque
from mgs_mj.params import Params
from mgs_mj.physics.weight import rest_angle

RIG = Params.nominal()  # the 0.5-m arm, g = 9.81 m/s^2


def test_bench_inertial_closed_form_matches_finite_differences():
    """f = R thdd x_h + R thd^2 y_h + g (sin th, cos th): check against the housing's
    position differentiated numerically (docs/model.md frames)."""
    e = BenchExcitation(1.1, 25.0)
    t = np.linspace(0.1, 1.0, 7)
    h = 1e-4

    def pos(tt):  # housing position in the swing plane (x right, z up), pivot at origin
        th = e.arm(tt)[0]
        return np.stack([0.5 * np.sin(th), -0.5 * np.cos(th)], axis=-1)

    acc = (pos(t + h) - 2 * pos(t) + pos(t - h)) / h**2
    f_world = acc + np.array([0.0, 9.81])  # specific force = a - g
    th = e.arm(t)[0]
    x_h = np.stack([np.cos(th), np.sin(th)], axis=-1)   # tangential unit vector
    y_h = np.stack([-np.sin(th), np.cos(th)], axis=-1)  # toward the pivot
    fx, fy, wz, wdz = e.inertial(t, RIG)
    np.testing.assert_allclose(np.sum(f_world * x_h, axis=1), fx, atol=1e-4)
    np.testing.assert_allclose(np.sum(f_world * y_h, axis=1), fy, atol=1e-4)
    wz_p, wz_m = e.inertial(t + h, RIG)[2], e.inertial(t - h, RIG)[2]
    np.testing.assert_allclose(wdz, (wz_p - wz_m) / (2 * h), atol=1e-5)


def test_rest_angle_hangs_down_on_the_bench():
    assert math.isclose(rest_angle(BenchExcitation(1.1, 25.0), RIG), -math.pi / 2)


def test_imu_spline_reproduces_samples_and_heading():
    t = np.linspace(0, 2, 201)
    acc = np.stack([np.sin(t), 9.81 + 0 * t, 0 * t], axis=1)
    gyro = np.stack([0 * t, 0 * t, np.cos(3 * t)], axis=1)
    e = ImuTable(t, acc, gyro)
    fx, fy, wz, wdz = e.inertial(t)
    np.testing.assert_allclose(fx, np.sin(t), atol=1e-12)
    np.testing.assert_allclose(wdz[20:-20], -3 * np.sin(3 * t[20:-20]), atol=1e-3)
    np.testing.assert_allclose(e.heading(t), np.sin(3 * t) / 3, atol=1e-6)
    np.testing.assert_array_equal(e.rate(t + 0.005), e.inertial(t + 0.005)[2])  # the spline between samples too
    np.testing.assert_allclose(wz, np.cos(3 * t), atol=1e-12)


def test_inertial_torque_restores_toward_rest():
    e = BenchExcitation(1.0, 1e-9)  # essentially at rest
    for d in (0.1, -0.1):
        assert -d * inertial_torque(e, RIG.replace(m_kg=4e-3, L_m=6.6e-3), 0.0, -math.pi / 2 + d) > 0
