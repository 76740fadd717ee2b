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


DISPLAY_ROLES = {"rotor": ROTOR_JOINT, "barrel": BARREL_JOINT}
"""The joints that only show the mechanism's state, by the hook's name for them (the hook
writes the rotor angle alpha and the spring angle beta into them; no physics)."""
DISPLAY_JOINTS = tuple(DISPLAY_ROLES.values())


def load_model(scene: str, params: Params, timestep: float, display: bool = True) -> mujoco.MjModel:
    """``scene`` compiled with ``params`` and rigid-body ``timestep`` [s]: a fresh copy (the
    hook writes into it) of a model compiled once per distinct scene, timestep,
    :data:`MODEL_FIELDS` and ``display`` (compiling costs ~6 ms, copying < 1 ms: sweeps and fits
    run many short simulations of one model).

    ``display=False``: the physics alone, for runs nobody watches live
    (:func:`mgs_mj.sim.simulate.run`; a video replays the run's trace in a displayed model):
    without the bodies of :data:`DISPLAY_JOINTS`, without geoms (all visual, contacts disabled;
    every body's inertia is explicit), cameras and lights, and without MuJoCo's island search,
    which makes ``mj_step`` ~15 % cheaper (a one-off timing; docs/diagnosis.md, "What one
    simulation costs"). The display bodies' masses (1e-4 and 1e-5 kg on the housing) are gone
    from the drive's inertia, which the drive prescribes anyway."""
    values = tuple(float(getattr(params, f)) for f in MODEL_FIELDS)
    return copy.copy(_compiled(scene, float(timestep), values, bool(display)))


@functools.lru_cache(maxsize=64)
def _compiled(scene: str, timestep: float, values: tuple[float, ...], display: bool) -> mujoco.MjModel:
    params = dict(zip(MODEL_FIELDS, values, strict=True))
    return _compile(scene, Params.nominal().replace(**params), timestep, display)


def _physics_only(spec: mujoco.MjSpec) -> None:
    """Remove the display bodies, every geom, camera and light from ``spec`` and turn off
    MuJoCo's constraint islands (one friction row here) (see :func:`load_model`)."""
    for name in DISPLAY_JOINTS:
        spec.delete(spec.joint(name).parent)
    for el in list(spec.geoms) + list(spec.cameras) + list(spec.lights):
        spec.delete(el)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ISLAND)


def _compile(scene: str, params: Params, timestep: float, display: bool = True) -> mujoco.MjModel:
    """Compile ``scene`` with ``params`` and rigid-body ``timestep`` [s] (``display``: see :func:`load_model`)."""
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
    if not display:
        _physics_only(spec)
    return spec.compile()
