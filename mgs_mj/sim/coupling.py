"""The thin MuJoCo coupling: the per-step plugin hook.

Called once between consecutive ``mj_step`` calls, :func:`hook` does, in compiled
code on numpy views of mjModel/mjData:

* post-step (the step just taken): read the weight joint's angle and rate and the
  torque the friction constraint put on it, and hand them to
  :func:`mgs_mj.physics.step.mechanism_step` (rectifier, spring, rotor sub-steps,
  jump log, voltage log, energy audit);
* pre-step (the step about to be taken): prescribe the drive joints (the arm
  pivot, or the IMU base's slides and yaw: position and velocity reset to the drive,
  acceleration by a feed-forward torque through a large armature), set the weight's
  ratchet band (bias torque in ``qfrc_applied`` and ``dof_frictionloss``), and move
  the display joints of the spring barrel and the rotor;
* trace: every ``tr_every`` steps, one row of the decimated state, its IMU columns the
  housing's specific force and rate that the drive table prescribed over the step just
  ended (what MuJoCo's accelerometer and gyro read there, to ~5e-6: see :func:`_trace_row`).

The band must be in place before ``mj_step`` (MuJoCo builds its friction rows in
the position stage), so the hook runs between steps rather than as a MuJoCo
callback. :func:`run_steps` runs a chunk of steps as one compiled loop that calls
MuJoCo's C ``mj_step`` through ctypes (the same function the Python bindings call),
which saves the Python loop and the numba dispatch per step.

Scheme (README, "Numerical scheme"): implicitfast rigid bodies at dt, noslip
friction for stick/slip and the ratchet band, the rotor in RK4 sub-steps inside the
hook.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import glob
import os
from collections.abc import Iterator

import mujoco
import numpy as np
from numba import cfunc, njit, types

from mgs_mj.physics.layout import (
    P_BM,
    P_J,
    P_L,
    P_M,
    S_ALPHA,
    S_ALPHAD,
    S_BETA,
    S_EDGE,
    S_ELOAD,
    S_FAIL,
    S_PHI,
    S_PHID,
    S_T,
)
from mgs_mj.physics.step import mechanism_step, reversal_kick, weight_band
from mgs_mj.physics.weight import inertial_load

MAX_DRIVE_JOINTS = 3         # the arm pivot, or the IMU base's two slides and yaw
# The hook's integer array: qpos / dof addresses of the joints it touches, trace every this
# many steps, counters (steps taken, trace rows in the current buffer), 1 to skip the rigid
# step while the weight sticks (see run_steps) and the steps skipped so, MuJoCo evaluates its
# sensors in every this many steps (0: never; the environment's observations read them every
# step, runs do not), the number of drive joints, then each drive joint's (qpos, dof) address.
INT_SLOTS = ("weight_qpos", "weight_dof", "rotor_qpos", "rotor_dof", "barrel_qpos", "barrel_dof",
             "trace_every", "steps", "trace_rows", "skip_stuck", "steps_skipped", "sensor_every",
             "n_drive", *(f"drive{j}_{a}" for j in range(MAX_DRIVE_JOINTS) for a in ("qpos", "dof")))
(I_WQ, I_WV, I_RQ, I_RV, I_BQ, I_BV, I_TREVERY, I_K, I_NTR, I_STICK, I_NSKIP, I_SENSORS, I_ND) = (
    INT_SLOTS.index(n) for n in ("weight_qpos", "weight_dof", "rotor_qpos", "rotor_dof", "barrel_qpos", "barrel_dof",
                                 "trace_every", "steps", "trace_rows", "skip_stuck", "steps_skipped", "sensor_every",
                                 "n_drive"))
I_DRIVE = INT_SLOTS.index("drive0_qpos")
I_SIZE = len(INT_SLOTS)
# The hook's float array: the feed-forward inertia of each drive joint, then the rigid step [s].
FLOAT_SLOTS = (*(f"drive{j}_ff_inertia" for j in range(MAX_DRIVE_JOINTS)), "dt_s")
C_FF, C_DT = FLOAT_SLOTS.index("drive0_ff_inertia"), FLOAT_SLOTS.index("dt_s")

# The drive table: one row per rigid step. Per drive joint its position, velocity and
# acceleration (q [m or rad], v, a), then the excitation of eq. (5) at the weight's
# axis: specific force f_x, f_y [m/s^2] and housing angular acceleration wd_z [rad/s^2],
# and the housing's angular rate w_z [rad/s] at the step's start (the trace's gyro).
DRIVE_SLOTS = ("q", "v", "a")
TABLE_COLUMNS = (*(f"drive{j}_{x}" for j in range(MAX_DRIVE_JOINTS) for x in DRIVE_SLOTS), "f_x", "f_y", "wd_z", "w_z")
T_FX, T_FY, T_WDZ, T_WZ = (TABLE_COLUMNS.index(c) for c in ("f_x", "f_y", "wd_z", "w_z"))
T_SIZE = len(TABLE_COLUMNS)


def table_column(joint: int, slot: str) -> int:
    """Drive-table column of drive joint ``joint``'s ``slot`` ("q", "v" or "a")."""
    return TABLE_COLUMNS.index(f"drive{joint}_{slot}")


