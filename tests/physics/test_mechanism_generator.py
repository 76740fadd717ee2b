"""Generator, eqs. (7)-(12), (14): conservation, energy bookkeeping, MuJoCo cross-checks."""

import math

import mujoco
import numpy as np
import pytest

from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.physics.generator import (
    detent_energy,
    detent_stiffness_sc,
    detent_torque,
    detent_torque_sc,
    emf,
    load_voltage,
    rotor_energy,
    rotor_rk4,
)
from mgs_mj.physics.spring import spring_energy


def _P(**kw):
    load = kw.pop("load_ohm", 1200.0)
    return layout.pack_params(Params.nominal().replace(**kw), load, 2.5e-6)


def _spin(P, alpha, alphad, beta, t_end, h, i=0.0):
    e = np.zeros(4)
    for _ in range(int(round(t_end / h))):
        alpha, alphad, i, *de = rotor_rk4(alpha, alphad, i, beta, 0.0, h, P)
        e += de
    return alpha, alphad, i, e


def test_detent_energy_is_the_potential_of_the_detent_torque():
    for asym in (0.0, 0.3):
        a = np.linspace(-1, 1, 2001)
        V = np.array([detent_energy(x, 1.1e-5, 7, asym) for x in a])
        T = np.array([detent_torque(x, 1.1e-5, 7, asym) for x in a])
        np.testing.assert_allclose(-np.gradient(V, a), T, atol=2e-8)
    assert detent_torque(0.01, 1.1e-5, 7) < 0 < detent_torque(-0.01, 1.1e-5, 7)  # wells at n pi / p


def test_detent_stiffness_is_minus_the_slope_of_the_detent_torque_and_the_sine_cosine_form_agrees():
    """detent_stiffness_sc = -dT_d/dalpha (2 p T_D at a well's bottom); eq. (11) from sin/cos of p alpha
    (sin 2 p alpha = 2 s c) is the same torque as from sin(2 p alpha) itself."""
    a = np.linspace(-1, 1, 4001)
    for asym in (0.0, 0.3):
        T = np.array([detent_torque(x, 1.1e-5, 7, asym) for x in a])
        K = np.array([detent_stiffness_sc(math.sin(7 * x), math.cos(7 * x), 1.1e-5, 7, asym) for x in a])
        np.testing.assert_allclose(K[1:-1], -np.gradient(T, a)[1:-1], atol=2e-7)  # K reaches 2 p T_D (1 + e) ~ 2e-4
        direct = -1.1e-5 * (1.0 + asym * np.cos(7 * a)) * np.sin(14 * a)
        sc = np.array([detent_torque_sc(math.sin(7 * x), math.cos(7 * x), 1.1e-5, asym) for x in a])
        np.testing.assert_allclose(sc, direct, rtol=0, atol=1e-19)
    assert detent_stiffness_sc(0.0, 1.0, 1.1e-5, 7) == pytest.approx(2 * 7 * 1.1e-5)


def test_lossless_rotor_conserves_spring_rotor_detent_energy():
    P = _P(b_gt_Nms=0.0, load_ohm=1e15)
    beta = 6.0  # wound past the detent: the rotor runs
    e0 = spring_energy(beta, 0.0, P[layout.P_K], P[layout.P_ETA2]) + rotor_energy(0.0, 0.0, 0.0, P)
    a, ad, i, _ = _spin(P, 0.0, 0.0, beta, 0.01, 2.5e-6)
    assert abs(ad) > 100  # it did run
    e1 = spring_energy(beta, a, P[layout.P_K], P[layout.P_ETA2]) + rotor_energy(a, ad, i, P)
    assert abs(e1 - e0) / e0 < 1e-8


@pytest.mark.parametrize("ext", [{}, {"L_coil_H": 0.05, "b_gt2_Nms2": 1e-12, "T_cgt_Nm": 1e-7, "detent_asym": 0.2}])
def test_one_release_books_every_joule(ext):
    P = _P(**ext)
    beta = 5.7
    e0 = spring_energy(beta, 0.0, P[layout.P_K], P[layout.P_ETA2]) + rotor_energy(0.0, 0.0, 0.0, P)
    a, ad, i, (e_load, e_coil, e_mech, _) = _spin(P, 0.0, 0.0, beta, 0.2, 2.5e-6)
    e1 = spring_energy(beta, a, P[layout.P_K], P[layout.P_ETA2]) + rotor_energy(a, ad, i, P)
    assert e_load > 30e-6  # a real jump
    assert abs(e0 - e1 - e_load - e_coil - e_mech) < 1e-6 * e0
    if not ext:  # the resistive divider of eq. (14)
        assert math.isclose(e_coil / e_load, 320 / 1200, rel_tol=1e-9)


