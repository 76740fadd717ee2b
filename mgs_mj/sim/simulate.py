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
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mgs_mj.motion.excitation import BenchExcitation, Excitation, ImuExcitation, rest_angle, swing_arm_inertial
from mgs_mj.motion.stepper import Stepper
from mgs_mj.params import Params, ParamsError
from mgs_mj.physics import layout as L
from mgs_mj.physics.generator import rotor_energy
from mgs_mj.physics.spring import spring_energy
from mgs_mj.sim import model as mdl
from mgs_mj.sim.coupling import (
    I_K,
    I_NTR,
    T_FX,
    T_FY,
    T_SIZE,
    T_WDZ,
    TR_SIZE,
    coupling_arrays,
    disableflags_view,
    mj_step_c,
    run_steps,
)

DEFAULT_TIMESTEP = 5e-4
DEFAULT_ROTOR_SUBSTEP = 2.5e-5
DEFAULT_VOLTAGE_RATE_HZ = 20_000.0
DEFAULT_TRACE_RATE_HZ = 1_000.0
DEFAULT_STEPPER = None  # exact sinusoid; Stepper(microsteps=N) models the quantised drive


@dataclasses.dataclass
class Result:
    """What a run produced. Units SI; time from the start of actuation.

    Attributes:
        v_load: load voltage [V] sampled uniformly at ``voltage_rate_hz`` from t = 0.
        jumps: one row per spring jump, columns of ``mechanism.layout.J_*``
            (start s, end s, energy to load J, peak rotor speed rad/s, spring work
            during the jump J, extended 0/1).
        trace: decimated state at ``trace_rate_hz``, columns of ``plugin.TR_*``
            (time, drive angle, weight angle/rate, beta, rotor angle/rate, ratchet
            edge, cumulative load energy, housing accelerometer xyz, gyro xyz).
        audit: the energy audit (see :func:`energy_audit`).
    """

    params: Params
    excitation: Excitation
    load_ohm: float
    duration_s: float
    timestep: float
    voltage_rate_hz: float
    v_load: np.ndarray
    jumps: np.ndarray
    trace: np.ndarray
    trace_rate_hz: float
    audit: dict[str, float]
    wall_s: float
    peak_memory_MiB: float = float("nan")

    @property
    def load_energy_J(self) -> float:
        """Electrical energy delivered to the load [J]."""
        return self.audit["load_J"]

    @property
    def mean_power_W(self) -> float:
        """Mean load power over the run [W]."""
        return self.load_energy_J / self.duration_s

    @property
    def n_jumps(self) -> int:
        """Completed spring jumps."""
        return int(self.jumps.shape[0])

    @property
    def mean_jump_energy_J(self) -> float:
        """Mean energy to the load per completed jump [J] (nan without jumps)."""
        return float(self.jumps[:, L.J_E].mean()) if self.n_jumps else float("nan")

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
            "n_jumps": self.n_jumps,
            "n_extended_jumps": int(self.jumps[:, L.J_EXT].sum()) if self.n_jumps else 0,
            "mean_jump_energy_J": None if self.n_jumps == 0 else self.mean_jump_energy_J,
            "jumps": [{"t_s": float(r[L.J_T0]), "energy_J": float(r[L.J_E]),
                       "duration_s": float(r[L.J_T1] - r[L.J_T0]),
                       "peak_rotor_rad_s": float(r[L.J_PEAK]), "extended": bool(r[L.J_EXT])}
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
            "params": self.params.as_dict(),
        }