# The decimated state trace (trace.npz "trace"): SI units, IMU columns in the housing frame.
TRACE_COLUMNS = ("t_s", "drive_rad", "phi_rad", "phid_rad_s", "beta_rad", "alpha_rad", "alphad_rad_s",
                 "edge", "load_energy_J", "acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z")
(TR_T, TR_DRIVE, TR_PHI, TR_PHID, TR_BETA, TR_ALPHA, TR_ALPHAD, TR_EDGE, TR_ELOAD, TR_ACC, TR_GYRO) = (
    TRACE_COLUMNS.index(c) for c in ("t_s", "drive_rad", "phi_rad", "phid_rad_s", "beta_rad", "alpha_rad",
                                     "alphad_rad_s", "edge", "load_energy_J", "acc_x", "gyro_x"))
TR_SIZE = len(TRACE_COLUMNS)
POST, PRE = 1, 2
N_SLOTS = len(DRIVE_SLOTS)


# Inlined (numba's inline="always") at its one call in run_steps: a call would take and drop a
# reference on each of its 13 arrays every step (atomic operations; ~16 % of a diagnosis
# simulation under perf; the same floats bit for bit, and no longer to compile). So are
# mechanism_step in it and the jump detector and voltage sampler in that (~5 % more).
@njit(cache=True, inline="always")
def hook(row, flags, table, ints, cf, qpos, qvel, qfrc_applied, qfrc_constraint, frictionloss,
         S, P, vlog, jlog, trace):
    """POST: the step of table[row - 1] just ended; PRE: table[row] is next (rows read by index:
    see :func:`sticks`)."""
    wq, wv = ints[I_WQ], ints[I_WV]
    r0 = row - 1
    if flags & POST:
        phi0 = S[S_PHI]
        A = inertial_load(P[P_M] * P[P_L], P[P_J], table[r0, T_FX], table[r0, T_FY], table[r0, T_WDZ], phi0)
        v1, f_c = reversal_kick(S[S_PHID], qvel[wv], qfrc_constraint[wv], frictionloss[wv], P[P_J], P[P_BM],
                                cf[C_DT])
        if v1 != qvel[wv]:  # the friction of a turning step, as it acts (see reversal_kick)
            qpos[wq] += cf[C_DT] * (v1 - qvel[wv])
            qvel[wv] = v1
        tau_mech = qfrc_applied[wv] + f_c
        mechanism_step(S, P, qpos[wq], qvel[wv], A, tau_mech, cf[C_DT], vlog, jlog)
        ints[I_K] += 1
    if ints[I_K] % ints[I_TREVERY] == 0 and ints[I_NTR] < trace.shape[0]:
        _trace_row(trace[ints[I_NTR]], ints, qpos, qvel, table[r0], S)
        ints[I_NTR] += 1
    if flags & PRE:
        for j in range(ints[I_ND]):
            qa, va = ints[I_DRIVE + 2 * j], ints[I_DRIVE + 2 * j + 1]
            col = N_SLOTS * j
            qpos[qa], qvel[va] = table[row, col], table[row, col + 1]
            qfrc_applied[va] = cf[C_FF + j] * table[row, col + 2]
        bias, fl = weight_band(S, P)
        qfrc_applied[wv] = bias
        frictionloss[wv] = fl
        if ints[I_RQ] >= 0:  # the display joints, when the model has them
            qpos[ints[I_RQ]], qvel[ints[I_RV]] = S[S_ALPHA], 0.0
        if ints[I_BQ] >= 0:
            qpos[ints[I_BQ]], qvel[ints[I_BV]] = S[S_BETA], 0.0


