"""Every MJCF file in models/ compiles and steps without MuJoCo warnings (as
mujoco_menagerie's model_test does), and load_model applies the parameters."""

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mgs_mj.params import Params
from mgs_mj.sim import model as mdl

MODEL_FILES = sorted(Path(mdl.MODELS_DIR).glob("*.xml"))


def test_models_dir_has_the_scenes():
    assert {p.name for p in MODEL_FILES} >= set(mdl.SCENES.values())


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: p.name)
def test_model_steps_without_warnings(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    for _ in range(int(1.0 / m.opt.timestep)):
        d.qfrc_applied[:] = 1e-5 * rng.standard_normal(m.nv)
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos))
    assert sum(w.number for w in d.warning) == 0, [(i, w.number) for i, w in enumerate(d.warning) if w.number]


@pytest.mark.parametrize("scene", sorted(mdl.SCENES))
def test_named_elements_exist(scene):
    m = mujoco.MjModel.from_xml_path(str(mdl.scene_path(scene)))
    for joint in (mdl.WEIGHT_JOINT, mdl.ROTOR_JOINT, mdl.BARREL_JOINT):
        m.joint(joint)
    m.sensor(mdl.ACC_SENSOR)
    m.sensor(mdl.GYRO_SENSOR)
    m.site("imu")
    m.camera("closeup")


def test_load_model_applies_params():
    p = Params.nominal().replace(m_kg=5e-3, L_m=7e-3, b_m_Nms=2e-6, T_c_Nm=1e-4, arm_length_m=0.4)
    m = mdl.load_model("benchtop", p, 2e-4)
    w = m.body("weight")
    assert math.isclose(w.mass[0], 5e-3) and math.isclose(w.ipos[0], 7e-3)
    assert math.isclose(w.inertia[2], p.I_cm_kg_m2)
    dof = m.joint(mdl.WEIGHT_JOINT).dofadr[0]
    assert math.isclose(m.dof_damping[dof], 2e-6) and math.isclose(m.dof_frictionloss[dof], 1e-4)
    assert m.opt.timestep == 2e-4
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    pivot, site = d.body("arm").xpos, d.site("imu").xpos
    assert math.isclose(pivot[2] - site[2], 0.4, rel_tol=1e-9)


def test_housing_frame_is_the_papers():
    """Housing z along the pivot axis, y from the housing toward the pivot."""
    m = mujoco.MjModel.from_xml_path(str(mdl.scene_path("benchtop")))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    R = d.body("housing").xmat.reshape(3, 3)
    np.testing.assert_allclose(R[:, 2], m.joint(mdl.ARM_JOINT).axis, atol=1e-12)
    np.testing.assert_allclose(R[:, 1], [0, 0, 1], atol=1e-12)


@pytest.mark.parametrize("arm_m", [0.3, 0.5, 0.7])
def test_the_closeup_camera_rides_with_the_housing_on_any_arm(arm_m):
    m = mdl.load_model("benchtop", Params.nominal().replace(arm_length_m=arm_m), 5e-4)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    housing = d.xpos[m.body("housing").id]
    assert np.linalg.norm(d.cam_xpos[m.camera("closeup").id] - housing) == pytest.approx(0.09 - 0.012, abs=1e-9)
    assert np.linalg.norm(housing - d.xpos[m.body("arm").id]) == pytest.approx(np.hypot(arm_m, 0.012), abs=1e-9)


def test_compiled_models_are_reused_but_every_run_gets_its_own_copy():
    p = Params.nominal()
    a, b = mdl.load_model("benchtop", p, 5e-4), mdl.load_model("benchtop", p, 5e-4)
    assert a is not b
    a.dof_frictionloss[:] = 123.0  # the hook writes into its model: the next run must not see it
    assert not np.any(mdl.load_model("benchtop", p, 5e-4).dof_frictionloss == 123.0)
    other = mdl.load_model("benchtop", p.replace(arm_length_m=0.3), 5e-4)
    d = mujoco.MjData(other)
    mujoco.mj_forward(other, d)
    assert np.linalg.norm(d.xpos[other.body("housing").id] - d.xpos[other.body("arm").id]) == pytest.approx(
        np.hypot(0.3, 0.012))


@pytest.mark.parametrize("scene", sorted(mdl.SCENES))
def test_the_physics_only_model_keeps_the_dynamics_and_drops_the_display(scene):
    """display=False: no display joints and no geoms, the same bodies' masses and inertias where
    they remain, and the same IMU site and sensors."""
    p = Params.nominal()
    full, bare = mdl.load_model(scene, p, 1e-3), mdl.load_model(scene, p, 1e-3, display=False)
    assert bare.ngeom == bare.ncam == bare.nlight == 0 and bare.nv == full.nv - len(mdl.DISPLAY_JOINTS)
    for name in mdl.DISPLAY_JOINTS:
        assert mujoco.mj_name2id(bare, mujoco.mjtObj.mjOBJ_JOINT, name) == -1
    for body in ("housing", "weight"):
        assert bare.body(body).mass[0] == full.body(body).mass[0]
        np.testing.assert_array_equal(bare.body(body).inertia, full.body(body).inertia)
    bare.sensor(mdl.ACC_SENSOR), bare.site("imu")


@pytest.mark.parametrize("kind", ["bench", "jog"])
def test_a_run_on_the_physics_only_model_matches_the_displayed_model(kind):
    """run() steps the physics-only model; the same run on the displayed one (whose display
    bodies add 1e-4 kg to the prescribed drive) gives the same jumps and power to 1e-6
    (measured: 2e-7 on 10 s of jogging, where the friction of a turning step is a switch, 5e-10 on the bench)."""
    from mgs_mj.motion.excitation import BenchExcitation
    from mgs_mj.motion.human import treadmill
    from mgs_mj.sim import simulate

    if kind == "bench":
        exc, load, t = BenchExcitation(1.25, 25.0), 1200.0, 10.0
    else:
        exc, load, t = treadmill("jog", 0, "wrist", duration_s=10.0)[1], 550.0, 10.0
    bare = simulate.run(exc, Params.nominal(), load, t)
    shown = simulate.run(exc, Params.nominal(), load, t, display=True)
    assert bare.n_jumps == shown.n_jumps > 0
    assert bare.mean_power_W == pytest.approx(shown.mean_power_W, rel=1e-6)
