"""The bench-top testbench as a dm_control environment, with a controller in the loop.

``load(**options)`` returns a :class:`dm_control.rl.control.Environment` (the
``dm_env`` API) over the swing-arm rig, as ``dm_control.suite.load`` does: a
:class:`Physics` subclass with named getters and a :class:`HarvestTask`. The
mechanism is the testbench's own: each control step runs the physics steps in the
testbench's compiled loop :func:`mgs_mj.sim.coupling.run_steps` (MuJoCo's C ``mj_step``
with the hook between steps: rectifier, spring, rotor sub-steps, jump log, energy
audit), as :func:`mgs_mj.sim.simulate.run` does, step for step. The only difference is
the drive: the arm follows the shaft of a :class:`~mgs_mj.control.stepper_motor.StepperMotor`
(driver limits, microsteps, pull-out torque, missed steps) commanded by the agent,
instead of the exact sinusoid.

Action: one float64 vector of shape (2,). Out-of-bounds values are clipped to the
bounds; a non-finite value or a wrong shape raises ``ValueError`` naming it.

| idx | name       | unit | min (default)           | max (default)           | meaning                          |
|-----|------------|------|-------------------------|-------------------------|----------------------------------|
| 0   | arm_target | rad  | -arm_limit (-60 deg)    | arm_limit (60 deg)      | stepper target at the step's end |
| 1   | load_ohm   | ohm  | load_range_ohm[0] (100) | load_range_ohm[1] (2e4) | load resistance R_l for the step |

The driver moves toward ``arm_target`` over the control step within its rate and
acceleration limits (:mod:`mgs_mj.control.stepper_motor`); the load holds for the step.

Observations: a dict (in this order) of float64 arrays, views of one array made afresh
each step (nothing is shared with the simulation or with another step's):

| name             | shape | unit  | range            | meaning                                                  |
|------------------|-------|-------|------------------|----------------------------------------------------------|
| arm_angle        | (1,)  | rad   | (-inf, inf)      | swing arm from hanging straight down (joint arm_pivot)   |
| arm_rate         | (1,)  | rad/s | (-inf, inf)      | its rate                                                 |
| housing_acc      | (3,)  | m/s^2 | (-inf, inf)      | specific force incl. gravity, housing frame (site imu)   |
| housing_gyro     | (3,)  | rad/s | (-inf, inf)      | raw gyro, housing frame (site imu)                       |
| weight_angle     | (1,)  | rad   | (-inf, inf)      | oscillating weight in the housing (joint weight_hinge)   |
| weight_rate      | (1,)  | rad/s | (-inf, inf)      | its rate                                                 |
| rectifier_edge   | (1,)  | -     | -1, 0, +1        | ratchet the weight is against (0: inside the window)     |
| backlash_offset  | (1,)  | rad   | [-D/2, D/2]      | weight angle minus the backlash window's centre          |
| spring_wind      | (1,)  | rad   | (-inf, inf)      | spring deflection beta - eta2 alpha (moment = k x this)  |
| rotor_speed      | (1,)  | rad/s | (-inf, inf)      | generator rotor rate alphad                              |
| load_voltage     | (1,)  | V     | (-inf, inf)      | voltage across R_l now                                   |
| harvested_energy | (1,)  | J     | [0, inf)         | energy delivered to the load since the episode began     |
| jumps            | (1,)  | -     | 0, 1, 2, ...     | completed spring jumps since the episode began           |
| motor_command    | (1,)  | rad   | (-inf, inf)      | driver's commanded (field) angle, microstep-quantised    |
| missed_steps     | (1,)  | -     | 0, 4, 8, ...     | full steps the motor has missed (4 per tooth pitch)      |

The IMU values are MuJoCo's sensors of the last physics step (computed before its
integration, as in the testbench trace). A missed step shows twice: in
``missed_steps``, and, once the motor has settled, as ``arm_angle`` off
``motor_command`` by a whole number of tooth pitches (7.2 deg) plus the small lag
the arm's load needs.

Reward: energy delivered to the load during the control step [J].

Starting state: the arm hangs at rest at 0 with the motor's field there; the weight
is at rest at its equilibrium (-90 deg) plus a uniform offset within
+-``weight_jitter_deg`` drawn from the task's ``random`` (the only random element), in
the middle of the backlash window; the spring is relaxed and the rotor at rest in a
detent well.

Episode end: after ``time_limit`` seconds (no other termination; discount 1). A
divergent state raises :class:`dm_control.rl.control.PhysicsError`.

Timesteps: the physics runs at ``physics_timestep`` (the testbench's legacy 5e-4 s, rotor
sub-stepped inside the hook at ``rotor_substep``, every step through MuJoCo: at the bench
runs' 1e-3 s the closed-loop stepper no longer tracks its command, tests/control); the agent
acts every ``control_timestep`` (0.01 s; a whole number of physics steps).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import mujoco as mj
import numpy as np
from numba import njit

from mgs_mj.control.stepper_motor import X_MISSED, X_THD, ArmLoad, StepperMotor
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.physics.generator import load_voltage as _load_voltage
from mgs_mj.physics.weight import rest_angle
from mgs_mj.sim import model as mdl
from mgs_mj.sim.coupling import I_K, I_NTR, I_TREVERY
from mgs_mj.sim.loop import Coupled, fill_bench_excitation
from mgs_mj.sim.simulate import LEGACY_STEP

os.environ.setdefault("MUJOCO_GL", "egl")  # before dm_control: headless, no glfw warning

from dm_control import mujoco  # noqa: E402
from dm_control.mujoco import wrapper  # noqa: E402
from dm_control.rl import control  # noqa: E402
from dm_control.suite import base  # noqa: E402
from dm_env import specs  # noqa: E402

DEFAULT_TIME_LIMIT = 40.0
DEFAULT_CONTROL_TIMESTEP = 0.01
PHYSICS_TIMESTEP = LEGACY_STEP["timestep"]  # [s]; see "Timesteps" above
PHYSICS_ROTOR_SUBSTEP = LEGACY_STEP["rotor_substep"]  # [s]
DEFAULT_ARM_LIMIT_DEG = 60.0
DEFAULT_LOAD_RANGE_OHM = (100.0, 20_000.0)
DEFAULT_WEIGHT_JITTER_DEG = 5.0
RESET_LOAD_OHM = 1200.0  # R_l until the first action sets it (no energy flows before then)

# (name, size): the order of the observation dict (the table above gives the units)
OBSERVATIONS = (("arm_angle", 1), ("arm_rate", 1), ("housing_acc", 3), ("housing_gyro", 3),
                ("weight_angle", 1), ("weight_rate", 1), ("rectifier_edge", 1), ("backlash_offset", 1),
                ("spring_wind", 1), ("rotor_speed", 1), ("load_voltage", 1), ("harvested_energy", 1),
                ("jumps", 1), ("motor_command", 1), ("missed_steps", 1))
ACTIONS = ("arm_target", "load_ohm")
_ENDS = np.cumsum([size for _, size in OBSERVATIONS])
OBS_SLICES = {name: slice(int(end) - size, int(end)) for (name, size), end in zip(OBSERVATIONS, _ENDS, strict=True)}
OBS_SIZE = int(_ENDS[-1])
_OBS_ITEMS = tuple(OBS_SLICES.items())
# _observe's index array: qpos/dof of the arm and the weight, sensordata of acc and gyro
_IX_AQ, _IX_AV, _IX_WQ, _IX_WV, _IX_ACC, _IX_GYRO = range(6)


class Physics(mujoco.Physics):
    """The bench-top rig (models/benchtop.xml) with the MGS mechanism coupled in.

    Build with :meth:`build`; :meth:`set_drive` sets the stepper target and the load
    for the following :meth:`step` calls.
    """

    @classmethod
    def build(cls, params: Params, motor: StepperMotor, timestep: float = PHYSICS_TIMESTEP,
              rotor_substep: float = PHYSICS_ROTOR_SUBSTEP) -> Physics:
        """The rig with ``params``, driven by ``motor``, at rigid step ``timestep`` [s]."""
        physics = cls.from_model(wrapper.MjModel(mdl.load_model("benchtop", params, timestep)))
        physics._couple(params, motor, timestep, rotor_substep)
        return physics

    def _couple(self, params: Params, motor: StepperMotor, dt: float, rotor_substep: float) -> None:
        m, d = self.model.ptr, self.data.ptr
        self._rig = rig = Coupled(m, d, params, (mdl.ARM_JOINT,), load_ohm=RESET_LOAD_OHM, timestep=dt,
                                  rotor_substep=rotor_substep, buffers=False, skip_stuck=False,
                                  sensor_every=1)
        self._d, self._dt, self._S, self._P = d, dt, rig.S, rig.P
        self._params, self.motor = params, motor
        arm = rig.addr[mdl.ARM_JOINT]
        self._obs_ix = np.array([*arm, *rig.weight_adr, *rig.sensor_adr], dtype=np.int64)
        self.arm_load = _arm_load(m, d, float(rig.ff_mass[0]) - float(m.dof_armature[arm[1]]), params.g_m_s2)
        self._mx = motor.initial_state()
        self.rest_angle = rest_angle(BenchExcitation(0.0, 0.0), params)
        self._target = 0.0
        self.start_episode(self.rest_angle)

    # ---- episode and drive ------------------------------------------------------------
    def copy(self, share_model: bool = False) -> Physics:
        """Not supported: the mechanism and motor state live outside MjData."""
        raise NotImplementedError("mgs_mj.control.env.Physics cannot be copied (mechanism state lives outside MjData); "
                                  "build another with mgs_mj.control.env.load()")

    def reset(self, keyframe_id: int | None = None) -> None:
        """MuJoCo's reset, then the mechanism's: a new episode from rest."""
        super().reset(keyframe_id)
        self.start_episode(self.rest_angle)

    def start_episode(self, weight_angle: float) -> None:
        """Mechanism and motor to the starting state, the weight at rest at
        ``weight_angle`` [rad] mid-window (call inside ``reset_context``)."""
        rig = self._rig
        rig.place_weight(weight_angle)
        self._mx[:] = self.motor.initial_state()
        self._target = 0.0
        rig.ints[I_K] = rig.ints[I_NTR] = 0
        rig.dflags[0] = rig.dflags_base
        rig.jlog[:] = 0.0
        self._P[layout.P_RL] = RESET_LOAD_OHM

    def set_drive(self, target_rad: float, load_ohm: float) -> None:
        """Stepper target angle [rad] and load resistance [ohm] from the next step on."""
        self._target = float(target_rad)
        self._P[layout.P_RL] = float(load_ohm)

    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` physics steps: the motor over them, then MuJoCo and the hook."""
        with self.check_invalid_state():
            self._advance(int(nstep))

    def _advance(self, n: int) -> None:
        rig = self._rig
        rows = rig.rows(n)
        self.motor.advance(self._mx, self._target, n, self._dt, self.arm_load, out=rows[:, :3])
        fill_bench_excitation(rows, self._params)
        # MuJoCo computes sensors only in a step ending at a multiple of I_TREVERY: the
        # last one of this call, whose sensors are the IMU observation (no trace kept)
        rig.ints[I_TREVERY] = rig.ints[I_K] + n
        rig.steps(n, False, True)
        S = self._S
        if S[layout.S_FAIL] or not math.isfinite(S[layout.S_PHID] + S[layout.S_BETA] + self._mx[X_THD]):
            rig.dflags[0] = rig.dflags_base  # run_steps stopped early: sensors back on
            raise control.PhysicsError(rig.problem(math.inf))

    # ---- observations -------------------------------------------------------------------
    def _snapshot(self) -> np.ndarray:
        """Every observation now, in one fresh flat array (layout ``OBS_SLICES``)."""
        out = np.empty(OBS_SIZE)
        _observe(out, self._d.qpos, self._d.qvel, self._d.sensordata, self._S, self._P, self._mx, self._obs_ix,
                 self.motor.field_rad(self._mx))
        return out

    def observation(self) -> dict[str, np.ndarray]:
        """All observations (module docstring), in its order: views of one fresh array."""
        flat = self._snapshot()
        return {name: flat[sl] for name, sl in _OBS_ITEMS}

    def arm_angle(self) -> np.ndarray:
        """Swing-arm angle [rad]."""
        return self._snapshot()[OBS_SLICES["arm_angle"]]

    def arm_rate(self) -> np.ndarray:
        """Swing-arm rate [rad/s]."""
        return self._snapshot()[OBS_SLICES["arm_rate"]]

    def housing_acc(self) -> np.ndarray:
        """Housing accelerometer, housing frame [m/s^2]."""
        return self._snapshot()[OBS_SLICES["housing_acc"]]

    def housing_gyro(self) -> np.ndarray:
        """Housing gyro, housing frame [rad/s]."""
        return self._snapshot()[OBS_SLICES["housing_gyro"]]

    def weight_angle(self) -> np.ndarray:
        """Oscillating weight's angle in the housing [rad]."""
        return self._snapshot()[OBS_SLICES["weight_angle"]]

    def weight_rate(self) -> np.ndarray:
        """Oscillating weight's rate [rad/s]."""
        return self._snapshot()[OBS_SLICES["weight_rate"]]

    def rectifier_edge(self) -> np.ndarray:
        """Ratchet edge the weight is against: -1, 0, +1."""
        return self._snapshot()[OBS_SLICES["rectifier_edge"]]

    def backlash_offset(self) -> np.ndarray:
        """Weight angle minus the backlash window's centre [rad]."""
        return self._snapshot()[OBS_SLICES["backlash_offset"]]

    def spring_wind(self) -> np.ndarray:
        """Spring deflection beta - eta2 alpha [rad]."""
        return self._snapshot()[OBS_SLICES["spring_wind"]]

    def rotor_speed(self) -> np.ndarray:
        """Generator rotor rate [rad/s]."""
        return self._snapshot()[OBS_SLICES["rotor_speed"]]

    def load_voltage(self) -> np.ndarray:
        """Voltage across the load [V]."""
        return self._snapshot()[OBS_SLICES["load_voltage"]]

    def harvested_energy(self) -> np.ndarray:
        """Energy delivered to the load this episode [J]."""
        return self._snapshot()[OBS_SLICES["harvested_energy"]]

    def jumps(self) -> np.ndarray:
        """Completed spring jumps this episode."""
        return self._snapshot()[OBS_SLICES["jumps"]]

    def motor_command(self) -> np.ndarray:
        """Driver's field angle [rad]."""
        return self._snapshot()[OBS_SLICES["motor_command"]]

    def missed_steps(self) -> np.ndarray:
        """Full steps the motor has missed this episode."""
        return self._snapshot()[OBS_SLICES["missed_steps"]]

    def load_energy_J(self) -> float:
        """Energy delivered to the load this episode [J] (a float)."""
        return float(self._S[layout.S_ELOAD])

    def jump_log(self) -> np.ndarray:
        """The completed jumps so far, columns of ``physics.layout.JUMP_COLUMNS`` (a copy)."""
        return self._rig.jumps()

    def energy_audit(self) -> dict[str, float]:
        """The testbench's energy audit of the episode so far [J]."""
        return self._rig.audit()