def run(excitation: Excitation, params: Params | None = None, load_ohm: float = 1200.0,
        duration_s: float = 40.0, *, timestep: float = DEFAULT_TIMESTEP,
        rotor_substep: float = DEFAULT_ROTOR_SUBSTEP,
        voltage_rate_hz: float = DEFAULT_VOLTAGE_RATE_HZ,
        trace_rate_hz: float = DEFAULT_TRACE_RATE_HZ, stepper: Stepper | None = DEFAULT_STEPPER,
        progress: Callable[[float], None] | None = None, chunk_steps: int = 20_000,
        sink: MemorySink | DiskSink | None = None, audit_bound: float = 0.05) -> Result:
    """Simulate the MGS under ``excitation`` for ``duration_s`` into ``load_ohm``.

    Args:
        excitation: a :class:`BenchExcitation` (swing arm) or :class:`ImuExcitation`.
        params: model parameters (nominal hybrid when None).
        load_ohm: load resistance R_l [ohm], > 0.
        duration_s: simulated time [s], > 0 (an IMU table must cover it).
        timestep: MuJoCo rigid-body step [s].
        rotor_substep: largest RK4 sub-step of the rotor, eq. (12) [s].
        voltage_rate_hz: least load-voltage sample rate [Hz] (rounded up to a whole
            number of rotor sub-steps per sample).
        trace_rate_hz: rate of the decimated state trace [Hz].
        stepper: the arm's stepper (bench only); None drives the exact sinusoid.
        progress: called with the completed fraction after each chunk.
        chunk_steps: rigid steps per compiled chunk (between progress reports/guards).
        sink: where voltage and trace go (:class:`MemorySink` by default; a
            :class:`DiskSink` keeps memory flat on long runs).
        audit_bound: stop when the energy audit is off by more than this fraction.

    Raises:
        SimulationError: when a guard trips (non-finite state, rotor past
            MAX_ROTOR_RAD_S, a MuJoCo warning, or the audit bound); its ``partial``
            is the result up to then.
    """
    params = params or Params.nominal()
    _check_run_args(excitation, load_ohm, duration_s, timestep, rotor_substep)
    t_wall = time.perf_counter()
    bench = isinstance(excitation, BenchExcitation)
    m = mdl.load_model("benchtop" if bench else "wrist", params, timestep)
    d = mujoco.MjData(m)
    drive_names = (mdl.ARM_JOINT,) if bench else mdl.BASE_JOINTS
    addr, ff_mass = joint_addresses(m, d, drive_names)
    n_steps = int(round(duration_s / timestep))
    tr_every = max(1, int(round(1.0 / (trace_rate_hz * timestep))))
    ints, cf = coupling_arrays(addr, drive_names, int(m.sensor(mdl.ACC_SENSOR).adr[0]),
                               int(m.sensor(mdl.GYRO_SENSOR).adr[0]), tr_every, ff_mass, timestep)
    v_dt = 1.0 / voltage_rate_hz
    P = L.pack_params(params, load_ohm, rotor_substep, v_dt)
    phi0 = rest_angle(excitation, params)
    S = L.initial_state(phi0)
    d.qpos[addr["weight"][0]] = phi0
    drive = _Drive(excitation, params, stepper, timestep)

    sink = sink if sink is not None else MemorySink()
    sink.add(np.zeros(1), np.zeros((0, TR_SIZE)))  # voltage sample 0: rotor at rest
    jlog = np.zeros((1024, L.J_SIZE))
    vbuf = np.zeros(int((chunk_steps + 2) * timestep / v_dt) + 8)
    trbuf = np.zeros((chunk_steps // tr_every + 2, TR_SIZE))
    table = np.zeros((chunk_steps + 2, T_SIZE))
    views = (d.qpos, d.qvel, d.qfrc_applied, d.qfrc_constraint, m.dof_frictionloss, d.sensordata)
    step = mj_step_c()
    dflags = disableflags_view(m)
    n_prev = 0

    def result(n_done: int) -> Result:
        v, tr = sink.arrays()
        return Result(params=params, excitation=excitation, load_ohm=load_ohm, duration_s=n_done * timestep,
                      timestep=timestep, voltage_rate_hz=voltage_rate_hz, v_load=v,
                      jumps=jlog[: int(S[L.S_NJ])].copy(), trace=tr, trace_rate_hz=1.0 / (tr_every * timestep),
                      audit=energy_audit(S, P, float(d.qvel[addr["weight"][1]])),
                      wall_s=time.perf_counter() - t_wall, peak_memory_MiB=peak_memory_mib())

    for k0 in range(0, n_steps, chunk_steps):
        n = min(chunk_steps, n_steps - k0)
        table[0] = table[n_prev] if k0 else 0.0
        table[1:n + 1] = drive.table(k0, n)
        ints[I_NTR] = 0
        run_steps(step, m._address, d._address, n, k0 > 0, k0 + n == n_steps, table, ints, cf, *views, S, P,
                  vbuf, jlog, trbuf, dflags)
        n_prev = n
        n_v = int(S[L.S_NEXTV]) - int(S[L.S_VBASE])
        sink.add(vbuf[:n_v], trbuf[: ints[I_NTR]])
        S[L.S_VBASE] += n_v
        if int(S[L.S_NJ]) > jlog.shape[0] // 2:
            jlog = np.concatenate([jlog, np.zeros_like(jlog)])
        problem = guard_message(S, d, timestep, energy_audit(S, P, float(d.qvel[addr["weight"][1]])), audit_bound)
        if problem:
            raise SimulationError(problem, result(int(ints[I_K])))
        if progress is not None:
            progress(min(1.0, (k0 + n) / n_steps))
    return result(n_steps)


class SimulationError(RuntimeError):
    """A run stopped by a guard; ``partial`` holds everything computed until then."""

    def __init__(self, message: str, partial: Result):
        super().__init__(message)
        self.partial = partial

    def __reduce__(self):  # picklable across process pools, partial result included
        return (SimulationError, (str(self), self.partial))


class MemorySink:
    """Keeps the voltage and the trace in memory (the default)."""

    def __init__(self) -> None:
        self._v: list[np.ndarray] = []
        self._tr: list[np.ndarray] = []

    def add(self, v: np.ndarray, trace_rows: np.ndarray) -> None:
        """Take a chunk of voltage samples [V] and trace rows (copied)."""
        self._v.append(v.copy())
        self._tr.append(trace_rows.copy())

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(voltage, trace) so far."""
        return np.concatenate(self._v), np.concatenate(self._tr).reshape(-1, TR_SIZE)


class DiskSink:
    """Streams the voltage and the trace to raw float64 files in ``directory`` (for
    long runs: memory stays flat); ``arrays()`` returns read-only memory maps."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self._files = {name: open(self.directory / f"{name}.f64", "wb") for name in ("voltage", "trace")}
        self._n = {"voltage": 0, "trace": 0}

    def add(self, v: np.ndarray, trace_rows: np.ndarray) -> None:
        """Append a chunk of voltage samples [V] and trace rows."""
        for name, arr in (("voltage", v), ("trace", trace_rows)):
            self._files[name].write(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
            self._files[name].flush()
            self._n[name] += arr.shape[0]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(voltage, trace) so far, memory-mapped."""
        def mm(name, shape):
            if shape[0] == 0:
                return np.zeros(shape)
            return np.memmap(self.directory / f"{name}.f64", dtype=np.float64, mode="r", shape=shape)
        return mm("voltage", (self._n["voltage"],)), mm("trace", (self._n["trace"], TR_SIZE))


def peak_memory_mib() -> float:
    """Peak resident memory of this process so far [MiB]."""
    import resource

    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0 if sys.platform != "darwin" else kb / 2**20


def guard_message(S: np.ndarray, d: mujoco.MjData, timestep: float, audit: dict[str, float], audit_bound: float) -> str:
    """Why the run must stop (empty when it may go on)."""
    t = S[L.S_FAIL_T] if S[L.S_FAIL] else S[L.S_T]
    state = (f"weight phi={S[L.S_PHI]:.4g} rad, phid={S[L.S_PHID]:.4g} rad/s; spring beta={S[L.S_BETA]:.4g} rad; "
             f"rotor alpha={S[L.S_ALPHA]:.4g} rad, alphad={S[L.S_ALPHAD]:.4g} rad/s")
    hint = f"likely cause: the timestep ({timestep:g} s) is too large for these parameters"
    if S[L.S_FAIL] == L.FAIL_NONFINITE or not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
        return f"simulation went non-finite at t={t:.6f} s ({state}); {hint}"
    if S[L.S_FAIL] == L.FAIL_OVERSPEED:
        return (f"rotor speed {abs(S[L.S_ALPHAD]):.4g} rad/s passed the physical limit {L.MAX_ROTOR_RAD_S:g} "
                f"rad/s at t={t:.6f} s ({state}); {hint}, or a parameter is far from the MGS")
    warned = [mujoco.mjtWarning(i).name for i, w in enumerate(d.warning) if w.number > 0]
    if warned:
        return f"MuJoCo warned {', '.join(warned)} by t={t:.6f} s ({state}); {hint}"
    if audit["work_in_J"] > 1e-6 and audit["closure_rel"] > audit_bound:
        return (f"energy audit off by {100 * audit['closure_rel']:.2f} % of the work in (bound "
                f"{100 * audit_bound:g} %) by t={t:.6f} s ({state}); {hint}")
    return ""


def energy_audit(S: np.ndarray, P: np.ndarray, phid: float) -> dict[str, float]:
    """The energy audit of a run's final state (model-notes.md, "Energy audit") [J].

    ``closure_rel`` compares the work in with everything it went to; the two
    coupling terms ``ratchet_J`` (work the weight did on the ratchet, from MuJoCo's
    constraint torque) and ``spring_in_J`` (work the rectifier did on the spring,
    from the rotor integration) are reported but not used in the balance, so any
    mismatch between them shows in the closure.
    """
    ke_w = 0.5 * P[L.P_J] * phid * phid
    e_spring = spring_energy(S[L.S_BETA], S[L.S_ALPHA], P[L.P_K], P[L.P_ETA2])
    e_rotor = rotor_energy(S[L.S_ALPHA], S[L.S_ALPHAD], S[L.S_I], P)
    stored = ke_w + e_spring + e_rotor
    mech = S[L.S_EWV] + S[L.S_EWC] + S[L.S_ERV]
    w_in = S[L.S_WIN]
    residual = w_in - (mech + S[L.S_ELOAD] + S[L.S_ECOIL] + stored)
    return {
        "work_in_J": float(w_in), "load_J": float(S[L.S_ELOAD]), "coil_J": float(S[L.S_ECOIL]),
        "mechanical_losses_J": float(mech), "stored_change_J": float(stored),
        "weight_viscous_J": float(S[L.S_EWV]), "weight_coulomb_J": float(S[L.S_EWC]),
        "rotor_viscous_J": float(S[L.S_ERV]), "ratchet_J": float(S[L.S_WRAT]),
        "spring_in_J": float(S[L.S_WSPR]),
        "closure_rel": float(abs(residual) / w_in) if w_in > 0 else 0.0,
    }


class _Drive:
    """Per-step drive table: the drive joints' (q, v, a) and eq. (5)'s excitation."""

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
            arm = self.stepper.follow(k0 * dt, dt, n, exc.arm, self.state)
            out[:, :3] = arm
            fx, fy, _, wdz = swing_arm_inertial(arm[:, 0], arm[:, 1], arm[:, 2], self.rig.arm_length_m,
                                               self.rig.g_m_s2)
            out[:, T_FX], out[:, T_FY], out[:, T_WDZ] = fx, fy, wdz
            return out
        t = (k0 + np.arange(n)) * dt
        fx, fy, wz, wdz = exc.inertial(t)
        yaw = exc.heading(t)
        c, s = np.cos(yaw), np.sin(yaw)
        out[:, 2] = c * fx - s * fy          # base_x acceleration (world) = R(yaw) f
        out[:, 5] = s * fx + c * fy          # base_y acceleration
        out[:, 6], out[:, 7], out[:, 8] = yaw, wz, wdz
        out[:, T_FX], out[:, T_FY], out[:, T_WDZ] = fx, fy, wdz
        return out


def joint_addresses(m: mujoco.MjModel, d: mujoco.MjData, drive_names: tuple[str, ...]):
    """(qpos, dof) addresses of the hook's joints and the drive joints' inertia."""
    def qv(name):
        j = m.joint(name)
        return int(j.qposadr[0]), int(j.dofadr[0])

    addr = {"weight": qv(mdl.WEIGHT_JOINT), "rotor": qv(mdl.ROTOR_JOINT), "barrel": qv(mdl.BARREL_JOINT)}
    addr.update({name: qv(name) for name in drive_names})
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    return addr, np.array([full[addr[n][1], addr[n][1]] for n in drive_names])


def _check_run_args(excitation, load_ohm, duration_s, timestep, rotor_substep) -> None:
    for name, v in (("load_ohm", load_ohm), ("duration_s", duration_s), ("timestep", timestep),
                    ("rotor_substep", rotor_substep)):
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ParamsError(f"{name} must be a finite number > 0, got {v!r}")
    if rotor_substep > timestep:
        raise ParamsError(f"rotor_substep ({rotor_substep}) must not exceed timestep ({timestep})")
    if isinstance(excitation, ImuExcitation) and duration_s > excitation.duration_s + 1e-9:
        raise ParamsError(f"duration_s={duration_s} exceeds the IMU table's {excitation.duration_s:.3f} s")