@njit(cache=True)
def _trace_row(tr, ints, qpos, qvel, prev, S):
    """The state at S[S_T]. The IMU columns are those of the step that just ended, at its
    start S[S_T] - dt as MuJoCo's sensors (computed before integration) read them: the drive
    row ``prev``'s specific force (f_x, f_y, 0) and rate (0, 0, w_z).
    In these planar scenes that is what the MJCF's accelerometer and gyro on the housing
    measure, up to the armature feed-forward's residual (~5e-6 of f_x; f_y and w_z to
    round-off: tests/sim/test_coupling.py), without MuJoCo's sensor stage in every traced step.
    """
    tr[TR_T], tr[TR_PHI], tr[TR_PHID] = S[S_T], qpos[ints[I_WQ]], qvel[ints[I_WV]]
    tr[TR_DRIVE] = qpos[ints[I_DRIVE + 2 * (ints[I_ND] - 1)]]
    tr[TR_BETA], tr[TR_ALPHA], tr[TR_ALPHAD] = S[S_BETA], S[S_ALPHA], S[S_ALPHAD]
    tr[TR_EDGE], tr[TR_ELOAD] = S[S_EDGE], S[S_ELOAD]
    tr[TR_ACC], tr[TR_ACC + 1], tr[TR_ACC + 2] = prev[T_FX], prev[T_FY], 0.0
    tr[TR_GYRO], tr[TR_GYRO + 1], tr[TR_GYRO + 2] = 0.0, 0.0, prev[T_WZ]


def coupling_arrays(addr: dict[str, tuple[int, int]], drive: tuple[str, ...], tr_every: int, ff_mass: np.ndarray,
                    dt: float, skip_stuck: bool = True, sensor_every: int = 0):
    """Pack the hook's integer and float coupling arrays.

    addr maps joint role ("weight", "rotor", "barrel") and each drive joint's name to
    its (qpos address, dof address); ``skip_stuck``: skip rigid steps while the weight sticks;
    ``sensor_every``: MuJoCo evaluates its sensors in every this many steps (0: never).
    """
    ints = np.zeros(I_SIZE, dtype=np.int64)
    ints[I_WQ], ints[I_WV] = addr["weight"]
    ints[I_RQ], ints[I_RV] = addr["rotor"]
    ints[I_BQ], ints[I_BV] = addr["barrel"]
    ints[I_TREVERY], ints[I_ND] = tr_every, len(drive)
    ints[I_STICK], ints[I_SENSORS] = int(skip_stuck), int(sensor_every)
    for j, name in enumerate(drive):
        ints[I_DRIVE + 2 * j], ints[I_DRIVE + 2 * j + 1] = addr[name]
    cf = np.zeros(len(FLOAT_SLOTS))
    cf[C_FF:C_FF + len(drive)] = ff_mass
    cf[C_DT] = dt
    return ints, cf


@njit(cache=True)
def run_steps(step, mp, dp, n, post_first, post_last, table, ints, cf, qpos, qvel, qfrc_applied,
              qfrc_constraint, frictionloss, S, P, vlog, jlog, trace, dflags):
    """n rigid steps with the hook between them; table[1:n+1] are their drive rows and
    table[0] the previous step's (posted first when ``post_first``); the last step is
    posted when ``post_last``. ``step(mp, dp)`` is MuJoCo's C mj_step. Stops early when
    a guard trips (S[S_FAIL]).

    ``dflags`` views mjModel.opt.disableflags: MuJoCo's sensors (its most expensive stage
    here) are evaluated only in every ``ints[I_SENSORS]``-th step (never when 0: the trace reads
    the drive table).

    While the weight sticks (:func:`sticks`) a step is not handed to MuJoCo: the drive is
    prescribed, so the stuck weight's state at the end of the step is known (same angle,
    rate 0) and the next step's hook resets the drive joints.
    """
    base = dflags[0] & ~SENSOR_OFF
    for j in range(n + 1):  # the hook before step j (and after step j - 1), and after the last
        if j < n or post_last:
            hook(j + 1, (POST if j > 0 or post_first else 0) | (PRE if j < n else 0), table, ints, cf, qpos, qvel,
                 qfrc_applied, qfrc_constraint, frictionloss, S, P, vlog, jlog, trace)
        if j == n or (j > 0 and S[S_FAIL] != 0.0):  # the last hook ran, or a guard tripped
            break
        if ints[I_STICK] and sticks(table, j, ints, qpos, qvel, qfrc_applied, frictionloss, P):
            _skip_step(table, j + 1, ints, cf[C_DT], qpos, qvel)
            continue
        every = ints[I_SENSORS]
        dflags[0] = base if every > 0 and (ints[I_K] + 1) % every == 0 else base | SENSOR_OFF
        step(mp, dp)
    dflags[0] = base


@njit(cache=True)
def _skip_step(table, row, ints, dt, qpos, qvel) -> None:
    """The end of a step not handed to MuJoCo (its weight stuck): the weight at rest where it
    was, and each drive joint moved as MuJoCo's semi-implicit Euler moves it under drive row
    ``table[row]``'s acceleration (v += dt a, q += dt v), so what the trace reads and the next step resets is
    what MuJoCo would have left (up to the feed-forward's ~1e-5 residual in a)."""
    qvel[ints[I_WV]] = 0.0
    for k in range(ints[I_ND]):
        qa, va, col = ints[I_DRIVE + 2 * k], ints[I_DRIVE + 2 * k + 1], N_SLOTS * k
        qvel[va] = table[row, col + 1] + dt * table[row, col + 2]
        qpos[qa] = table[row, col] + dt * qvel[va]
    ints[I_NSKIP] += 1


