"""Synthetic recordings with a known (hidden) effect, to test the diagnosis.

A :class:`Condition` is one test run: a bench-top swing (frequency, amplitude,
load, length) or a synthetic arm-swing IMU table (a pendulum of radius
``imu_radius_m`` whose amplitude breathes slowly, sampled at ``imu_rate_hz``).
:func:`make_recording` simulates it with the given parameters at :data:`RECORDING_STEPS`
(finer than the diagnosis's model runs), optionally

* with another integrator: ``"fine"`` (4x finer rigid-body and rotor steps) or
  ``"reference"`` (the independent scipy integrator :mod:`mgs_mj.sim.reference`, paper
  model only, bench only);
* with the IMU at an in-plane offset from the weight's axis (the recorded table is
  what the offset IMU reads; the voltage is that of the true, axis excitation);
* with measurement errors: white voltage noise [V] and a voltage gain error;
* with a distortion of the voltage the model does not have (``distort``);
* at another voltage sample rate,

and returns an mgs-recording/1 :class:`~mgs_mj.io.recording.Recording`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from mgs_mj.diagnose.effects import offset_table
from mgs_mj.io.recording import BenchtopSpec, Recording
from mgs_mj.motion.excitation import BenchExcitation, ImuTable, swing_arm_inertial
from mgs_mj.params import Params

INTEGRATORS = ("default", "fine", "reference")
RECORDING_STEPS = (5e-4, 2.5e-5)
"""(rigid-body step, rotor sub-step) [s] of the ``default`` synthetic recording (``fine``: both
/ 4): the simulator's legacy step. A recording stands in for reality and the model for the
simulator, so they are set apart: the diagnosis simulates its models at
:data:`mgs_mj.diagnose.compare.MODEL_STEPS` (the simulator's default 1e-3 s rigid step, twice
this sub-step), so the model's rigid-step error shows against every recording."""


@dataclasses.dataclass(frozen=True)
class Condition:
    """One synthetic test run.

    Attributes:
        kind: ``benchtop`` or ``imu``.
        freq_hz, amp_deg: swing frequency [Hz] and amplitude [deg].
        load_ohm: load [ohm]; duration_s: length [s].
        arm_length_m: bench arm (benchtop) [m].
        imu_radius_m: pendulum radius of the arm swing (imu) [m].
        imu_rate_hz: IMU sample rate (imu) [Hz].
        mount_deg: rotation of the housing on the arm about the weight's axis (imu) [deg].
    """

    kind: str
    freq_hz: float
    amp_deg: float
    load_ohm: float
    duration_s: float
    arm_length_m: float = 0.5
    imu_radius_m: float = 0.35
    imu_rate_hz: float = 100.0
    mount_deg: float = 0.0

    def label(self) -> str:
        """A human label."""
        if self.kind == "benchtop":
            return f"bench {self.freq_hz:g} Hz {self.amp_deg:g} deg, {self.load_ohm:g} ohm"
        return (f"imu arm swing {self.freq_hz:g} Hz {self.amp_deg:g} deg (mount {self.mount_deg:g} deg), "
                f"{self.load_ohm:g} ohm")


def arm_swing_table(cond: Condition, g_m_s2: float = 9.81) -> ImuTable:
    """An IMU table at the weight's axis for a swinging arm: a pendulum of radius
    imu_radius_m at amp (1 + 0.15 sin(2 pi 0.13 t)) sin(2 pi f t), the housing turned by
    mount_deg on the arm (at 0: y towards the pivot, z along the weight's axis)."""
    n = int(math.ceil(cond.duration_s * cond.imu_rate_hz)) + 2
    t = np.arange(n) / cond.imu_rate_hz
    w, wm = 2 * math.pi * cond.freq_hz, 2 * math.pi * 0.13
    a0 = math.radians(cond.amp_deg)
    env = a0 * (1 + 0.15 * np.sin(wm * t))
    envd = a0 * 0.15 * wm * np.cos(wm * t)
    envdd = -a0 * 0.15 * wm * wm * np.sin(wm * t)
    s, c = np.sin(w * t), np.cos(w * t)
    th = env * s
    thd = envd * s + env * w * c
    thdd = envdd * s + 2 * envd * w * c - env * w * w * s
    r = cond.imu_radius_m  # a pendulum of this radius: the swing arm's kinematics
    fx, fy, _, _ = swing_arm_inertial(th, thd, thdd, r, g_m_s2)
    cm, sm = math.cos(math.radians(cond.mount_deg)), math.sin(math.radians(cond.mount_deg))
    acc = np.column_stack([cm * fx + sm * fy, -sm * fx + cm * fy, np.zeros(n)])
    gyro = np.column_stack([np.zeros(n), np.zeros(n), thd])
    return ImuTable(t, acc, gyro)


