"""A run on disk: an mgs-recording/1 directory plus ``summary.json`` and ``trace.npz``.

``write_run`` turns a :class:`~mgs_mj.sim.simulate.Result` into the directory the other
tools read (the recording through :mod:`mgs_mj.io.recording`, the only reader/writer of
the format); ``Recording.to_excitation`` rebuilds the excitation of any recording.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.io.jsonsafe import json_safe
from mgs_mj.io.reader import read_recording
from mgs_mj.io.recording import BenchtopSpec, Recording
from mgs_mj.motion.excitation import BenchExcitation, ImuTable
from mgs_mj.sim import coupling
from mgs_mj.sim.coupling import TRACE_COLUMNS
from mgs_mj.sim.simulate import Result


def to_recording(result: Result, label: str = "") -> Recording:
    """The mgs-recording/1 content of a simulated run."""
    exc = result.excitation
    t = np.arange(result.v_load.size) / result.voltage_rate_hz
    common = dict(load_ohm=result.load_ohm, duration_s=result.duration_s, t_s=t,
                  v_load_V=result.v_load, label=label or _label(result))
    if isinstance(exc, BenchExcitation):
        tr = result.trace
        return Recording(excitation="benchtop", benchtop=BenchtopSpec(exc.freq_hz, exc.amp_deg,
                                                                            result.params.arm_length_m),
                         arm=(tr[:, coupling.TR_T], tr[:, coupling.TR_DRIVE]), **common)
    return Recording(excitation="imu", imu=ImuTable(exc.t_s - exc.t_s[0], exc.acc, exc.gyro), **common)


def write_run(result: Result, out_dir: str | Path, extra_summary: dict[str, Any] | None = None,
              force: bool = False, voltage: str = "csv") -> Path:
    """Write the run atomically: either the whole directory appears or none of it.

    An existing run directory is replaced; one holding files the testbench did not
    write is refused unless ``force`` (see :func:`mgs_mj.io.writer.write_recording`).
    ``voltage="npy"`` writes the load voltage to the binary extension (float32
    voltage.npy, read back memory-mapped; for long runs) instead of voltage.csv.

    A result whose voltage is memory-mapped (a :class:`~mgs_mj.sim.simulate.DiskSink`
    run) is streamed to voltage.csv block by block, so long runs stay in flat memory.
    """
    from mgs_mj.io.writer import write_recording, write_recording_streamed

    out_dir = Path(out_dir)
    summary = result.summary()
    summary.update(extra_summary or {})

    def extra(tmp: Path) -> None:
        (tmp / "summary.json").write_text(json.dumps(json_safe(summary), indent=2) + "\n")
        save_npz(tmp / "trace.npz", trace=result.trace, columns=np.array(TRACE_COLUMNS),
                 jumps=result.jumps, trace_rate_hz=result.trace_rate_hz)

    if voltage not in ("csv", "npy"):
        raise ValueError(f"voltage must be 'csv' or 'npy', got {voltage!r}")
    if isinstance(result.v_load, np.memmap) or voltage == "npy":
        head = dataclasses.replace(result, v_load=np.asarray(result.v_load[:2]),
                                   duration_s=1.0 / result.voltage_rate_hz)
        return write_recording_streamed(out_dir, to_recording(head), result.v_load, result.voltage_rate_hz,
                                        result.duration_s, extra, force=force,
                                        voltage_dtype="<f4" if voltage == "npy" else None)
    return write_recording(out_dir, to_recording(result), extra=extra, force=force)


TRACE_NPZ_LEVEL = 1
"""zlib level of trace.npz: a 1-hour IMU run's trace (360 001 rows at 100 Hz) deflates to the
same 28 MiB at level 1 as at numpy's level 6 in about 60 % of the time (1.4 s against 2.2 s)."""


def save_npz(path: Path, **arrays: Any) -> None:
    """``np.savez_compressed(path, **arrays)`` at zlib level :data:`TRACE_NPZ_LEVEL`: the same
    .npz format (``np.load`` reads it), written faster."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=TRACE_NPZ_LEVEL,
                         allowZip64=True) as zf:
        for name, value in arrays.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(value), allow_pickle=False)


def load_run(path: str | Path) -> tuple[Recording, dict[str, Any] | None]:
    """A run directory's recording and, when present, its summary."""
    rec = read_recording(path)
    summary_path = Path(path) / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else None
    return rec, summary


def _label(result: Result) -> str:
    exc = result.excitation
    head = (f"bench {exc.freq_hz:g} Hz {exc.amp_deg:g} deg" if isinstance(exc, BenchExcitation)
            else f"imu {len(exc.t_s)} samples")
    return f"mgs-mj {head}, {result.load_ohm:g} ohm, {result.params.damping}"


def simulated_imu(result: Result) -> ImuTable:
    """The housing IMU MuJoCo logged during a run, as an imu.csv table from t = 0.

    A trace row's sensor columns are those of the step that ended at the row's time
    (MuJoCo computes sensors before integrating), so they belong at t - dt; they are
    put back on the trace's uniform grid from t = 0 by linear interpolation (the first
    sample extrapolated).
    """
    tr = result.trace[1:]
    t = tr[:, coupling.TR_T] - result.timestep
    cols = np.r_[coupling.TR_ACC:coupling.TR_ACC + 3, coupling.TR_GYRO:coupling.TR_GYRO + 3]
    data = tr[:, cols]
    first = data[0] - (data[1] - data[0]) * t[0] / (t[1] - t[0])
    t, data = np.r_[0.0, t], np.vstack([first, data])
    grid = np.arange(int(t[-1] * result.trace_rate_hz + 1e-9) + 1) / result.trace_rate_hz
    out = np.stack([np.interp(grid, t, data[:, i]) for i in range(6)], axis=1)
    return ImuTable(grid, out[:, :3], out[:, 3:])