class HarvestTask(base.Task):
    """Drive the arm, choose the load, harvest: reward = load energy per control step [J]."""

    def __init__(self, arm_limit_rad: float, load_range_ohm: tuple[float, float], weight_jitter_rad: float,
                 random: int | np.random.RandomState | None = None):
        lo, hi = (float(v) for v in load_range_ohm)
        if not (math.isfinite(arm_limit_rad) and arm_limit_rad > 0):
            raise ValueError(f"arm_limit must be a finite angle > 0, got {arm_limit_rad!r}")
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise ValueError(f"load_range_ohm must be 0 < low < high (finite), got {load_range_ohm!r}")
        if not (math.isfinite(weight_jitter_rad) and weight_jitter_rad >= 0):
            raise ValueError(f"weight_jitter must be a finite angle >= 0, got {weight_jitter_rad!r}")
        self._lo = np.array([-arm_limit_rad, lo])
        self._hi = np.array([arm_limit_rad, hi])
        self._jitter = weight_jitter_rad
        self._e0 = 0.0
        super().__init__(random=random)

    def initialize_episode(self, physics: Physics) -> None:
        physics.start_episode(physics.rest_angle + self.random.uniform(-self._jitter, self._jitter))
        self._e0 = 0.0
        super().initialize_episode(physics)

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        return specs.BoundedArray((2,), np.float64, self._lo.copy(), self._hi.copy(), name="\t".join(ACTIONS))

    def observation_spec(self, physics: Physics) -> dict[str, specs.Array]:
        return {name: specs.Array((size,), np.float64, name=name) for name, size in OBSERVATIONS}

    def before_step(self, action: Any, physics: Physics) -> None:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,) = ({', '.join(ACTIONS)}), got shape {a.shape}")
        target, load_ohm = float(a[0]), float(a[1])
        if not (math.isfinite(target) and math.isfinite(load_ohm)):
            raise ValueError(f"action must be finite, got {ACTIONS[0]}={target!r}, {ACTIONS[1]}={load_ohm!r}")
        self._e0 = physics.load_energy_J()
        lo, hi = self._lo, self._hi
        physics.set_drive(min(max(target, lo[0]), hi[0]), min(max(load_ohm, lo[1]), hi[1]))

    def get_observation(self, physics: Physics) -> dict[str, np.ndarray]:
        return physics.observation()

    def get_reward(self, physics: Physics) -> float:
        return physics.load_energy_J() - self._e0