def test_spring_work_quadrature_is_exact_for_a_fixed_rotor():
    P = _P(I_gt_kg_m2=1e6)  # a rotor too heavy to move
    _, _, _, _, _, _, w = rotor_rk4(0.0, 0.0, 0.0, 1.0, 2.0, 0.5, P)
    # integral of k (beta0 + 2 t) d(beta) over beta 1 -> 2 with the rotor still
    assert math.isclose(w, P[layout.P_K] * (2.0**2 - 1.0**2) / 2, rel_tol=1e-6)


def test_load_voltage_is_the_divider_of_the_emf():
    P = _P()
    e = emf(0.3, 500.0, 7, 7e-4)
    assert math.isclose(load_voltage(0.3, 500.0, 0.0, P), e * 1200 / 1520)


ROTOR_XML = """
<mujoco>
  <option timestep="2e-6" integrator="RK4"/>
  <worldbody>
    <body name="rotor">
      <joint name="rotor" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1e-4" diaginertia="2.75e-11 2.75e-11 5.5e-11"/>
    </body>
  </worldbody>
  <actuator>
    <dcmotor name="gen" joint="rotor" input="none" resistance="{R}" motorconst="{K} {K}"
             cogging="{T_D} 14 3.141592653589793"/>
  </actuator>
</mujoco>
"""


def _mujoco_spin(R, K, T_D, alpha0, alphad0, t_end):
    m = mujoco.MjModel.from_xml_string(ROTOR_XML.format(R=R, K=K, T_D=T_D))
    d = mujoco.MjData(m)
    d.qpos[0], d.qvel[0] = alpha0, alphad0
    mujoco.mj_step(m, d, nstep=int(round(t_end / m.opt.timestep)))
    return d.qpos[0], d.qvel[0]


def test_detent_well_frequency_matches_mujoco_dcmotor_cogging():
    """MuJoCo's native cogging torque and eq. (11) ring at the same well frequency."""
    P = _P(b_gt_Nms=0.0, load_ohm=1e15)
    a0 = 0.01
    w_theory = math.sqrt(2 * 7 * 1.1e-5 / 5.5e-11)  # ~1673 rad/s, the ~266 Hz of docs/model.md
    t_half = math.pi / w_theory
    a_ours, _, _, _ = _spin(P, a0, 0.0, 0.0, t_half, 2e-6)
    a_mj, _ = _mujoco_spin(1e12, 1e-12, 1.1e-5, a0, 0.0, t_half)
    assert a_ours < -0.99 * a0 and a_mj < -0.99 * a0  # half a period later: the other side
    assert abs(a_ours - a_mj) < 2e-3 * a0


def test_em_braking_averages_to_dcmotor_with_rms_constant():
    """Spinning fast, sin^2(p alpha) averages to 1/2: eq. (8) brakes like a DC motor with
    K = p Phi / sqrt(2). Cross-check against MuJoCo's <dcmotor> spin-down."""
    P = _P(b_gt_Nms=0.0, T_D_Nm=0.0, k_Nm_per_rad=1e-30, load_ohm=880.0)
    R = 320.0 + 880.0
    K = 7 * 7e-4 / math.sqrt(2)
    _, ad_ours, _, _ = _spin(P, 0.0, 900.0, 0.0, 0.003, 2e-6)
    _, ad_mj = _mujoco_spin(R, K, 0.0, 0.0, 900.0, 0.003)
    tau = 5.5e-11 * R / K**2
    assert math.isclose(ad_mj, 900 * math.exp(-0.003 / tau), rel_tol=1e-4)
    assert ad_ours < 0.7 * 900  # really braked
    assert math.isclose(ad_ours, ad_mj, rel_tol=0.02)
