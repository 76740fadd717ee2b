"""mgs-recording/1: the data model of MGS test-run recordings (reader in ``io.reader``,
writer in ``io.writer``, atomic files in ``io.atomic``).

A recording is a directory (docs/recording-format.md is the full specification)::

    my-run/
      meta.json     required  {"format": "mgs-recording/1", "excitation": ..., "load_ohm": ..., ...}
      voltage.csv   required  t_s,v_load_V            uniform, >= 20 kHz
      imu.csv       imu only  t_s,ax,ay,az,gx,gy,gz   m/s^2 and rad/s, any uniform rate
      arm.csv       optional  t_s,arm_angle_rad       benchtop only (ignored for imu recordings)

Reading is strict: anything that is not a valid recording raises :class:`RecordingError`, whose
one-line message names the file and the line / key / column at fault. Nothing else escapes the
reader (no raw tracebacks from the parser, no silent acceptance of NaN, truncation, wrong units).

Writing goes through :func:`atomic_dir`, so a writer killed at any moment leaves at the target
path either the complete old recording, the complete new one, or (only when there was no old one,
or on platforms without an atomic directory exchange) nothing. Temporary directories live beside
the target under hidden names ``.<name>.mgs-tmp.<host>.<pid>.<token>`` and are swept once their
process is gone. The writer reads what it wrote back before committing it, so it never produces a
recording the reader rejects.

Numeric rules worth knowing (all in seconds, volts, m/s^2, rad/s):

* CSV time must be strictly increasing and uniform: each step may differ from the mean step by
  1e-3 of a step, or by the rounding of times printed with 6 significant digits, whichever is
  larger, but never by half a step (so gaps, duplicates and reordering are always caught).
* voltage.csv is sampled at >= 20 kHz; voltage.csv and imu.csv must span ``duration_s`` to within
  one sample or 1 % of it.
* absurd magnitudes are errors: |v_load_V| > 1000 V, |acc| > 2000 m/s^2, |gyro| > 200 rad/s,
  |t_s| > 1e7 s, a sample step < 1 ns, |arm_angle_rad| > 2 pi, load_ohm outside [1e-3, 1e12].
* an accelerometer reading ~1 for gravity (median |a| in [0.5, 1.5], no sample above 30) is taken
  to be in g; a gyro whose 99th-percentile rate exceeds 60 rad/s is taken to be in deg/s. Both
  are errors asking for the conversion.
* CSV files may be at most 4 GiB (a 1 h, 20 kHz voltage.csv written by this module is ~1.8 GB);
  parsing streams through numpy, so memory is the float arrays (16 bytes per voltage sample).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mgs_mj.motion.excitation import BenchExcitation, ImuTable, float_array

if TYPE_CHECKING:
    from mgs_mj.params import Params


FORMAT = "mgs-recording/1"
EXCITATIONS = ("benchtop", "imu")
VOLTAGE_HEADER = ("t_s", "v_load_V")
IMU_HEADER = ("t_s", "ax", "ay", "az", "gx", "gy", "gz")
ARM_HEADER = ("t_s", "arm_angle_rad")

MIN_VOLTAGE_RATE_HZ = 20_000.0   # voltage.csv sampling floor [Hz]
RATE_REL_TOL = 1e-3              # a 19.98 kHz clock still counts as 20 kHz
JITTER_REL_TOL = 1e-3            # allowed |dt - mean dt| as a fraction of the step
PRINT_DIGITS_ASSUMED = 6         # times printed with >= 6 significant digits must pass
COVER_REL_TOL = 0.01             # data must span duration_s to within 1 % (or one sample)
MAX_ABS_V = 1000.0               # [V]
MAX_ABS_ACC = 2000.0             # [m/s^2]
MAX_ABS_GYRO = 200.0             # [rad/s]
MAX_ABS_T = 1e7                  # [s]; time 0 is the start of actuation, not an epoch
MAX_ABS_ARM = 2 * math.pi        # [rad]
LOAD_RANGE_OHM = (1e-3, 1e12)    # a load outside this is absurd (and would overflow the power)
MIN_STEP_S = 1e-9                # a sample step below this (> 1 GHz) is absurd
G_SUSPECT_MEDIAN = (0.5, 1.5)    # median |a| range that means "accelerometer in g"
G_SUSPECT_MAX = 30.0             # ... provided no component exceeds this
DEG_SUSPECT_P99 = 60.0           # 99th percentile |w| [rad/s] above which deg/s is suspected
PRECISION_LINES = 5000            # rows read to tell the printed precision of the time column
MAX_CSV_BYTES = 4 * 1024**3      # refuse larger CSV files
MAX_META_BYTES = 1024**2         # refuse larger meta.json
_HEADER_LIMIT = 4096             # characters read for a CSV header line
_WRITE_BLOCK = 100_000           # rows formatted at a time by the writer
BLOCK = 1_000_000                # samples of a memory-mapped voltage handled at a time
VOLTAGE_NPY = "npy/1"            # the binary voltage extension (meta.json "voltage" block), version 1
NPY_DTYPES = ("<f4", "<f8")      # float32 or float64, little-endian


# --------------------------------------------------------------------------------------- errors


def _one_line(s: str) -> str:
    return s.replace("\r", " ").replace("\n", " ")


def _show(value: Any, limit: int = 60) -> str:
    """repr() of a user value, cut to `limit` characters, safe for a one-line message."""
    r = repr(value)
    return r if len(r) <= limit else r[: limit - 3] + "..."


class RecordingError(ValueError):
    """A recording, or one of its files, is not valid mgs-recording/1.

    ``str(err)`` is one human-readable line ``"<file>: <where>: <problem>"``.

    Attributes:
        path: the offending file (or directory) as a string.
        where: the line / key / column at fault, e.g. ``"line 12, column v_load_V"`` or
            ``"key 'benchtop.freq_hz'"``; empty when the whole file is at fault.
        problem: what is wrong, and where possible how to fix it.
    """

    def __init__(self, path: str | os.PathLike[str], where: str, problem: str) -> None:
        self.path = os.fspath(path)
        self.where = where
        self.problem = problem
        where_part = f"{where}: " if where else ""
        super().__init__(_one_line(f"{self.path}: {where_part}{problem}"))

    def __reduce__(self) -> tuple[Any, ...]:  # picklable (dask workers, multiprocessing)
        return (type(self), (self.path, self.where, self.problem))


# ---------------------------------------------------------------------------------- data model


@dataclasses.dataclass(frozen=True)
class BenchtopSpec(BenchExcitation):
    """A recording's bench-top block: the swing-arm drive (a :class:`BenchExcitation`,
    arm angle amp_deg * sin(2 pi freq_hz t) from vertical) and the rig's arm length.

    Attributes:
        freq_hz: drive frequency [Hz], finite, > 0.
        amp_deg: drive amplitude [deg], in (0, 180).
        arm_length_m: pivot-to-housing distance [m], > 0 (the simulation reads it through
            :meth:`Recording.rig`).
    """

    arm_length_m: float = 0.5

    def __post_init__(self) -> None:
        for name in ("freq_hz", "amp_deg", "arm_length_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise TypeError(f"BenchtopSpec.{name} must be a number, got {_show(value)}")
            value = float(value)
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"BenchtopSpec.{name} must be finite and > 0, got {value!r}")
            object.__setattr__(self, name, value)
        if self.amp_deg >= 180:
            raise ValueError(f"BenchtopSpec.amp_deg must be < 180, got {self.amp_deg!r}")

    def to_excitation(self) -> BenchExcitation:
        """The drive alone (the arm length is the rig's, see :meth:`Recording.rig`)."""
        return BenchExcitation(self.freq_hz, self.amp_deg)


@dataclasses.dataclass(frozen=True, eq=False)
class Recording:
    """One test run: the excitation that drove the MGS and the voltage across its load.

    Attributes:
        excitation: ``"benchtop"`` or ``"imu"``.
        load_ohm: load resistance [ohm], > 0.
        duration_s: run duration [s], > 0.
        t_s: voltage sample times (N,) [s], uniform, >= 20 kHz.
        v_load_V: voltage across the load (N,) [V].
        benchtop: the swing-arm drive; required iff excitation is ``"benchtop"``.
        imu: the IMU table; required iff excitation is ``"imu"``.
        arm: measured arm angle ``(t_s [s], arm_angle_rad [rad])``, benchtop only, optional.
        label: free text.
        meta: the raw meta.json as read (unknown keys kept); on writing, keys other than the
            ones this class owns are written back unchanged.
        path: the directory it was read from (None for in-memory recordings).

    Equality compares the content (excitation, load, duration, arrays, specs, label) exactly and
    ignores ``meta`` and ``path``. Note that a write/read round trip reproduces arrays only to the
    printed precision (9 significant digits), so compare round-tripped arrays with a tolerance;
    a recording read twice from the same files compares equal.
    """

    excitation: str
    load_ohm: float
    duration_s: float
    t_s: np.ndarray
    v_load_V: np.ndarray
    benchtop: BenchtopSpec | None = None
    imu: ImuTable | None = None
    arm: tuple[np.ndarray, np.ndarray] | None = None
    label: str = ""
    meta: dict = field(default_factory=dict)
    path: Path | None = None
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.excitation not in EXCITATIONS:
            raise ValueError(f"Recording.excitation must be one of {EXCITATIONS}, "
                             f"got {_show(self.excitation)}")
        for name in ("load_ohm", "duration_s"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"Recording.{name} must be finite and > 0, got {value!r}")
            object.__setattr__(self, name, value)
        t = float_array(self.t_s, "Recording.t_s", 1)
        v = float_array(self.v_load_V, "Recording.v_load_V", 1, keep_float32=True)
        if t.size < 2 or v.shape != t.shape:
            raise ValueError(f"Recording.t_s and v_load_V must be 1-D of equal length >= 2, "
                             f"got {t.shape} and {v.shape}")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "v_load_V", v)
        if self.excitation == "benchtop":
            if not isinstance(self.benchtop, BenchtopSpec) or self.imu is not None:
                raise ValueError("a benchtop Recording needs benchtop=BenchtopSpec(...) and imu=None")
        else:
            if not isinstance(self.imu, ImuTable) or self.benchtop is not None:
                raise ValueError("an imu Recording needs imu=ImuTable(...) and benchtop=None")
            if self.arm is not None:
                raise ValueError("arm is benchtop only (arm.csv); an imu Recording needs arm=None")
        if self.arm is not None:
            if len(self.arm) != 2:
                raise ValueError("Recording.arm must be a pair (t_s, arm_angle_rad)")
            at = float_array(self.arm[0], "Recording.arm[0]", 1)
            aa = float_array(self.arm[1], "Recording.arm[1]", 1)
            if at.size < 2 or aa.shape != at.shape:
                raise ValueError(f"Recording.arm arrays must be 1-D of equal length >= 2, "
                                 f"got {at.shape} and {aa.shape}")
            object.__setattr__(self, "arm", (at, aa))
        if not isinstance(self.label, str):
            raise TypeError(f"Recording.label must be a str, got {_show(self.label)}")
        if not isinstance(self.meta, dict):
            raise TypeError(f"Recording.meta must be a dict, got {type(self.meta).__name__}")
        if self.path is not None:
            object.__setattr__(self, "path", Path(self.path))

    @property
    def power_W(self) -> np.ndarray:
        """Electrical power in the load, v_load_V**2 / load_ohm (N,) [W]."""
        return self.v_load_V**2 / self.load_ohm

    @property
    def mean_power_W(self) -> float:
        """Mean electrical power over the samples from t = 0 on [W] (a pre-trigger, t < 0,
        is before actuation and does not count). A memory-mapped voltage is read in blocks."""
        if not isinstance(self.v_load_V, np.memmap):
            return float(np.mean(self.power_W[self.t_s >= 0.0]))
        i0 = int(np.searchsorted(self.t_s, 0.0))
        total = 0.0
        for start, v in memmap_blocks(self.v_load_V, BLOCK):
            kept = v[max(i0 - start, 0):]
            total += float(np.dot(kept, kept))
        return total / self.load_ohm / (self.v_load_V.shape[0] - i0)

    @property
    def sample_rate_hz(self) -> float:
        """Mean voltage sample rate [Hz]."""
        return (self.t_s.size - 1) / float(self.t_s[-1] - self.t_s[0])

    def to_excitation(self) -> BenchExcitation | ImuTable:
        """The excitation model (mgs_mj.motion.excitation) that drove this run."""
        if self.excitation == "benchtop":
            assert self.benchtop is not None
            return self.benchtop.to_excitation()
        assert self.imu is not None
        return self.imu

    def rig(self, params: Params) -> Params:
        """``params`` on this recording's rig: a bench-top recording's arm length
        replaces ``params.arm_length_m`` (the one place the simulation reads it from)."""
        if self.excitation == "benchtop":
            assert self.benchtop is not None
            return params.replace(arm_length_m=self.benchtop.arm_length_m)
        return params

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Recording):
            return NotImplemented
        if (self.excitation, self.load_ohm, self.duration_s, self.benchtop, self.imu, self.label) != (
                other.excitation, other.load_ohm, other.duration_s, other.benchtop, other.imu, other.label):
            return False
        if not (np.array_equal(self.t_s, other.t_s) and np.array_equal(self.v_load_V, other.v_load_V)):
            return False
        if (self.arm is None) != (other.arm is None):
            return False
        return self.arm is None or all(np.array_equal(a, b) for a, b in zip(self.arm, other.arm, strict=True))


def memmap_blocks(v: np.ndarray, size: int = BLOCK):
    """(start, float64 block) over ``v``; a memmap is read through its file, so its pages
    never become resident memory of this process (a 1-hour voltage is 0.3-0.6 GB)."""
    n = int(v.shape[0])
    if isinstance(v, np.memmap) and v.filename is not None:
        with open(v.filename, "rb") as f:
            f.seek(v.offset)
            for start in range(0, n, size):
                yield start, np.fromfile(f, dtype=v.dtype, count=min(size, n - start)).astype(np.float64)
        return
    for start in range(0, n, size):
        yield start, np.asarray(v[start:start + size], dtype=np.float64)
