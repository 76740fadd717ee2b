"""``run(excitation, params, load_ohm, duration_s) -> Result``: the one entry point.

A run steps the MuJoCo scene of the excitation (``benchtop`` for the swing arm,
``wrist`` for an IMU table) with the plugin hook between steps, in chunks: the drive
table of each chunk is computed vectorised, the voltage and trace buffers are
drained after it (to memory, or to a ``sink`` for long runs), and ``progress`` is
told how far the run is.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from mgs_mj.motion.excitation import BenchExcitation, Excitation, ImuTable
from mgs_mj.motion.stepper import Stepper
from mgs_mj.params import Params, ParamsError
from mgs_mj.physics import layout
from mgs_mj.physics.weight import rest_angle
from mgs_mj.sim import model as mdl
from mgs_mj.sim.coupling import (
    T_FX,
    T_FY,
    T_SIZE,
    T_WDZ,
    T_WZ,
    TR_ELOAD,
    TR_SIZE,
    TR_T,
    table_column,
)
from mgs_mj.sim.loop import Coupled, fill_bench_excitation
from mgs_mj.sim.sinks import DiskSink, MemorySink, peak_memory_mib

BENCH_TIMESTEP = 1e-3
"""The rigid step [s] of bench-top runs: on the 48-run bench grid its mean power is within
1 % of a 4x finer step's, with the same jump count, at 47 points against the legacy 5e-4 s
step's 46 (``python experiments/bench_grid.py --accuracy``), at twice the speed. The exception,
1.25 Hz / 18 deg / 550 ohm, sits where the jumps switch between two kinds, and its 40-s power
changes by 4.7 % over 0.22 % of amplitude at 16x this step (``python experiments/grid_outlier.py``)."""
IMU_TIMESTEP = 1e-3
"""The rigid step [s] of IMU runs, as the bench's. With the table's force held at its mid-step
value (:class:`_Drive`), 14 of 16 synthetic and recorded IMU runs (60 s) keep their power within
1 % of a 4x finer step's with the same jumps, as many as at 5e-4 s (median difference 0.08 %
against 0.05 %; the other two are jogging runs that take another path at the finer step:
-3.9 % and one jump more at 1e-3 s, -2.6 % at 5e-4 s; one jump fewer at 1e-3 s, four at 5e-4 s),
and with the audit booked as MuJoCo's step does the work it closes to 0.013 % or better
(``python experiments/step_choices.py``)."""
DEFAULT_ROTOR_SUBSTEP = 5e-5
"""The largest rotor RK4 sub-step [s]: the load-voltage sample interval at 20 kHz, so every
sample falls on a sub-step's end (``python experiments/step_choices.py``: 2.5e-5 s and 1e-4 s
give the bench run's power within 0.1 %)."""


def default_timestep(excitation: Excitation) -> float:
    """The rigid step [s] a run of ``excitation`` takes unless told: :data:`BENCH_TIMESTEP`
    for the bench sinusoid, :data:`IMU_TIMESTEP` for an IMU table."""
    return BENCH_TIMESTEP if isinstance(excitation, BenchExcitation) else IMU_TIMESTEP


LEGACY_STEP = {"timestep": 5e-4, "rotor_substep": 2.5e-5, "skip_stuck": False, "mj_sensors": True, "display": True}
"""The step before issue 14 (``--legacy-step``, and the baseline of ``mgs-mj bench-speed``):
a 5e-4 s rigid step, 2.5e-5 s rotor sub-steps and every step handed to MuJoCo, with its
sensors evaluated in every traced step, in the displayed model."""
QUICK_TRACE_RATE_HZ = 10.0
"""Trace rate [Hz] of runs whose trace nobody reads (sweep rows, design objectives): few
traced steps to write."""
DEFAULT_VOLTAGE_RATE_HZ = 20_000.0
DEFAULT_TRACE_RATE_HZ = 1_000.0
DEFAULT_STEPPER = None  # exact sinusoid; Stepper(microsteps=N) models the quantised drive


