"""The CSV tables of mgs-recording/1: strict parsing (exact header, finite numbers,
the line at fault named) and the rules every time column obeys (increasing, uniform to
the printed precision, sane, covering duration_s); docs/recording-format.md, section 4."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    pass

from mgs_mj.io.recording import (
    _HEADER_LIMIT,
    COVER_REL_TOL,
    JITTER_REL_TOL,
    MAX_ABS_T,
    MAX_CSV_BYTES,
    MIN_STEP_S,
    PRECISION_LINES,
    PRINT_DIGITS_ASSUMED,
    RecordingError,
    _one_line,
    _show,
)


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


def line_of_row(path: Path, row: int) -> str:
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


def read_table(path: Path, header: Sequence[str]) -> np.ndarray:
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
        raise RecordingError(path, line_of_row(path, 0),
                             f"expected {n} comma-separated fields ({','.join(header)}), "
                             f"found {data.shape[1]}")
    finite = np.isfinite(data)
    if not finite.all():
        row, col = np.argwhere(~finite)[0]
        raise RecordingError(path, f"{line_of_row(path, int(row))}, column {header[col]}",
                             f"not a finite number ({float(data[row, col])!r})")
    return data


def _rounding_6_digits(t: np.ndarray) -> np.ndarray:
    """Half a unit in the 6th significant digit of each |t| [s]: the error of %.6g printing."""
    with np.errstate(divide="ignore"):
        exponent = np.floor(np.log10(np.abs(t)))
    return 0.5 * 10.0 ** (exponent - (PRINT_DIGITS_ASSUMED - 1))


def _printed_decimals(path: Path, lines: int = PRECISION_LINES) -> int | None:
    """Decimals of the time column when the file prints it fixed-point with one count
    of decimals (``%.6f``, as DAQ exports do) in its first ``lines`` rows, else None."""
    seen = set()
    with _open_text(path) as f:
        f.readline(_HEADER_LIMIT)
        for _, line in zip(range(lines), f, strict=False):
            field = line.split(",", 1)[0].strip().lower()
            if not field:
                continue
            if "e" in field or "." not in field:
                return None
            seen.add(len(field.partition(".")[2]))
            if len(seen) > 1:
                return None
    return seen.pop() if seen else None


def _resolution_text(res: float) -> str:
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if res >= scale * 0.999:
            return f"{res / scale:g} {unit}"
    return f"{res:g} s"


def check_time(path: Path, t: np.ndarray, column: str = "t_s") -> tuple[np.ndarray, float, str]:
    """Check strictly increasing, uniform, sane times.

    Returns (the times to use, the mean step [s], a note). Times printed fixed-point
    with d decimals may jitter by their rounding (10^-d s): when only that explains the
    jitter, they are read as the uniform grid t_0 + k step and the note says so.
    """
    big = np.flatnonzero(np.abs(t) > MAX_ABS_T)
    if big.size:
        i = int(big[0])
        raise RecordingError(path, f"{line_of_row(path, i)}, column {column}",
                             f"time {float(t[i])!r} s is absurd (|t| > {MAX_ABS_T:g} s); time 0 is the start "
                             f"of actuation (epoch timestamps?)")
    dt = np.diff(t)
    bad = np.flatnonzero(~(dt > 0))
    if bad.size:
        i = int(bad[0]) + 1
        hint = " (duplicate time: written with too few digits?)" if dt[i - 1] == 0 else ""
        raise RecordingError(path, f"{line_of_row(path, i)}, column {column}",
                             f"time not strictly increasing: {float(t[i])!r} after {float(t[i - 1])!r}{hint}")
    step = float(t[-1] - t[0]) / (t.size - 1)
    if step < MIN_STEP_S:
        raise RecordingError(path, f"column {column}",
                             f"absurd sample step {step:.3g} s (more than {1 / MIN_STEP_S:.0e} samples/s)")
    q6 = _rounding_6_digits(t)
    decimals = _printed_decimals(path)
    res = 10.0 ** -decimals if decimals is not None else 0.0
    q = np.maximum(q6, 0.5 * res)
    tol = np.minimum(np.maximum(JITTER_REL_TOL * step, 1.01 * (q[:-1] + q[1:])), 0.5 * step)
    dev = np.abs(dt - step)
    if (dev > tol).any():
        with np.errstate(all="ignore"):  # tol may underflow to 0 for absurdly small steps
            ratio = dev / tol
        # the first step among the worst: a gap or a displaced sample, not their effect on the mean
        i = int(np.argmax(ratio >= 0.5 * ratio.max())) + 1
        printed = f"; times printed to {_resolution_text(res)}" if res else ""
        raise RecordingError(path, f"{line_of_row(path, i)}, column {column}",
                             f"non-uniform sampling: step {dt[i - 1]:.9g} s here, mean step {step:.9g} s "
                             f"(mgs-recording/1 needs uniform sampling{printed})")
    tol6 = np.minimum(np.maximum(JITTER_REL_TOL * step, 1.01 * (q6[:-1] + q6[1:])), 0.5 * step)
    if (dev > tol6).any():
        note = (f"{path.name}: timestamps rounded to {_resolution_text(res)}; read as a uniform "
                f"{1 / step:.6g} Hz grid from t = {float(t[0]):.6g} s")
        return t[0] + np.arange(t.size) * step, step, note
    return t, step, ""


def check_abs(path: Path, data: np.ndarray, header: Sequence[str], cols: Sequence[int],
               limit: float, unit: str) -> None:
    block = np.abs(data[:, cols])
    over = block > limit
    if over.any():
        row, j = np.argwhere(over)[0]
        raise RecordingError(path, f"{line_of_row(path, int(row))}, column {header[cols[j]]}",
                             f"absurd value {float(data[row, cols[j]])!r} (|value| > {limit:g} {unit})")


def check_cover(path: Path, span: float, step: float, duration_s: float, n: int) -> None:
    tol = max(1.001 * step, COVER_REL_TOL * duration_s)
    if span < duration_s - tol:
        raise RecordingError(path, "column t_s",
                             f"meta.json says duration_s={duration_s:g} but {path.name} spans {span:.6g} s "
                             f"({n} samples at {1 / step:.6g} Hz)")
