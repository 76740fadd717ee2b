"""Load the recordings of a diagnosis and cross-check their metadata.

A recording that breaks mgs-recording/1 fails in :func:`mgs_mj.io.recording.read_recording`
with a :class:`~mgs_mj.io.recording.RecordingError` naming the file and field (duration
vs data included). Recordings that are valid alone but contradict each other or
their own data are *rejected* here, with the reason, instead of being used:

* the same label, or the same bench condition (frequency and amplitude), with a
  different arm length or excitation kind (one rig, one arm);
* an ``arm.csv`` that does not follow the ``benchtop`` sinusoid it is filed under
  (amplitude or phase off by more than :data:`ARM_TOL`);
* the same recording given twice.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mgs_mj.io.reader import read_recording
from mgs_mj.io.recording import Recording

ARM_TOL = 0.1
"""Largest rms deviation of arm.csv from the commanded sinusoid, relative to its amplitude."""


@dataclasses.dataclass(frozen=True)
class Rejected:
    """A recording left out of the diagnosis, and why."""

    name: str
    reason: str


def _name(rec: Recording, i: int) -> str:
    return rec.path.name if rec.path is not None else f"recording-{i}"


def _digest(rec: Recording) -> str:
    h = hashlib.sha256(np.ascontiguousarray(rec.v_load_V).tobytes())
    h.update(repr((rec.excitation, rec.load_ohm, rec.benchtop)).encode())
    return h.hexdigest()


def _arm_problem(rec: Recording) -> str | None:
    if rec.arm is None or rec.benchtop is None:
        return None
    t, th = rec.arm
    b = rec.benchtop
    want = math.radians(b.amp_deg) * np.sin(2 * math.pi * b.freq_hz * t)
    dev = float(np.sqrt(np.mean((th - want) ** 2))) / math.radians(b.amp_deg)
    if dev > ARM_TOL:
        return (f"arm.csv deviates from benchtop amp_deg={b.amp_deg:g} sin(2 pi {b.freq_hz:g} t) by "
                f"{100 * dev:.0f} % rms of the amplitude: the metadata contradict the measured arm")
    return None


def load_recordings(sources: Sequence[str | Path | Recording]) -> tuple[list[tuple[str, Recording]], list[Rejected]]:
    """Read ``sources`` (directories or Recording objects) and split off the contradictory ones.

    Returns (accepted [(name, recording)], rejected). Raises RecordingError for a
    malformed recording and ValueError when nothing is left.
    """
    recs: list[tuple[str, Recording]] = []
    names: set[str] = set()
    for i, src in enumerate(sources):
        rec = src if isinstance(src, Recording) else read_recording(src)
        name = _name(rec, i)
        while name in names:
            name = f"{name}~{i}"
        names.add(name)
        recs.append((name, rec))
    rejected: dict[str, str] = {}
    seen: dict[str, str] = {}
    for name, rec in recs:
        d = _digest(rec)
        if d in seen:
            rejected[name] = f"the same data as {seen[d]} (given twice)"
        else:
            seen[d] = name
        problem = _arm_problem(rec)
        if problem:
            rejected[name] = problem
    for i, (na, a) in enumerate(recs):
        for nb, b in recs[i + 1:]:
            why = _conflict(a, b)
            if why:
                for n, other in ((na, nb), (nb, na)):
                    rejected.setdefault(n, f"contradicts {other}: {why}")
    accepted = [(n, r) for n, r in recs if n not in rejected]
    if not accepted:
        reasons = "; ".join(f"{n}: {w}" for n, w in rejected.items())
        raise ValueError(f"no usable recordings left ({reasons})")
    return accepted, [Rejected(n, w) for n, w in rejected.items()]


def _conflict(a: Recording, b: Recording) -> str | None:
    same_label = bool(a.label) and a.label == b.label
    same_bench = (a.benchtop is not None and b.benchtop is not None
                  and (a.benchtop.freq_hz, a.benchtop.amp_deg) == (b.benchtop.freq_hz, b.benchtop.amp_deg))
    if not (same_label or same_bench):
        return None
    why = f"same label {a.label!r}" if same_label else (
        f"same bench condition {a.benchtop.freq_hz:g} Hz / {a.benchtop.amp_deg:g} deg")
    if a.excitation != b.excitation:
        return f"{why} but excitation {a.excitation} vs {b.excitation}"
    if a.benchtop is not None and b.benchtop is not None and a.benchtop.arm_length_m != b.benchtop.arm_length_m:
        return f"{why} but arm_length_m {a.benchtop.arm_length_m:g} vs {b.benchtop.arm_length_m:g}"
    return None