def _voltage(cond: Condition, params: Params, integrator: str, rate_hz: float,
             table: ImuTable | None) -> np.ndarray:
    """Noise-free load voltage at rate_hz from t = 0 [V]."""
    from mgs_mj.sim.simulate import run

    if cond.kind == "benchtop":
        exc, params = BenchExcitation(cond.freq_hz, cond.amp_deg), params.replace(arm_length_m=cond.arm_length_m)
    else:
        exc = table
    n = int(round(cond.duration_s * rate_hz)) + 1
    if integrator == "reference":
        from mgs_mj.sim.reference import simulate_reference

        if cond.kind != "benchtop":
            raise ValueError("the reference integrator is used for bench-top conditions only")
        rr = simulate_reference(params, exc, cond.load_ohm, cond.duration_s, rtol=1e-7, trace_dt=1.0 / rate_hz)
        return np.interp(np.arange(n) / rate_hz, rr.trace["t"], rr.trace["v_load"])
    div = 4 if integrator == "fine" else 1
    res = run(exc, params, cond.load_ohm, cond.duration_s, timestep=RECORDING_STEPS[0] / div,
              rotor_substep=RECORDING_STEPS[1] / div, voltage_rate_hz=rate_hz)
    return res.v_load[:n]


def make_recording(cond: Condition, params: Params, *, integrator: str = "default",
                   imu_offset_m: tuple[float, float] = (0.0, 0.0), noise_v: float = 0.0, gain: float = 1.0,
                   rate_hz: float = 20_000.0, seed: int = 0, label: str | None = None,
                   distort: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> Recording:
    """Simulate ``cond`` with ``params`` and return it as a recording (see the module doc).

    Args:
        integrator: one of :data:`INTEGRATORS`.
        imu_offset_m: where the IMU sits relative to the weight's axis (imu) [m].
        noise_v: white voltage noise [V rms]; gain: voltage gain of the channel.
        rate_hz: voltage sample rate [Hz] (>= 20 kHz).
        seed: noise seed.
        distort: ``distort(t [s], v [V]) -> v [V]``, applied to the noise-free voltage before
            gain and noise: physics the model does not have (a diode drop, a clipping
            amplifier), to prove the diagnosis outside its grammar.
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    table = arm_swing_table(cond, params.g_m_s2) if cond.kind == "imu" else None
    v = _voltage(cond, params, integrator, rate_hz, table)
    if distort is not None:
        v = np.asarray(distort(np.arange(v.size) / rate_hz, v), dtype=float)
    rng = np.random.default_rng(seed)
    v = gain * v + rng.normal(0.0, noise_v, v.size) if noise_v > 0 else gain * v
    t = np.arange(v.size) / rate_hz
    lab = label if label is not None else cond.label()
    if cond.kind == "benchtop":
        return Recording("benchtop", cond.load_ohm, cond.duration_s, t, v, label=lab,
                         benchtop=BenchtopSpec(cond.freq_hz, cond.amp_deg, cond.arm_length_m))
    recorded = offset_table(table, imu_offset_m) if any(imu_offset_m) else table
    return Recording("imu", cond.load_ohm, cond.duration_s, t, v, imu=recorded, label=lab)
