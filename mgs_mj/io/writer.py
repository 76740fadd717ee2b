"""Writing mgs-recording/1 through :func:`~mgs_mj.io.atomic.atomic_dir`; the writer
reads what it wrote back before committing it, so it never makes a recording the reader
rejects."""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    pass

from mgs_mj.io.atomic import (
    _atomic_file,
    atomic_dir,
)
from mgs_mj.io.reader import (
    read_imu_csv,
    read_recording,
)
from mgs_mj.io.recording import (
    _WRITE_BLOCK,
    ARM_HEADER,
    FORMAT,
    IMU_HEADER,
    NPY_DTYPES,
    VOLTAGE_HEADER,
    VOLTAGE_NPY,
    Recording,
    RecordingError,
    memmap_blocks,
)
from mgs_mj.motion.excitation import ImuTable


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


_OWNED_KEYS = ("format", "excitation", "load_ohm", "duration_s", "benchtop", "imu", "label", "voltage")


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


WRITTEN_FILES = frozenset({"meta.json", "voltage.csv", "voltage.npy", "imu.csv", "arm.csv", "summary.json", "trace.npz",
                           "report.html", "video.mp4"})
"""What the testbench itself puts in a recording or run directory (a rerun may replace these)."""


CSV_BYTES_PER_SAMPLE = 26       # a voltage.csv row as this writer prints it (1 h at 20 kHz: 1.8 GB)
NPY_BYTES_PER_SAMPLE = 4        # voltage.npy of a long run (float32)
SINK_BYTES_PER_SAMPLE = 8       # float64 in a long run's scratch sink
DISK_MARGIN = 1.1               # ask for this much more than the projection


def projected_run_bytes(duration_s: float, streamed: bool, voltage_rate_hz: float = 20_000.0) -> int:
    """Bytes a run of ``duration_s`` [s] writes: its voltage.csv, or for a streamed (long)
    run its voltage.npy plus the scratch sink it holds meanwhile (the trace adds < 2 %)."""
    per_sample = NPY_BYTES_PER_SAMPLE + SINK_BYTES_PER_SAMPLE if streamed else CSV_BYTES_PER_SAMPLE
    return int(duration_s * voltage_rate_hz * per_sample * 1.02)


