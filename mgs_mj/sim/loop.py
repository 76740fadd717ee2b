"""The one stepping loop: a compiled MuJoCo model and data with the MGS mechanism
coupled in (:class:`Coupled`), used by :func:`mgs_mj.sim.simulate.run` and by the
dm_control environment :class:`mgs_mj.control.env.Physics`, and its guards."""

from __future__ import annotations

import mujoco
import numpy as np

from mgs_mj.motion.excitation import swing_arm_inertial
from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.physics.audit import energy_audit
from mgs_mj.sim import model as mdl
from mgs_mj.sim.coupling import (
    I_K,
    I_NSKIP,
    I_NTR,
    T_FX,
    T_FY,
    T_SIZE,
    T_WDZ,
    T_WZ,
    TR_SIZE,
    coupling_arrays,
    disableflags_view,
    mj_step_c,
    profiling_clock_off,
    run_steps,
)


def guard_message(S: np.ndarray, d: mujoco.MjData, timestep: float, audit: dict[str, float], audit_bound: float) -> str:
    """Why the run must stop (empty when it may go on): names the time, the state and the likely cause."""
    lo = layout
    t = S[lo.S_FAIL_T] if S[lo.S_FAIL] else S[lo.S_T]
    state = (f"weight phi={S[lo.S_PHI]:.4g} rad, phid={S[lo.S_PHID]:.4g} rad/s; spring beta={S[lo.S_BETA]:.4g} rad; "
             f"rotor alpha={S[lo.S_ALPHA]:.4g} rad, alphad={S[lo.S_ALPHAD]:.4g} rad/s")
    hint = f"likely cause: the timestep ({timestep:g} s) is too large for these parameters"
    if S[lo.S_FAIL] == lo.FAIL_NONFINITE or not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
        return f"simulation went non-finite at t={t:.6f} s ({state}); {hint}"
    if S[lo.S_FAIL] == lo.FAIL_OVERSPEED:
        return (f"rotor speed {abs(S[lo.S_ALPHAD]):.4g} rad/s passed the physical limit {lo.MAX_ROTOR_RAD_S:g} "
                f"rad/s at t={t:.6f} s ({state}); {hint}, or a parameter is far from the MGS")
    warned = [mujoco.mjtWarning(i).name for i, w in enumerate(d.warning) if w.number > 0]
    if warned:
        return f"MuJoCo warned {', '.join(warned)} by t={t:.6f} s ({state}); {hint}"
    if audit["work_in_J"] > 1e-6 and audit["closure_rel"] > audit_bound:
        return (f"energy audit off by {100 * audit['closure_rel']:.2f} % of the work in (bound "
                f"{100 * audit_bound:g} %) by t={t:.6f} s ({state}); {hint}")
    return ""


def joint_addresses(m: mujoco.MjModel, d: mujoco.MjData, drive_names: tuple[str, ...]):
    """(qpos, dof) addresses of the hook's joints and the drive joints' inertia; (-1, -1) for a
    display joint the model leaves out (``load_model(..., display=False)``)."""
    def qv(name):
        j = m.joint(name)
        return int(j.qposadr[0]), int(j.dofadr[0])

    absent = (-1, -1)
    addr = {"weight": qv(mdl.WEIGHT_JOINT)}
    addr.update({role: qv(name) if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0 else absent
                 for role, name in mdl.DISPLAY_ROLES.items()})
    addr.update({name: qv(name) for name in drive_names})
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    return addr, np.array([full[addr[n][1], addr[n][1]] for n in drive_names])


