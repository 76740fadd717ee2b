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