STICK_RAD_S = 1e-9
"""A weight slower than this [rad/s] relative to the housing counts as stuck (MuJoCo's
noslip leaves a stuck weight at ~1e-17 rad/s)."""
STICK_MARGIN = 0.99
"""A stuck weight stays stuck over a step when the torque the friction band must hold
is below this fraction of the band at both ends of the step (else MuJoCo steps it)."""


@njit(cache=True)
def sticks(table, j, ints, qpos, qvel, qfrc_applied, frictionloss, P) -> bool:
    """Whether the weight, at rest on the housing, stays stuck through the step of drive
    row ``table[j + 1]``: the inertial load A of eq. (5) plus the ratchet's bias stays inside the
    friction band (Coulomb T_c plus the ratchet's share) at the step's start and at its
    end, A there extrapolated from ``table[j]`` (the previous step's row), so the decision
    does not depend on where a chunk of steps ends.

    The rows are read by index, not as row views: a view takes a reference on the table (an
    atomic increment and decrement) and these run every step: reference counting was ~33 % of
    a diagnosis simulation's samples under ``perf``, ~14 % without these views and the hook's
    (the same floats)."""
    wq, wv = ints[I_WQ], ints[I_WV]
    if abs(qvel[wv]) > STICK_RAD_S:
        return False
    mL, J, phi = P[P_M] * P[P_L], P[P_J], qpos[wq]
    a0 = inertial_load(mL, J, table[j + 1, T_FX], table[j + 1, T_FY], table[j + 1, T_WDZ], phi)
    a_prev = inertial_load(mL, J, table[j, T_FX], table[j, T_FY], table[j, T_WDZ], phi)
    hold, bias = STICK_MARGIN * frictionloss[wv], qfrc_applied[wv]
    return abs(a0 + bias) <= hold and abs(2.0 * a0 - a_prev + bias) <= hold


SENSOR_OFF = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


def disableflags_view(m: mujoco.MjModel) -> np.ndarray:
    """A writable one-element int32 view of ``m.opt.disableflags``.

    The bindings expose the flag as a Python int only; compiled code needs its
    address, which is found by writing two probe values and looking for the one slot
    of the struct's first 4 KiB that follows both.
    """
    raw = np.frombuffer((ctypes.c_int32 * 1024).from_address(m._address), dtype=np.int32)
    old, hits = m.opt.disableflags, None
    for probe in (0x2A5A5A5A, 0x13572468):
        m.opt.disableflags = probe
        found = set(np.flatnonzero(raw == probe).tolist())
        hits = found if hits is None else hits & found
    m.opt.disableflags = old
    if len(hits) != 1:
        raise RuntimeError("cannot locate mjModel.opt.disableflags")
    i = hits.pop()
    return raw[i:i + 1]


@cfunc(types.float64(), cache=True)
def _no_clock():
    """A stand-in for MuJoCo's profiling clock: always 0 s."""
    return 0.0


@contextlib.contextmanager
def profiling_clock_off() -> Iterator[None]:
    """MuJoCo's profiling timers off while the block runs (its clock callback ``mjcb_time``
    set to a compiled function returning 0, then restored).

    Left unset, MuJoCo times each stage of every ``mj_step`` with two reads of the system
    clock: about 0.6 us of a 2.3 us step on this rig (``python experiments/step_choices.py``).
    The timers only fill ``mjData.timer``, which nothing here reads; the physics is the same
    bit for bit. The callback is process-wide, so it is restored on the way out.
    """
    previous = mujoco.get_mjcb_time()
    mujoco.set_mjcb_time(_no_clock.ctypes)
    try:
        yield
    finally:
        mujoco.set_mjcb_time(previous)


@functools.cache
def mj_step_c():
    """MuJoCo's C ``mj_step(const mjModel*, mjData*)`` from the wheel's libmujoco, for
    compiled loops (pass ``model._address``, ``data._address``)."""
    here = os.path.dirname(mujoco.__file__)
    libs = sorted(glob.glob(os.path.join(here, "libmujoco.so*")) + glob.glob(os.path.join(here, "libmujoco*.dylib")))
    if not libs:
        raise RuntimeError(f"cannot find libmujoco in {here}")
    fn = ctypes.CDLL(libs[0]).mj_step
    fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    fn.restype = None
    return fn
