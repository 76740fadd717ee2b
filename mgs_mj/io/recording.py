"""mgs-recording/1: the one reader and writer of MGS test-run recordings.

A recording is a directory (see /work/shared/recording-format.md)::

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

import contextlib
import ctypes
import dataclasses
import errno
import json
import math
import os
import re
import secrets
import shutil
import socket
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from mgs_mj.motion.excitation import BenchExcitation, ImuExcitation
    from mgs_mj.params import Params

__all__ = [
    "FORMAT",
    "BenchtopSpec",
    "ImuTable",
    "Recording",
    "RecordingError",
    "atomic_dir",
    "atomic_write_text",
    "read_imu_csv",
    "read_recording",
    "write_imu_csv",
    "write_recording",
]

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
MAX_CSV_BYTES = 4 * 1024**3      # refuse larger CSV files
MAX_META_BYTES = 1024**2         # refuse larger meta.json
_HEADER_LIMIT = 4096             # characters read for a CSV header line
_WRITE_BLOCK = 100_000           # rows formatted at a time by the writer
_TMP_MARK = ".mgs-tmp."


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
class BenchtopSpec:
    """The swing-arm drive of a benchtop run: arm angle amp_deg * sin(2 pi freq_hz t) from vertical.

    Attributes:
        freq_hz: drive frequency [Hz], finite, > 0.
        amp_deg: drive amplitude [deg], in (0, 180).
        arm_length_m: pivot-to-housing distance [m], > 0.
    """

    freq_hz: float
    amp_deg: float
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
        """The :class:`mgs_mj.motion.excitation.BenchExcitation` this spec describes (the arm
        length is the rig's, see :meth:`Recording.rig`)."""
        from mgs_mj.motion.excitation import BenchExcitation

        return BenchExcitation(self.freq_hz, self.amp_deg)


def _float_array(value: Any, name: str, ndim: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, got shape {arr.shape}")
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class ImuTable:
    """A raw 6-axis IMU table on the housing (the content of imu.csv).

    Attributes:
        t_s: sample times (N,) [s], uniform and increasing.
        acc: accelerometer specific force (N, 3) [m/s^2], housing frame (reads +9.81 up at rest).
        gyro: gyroscope angular rate (N, 3) [rad/s], housing frame.

    Equality compares the arrays exactly.
    """

    t_s: np.ndarray
    acc: np.ndarray
    gyro: np.ndarray

    def __post_init__(self) -> None:
        t = _float_array(self.t_s, "ImuTable.t_s", 1)
        acc = _float_array(self.acc, "ImuTable.acc", 2)
        gyro = _float_array(self.gyro, "ImuTable.gyro", 2)
        if t.size < 2 or acc.shape != (t.size, 3) or gyro.shape != (t.size, 3):
            raise ValueError(f"ImuTable needs t_s (N>=2,), acc (N,3), gyro (N,3); "
                             f"got {t.shape}, {acc.shape}, {gyro.shape}")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "acc", acc)
        object.__setattr__(self, "gyro", gyro)

    @property
    def rate_hz(self) -> float:
        """Mean sample rate [Hz]."""
        return (self.t_s.size - 1) / float(self.t_s[-1] - self.t_s[0])

    @property
    def span_s(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.t_s[-1] - self.t_s[0])

    def to_excitation(self) -> ImuExcitation:
        """The :class:`mgs_mj.motion.excitation.ImuExcitation` interpolating this table."""
        from mgs_mj.motion.excitation import ImuExcitation

        return ImuExcitation(self.t_s, self.acc, self.gyro)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ImuTable):
            return NotImplemented
        return all(np.array_equal(a, b) for a, b in
                   ((self.t_s, other.t_s), (self.acc, other.acc), (self.gyro, other.gyro)))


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

    def __post_init__(self) -> None:
        if self.excitation not in EXCITATIONS:
            raise ValueError(f"Recording.excitation must be one of {EXCITATIONS}, "
                             f"got {_show(self.excitation)}")
        for name in ("load_ohm", "duration_s"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"Recording.{name} must be finite and > 0, got {value!r}")
            object.__setattr__(self, name, value)
        t = _float_array(self.t_s, "Recording.t_s", 1)
        v = _float_array(self.v_load_V, "Recording.v_load_V", 1)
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
            at = _float_array(self.arm[0], "Recording.arm[0]", 1)
            aa = _float_array(self.arm[1], "Recording.arm[1]", 1)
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
        """Mean electrical power over the samples [W]."""
        return float(np.mean(self.power_W))

    @property
    def sample_rate_hz(self) -> float:
        """Mean voltage sample rate [Hz]."""
        return (self.t_s.size - 1) / float(self.t_s[-1] - self.t_s[0])

    def to_excitation(self) -> BenchExcitation | ImuExcitation:
        """The excitation model (mgs_mj.motion.excitation) that drove this run."""
        if self.excitation == "benchtop":
            assert self.benchtop is not None
            return self.benchtop.to_excitation()
        assert self.imu is not None
        return self.imu.to_excitation()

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


