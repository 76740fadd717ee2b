"""Reading mgs-recording/1: strict parsing of meta.json and the CSV files.

Every problem is a :class:`~mgs_mj.io.recording.RecordingError` naming the file and the
line, key or column at fault (rules: docs/recording-format.md)."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mgs_mj.io.tables import check_abs, check_cover, check_time, line_of_row, read_table

if TYPE_CHECKING:
    pass

from mgs_mj.io.recording import (
    ARM_HEADER,
    DEG_SUSPECT_P99,
    EXCITATIONS,
    FORMAT,
    G_SUSPECT_MAX,
    G_SUSPECT_MEDIAN,
    IMU_HEADER,
    LOAD_RANGE_OHM,
    MAX_ABS_ACC,
    MAX_ABS_ARM,
    MAX_ABS_GYRO,
    MAX_ABS_T,
    MAX_ABS_V,
    MAX_META_BYTES,
    MIN_VOLTAGE_RATE_HZ,
    NPY_DTYPES,
    RATE_REL_TOL,
    VOLTAGE_HEADER,
    VOLTAGE_NPY,
    BenchtopSpec,
    Recording,
    RecordingError,
    _one_line,
    _show,
    memmap_blocks,
)
from mgs_mj.motion.excitation import ImuTable

# ------------------------------------------------------------------------------------ meta.json


@dataclasses.dataclass(frozen=True)
class _MetaInfo:
    excitation: str
    load_ohm: float
    duration_s: float
    benchtop: BenchtopSpec | None
    imu_file: str | None
    label: str
    voltage_npy: tuple[str, float, float] | None = None  # (file, t0 [s], rate [Hz]) of the npy/1 extension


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
            below: float | None = None, sane: tuple[float, float] | None = None, positive: bool = True) -> float:
    """block[key] as a finite float > 0 (any sign unless `positive`; and < `below`, and within
    `sane`), or `default` if absent."""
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
    if positive and x <= 0:
        raise RecordingError(path, name, f"must be > 0, got {x!r}")
    if not positive and abs(x) > MAX_ABS_T:
        raise RecordingError(path, name, f"absurd value {x!r} (|t| > {MAX_ABS_T:g} s)")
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
    return _MetaInfo(excitation, load_ohm, duration_s, benchtop, imu_file, label, _voltage_block(path, meta))


def _voltage_block(path: Path, meta: dict[str, Any]) -> tuple[str, float, float] | None:
    """The ``voltage`` block of the binary extension (docs/recording-format.md), or None."""
    if "voltage" not in meta:
        return None
    block = meta["voltage"]
    if not isinstance(block, dict):
        raise RecordingError(path, "key 'voltage'", f"must be a JSON object, got {_show(block)}")
    if block.get("format") != VOLTAGE_NPY:
        raise RecordingError(path, "key 'voltage.format'",
                             f"is {_show(block.get('format'))}; this reader handles {VOLTAGE_NPY!r}")
    if "file" not in block:
        raise RecordingError(path, "key 'voltage.file'", "missing (required, normally \"voltage.npy\")")
    return (_plain_file_name(path, block["file"], "voltage.file"),
            _number(path, block, "t0_s", "voltage.", default=0.0, positive=False),
            _number(path, block, "rate_hz", "voltage."))


# ----------------------------------------------------------------------------- the files


def _imu_from_table(path: Path, data: np.ndarray) -> tuple[ImuTable, float, str]:
    """The checked ImuTable of imu.csv data, its sample step [s] and a note on its times."""
    t = np.ascontiguousarray(data[:, 0])
    acc = np.ascontiguousarray(data[:, 1:4])
    gyro = np.ascontiguousarray(data[:, 4:7])
    t, step, note = check_time(path, t)
    check_abs(path, data, IMU_HEADER, (1, 2, 3), MAX_ABS_ACC, "m/s^2")  # (data in g is never absurd)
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
    check_abs(path, data, IMU_HEADER, (4, 5, 6), MAX_ABS_GYRO, "rad/s")
    return ImuTable(t, acc, gyro), step, note


def read_imu_csv(path: str | os.PathLike[str]) -> ImuTable:
    """Read and check an imu.csv (``t_s,ax,ay,az,gx,gy,gz``; s, m/s^2, rad/s).

    Raises:
        RecordingError: naming the file and line/column for any violation of mgs-recording/1.
    """
    p = Path(path)
    return _imu_from_table(p, read_table(p, IMU_HEADER))[0]


def _read_voltage(path: Path, duration_s: float) -> tuple[np.ndarray, np.ndarray, str]:
    data = read_table(path, VOLTAGE_HEADER)
    t = np.ascontiguousarray(data[:, 0])
    v = np.ascontiguousarray(data[:, 1])
    t, step, note = check_time(path, t)
    rate = 1.0 / step
    if rate < MIN_VOLTAGE_RATE_HZ * (1 - RATE_REL_TOL):
        raise RecordingError(path, "column t_s",
                             f"sampled at {rate:.6g} Hz; mgs-recording/1 needs "
                             f">= {MIN_VOLTAGE_RATE_HZ / 1e3:g} kHz")
    check_abs(path, data, VOLTAGE_HEADER, (1,), MAX_ABS_V, "V")
    check_cover(path, float(t[-1] - t[0]), step, duration_s, t.size)
    return t, v, note


def _read_voltage_npy(path: Path, t0_s: float, rate_hz: float, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The binary voltage (a memory map, checked block by block) and its time base [s]."""
    if not path.is_file():
        raise RecordingError(path, "", "file is missing (meta.json key 'voltage.file' names it)")
    try:
        v = np.load(path, mmap_mode="r", allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise RecordingError(path, "", f"not a NumPy .npy file: {_one_line(str(e))}") from None
    if v.dtype.str not in NPY_DTYPES or v.ndim != 1 or v.shape[0] < 2:
        raise RecordingError(path, "", f"must hold a 1-D float32 or float64 array of >= 2 samples, "
                                       f"found {v.dtype.str} of shape {v.shape}")
    if rate_hz < MIN_VOLTAGE_RATE_HZ * (1 - RATE_REL_TOL):
        raise RecordingError(path.with_name("meta.json"), "key 'voltage.rate_hz'",
                             f"{rate_hz:.6g} Hz; mgs-recording/1 needs >= {MIN_VOLTAGE_RATE_HZ / 1e3:g} kHz")
    for start, block in memmap_blocks(v):
        bad = np.flatnonzero(~(np.abs(block) <= MAX_ABS_V))
        if bad.size:
            i = start + int(bad[0])
            raise RecordingError(path, f"sample {i}", f"not a finite voltage within {MAX_ABS_V:g} V "
                                                      f"({float(block[bad[0]])!r})")
    n, step = int(v.shape[0]), 1.0 / rate_hz
    check_cover(path, (n - 1) * step, step, duration_s, n)
    t = np.arange(n, dtype=np.float64)
    t /= rate_hz
    if t0_s:
        t += t0_s
    return t, v


def _read_arm(path: Path) -> tuple[np.ndarray, np.ndarray]:
    data = read_table(path, ARM_HEADER)
    t, _, _ = check_time(path, np.ascontiguousarray(data[:, 0]))
    over = np.flatnonzero(np.abs(data[:, 1]) > MAX_ABS_ARM)
    if over.size:
        i = int(over[0])
        raise RecordingError(path, f"{line_of_row(path, i)}, column arm_angle_rad",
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
    if info.voltage_npy is not None:
        name, t0_s, rate_hz = info.voltage_npy
        t, v = _read_voltage_npy(d / name, t0_s, rate_hz, info.duration_s)
        note = ""
    else:
        t, v, note = _read_voltage(d / "voltage.csv", info.duration_s)
    notes = [note] if note else []
    imu = None
    arm = None
    if info.excitation == "imu":
        assert info.imu_file is not None
        imu_path = d / info.imu_file
        if not imu_path.exists():
            raise RecordingError(imu_path, "",
                                 f"file is missing (meta.json key 'imu.file' names {info.imu_file!r})")
        imu, imu_step, imu_note = _imu_from_table(imu_path, read_table(imu_path, IMU_HEADER))
        notes += [imu_note] if imu_note else []
        check_cover(imu_path, imu.span_s, imu_step, info.duration_s, imu.t_s.size)
    elif (d / "arm.csv").exists():
        arm = _read_arm(d / "arm.csv")
    return Recording(excitation=info.excitation, load_ohm=info.load_ohm, duration_s=info.duration_s,
                     t_s=t, v_load_V=v, benchtop=info.benchtop, imu=imu, arm=arm, label=info.label,
                     meta=meta, path=d, notes=tuple(notes))