class Coupled:
    """A compiled MuJoCo scene with the MGS mechanism coupled in, stepped in compiled chunks.

    Owns the hook's arrays: the mechanism's parameters ``P`` and state ``S``
    (:mod:`mgs_mj.physics.layout`), the coupling integers and floats, the jump log, the
    drive table (one row per step, columns :data:`~mgs_mj.sim.coupling.TABLE_COLUMNS`)
    and the voltage and trace buffers that :meth:`drain` empties into a sink.

    Args:
        m, d: the compiled model (:func:`mgs_mj.sim.model.load_model`) and its data.
        params: model parameters; drive_names: the joints the drive prescribes.
        load_ohm: load resistance R_l [ohm]; timestep: the rigid step [s];
        rotor_substep: largest rotor RK4 sub-step [s]; voltage_dt: load-voltage sample interval [s].
        tr_every: trace every this many steps; chunk_steps: the largest chunk :meth:`steps` takes.
        buffers: keep voltage samples and trace rows (False: the environment, which reads the state).
        skip_stuck: skip rigid steps while the weight sticks (:func:`~mgs_mj.sim.coupling.sticks`).
        sensor_every: have MuJoCo evaluate its sensors in every this many steps (0: never; the
            environment reads them every step, a run's trace takes its IMU columns from the drive table).
    """

    def __init__(self, m: mujoco.MjModel, d: mujoco.MjData, params: Params, drive_names: tuple[str, ...], *,
                 load_ohm: float, timestep: float, rotor_substep: float, voltage_dt: float = 5e-5,
                 tr_every: int = 1, chunk_steps: int = 1, buffers: bool = True, skip_stuck: bool = True,
                 sensor_every: int = 0) -> None:
        addr, ff_mass = joint_addresses(m, d, drive_names)
        self.m, self.d, self.timestep, self.addr, self.ff_mass = m, d, timestep, addr, ff_mass
        acc, gyro = int(m.sensor(mdl.ACC_SENSOR).adr[0]), int(m.sensor(mdl.GYRO_SENSOR).adr[0])
        self.sensor_adr = (acc, gyro)
        self.ints, self.floats = coupling_arrays(addr, drive_names, tr_every, ff_mass, timestep, skip_stuck,
                                                 sensor_every)
        self.P = layout.pack_params(params, load_ohm, rotor_substep, voltage_dt)
        self.S = layout.initial_state(0.0)
        self.jlog = np.zeros((1024, layout.J_SIZE))
        self.table = np.zeros((chunk_steps + 2, T_SIZE))
        n_v = int((chunk_steps + 2) * timestep / voltage_dt) + 8 if buffers else 0
        # written before they are read (drain takes what a chunk wrote): no need to zero ~10 MB per run
        self.vbuf = np.empty(n_v)
        self.trbuf = np.empty((chunk_steps // tr_every + 2 if buffers else 0, TR_SIZE))
        self._mj_step, self.dflags = mj_step_c(), disableflags_view(m)
        self.dflags_base = int(self.dflags[0])

    @property
    def weight_adr(self) -> tuple[int, int]:
        """(qpos, dof) address of the weight's hinge."""
        return self.addr["weight"]

    def place_weight(self, phi0: float, spring_twist0_rad: float = 0.0) -> None:
        """The mechanism's start state with the weight at rest at ``phi0`` [rad] mid-window and the
        spring pre-wound by ``spring_twist0_rad`` [rad] (0: relaxed; the rotor at rest at alpha = 0)."""
        self.S[:] = layout.initial_state(phi0, spring_twist0_rad, float(self.P[layout.P_K]))
        self.d.qpos[self.weight_adr[0]] = phi0
        self.d.qvel[self.weight_adr[1]] = 0.0

    def rows(self, n: int) -> np.ndarray:
        """The drive-table rows of the next ``n`` steps (``table[1:n + 1]``; grown as needed)."""
        if self.table.shape[0] < n + 2:
            grown = np.zeros((n + 2, T_SIZE))
            grown[: self.table.shape[0]] = self.table
            self.table = grown
        return self.table[1:n + 1]

    def steps(self, n: int, post_first: bool, post_last: bool) -> None:
        """Take ``n`` rigid steps with the hook between them (see
        :func:`~mgs_mj.sim.coupling.run_steps`); stops early when a guard trips."""
        m, d = self.m, self.d
        with profiling_clock_off():
            run_steps(self._mj_step, m._address, d._address, n, post_first, post_last, self.table, self.ints,
                      self.floats, d.qpos, d.qvel, d.qfrc_applied, d.qfrc_constraint, m.dof_frictionloss,
                      self.S, self.P, self.vbuf, self.jlog, self.trbuf, self.dflags)
        if int(self.S[layout.S_NJ]) > self.jlog.shape[0] // 2:
            self.jlog = np.concatenate([self.jlog, np.zeros_like(self.jlog)])

    def drain(self, sink) -> None:
        """Hand the buffered voltage samples and trace rows to ``sink`` and empty the buffers."""
        S = self.S
        n_v = int(S[layout.S_NEXTV]) - int(S[layout.S_VBASE])
        sink.add(self.vbuf[:n_v], self.trbuf[: self.ints[I_NTR]])
        S[layout.S_VBASE] += n_v
        self.ints[I_NTR] = 0

    def jumps(self) -> layout.JumpLog:
        """The completed jumps so far (a copy; columns :data:`~mgs_mj.physics.layout.JUMP_COLUMNS`)."""
        return layout.JumpLog(self.jlog[: int(self.S[layout.S_NJ])].copy())

    def audit(self) -> dict[str, float]:
        """The energy audit of the steps posted so far (:func:`mgs_mj.physics.audit.energy_audit`),
        with the weight's rate at the last of them: between chunks MuJoCo is a step ahead of the
        mechanism state (the chunk's last step is posted by the next), so its current rate would
        count a step's kinetic energy whose work is not booked yet."""
        return energy_audit(self.S, self.P, float(self.S[layout.S_PHID]))

    def problem(self, audit_bound: float) -> str:
        """Why stepping must stop (empty when it may go on)."""
        return guard_message(self.S, self.d, self.timestep, self.audit(), audit_bound)

    @property
    def steps_taken(self) -> int:
        """Rigid steps taken since the start."""
        return int(self.ints[I_K])

    @property
    def steps_skipped(self) -> int:
        """Of them, the steps not handed to MuJoCo because the weight stuck."""
        return int(self.ints[I_NSKIP])


def fill_bench_excitation(rows: np.ndarray, rig: Params) -> None:
    """Fill the eq. (5) columns and the housing rate of bench drive-table ``rows`` from their arm
    columns (angle, rate, acceleration of drive joint 0) on the rig of ``rig`` (arm length, g)."""
    fx, fy, wz, wdz = swing_arm_inertial(rows[:, 0], rows[:, 1], rows[:, 2], rig.arm_length_m, rig.g_m_s2)
    rows[:, T_FX], rows[:, T_FY], rows[:, T_WDZ], rows[:, T_WZ] = fx, fy, wdz, wz