@dataclasses.dataclass
class Result:
    """What a run produced. Units SI; time from the start of actuation.

    Attributes:
        v_load: load voltage [V] sampled uniformly at ``voltage_rate_hz`` from t = 0.
        jumps: one row per spring jump, a :class:`~mgs_mj.physics.layout.JumpLog` (columns
            and attributes ``start_s``, ``end_s``, ``energy_J``, ``peak_rotor_rad_s``,
            ``spring_work_J``, ``extended``).
        trace: decimated state at ``trace_rate_hz``, columns
            :data:`~mgs_mj.sim.coupling.TRACE_COLUMNS` (time, drive angle, weight
            angle/rate, beta, rotor angle/rate, ratchet edge, cumulative load energy,
            housing accelerometer xyz, gyro xyz).
        audit: the energy audit (see :func:`energy_audit`).
        timestep, rotor_substep: the rigid step and largest rotor sub-step [s] it ran at.
        steps_skipped: rigid steps not handed to MuJoCo because the weight stuck.
        spring_twist0_rad: the spring's twist at the start [rad] (0: relaxed; see :func:`run`).
    """

    params: Params
    excitation: Excitation
    load_ohm: float
    duration_s: float
    timestep: float
    rotor_substep: float
    voltage_rate_hz: float
    v_load: np.ndarray
    jumps: layout.JumpLog
    trace: np.ndarray
    trace_rate_hz: float
    audit: dict[str, float]
    wall_s: float
    peak_memory_MiB: float = float("nan")
    steps_skipped: int = 0
    spring_twist0_rad: float = 0.0

    @property
    def load_energy_J(self) -> float:
        """Electrical energy delivered to the load [J]."""
        return self.audit["load_J"]

    @property
    def mean_power_W(self) -> float:
        """Mean load power over the run [W]."""
        return self.load_energy_J / self.duration_s

    @property
    def steady_from_s(self) -> float:
        """When the steady state starts [s]: the end of the first completed spring jump
        (nan without one). Before it the weight winds the relaxed spring from rest."""
        return float(self.jumps[0, layout.J_T1]) if self.n_jumps else float("nan")

    @property
    def steady_power_W(self) -> float:
        """Steady-state load power [W]: the load energy delivered after the first completed
        jump over the time after it (docs/model.md, "Steady-state power"); the first
        winding from a relaxed spring is discarded. nan without a completed jump."""
        t0 = self.steady_from_s
        if not t0 < self.duration_s or self.trace.shape[0] == 0:
            return float("nan")
        e0 = float(np.interp(t0, self.trace[:, TR_T], self.trace[:, TR_ELOAD]))
        return (self.load_energy_J - e0) / (self.duration_s - t0)

    @property
    def n_jumps(self) -> int:
        """Completed spring jumps."""
        return int(self.jumps.shape[0])

    @property
    def mean_jump_energy_J(self) -> float:
        """Mean energy to the load per completed jump [J] (nan without jumps)."""
        return float(self.jumps[:, layout.J_E].mean()) if self.n_jumps else float("nan")

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.duration_s / self.wall_s if self.wall_s > 0 else float("inf")

    def summary(self) -> dict[str, Any]:
        """The summary.json content (issue 2's keys, plus context)."""
        exc = self.excitation
        ex = ({"kind": "benchtop", "freq_hz": exc.freq_hz, "amp_deg": exc.amp_deg,
               "arm_length_m": self.params.arm_length_m} if isinstance(exc, BenchExcitation)
              else {"kind": "imu", "samples": int(len(exc.t_s))})
        return {
            "mean_power_W": self.mean_power_W,
            "steady_power_W": self.steady_power_W,
            "steady_from_s": self.steady_from_s,
            "n_jumps": self.n_jumps,
            "spring_twist0_rad": self.spring_twist0_rad,
            "n_extended_jumps": int(self.jumps[:, layout.J_EXT].sum()) if self.n_jumps else 0,
            "mean_jump_energy_J": None if self.n_jumps == 0 else self.mean_jump_energy_J,
            "jumps": [{"t_s": float(r[layout.J_T0]), "energy_J": float(r[layout.J_E]),
                       "duration_s": float(r[layout.J_T1] - r[layout.J_T0]),
                       "peak_rotor_rad_s": float(r[layout.J_PEAK]), "extended": bool(r[layout.J_EXT])}
                      for r in self.jumps],
            "energy_audit": self.audit,
            "load_ohm": self.load_ohm,
            "damping": self.params.damping,
            "excitation": ex,
            "sim_s": self.duration_s,
            "wall_s": self.wall_s,
            "realtime_factor": self.realtime_factor,
            "peak_memory_MiB": self.peak_memory_MiB,
            "timestep_s": self.timestep,
            "rotor_substep_s": self.rotor_substep,
            "params": self.params.as_dict(),
        }


