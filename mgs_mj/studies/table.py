"""The resumable results table of a sweep: an append-only CSV, one fsynced row per
finished run keyed by a hash of its inputs, locked for one writer; a torn last line
(a kill mid-write) is dropped before appending."""

from __future__ import annotations

import csv
import fcntl
import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.studies.spec import input_key, text_of

RESULTS_NAME = "results.csv"


BASE_INPUTS = ("excitation", "freq_hz", "amp_deg", "imu_sha256", "load_ohm", "damping", "duration_s", "timestep_s")
"""Input columns every table has, before the parameter-override columns."""


OUTPUTS = ("mean_power_W", "n_jumps", "mean_jump_energy_J", "n_extended", "closure_rel",
           "bound_W", "bound_b_e_Nms", "efficiency", "bound_key", "wall_s")
"""Output columns, after the inputs: SI units; closure_rel is the energy audit's
closure, bound_key what the bound was cached under, wall_s the run's wall time [s]."""


TEXT_COLUMNS = ("key", "excitation", "imu_sha256", "damping", "bound_key")


# ---- the results table -------------------------------------------------------------------
class ResultsTable:
    """The append-only CSV of a sweep, locked for one writer.

    Open with :meth:`open`; ``rows`` maps key -> row (text values) of the complete
    rows on disk; :meth:`append` writes one row whole and fsyncs it.
    """

    def __init__(self, path: Path, fd: int, header: list[str], rows: dict[str, dict[str, str]], dropped: bool):
        self.path, self._fd, self.header, self.rows = path, fd, header, rows
        self.dropped_partial = dropped

    @classmethod
    def open(cls, path: str | os.PathLike[str], needed_columns: Sequence[str]) -> ResultsTable:
        """Open (creating) the table at ``path``, lock it, drop a torn last line."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ValueError(f"{path}: another sweep is writing this table") from None
        try:
            header, rows, keep, dropped = parse_table(path, _read_all(fd))
            if keep is not None:
                os.ftruncate(fd, keep)
                os.fsync(fd)
            if header is None:
                header = list(needed_columns)
                _write_line(fd, header)
                _fsync_dir(path.parent)
            missing = [c for c in needed_columns if c not in header]
            if missing:
                raise ValueError(f"{path}: the table has no column(s) {', '.join(missing)} that this sweep needs; "
                                 f"write to another --out")
        except BaseException:
            os.close(fd)
            raise
        return cls(path, fd, header, rows, dropped)

    def append(self, row: dict[str, Any]) -> None:
        """Write ``row`` (all header columns; missing = '') as one line, then fsync."""
        _write_line(self._fd, [_cell(row.get(c, "")) for c in self.header])
        self.rows[str(row["key"])] = {c: _cell(row.get(c, "")) for c in self.header}

    def close(self) -> None:
        """Release the lock."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> ResultsTable:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _read_all(fd: int) -> bytes:
    os.lseek(fd, 0, os.SEEK_SET)
    chunks = []
    while chunk := os.read(fd, 1 << 20):
        chunks.append(chunk)
    return b"".join(chunks)


def _write_line(fd: int, cells: Sequence[str]) -> None:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    data = buf.getvalue().encode()
    written = os.write(fd, data)
    while written < len(data):
        written += os.write(fd, data[written:])
    os.fsync(fd)


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _cell(v: Any) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return text_of(float(v))


def parse_table(path: Path, data: bytes):
    """(header, rows by key, byte length to keep or None, whether a torn line was dropped)."""
    if not data:
        return None, {}, None, False
    keep = None
    if not data.endswith(b"\n"):
        keep = data.rfind(b"\n") + 1
        data = data[:keep]
    if not data:
        return None, {}, 0, True
    lines = list(csv.reader(io.StringIO(data.decode())))
    header, rows = lines[0], {}
    if not header or header[0] != "key":
        raise ValueError(f"{path}: not a sweep results table (first column {header[:1]!r}, expected 'key')")
    inputs = [c for c in header if c != "key" and c not in OUTPUTS]
    for n, cells in enumerate(lines[1:], start=2):
        row = dict(zip(header, cells, strict=False))
        if len(cells) != len(header) or input_key({c: row[c] for c in inputs}) != row["key"]:
            raise ValueError(f"{path}: line {n} is corrupt (wrong field count or key); fix or remove it")
        rows[row["key"]] = row
    return header, rows, keep, keep is not None


def read_results(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The complete rows of a results table, numbers as float/int (torn last line ignored)."""
    path = Path(path)
    if path.is_dir():
        path = path / RESULTS_NAME
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such results table")
    _, rows, _, _ = parse_table(path, path.read_bytes())
    return [typed_row(r) for r in rows.values()]


def typed_row(row: dict[str, str]) -> dict[str, Any]:
    """A text row with its numeric columns parsed ('' -> None)."""
    out: dict[str, Any] = {}
    for k, v in row.items():
        if k in TEXT_COLUMNS or v == "":
            out[k] = v if v != "" else None
        elif k in ("n_jumps", "n_extended"):
            out[k] = int(v)
        else:
            out[k] = float(v)
    return out