def load(*, params: Params | None = None, motor: StepperMotor | None = None,
         time_limit: float = DEFAULT_TIME_LIMIT, control_timestep: float = DEFAULT_CONTROL_TIMESTEP,
         physics_timestep: float = PHYSICS_TIMESTEP, rotor_substep: float = PHYSICS_ROTOR_SUBSTEP,
         arm_limit_deg: float = DEFAULT_ARM_LIMIT_DEG,
         load_range_ohm: tuple[float, float] = DEFAULT_LOAD_RANGE_OHM,
         weight_jitter_deg: float = DEFAULT_WEIGHT_JITTER_DEG,
         random: int | np.random.RandomState | None = None) -> control.Environment:
    """The swing-arm harvesting environment.

    Args:
        params: MGS parameters (nominal hybrid when None).
        motor: the stepper and its driver (:class:`StepperMotor` defaults when None);
            the arm it carries is taken from the model (:attr:`Physics.arm_load`).
        time_limit: episode length [s].
        control_timestep: interval between actions [s], a multiple of physics_timestep.
        physics_timestep: MuJoCo rigid-body step [s].
        rotor_substep: largest RK4 sub-step of the generator rotor [s].
        arm_limit_deg: bound on the arm target [deg] (symmetric).
        load_range_ohm: (low, high) bounds on the load resistance [ohm].
        weight_jitter_deg: the weight starts at rest within this of its equilibrium [deg].
        random: seed or RandomState of the task (the weight's start).
    """
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise ValueError(f"time_limit must be a number of seconds > 0, got {time_limit!r}")
    physics = Physics.build(params or Params.nominal(), motor or StepperMotor(), physics_timestep, rotor_substep)
    task = HarvestTask(math.radians(arm_limit_deg), load_range_ohm, math.radians(weight_jitter_deg), random=random)
    return control.Environment(physics, task, time_limit=time_limit, control_timestep=control_timestep)