def run(excitation: Excitation, params: Params | None = None, load_ohm: float = 1200.0,
        duration_s: float = 40.0, *, timestep: float | None = None, rotor_substep: float = DEFAULT_ROTOR_SUBSTEP,
        voltage_rate_hz: float = DEFAULT_VOLTAGE_RATE_HZ,
        trace_rate_hz: float = DEFAULT_TRACE_RATE_HZ, stepper: Stepper | None = DEFAULT_STEPPER,
        progress: Callable[[float], None] | None = None, chunk_steps: int = 50_000,
        sink: MemorySink | DiskSink | None = None, audit_bound: float = 0.05,
        load_control: Callable[[float, float, int], float] | None = None, control_every_s: float = 0.05,
        skip_stuck: bool = True, spring_twist0_rad: float = 0.0, mj_sensors: bool = False,
        display: bool = False) -> Result:
    """Simulate the MGS under ``excitation`` for ``duration_s`` into ``load_ohm``.

    Args:
        excitation: a :class:`BenchExcitation` (swing arm) or :class:`ImuTable`.
        params: model parameters (nominal hybrid when None).
        load_ohm: load resistance R_l [ohm], > 0.
        duration_s: simulated time [s], > 0 (an IMU table must cover it).
        timestep: MuJoCo rigid-body step [s] (None: :func:`default_timestep`).
        rotor_substep: largest RK4 sub-step of the rotor, eq. (12) [s].
        voltage_rate_hz: load-voltage sample rate [Hz] (on the grid k / rate, linear between sub-steps).
        trace_rate_hz: rate of the decimated state trace [Hz].
        stepper: the arm's stepper (bench only); None drives the exact sinusoid.
        progress: called with the completed fraction after each chunk.
        chunk_steps: rigid steps per compiled chunk (between progress reports/guards).
        sink: where voltage and trace go (:class:`MemorySink`; a :class:`DiskSink` keeps memory flat).
        audit_bound: stop when the energy audit is off by more than this fraction.
        load_control: a load controller in the loop (:meth:`mgs_mj.control.controllers.PerturbObserve.update`):
            called every ``control_every_s`` [s] with (time [s], load energy so far [J], completed
            jumps), it returns the load [ohm] to hold next; ``load_ohm`` is the start load.
        skip_stuck: skip MuJoCo in steps where the weight sticks (:func:`~mgs_mj.sim.coupling.sticks`).
        spring_twist0_rad: the spring pre-wound by this twist at the start [rad], >= 0 (rotor at rest
            at alpha = 0); the audit books k twist^2 / 2 as stored at the start (``stored_start_J``).
        mj_sensors: MuJoCo's sensors evaluated in traced steps (:data:`LEGACY_STEP`; the trace reads the table).
        display: step the displayed model (the dm_control environment's, :data:`LEGACY_STEP`), not
            the physics-only one (:func:`mgs_mj.sim.model.load_model`; a video replays the trace).

    Raises:
        ParamsError: a bad argument (e.g. ``spring_twist0_rad`` negative or not finite).
        SimulationError: when a guard trips (non-finite state, rotor past MAX_ROTOR_RAD_S, a MuJoCo
            warning, or the audit bound); its ``partial`` is the result up to then.
    """
    params, timestep = params or Params.nominal(), default_timestep(excitation) if timestep is None else timestep
    _check_run_args(excitation, load_ohm, duration_s, timestep, rotor_substep, spring_twist0_rad)
    every_s = min(duration_s, control_every_s if load_control is not None else duration_s)  # the run or control period
    chunk_steps = min(chunk_steps, max(1, int(round(every_s / timestep))))  # buffers no larger than it
    t_wall = time.perf_counter()
    bench = isinstance(excitation, BenchExcitation)
    n_steps = int(round(duration_s / timestep))
    tr_every = max(1, int(round(1.0 / (trace_rate_hz * timestep))))
    rig = _rig(bench, params, timestep, display, load_ohm=load_ohm, rotor_substep=rotor_substep,
               voltage_dt=1.0 / voltage_rate_hz, tr_every=tr_every, chunk_steps=chunk_steps, skip_stuck=skip_stuck,
               sensor_every=tr_every if mj_sensors else 0)
    rig.place_weight(rest_angle(excitation, params), float(spring_twist0_rad))
    drive = _Drive(excitation, params, stepper, timestep)
    sink = sink if sink is not None else MemorySink()
    sink.add(np.zeros(1), np.zeros((0, TR_SIZE)))  # voltage sample 0: rotor at rest

    def result(n_done: int) -> Result:
        v, tr = sink.arrays()
        return Result(params=params, excitation=excitation, load_ohm=load_ohm, duration_s=n_done * timestep,
                      timestep=timestep, rotor_substep=rotor_substep, voltage_rate_hz=voltage_rate_hz, v_load=v,
                      jumps=rig.jumps(), trace=tr, trace_rate_hz=1.0 / (tr_every * timestep), audit=rig.audit(),
                      wall_s=time.perf_counter() - t_wall, peak_memory_MiB=peak_memory_mib(),
                      steps_skipped=rig.steps_skipped, spring_twist0_rad=float(spring_twist0_rad))

    n_prev = 0
    for k0 in range(0, n_steps, chunk_steps):
        n = min(chunk_steps, n_steps - k0)
        rig.table[0] = rig.table[n_prev] if k0 else 0.0
        rig.rows(n)[:] = drive.table(k0, n)
        rig.steps(n, k0 > 0, k0 + n == n_steps)
        n_prev = n
        rig.drain(sink)
        problem = rig.problem(audit_bound)
        if problem:
            raise SimulationError(problem, result(rig.steps_taken))
        if load_control is not None:
            _control_load(rig, load_control)
        if progress is not None:
            progress(min(1.0, (k0 + n) / n_steps))
    return result(n_steps)


