"""Load the MJCF scenes in ``models/`` with a :class:`~mgs_mj.params.Params` applied.

The XML carries the nominal values with their sources; :func:`load_model` rewrites
the weight's mass, inertia, eccentricity and bearing losses, the arm length and the
timestep from ``params`` through ``mujoco.MjSpec``, addressing everything by name.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path

import mujoco

from mgs_mj.params import Params

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
SCENES = {"benchtop": "benchtop.xml", "wrist": "wrist.xml"}

# Names the code refers to (model-side constants, as mujoco_playground's *_constants).
WEIGHT_JOINT = "weight_hinge"
ROTOR_JOINT = "rotor_hinge"
BARREL_JOINT = "barrel_hinge"
ARM_JOINT = "arm_pivot"
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
ACC_SENSOR, GYRO_SENSOR = "housing_acc", "housing_gyro"


def scene_path(scene: str) -> Path:
    """Path of a scene's MJCF file ("benchtop" or "wrist")."""
    if scene not in SCENES:
        raise ValueError(f"unknown scene {scene!r}; known: {', '.join(SCENES)}")
    path = MODELS_DIR / SCENES[scene]
    if not path.exists():
        raise FileNotFoundError(f"model file {path} is missing (models/ must sit beside mgs_mj/)")
    return path


MODEL_FIELDS = ("m_kg", "L_m", "I_cm_kg_m2", "b_m_Nms", "T_c_Nm", "arm_length_m", "g_m_s2")
"""The parameters the MJCF carries (the rest act in the compiled hook)."""


def load_model(scene: str, params: Params, timestep: float) -> mujoco.MjModel:
    """``scene`` compiled with ``params`` and rigid-body ``timestep`` [s]: a fresh copy (the
    hook writes into it) of a model compiled once per distinct scene, timestep and
    :data:`MODEL_FIELDS` (compiling costs ~6 ms, copying < 1 ms: sweeps and fits run many
    short simulations of one model)."""
    return copy.copy(_compiled(scene, float(timestep), tuple(float(getattr(params, f)) for f in MODEL_FIELDS)))


@functools.lru_cache(maxsize=64)
def _compiled(scene: str, timestep: float, values: tuple[float, ...]) -> mujoco.MjModel:
    params = dict(zip(MODEL_FIELDS, values, strict=True))
    return _compile(scene, Params.nominal().replace(**params), timestep)


def _compile(scene: str, params: Params, timestep: float) -> mujoco.MjModel:
    """Compile ``scene`` with ``params`` and rigid-body ``timestep`` [s]."""
    spec = mujoco.MjSpec.from_file(str(scene_path(scene)))
    spec.option.timestep = timestep
    weight = spec.body("weight")
    weight.mass = params.m_kg
    weight.ipos = [params.L_m, 0.0, 0.0]
    weight.inertia = [params.I_cm_kg_m2 / 2, params.I_cm_kg_m2 / 2, params.I_cm_kg_m2]
    hinge = spec.joint(WEIGHT_JOINT)
    hinge.damping = [params.b_m_Nms] + list(hinge.damping[1:])
    hinge.frictionloss = params.T_c_Nm
    if scene == "benchtop":
        mount = spec.frame("housing_mount")
        mount.pos = [mount.pos[0], mount.pos[1], -params.arm_length_m]
        closeup = spec.camera("closeup")  # the camera rides with the housing wherever the arm puts it
        closeup.pos = [closeup.pos[0], closeup.pos[1], -params.arm_length_m]
        spec.option.gravity = [0.0, 0.0, -params.g_m_s2]
    return spec.compile()