def rollout(env: control.Environment, policy: Callable[[Any], Any]) -> dict[str, np.ndarray]:
    """Run one episode of ``env`` with ``policy(time_step) -> action``.

    Returns arrays stacked over the control steps: ``time`` [s] (K + 1, from the
    reset), every observation (K + 1, size), ``action`` (K, 2) as the policy gave it
    and ``reward`` (K,) [J].
    """
    ts = env.reset()
    times, obs, actions, rewards = [env.physics.time()], [ts.observation], [], []
    while not ts.last():
        action = policy(ts)
        ts = env.step(action)
        times.append(env.physics.time())
        obs.append(ts.observation)
        actions.append(np.asarray(action, dtype=np.float64))
        rewards.append(ts.reward)
    out = {name: np.stack([o[name] for o in obs]) for name, _ in OBSERVATIONS}
    out.update(time=np.array(times), action=np.array(actions), reward=np.array(rewards))
    return out


# where _observe writes each observation: looked up by name in OBSERVATIONS
_AT = {name: sl.start for name, sl in OBS_SLICES.items()}
_O_ARM, _O_ARMD, _O_ACC, _O_GYRO = _AT["arm_angle"], _AT["arm_rate"], _AT["housing_acc"], _AT["housing_gyro"]
_O_PHI, _O_PHID = _AT["weight_angle"], _AT["weight_rate"]
_O_EDGE, _O_OFFSET = _AT["rectifier_edge"], _AT["backlash_offset"]
_O_WIND, _O_ALPHAD, _O_V, _O_E = _AT["spring_wind"], _AT["rotor_speed"], _AT["load_voltage"], _AT["harvested_energy"]
_O_NJ, _O_FIELD, _O_MISSED = _AT["jumps"], _AT["motor_command"], _AT["missed_steps"]