def _rig(bench: bool, params: Params, timestep: float, display: bool, **kw) -> Coupled:
    """The bench or wrist scene (``display``: see :func:`mgs_mj.sim.model.load_model`) compiled
    with ``params`` and the rigid ``timestep`` [s], the mechanism coupled in (``kw``: :class:`Coupled`'s)."""
    m = mdl.load_model("benchtop" if bench else "wrist", params, timestep, display=display)
    return Coupled(m, mujoco.MjData(m), params, (mdl.ARM_JOINT,) if bench else mdl.BASE_JOINTS, timestep=timestep,
                   **kw)


class SimulationError(RuntimeError):
    """A run stopped by a guard; ``partial`` holds everything computed until then."""

    def __init__(self, message: str, partial: Result):
        super().__init__(message)
        self.partial = partial

    def __reduce__(self):  # picklable across process pools, partial result included
        return (SimulationError, (str(self), self.partial))


class _Drive:
    """Per-step drive table: the drive joints' (q, v, a) and eq. (5)'s excitation.

    An IMU table's specific force and angular acceleration are taken at mid-step (the
    step holds them constant: the midpoint rule, second order in dt), its heading and
    rate at the step's start, where MuJoCo's step begins; the base is driven with
    R(heading at the start) f, so the housing-frame force MuJoCo applies is the f the
    hook's A of eq. (5) uses. Sampled at the step's start, a 1e-3 s step wound the
    spring 4 % more than a 4x finer one on synthetic fast walking and gave +21 % power
    (5 jumps in 60 s); at mid-step it is +0.19 % (``python experiments/step_choices.py``).
    """

    def __init__(self, excitation: Excitation, rig: Params, stepper: Stepper | None, dt: float):
        self.exc, self.rig, self.dt = excitation, rig, dt
        self.stepper = stepper or Stepper(microsteps=None)
        if isinstance(excitation, BenchExcitation):
            _, thd0, _ = excitation.arm(0.0)
            self.state = np.array([0.0, float(thd0)])

    def table(self, k0: int, n: int) -> np.ndarray:
        out = np.zeros((n, T_SIZE))
        exc, dt = self.exc, self.dt
        if isinstance(exc, BenchExcitation):
            out[:, :3] = self.stepper.follow(k0 * dt, dt, n, exc.arm, self.state)
            fill_bench_excitation(out, self.rig)
            return out
        t = (k0 + np.arange(n)) * dt
        wz = exc.rate(t)
        fx, fy, _, wdz = exc.inertial(t + 0.5 * dt)  # held over the step: its mid-step value
        yaw = exc.heading(t)
        c, s = np.cos(yaw), np.sin(yaw)
        x, y, z = range(len(mdl.BASE_JOINTS))  # base_x, base_y, base_yaw
        out[:, table_column(x, "a")] = c * fx - s * fy  # base acceleration (world) = R(yaw) f
        out[:, table_column(y, "a")] = s * fx + c * fy
        out[:, table_column(z, "q")], out[:, table_column(z, "v")], out[:, table_column(z, "a")] = yaw, wz, wdz
        out[:, T_FX], out[:, T_FY], out[:, T_WDZ], out[:, T_WZ] = fx, fy, wdz, wz
        return out