# ------------------------------------------------------------------------------------ meta.json


@dataclasses.dataclass(frozen=True)
class _MetaInfo:
    excitation: str
    load_ohm: float
    duration_s: float
    benchtop: BenchtopSpec | None
    imu_file: str | None
    label: str


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


class _DuplicateKey(Exception):
    pass


def _load_meta_json(path: Path) -> dict[str, Any]:
    """meta.json as a dict; RecordingError for a missing, oversized or malformed file."""
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise RecordingError(path, "", "not a regular file")
        if size > MAX_META_BYTES:
            raise RecordingError(path, "", f"{size} bytes; meta.json is limited to {MAX_META_BYTES} bytes")
        data = path.read_bytes()
    except FileNotFoundError:
        raise RecordingError(path, "", "missing (every recording needs meta.json)") from None
    except OSError as e:
        raise RecordingError(path, "", f"cannot read: {e.strerror or e}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise RecordingError(path, f"line {line}", "not valid UTF-8 text") from None
    try:
        obj = json.loads(text, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as e:
        raise RecordingError(path, f"line {e.lineno} column {e.colno}", f"invalid JSON: {e.msg}") from None
    except _DuplicateKey as e:
        raise RecordingError(path, f"key {e.args[0]!r}", "appears twice") from None
    except (ValueError, RecursionError) as e:  # e.g. a 5000-digit integer, absurd nesting
        raise RecordingError(path, "", f"invalid JSON: {_one_line(str(e))[:120]}") from None
    if not isinstance(obj, dict):
        raise RecordingError(path, "", f"must hold a JSON object, found {type(obj).__name__}")
    return obj


def _number(path: Path, block: dict[str, Any], key: str, prefix: str = "", default: float | None = None,
            below: float | None = None, sane: tuple[float, float] | None = None) -> float:
    """block[key] as a finite float > 0 (and < `below`, and within `sane`), or `default` if absent."""
    name = f"key '{prefix}{key}'"
    if key not in block:
        if default is not None:
            return default
        raise RecordingError(path, name, "missing (required)")
    value = block[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RecordingError(path, name, f"must be a number, got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise RecordingError(path, name, f"must be a finite number, got {_show(value)}")
    if x <= 0:
        raise RecordingError(path, name, f"must be > 0, got {x!r}")
    if below is not None and x >= below:
        raise RecordingError(path, name, f"must be < {below:g}, got {x!r}")
    if sane is not None and not sane[0] <= x <= sane[1]:
        raise RecordingError(path, name, f"absurd value {x!r} (expected {sane[0]:g} to {sane[1]:g})")
    return x


def _plain_file_name(path: Path, value: Any, key: str) -> str:
    """A file name that stays inside the recording directory (no separators, no '..')."""
    if not isinstance(value, str):
        raise RecordingError(path, f"key {key!r}", f"must be a file name string, got {_show(value)}")
    if (value in ("", ".", "..") or any(c in value for c in "/\\:\0")
            or value != value.strip() or os.path.isabs(value)):
        raise RecordingError(path, f"key {key!r}",
                             f"must be a plain file name inside the recording directory, got {_show(value)}")
    return value


def _parse_meta(path: Path, meta: dict[str, Any]) -> _MetaInfo:
    if "format" not in meta:
        raise RecordingError(path, "key 'format'", f"missing (required, must be {FORMAT!r})")
    if meta["format"] != FORMAT:
        raise RecordingError(path, "key 'format'",
                             f"is {_show(meta['format'])}; this reader handles {FORMAT!r} only")
    if "excitation" not in meta:
        raise RecordingError(path, "key 'excitation'", "missing (required: 'benchtop' or 'imu')")
    excitation = meta["excitation"]
    if excitation not in EXCITATIONS:
        raise RecordingError(path, "key 'excitation'",
                             f"must be 'benchtop' or 'imu', got {_show(excitation)}")
    load_ohm = _number(path, meta, "load_ohm", sane=LOAD_RANGE_OHM)
    duration_s = _number(path, meta, "duration_s")
    label = meta.get("label", "")
    if label is None:
        label = ""
    if not isinstance(label, str):
        raise RecordingError(path, "key 'label'", f"must be a string, got {_show(label)}")
    benchtop = None
    imu_file = None
    block_name = excitation
    if block_name not in meta:
        raise RecordingError(path, f"key {block_name!r}",
                             f"missing (required when excitation is {block_name!r})")
    block = meta[block_name]
    if not isinstance(block, dict):
        raise RecordingError(path, f"key {block_name!r}", f"must be a JSON object, got {_show(block)}")
    if excitation == "benchtop":
        benchtop = BenchtopSpec(
            freq_hz=_number(path, block, "freq_hz", "benchtop."),
            amp_deg=_number(path, block, "amp_deg", "benchtop.", below=180.0),
            arm_length_m=_number(path, block, "arm_length_m", "benchtop.", default=0.5),
        )
    else:
        if "file" not in block:
            raise RecordingError(path, "key 'imu.file'", "missing (required, normally \"imu.csv\")")
        imu_file = _plain_file_name(path, block["file"], "imu.file")
    return _MetaInfo(excitation, load_ohm, duration_s, benchtop, imu_file, label)


# ------------------------------------------------------------------------------------ CSV files


def _open_text(path: Path):
    # Universal newlines (LF, CRLF, CR); undecodable bytes become U+FFFD and then fail as numbers.
    return open(path, encoding="utf-8", errors="replace", newline=None)


def _header_names(line: str) -> tuple[str, ...]:
    return tuple(name.strip() for name in line.lstrip("\ufeff").strip().split(","))


def _is_number(text: str) -> bool:
    """What numpy's loadtxt accepts as a float (ASCII, no digit underscores)."""
    s = text.strip(" \t\f\v\r")
    if not s.isascii() or "_" in s:
        return False
    try:
        float(s)
    except ValueError:
        return False
    return True


def _diagnose(path: Path, header: Sequence[str], numpy_message: str) -> RecordingError:
    """Slow second pass after the fast parser failed: find the first bad line."""
    n = len(header)
    with _open_text(path) as f:
        f.readline(_HEADER_LIMIT)
        for lineno, line in enumerate(f, start=2):
            body = line.rstrip("\n")
            if body == "":
                continue
            fields = body.split(",")
            if len(fields) != n:
                return RecordingError(path, f"line {lineno}",
                                      f"expected {n} comma-separated fields ({','.join(header)}), "
                                      f"found {len(fields)}: {_show(body)}")
            for name, text in zip(header, fields, strict=True):
                if not _is_number(text):
                    return RecordingError(path, f"line {lineno}, column {name}",
                                          f"not a number: {_show(text)}")
    return RecordingError(path, "", f"cannot parse the data: {_one_line(numpy_message)[:160]}")


def _line_of_row(path: Path, row: int) -> str:
    """'line N' of data row `row` (0-based; blank lines are skipped like the parser does)."""
    k = -1
    with _open_text(path) as f:
        f.readline(_HEADER_LIMIT)
        for lineno, line in enumerate(f, start=2):
            if line != "\n":
                k += 1
                if k == row:
                    return f"line {lineno}"
    return f"data row {row + 1}"


def _read_table(path: Path, header: Sequence[str]) -> np.ndarray:
    """The data rows of a CSV file with exactly `header`, as a finite float64 (N >= 2, ncols) array."""
    n = len(header)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise RecordingError(path, "", "file is missing") from None
    except OSError as e:
        raise RecordingError(path, "", f"cannot read: {e.strerror or e}") from None
    if not path.is_file():
        raise RecordingError(path, "", "not a regular file")
    if st.st_size > MAX_CSV_BYTES:
        raise RecordingError(path, "", f"{st.st_size / 1e9:.1f} GB; CSV files are limited to "
                                       f"{MAX_CSV_BYTES / 1e9:.1f} GB (split the run into shorter ones)")
    try:
        with _open_text(path) as f:
            first = f.readline(_HEADER_LIMIT)
            if _header_names(first) != tuple(header):
                hint = " (header line missing?)" if _is_number(first.split(",")[0]) else ""
                raise RecordingError(path, "line 1", f"header must be {','.join(header)!r}, "
                                                     f"found {_show(first.strip())}{hint}")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "input contained no data" is reported below
                data = np.loadtxt(f, delimiter=",", comments=None, ndmin=2, dtype=np.float64)
    except ValueError as e:
        if isinstance(e, RecordingError):
            raise
        raise _diagnose(path, header, str(e)) from None
    except OSError as e:
        raise RecordingError(path, "", f"cannot read: {e.strerror or e}") from None
    if data.shape[0] < 2:
        raise RecordingError(path, "", f"needs at least 2 data rows, found {data.shape[0]}")
    if data.shape[1] != n:
        raise RecordingError(path, _line_of_row(path, 0),
                             f"expected {n} comma-separated fields ({','.join(header)}), "
                             f"found {data.shape[1]}")
    finite = np.isfinite(data)
    if not finite.all():
        row, col = np.argwhere(~finite)[0]
        raise RecordingError(path, f"{_line_of_row(path, int(row))}, column {header[col]}",
                             f"not a finite number ({float(data[row, col])!r})")
    return data


def _rounding_6_digits(t: np.ndarray) -> np.ndarray:
    """Half a unit in the 6th significant digit of each |t| [s]: the error of %.6g printing."""
    with np.errstate(divide="ignore"):
        exponent = np.floor(np.log10(np.abs(t)))
    return 0.5 * 10.0 ** (exponent - (PRINT_DIGITS_ASSUMED - 1))


def _check_time(path: Path, t: np.ndarray, column: str = "t_s") -> float:
    """Check strictly increasing, uniform, sane times; return the mean step [s]."""
    big = np.flatnonzero(np.abs(t) > MAX_ABS_T)
    if big.size:
        i = int(big[0])
        raise RecordingError(path, f"{_line_of_row(path, i)}, column {column}",
                             f"time {float(t[i])!r} s is absurd (|t| > {MAX_ABS_T:g} s); time 0 is the start "
                             f"of actuation (epoch timestamps?)")
    dt = np.diff(t)
    bad = np.flatnonzero(~(dt > 0))
    if bad.size:
        i = int(bad[0]) + 1
        hint = " (duplicate time: written with too few digits?)" if dt[i - 1] == 0 else ""
        raise RecordingError(path, f"{_line_of_row(path, i)}, column {column}",
                             f"time not strictly increasing: {float(t[i])!r} after {float(t[i - 1])!r}{hint}")
    step = float(t[-1] - t[0]) / (t.size - 1)
    if step < MIN_STEP_S:
        raise RecordingError(path, f"column {column}",
                             f"absurd sample step {step:.3g} s (more than {1 / MIN_STEP_S:.0e} samples/s)")
    q = _rounding_6_digits(t)
    tol = np.minimum(np.maximum(JITTER_REL_TOL * step, 1.01 * (q[:-1] + q[1:])), 0.5 * step)
    dev = np.abs(dt - step)
    if (dev > tol).any():
        with np.errstate(all="ignore"):  # tol may underflow to 0 for absurdly small steps
            ratio = dev / tol
        # the first step among the worst: a gap or a displaced sample, not their effect on the mean
        i = int(np.argmax(ratio >= 0.5 * ratio.max())) + 1
        raise RecordingError(path, f"{_line_of_row(path, i)}, column {column}",
                             f"non-uniform sampling: step {dt[i - 1]:.9g} s here, mean step {step:.9g} s "
                             f"(mgs-recording/1 needs uniform sampling)")
    return step


def _check_abs(path: Path, data: np.ndarray, header: Sequence[str], cols: Sequence[int],
               limit: float, unit: str) -> None:
    block = np.abs(data[:, cols])
    over = block > limit
    if over.any():
        row, j = np.argwhere(over)[0]
        raise RecordingError(path, f"{_line_of_row(path, int(row))}, column {header[cols[j]]}",
                             f"absurd value {float(data[row, cols[j]])!r} (|value| > {limit:g} {unit})")


def _check_cover(path: Path, span: float, step: float, duration_s: float, n: int) -> None:
    tol = max(1.001 * step, COVER_REL_TOL * duration_s)
    if span < duration_s - tol:
        raise RecordingError(path, "column t_s",
                             f"meta.json says duration_s={duration_s:g} but {path.name} spans {span:.6g} s "
                             f"({n} samples at {1 / step:.6g} Hz)")


def _imu_from_table(path: Path, data: np.ndarray) -> tuple[ImuTable, float]:
    """The checked ImuTable of imu.csv data, and its sample step [s]."""
    t = np.ascontiguousarray(data[:, 0])
    acc = np.ascontiguousarray(data[:, 1:4])
    gyro = np.ascontiguousarray(data[:, 4:7])
    step = _check_time(path, t)
    _check_abs(path, data, IMU_HEADER, (1, 2, 3), MAX_ABS_ACC, "m/s^2")  # (data in g is never absurd)
    med = float(np.median(np.sqrt(np.einsum("ij,ij->i", acc, acc))))
    if G_SUSPECT_MEDIAN[0] <= med <= G_SUSPECT_MEDIAN[1] and float(np.max(np.abs(acc))) <= G_SUSPECT_MAX:
        raise RecordingError(path, "columns ax,ay,az",
                             f"accelerometer looks like it is in g (median |a| = {med:.3g}, gravity should "
                             f"read ~9.81); mgs-recording/1 needs m/s^2: multiply by 9.81")
    g = np.clip(gyro, -1e6, 1e6)  # no overflow in the norm; the absurd check below reports such values
    p99 = float(np.percentile(np.sqrt(np.einsum("ij,ij->i", g, g)), 99))
    if DEG_SUSPECT_P99 < p99 <= math.degrees(MAX_ABS_GYRO):
        raise RecordingError(path, "columns gx,gy,gz",
                             f"gyroscope looks like deg/s (99th percentile |w| = {p99:.3g} > "
                             f"{DEG_SUSPECT_P99:g} rad/s); mgs-recording/1 needs rad/s: multiply by pi/180")
    _check_abs(path, data, IMU_HEADER, (4, 5, 6), MAX_ABS_GYRO, "rad/s")
    return ImuTable(t, acc, gyro), step


def read_imu_csv(path: str | os.PathLike[str]) -> ImuTable:
    """Read and check an imu.csv (``t_s,ax,ay,az,gx,gy,gz``; s, m/s^2, rad/s).

    Raises:
        RecordingError: naming the file and line/column for any violation of mgs-recording/1.
    """
    p = Path(path)
    return _imu_from_table(p, _read_table(p, IMU_HEADER))[0]


def _read_voltage(path: Path, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    data = _read_table(path, VOLTAGE_HEADER)
    t = np.ascontiguousarray(data[:, 0])
    v = np.ascontiguousarray(data[:, 1])
    step = _check_time(path, t)
    rate = 1.0 / step
    if rate < MIN_VOLTAGE_RATE_HZ * (1 - RATE_REL_TOL):
        raise RecordingError(path, "column t_s",
                             f"sampled at {rate:.6g} Hz; mgs-recording/1 needs "
                             f">= {MIN_VOLTAGE_RATE_HZ / 1e3:g} kHz")
    _check_abs(path, data, VOLTAGE_HEADER, (1,), MAX_ABS_V, "V")
    _check_cover(path, float(t[-1] - t[0]), step, duration_s, t.size)
    return t, v


def _read_arm(path: Path) -> tuple[np.ndarray, np.ndarray]:
    data = _read_table(path, ARM_HEADER)
    t = np.ascontiguousarray(data[:, 0])
    _check_time(path, t)
    over = np.flatnonzero(np.abs(data[:, 1]) > MAX_ABS_ARM)
    if over.size:
        i = int(over[0])
        raise RecordingError(path, f"{_line_of_row(path, i)}, column arm_angle_rad",
                             f"|angle| = {abs(data[i, 1]):.6g} > 2 pi rad (degrees instead of radians?)")
    return t, np.ascontiguousarray(data[:, 1])


def read_recording(path: str | os.PathLike[str]) -> Recording:
    """Read and check an mgs-recording/1 directory.

    Args:
        path: the recording directory (holding meta.json, voltage.csv, ...).

    Returns:
        The :class:`Recording` (times [s], voltage [V], IMU in m/s^2 and rad/s, arm angle [rad]).

    Raises:
        RecordingError: for anything that is not a valid recording; the one-line message names the
            file and the key / line / column at fault.
    """
    d = Path(path)
    if not d.exists():
        raise RecordingError(d, "", "no such recording directory")
    if not d.is_dir():
        raise RecordingError(d, "", "not a directory (a recording is a directory holding meta.json, "
                                    "voltage.csv, ...)")
    meta_path = d / "meta.json"
    meta = _load_meta_json(meta_path)
    info = _parse_meta(meta_path, meta)
    t, v = _read_voltage(d / "voltage.csv", info.duration_s)
    imu = None
    arm = None
    if info.excitation == "imu":
        assert info.imu_file is not None
        imu_path = d / info.imu_file
        if not imu_path.exists():
            raise RecordingError(imu_path, "",
                                 f"file is missing (meta.json key 'imu.file' names {info.imu_file!r})")
        imu, imu_step = _imu_from_table(imu_path, _read_table(imu_path, IMU_HEADER))
        _check_cover(imu_path, imu.span_s, imu_step, info.duration_s, imu.t_s.size)
    elif (d / "arm.csv").exists():
        arm = _read_arm(d / "arm.csv")
    return Recording(excitation=info.excitation, load_ohm=info.load_ohm, duration_s=info.duration_s,
                     t_s=t, v_load_V=v, benchtop=info.benchtop, imu=imu, arm=arm, label=info.label,
                     meta=meta, path=d)


# ----------------------------------------------------------------------------- atomic writing


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:40] or "host"


def _tmp_name(target: Path) -> Path:
    """A hidden sibling name for temporary content of `target`."""
    return target.with_name(f".{target.name}{_TMP_MARK}{_host()}.{os.getpid()}.{secrets.token_hex(4)}")


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            path.unlink()


def _sweep_stale(target: Path) -> None:
    """Remove temporaries of `target` left by killed processes on this host."""
    prefix = f".{target.name}{_TMP_MARK}"
    host = _host()
    try:
        entries = [e.name for e in os.scandir(target.parent) if e.name.startswith(prefix)]
    except OSError:
        return
    for name in entries:
        parts = name[len(prefix):].split(".")
        if len(parts) == 3 and parts[0] == host and parts[1].isdigit() and not _pid_alive(int(parts[1])):
            _remove(target.parent / name)


def _fsync_path(path: Path, directory: bool = False) -> None:
    try:
        fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # e.g. directories on some platforms
    finally:
        os.close(fd)


def _fsync_tree(root: Path) -> None:
    for dirpath, _dirs, files in os.walk(root):
        for name in files:
            _fsync_path(Path(dirpath) / name)
        _fsync_path(Path(dirpath), directory=True)


_RENAME_NOREPLACE = 1
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_renameat2_fn: Any = None


def _renameat2(src: Path, dst: Path, flags: int) -> bool:
    """Linux renameat2(2). True if done; False if unsupported here; OSError on a real failure."""
    global _renameat2_fn
    if not sys.platform.startswith("linux"):
        return False
    if _renameat2_fn is None:
        try:
            _renameat2_fn = ctypes.CDLL(None, use_errno=True).renameat2
            _renameat2_fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                      ctypes.c_uint]
            _renameat2_fn.restype = ctypes.c_int
        except (OSError, AttributeError):
            _renameat2_fn = False
    if _renameat2_fn is False:
        return False
    if _renameat2_fn(_AT_FDCWD, os.fsencode(src), _AT_FDCWD, os.fsencode(dst), flags) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), os.fspath(src), None, os.fspath(dst))


def _commit(tmp: Path, target: Path, overwrite: bool) -> Path | None:
    """Move the finished `tmp` onto `target`; return the path of the old content to delete, if any."""
    if not overwrite:
        if _renameat2(tmp, target, _RENAME_NOREPLACE):
            return None
        if os.path.lexists(target):
            raise FileExistsError(errno.EEXIST, "exists (overwrite=False)", os.fspath(target))
        os.rename(tmp, target)
        return None
    try:
        if _renameat2(tmp, target, _RENAME_EXCHANGE):  # atomic swap: tmp now holds the old content
            return tmp
    except FileNotFoundError:
        pass  # nothing at target yet
    if not os.path.lexists(target):
        os.rename(tmp, target)
        return None
    # No atomic exchange on this platform: two renames; a kill between them leaves no target.
    trash = _tmp_name(target)
    os.rename(target, trash)
    try:
        os.rename(tmp, target)
    except BaseException:
        os.rename(trash, target)
        raise
    return trash


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike[str], overwrite: bool = True) -> Iterator[Path]:
    """Build a directory atomically.

    Yields a fresh temporary directory beside `path` (hidden name ``.<name>.mgs-tmp.<host>.<pid>.<token>``).
    On a clean exit its files are fsynced and it replaces `path` (an old directory or file there is
    swapped out atomically with Linux renameat2(RENAME_EXCHANGE), then deleted; elsewhere two renames
    are used). On an exception the temporary directory is removed and `path` is untouched. A process
    killed at any moment leaves at `path` the complete old content or the complete new one (or, when
    nothing was there, nothing); its leftover temporary is swept by the next atomic write to `path`.

    Args:
        path: the directory to create or replace; missing parent directories are created.
        overwrite: if False, raise FileExistsError when `path` already exists (checked atomically).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale(target)
    if not overwrite and os.path.lexists(target):
        raise FileExistsError(errno.EEXIST, "exists (overwrite=False)", os.fspath(target))
    tmp = _tmp_name(target)
    tmp.mkdir()
    try:
        yield tmp
        _fsync_tree(tmp)
        old = _commit(tmp, target, overwrite)
    except BaseException:
        _remove(tmp)
        raise
    _fsync_path(target.parent, directory=True)
    if old is not None:
        _remove(old)


@contextlib.contextmanager
def _atomic_file(path: Path) -> Iterator[tuple[Path, Any]]:
    """Yield (tmp_path, text file) beside `path`; on clean exit fsync and os.replace onto `path`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale(path)
    tmp = _tmp_name(path)
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            yield tmp, f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_path(path.parent, directory=True)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write `text` (UTF-8, newlines as given) to `path` atomically: temp file in the same
    directory, fsync, os.replace. Readers see the old file or the new one, never a partial one."""
    with _atomic_file(Path(path)) as (_tmp, f):
        f.write(text)


def _time_format(t: np.ndarray) -> str:
    """%-format for times with enough significant digits that the step survives to ~1e-4."""
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    step = span / (t.size - 1) if t.size > 1 else 0.0
    top = float(np.max(np.abs(t))) if t.size else 0.0
    if not (step > 0 and math.isfinite(step) and math.isfinite(top)) or top == 0:
        return "%.17g"
    digits = math.ceil(math.log10(max(top / step, 1.0))) + 4
    return f"%.{min(max(digits, 9), 17)}g"


def _write_csv(f: Any, header: Sequence[str], columns: Sequence[np.ndarray], formats: Sequence[str]) -> None:
    f.write(",".join(header) + "\n")
    row = ",".join(formats) + "\n"
    n = len(columns[0])
    for start in range(0, n, _WRITE_BLOCK):
        stop = start + _WRITE_BLOCK
        block = np.column_stack([np.asarray(c[start:stop], dtype=np.float64) for c in columns])
        f.write((row * block.shape[0]) % tuple(block.ravel().tolist()))


def _imu_columns(imu: ImuTable) -> tuple[list[np.ndarray], list[str]]:
    cols = [imu.t_s, *imu.acc.T, *imu.gyro.T]
    return cols, [_time_format(imu.t_s)] + ["%.9g"] * 6


def write_imu_csv(path: str | os.PathLike[str], imu: ImuTable) -> None:
    """Write `imu` as an imu.csv (``t_s,ax,ay,az,gx,gy,gz``; s, m/s^2, rad/s), atomically.

    Raises:
        RecordingError: if the table is not valid imu.csv content (checked on the written file
            before it replaces `path`).
    """
    target = Path(path)
    cols, fmts = _imu_columns(imu)
    with _atomic_file(target) as (tmp, f):
        _write_csv(f, IMU_HEADER, cols, fmts)
        f.flush()
        try:
            read_imu_csv(tmp)
        except RecordingError as e:
            raise RecordingError(target, e.where, f"refusing to write: {e.problem}") from None


_OWNED_KEYS = ("format", "excitation", "load_ohm", "duration_s", "benchtop", "imu", "label")


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def _meta_for(rec: Recording) -> dict[str, Any]:
    meta: dict[str, Any] = {"format": FORMAT, "excitation": rec.excitation,
                            "load_ohm": rec.load_ohm, "duration_s": rec.duration_s}
    old_block = rec.meta.get(rec.excitation)
    block = dict(old_block) if isinstance(old_block, dict) else {}
    if rec.benchtop is not None:
        block.update(freq_hz=rec.benchtop.freq_hz, amp_deg=rec.benchtop.amp_deg,
                     arm_length_m=rec.benchtop.arm_length_m)
    else:
        block["file"] = "imu.csv"
    meta[rec.excitation] = block
    meta["label"] = rec.label
    meta.update((k, v) for k, v in rec.meta.items() if k not in _OWNED_KEYS)
    return meta


def write_recording(path: str | os.PathLike[str], rec: Recording, overwrite: bool = True,
                    extra: Callable[[Path], None] | None = None) -> Path:
    """Write `rec` as an mgs-recording/1 directory at `path`, atomically (see :func:`atomic_dir`).

    Writes meta.json (format, excitation, load_ohm, duration_s, the benchtop / imu block, label and
    any other keys of ``rec.meta``), voltage.csv, imu.csv (imu) and arm.csv (when ``rec.arm``).
    Values are printed with 9 significant digits, times with enough digits (9-17) that the step is
    kept to ~1e-4. The result is read back before it is committed.

    Args:
        path: target directory. An existing one is replaced only if it is a recording (holds
            meta.json) or empty; anything else is refused.
        rec: the recording.
        overwrite: if False, refuse (FileExistsError) when `path` exists.
        extra: called with the temporary directory to add files (a summary) that are
            committed together with the recording.

    Returns:
        The target path.

    Raises:
        RecordingError: if `rec` would not read back as a valid recording, or `path` holds
            something other than a recording.
        FileExistsError: `path` exists and overwrite is False.
    """
    if not isinstance(rec, Recording):
        raise TypeError(f"write_recording needs a Recording, got {type(rec).__name__}")
    target = Path(path)
    if overwrite and os.path.lexists(target):
        if not target.is_dir() or (any(target.iterdir()) and not (target / "meta.json").is_file()):
            raise RecordingError(target, "", "exists and is not a recording directory; "
                                             "refusing to replace it")
    try:
        meta_text = json.dumps(_meta_for(rec), indent=2, allow_nan=False, default=_json_default) + "\n"
    except (TypeError, ValueError) as e:
        raise RecordingError(target / "meta.json", "", f"cannot encode meta as strict JSON: {e}") from None
    with atomic_dir(target, overwrite=overwrite) as tmp:
        (tmp / "meta.json").write_text(meta_text, encoding="utf-8")
        with open(tmp / "voltage.csv", "w", encoding="utf-8", newline="") as f:
            _write_csv(f, VOLTAGE_HEADER, [rec.t_s, rec.v_load_V], [_time_format(rec.t_s), "%.9g"])
        if rec.imu is not None:
            cols, fmts = _imu_columns(rec.imu)
            with open(tmp / "imu.csv", "w", encoding="utf-8", newline="") as f:
                _write_csv(f, IMU_HEADER, cols, fmts)
        if rec.arm is not None:
            with open(tmp / "arm.csv", "w", encoding="utf-8", newline="") as f:
                _write_csv(f, ARM_HEADER, list(rec.arm), [_time_format(rec.arm[0]), "%.9g"])
        try:
            read_recording(tmp)
        except RecordingError as e:
            raise RecordingError(e.path.replace(os.fspath(tmp), os.fspath(target)), e.where,
                                 f"refusing to write: {e.problem}") from None
        if extra is not None:
            extra(tmp)
    return target


def write_recording_streamed(path: str | os.PathLike[str], head: Recording, v_load: np.ndarray, rate_hz: float,
                             duration_s: float, extra: Callable[[Path], None] | None = None) -> Path:
    """Write a recording too long to hold in memory, atomically.

    ``head`` carries everything but the long voltage (meta, IMU table, arm trace) and a
    short voltage prefix, with its own short ``duration_s``; it is written and read
    back through :func:`write_recording` first, so everything it holds is validated,
    and its meta.json then gets the full ``duration_s`` [s]. The full voltage ``v_load`` (an array
    or a ``numpy.memmap``, sampled uniformly at ``rate_hz`` from t = 0) is then
    streamed to voltage.csv block by block, its time column computed per block, so
    memory stays flat however long the run. ``extra(tmp_dir)`` may add files (a
    summary) before the directory is committed.
    """
    target = Path(path)
    n = int(v_load.shape[0])
    step = 1.0 / float(rate_hz)
    if n < 2 or not math.isfinite(step) or step <= 0 or (n - 1) * step < duration_s * (1 - 1e-9) - step:
        raise RecordingError(target / "voltage.csv", "", f"{n} samples at {rate_hz} Hz do not cover {duration_s} s")
    t_fmt = _time_format(np.array([0.0, step, (n - 1) * step]))
    with atomic_dir(target) as tmp:
        write_recording(tmp / "head", head)
        for name in ("meta.json", "imu.csv", "arm.csv"):
            if (tmp / "head" / name).exists():
                (tmp / "head" / name).rename(tmp / name)
        shutil.rmtree(tmp / "head")
        meta = json.loads((tmp / "meta.json").read_text(encoding="utf-8"))
        meta["duration_s"] = float(duration_s)
        (tmp / "meta.json").write_text(json.dumps(meta, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        with open(tmp / "voltage.csv", "w", encoding="utf-8", newline="") as f:
            f.write(",".join(VOLTAGE_HEADER) + "\n")
            row = f"{t_fmt},%.9g\n"
            for start, v in _blocks(v_load, _WRITE_BLOCK):
                if not np.all(np.isfinite(v)):
                    bad = start + int(np.flatnonzero(~np.isfinite(v))[0])
                    raise RecordingError(target / "voltage.csv", f"line {bad + 2}",
                                         "refusing to write a non-finite voltage")
                block = np.column_stack([(start + np.arange(v.size)) * step, v])
                f.write((row * block.shape[0]) % tuple(block.ravel().tolist()))
        if extra is not None:
            extra(tmp)
    return target


def _blocks(v: np.ndarray, size: int) -> Iterator[tuple[int, np.ndarray]]:
    """(start, block) over ``v``; a memmap is read through its file, so its pages never
    become resident memory of this process."""
    n = int(v.shape[0])
    if isinstance(v, np.memmap) and v.filename is not None:
        with open(v.filename, "rb") as f:
            f.seek(v.offset)
            for start in range(0, n, size):
                yield start, np.fromfile(f, dtype=v.dtype, count=min(size, n - start)).astype(np.float64)
        return
    for start in range(0, n, size):
        yield start, np.asarray(v[start:start + size], dtype=np.float64)