def _size_text(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"


def check_disk(target: str | os.PathLike[str], needed_bytes: int) -> None:
    """Refuse (ValueError naming both sizes and what to do) when ``needed_bytes`` would not fit
    on the file system ``target`` is to be written to."""
    parent = Path(target).parent
    parent.mkdir(parents=True, exist_ok=True)
    free = shutil.disk_usage(parent).free
    if needed_bytes * DISK_MARGIN > free:
        raise ValueError(f"{target}: this run would write about {_size_text(needed_bytes)} (the 20-kHz load "
                         f"voltage) but {_size_text(free)} is free there; shorten --duration or choose --out on "
                         f"a larger disk")


def check_replaceable(target: Path, force: bool) -> None:
    """Refuse to replace ``target`` unless it is a recording (or empty) holding only what the
    testbench writes; with ``force``, a recording holding other files is replaced too."""
    if not target.is_dir() or (any(target.iterdir()) and not (target / "meta.json").is_file()):
        raise RecordingError(target, "", "exists and is not a recording directory; refusing to replace it")
    theirs = sorted(p.name for p in target.iterdir() if p.name not in WRITTEN_FILES and not p.name.startswith("."))
    try:
        imu_file = json.loads((target / "meta.json").read_text()).get("imu", {}).get("file")
    except (OSError, ValueError, AttributeError):
        imu_file = None
    theirs = [name for name in theirs if name != imu_file]
    if theirs and not force:
        shown = ", ".join(theirs[:5]) + (f" and {len(theirs) - 5} more" if len(theirs) > 5 else "")
        raise RecordingError(target, "", f"holds files the testbench did not write ({shown}); refusing to "
                                         f"delete them: move them, choose another output directory, or force it "
                                         f"(--force)")


def write_recording(path: str | os.PathLike[str], rec: Recording, overwrite: bool = True,
                    extra: Callable[[Path], None] | None = None, force: bool = False) -> Path:
    """Write `rec` as an mgs-recording/1 directory at `path`, atomically (see :func:`atomic_dir`).

    Writes meta.json (format, excitation, load_ohm, duration_s, the benchtop / imu block, label and
    any other keys of ``rec.meta``), voltage.csv, imu.csv (imu) and arm.csv (when ``rec.arm``).
    Values are printed with 9 significant digits, times with enough digits (9-17) that the step is
    kept to ~1e-4. The result is read back before it is committed.

    Args:
        path: target directory. An existing one is replaced only if it is a recording (holds
            meta.json) or empty, and holds nothing but what the testbench writes
            (:data:`WRITTEN_FILES`); anything else is refused unless ``force``.
        rec: the recording.
        overwrite: if False, refuse (FileExistsError) when `path` exists.
        extra: called with the temporary directory to add files (a summary) that are
            committed together with the recording.
        force: replace an existing recording even if it holds files the testbench did not write.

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
        check_replaceable(target, force)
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
                             duration_s: float, extra: Callable[[Path], None] | None = None,
                             force: bool = False, voltage_dtype: str | None = None) -> Path:
    """Write a recording too long to hold in memory, atomically.

    ``head`` carries everything but the long voltage (meta, IMU table, arm trace) and a
    short voltage prefix, with its own short ``duration_s``; it is written and read
    back through :func:`write_recording` first, so everything it holds is validated,
    and its meta.json then gets the full ``duration_s`` [s]. The full voltage ``v_load`` (an array
    or a ``numpy.memmap``, sampled uniformly at ``rate_hz`` from t = 0) is then
    streamed to voltage.csv block by block, its time column computed per block, so
    memory stays flat however long the run. ``extra(tmp_dir)`` may add files (a
    summary) before the directory is committed. An existing ``path`` is replaced on the
    terms of :func:`write_recording` (``force`` as there).

    The voltage goes to the binary extension ``voltage.npy`` (``voltage_dtype`` "<f4" or
    "<f8"; docs/recording-format.md, "Binary voltage") so it reads back memory-mapped, or
    with ``voltage_dtype=None`` to voltage.csv.
    """
    if voltage_dtype is not None and voltage_dtype not in NPY_DTYPES:
        raise ValueError(f"voltage_dtype must be one of {NPY_DTYPES} or None, got {voltage_dtype!r}")
    target = Path(path)
    if os.path.lexists(target):
        check_replaceable(target, force)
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
        if voltage_dtype is None:
            _stream_csv(tmp / "voltage.csv", v_load, step, t_fmt)
        else:
            _stream_npy(tmp / "voltage.npy", v_load, voltage_dtype)
            meta["voltage"] = {"format": VOLTAGE_NPY, "file": "voltage.npy", "t0_s": 0.0, "rate_hz": float(rate_hz)}
        (tmp / "meta.json").write_text(json.dumps(meta, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        if extra is not None:
            extra(tmp)
    return target


def _stream_csv(path: Path, v_load: np.ndarray, step: float, t_fmt: str) -> None:
    """voltage.csv written block by block, its times k step computed per block."""
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write(",".join(VOLTAGE_HEADER) + "\n")
        row = f"{t_fmt},%.9g\n"
        for start, v in memmap_blocks(v_load, _WRITE_BLOCK):
            _check_finite_block(path, start, v)
            block = np.column_stack([(start + np.arange(v.size)) * step, v])
            f.write((row * block.shape[0]) % tuple(block.ravel().tolist()))


def _stream_npy(path: Path, v_load: np.ndarray, dtype: str) -> None:
    """voltage.npy (a 1-D ``dtype`` array) written block by block."""
    with open(path, "wb") as f:
        np.lib.format.write_array_header_1_0(f, {"descr": dtype, "fortran_order": False,
                                                  "shape": (int(v_load.shape[0]),)})
        for start, v in memmap_blocks(v_load):
            _check_finite_block(path, start, v)
            f.write(v.astype(dtype).tobytes())


def _check_finite_block(path: Path, start: int, v: np.ndarray) -> None:
    if not np.all(np.isfinite(v)):
        bad = start + int(np.flatnonzero(~np.isfinite(v))[0])
        raise RecordingError(path, f"sample {bad}", "refusing to write a non-finite voltage")