def _control_load(rig: Coupled, control: Callable[[float, float, int], float]) -> None:
    """Ask the load controller for the next load and hand it to the hook (eq. (14)'s R_l)."""
    S = rig.S
    load = control(float(S[layout.S_T]), float(S[layout.S_ELOAD]), int(S[layout.S_NJ]))
    if not (isinstance(load, (int, float)) and math.isfinite(load) and load > 0):
        raise ParamsError(f"the load controller returned {load!r}; a load must be a finite number of ohms > 0")
    rig.P[layout.P_RL] = float(load)


def _check_twist(spring_twist0_rad: float) -> None:
    v = spring_twist0_rad
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise ParamsError(f"spring_twist0_rad must be a finite number >= 0 [rad], got {v!r}")


def _check_run_args(excitation, load_ohm, duration_s, timestep, rotor_substep, spring_twist0_rad=0.0) -> None:
    _check_twist(spring_twist0_rad)
    for name, v in (("load_ohm", load_ohm), ("duration_s", duration_s), ("timestep", timestep),
                    ("rotor_substep", rotor_substep)):
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ParamsError(f"{name} must be a finite number > 0, got {v!r}")
    if rotor_substep > timestep:
        raise ParamsError(f"rotor_substep ({rotor_substep}) must not exceed timestep ({timestep})")
    if isinstance(excitation, ImuTable) and duration_s > excitation.span_s + 1e-9:
        raise ParamsError(f"duration_s={duration_s} exceeds the IMU table's {excitation.span_s:.3f} s")