@njit(cache=True)
def _observe(out, qpos, qvel, sensordata, S, P, mx, ix, field):
    """Fill ``out`` with the observations at the offsets of ``OBS_SLICES`` (``field``: the
    motor's field angle, passed in so this compiled function calls nothing outside
    the modules whose source keys the numba cache)."""
    out[_O_ARM], out[_O_ARMD] = qpos[ix[_IX_AQ]], qvel[ix[_IX_AV]]
    for i in range(3):
        out[_O_ACC + i] = sensordata[ix[_IX_ACC] + i]
        out[_O_GYRO + i] = sensordata[ix[_IX_GYRO] + i]
    out[_O_PHI], out[_O_PHID] = qpos[ix[_IX_WQ]], qvel[ix[_IX_WV]]
    out[_O_EDGE], out[_O_OFFSET] = S[layout.S_EDGE], S[layout.S_PHI] - S[layout.S_C]
    out[_O_WIND], out[_O_ALPHAD] = S[layout.S_BETA] - P[layout.P_ETA2] * S[layout.S_ALPHA], S[layout.S_ALPHAD]
    out[_O_V] = _load_voltage(S[layout.S_ALPHA], S[layout.S_ALPHAD], S[layout.S_I], P)
    out[_O_E], out[_O_NJ] = S[layout.S_ELOAD], S[layout.S_NJ]
    out[_O_FIELD], out[_O_MISSED] = field, mx[X_MISSED]


def _arm_load(m: mj.MjModel, d: mj.MjData, inertia: float, g: float) -> ArmLoad:
    """The arm as the motor sees it: ``inertia`` about the pivot [kg m^2] (the
    model's, less the stepper armature) and the gravity moment of everything it
    carries, from the model's masses at arm angle 0 (after ``mj_forward``)."""
    body = m.body("arm").id
    r_com = float(d.xpos[body][2] - d.subtree_com[body][2])
    return ArmLoad(inertia_kg_m2=inertia, gravity_moment_Nm=float(m.body_subtreemass[body]) * g * r_com)
