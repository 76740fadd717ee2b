"""A wearer's day: activities with their hours and the motion that drives each.

MIX.json (every key checked; an unknown one, a missing file or a day over 24 h is an
error naming the file and the key)::

    {"activities": [
      {"name": "walking", "hours": 1.0, "source": "synthetic", "task": "fast_walk"},
      {"name": "jogging", "hours": 0.25, "source": "synthetic", "task": "jog", "duration_s": 30},
      {"name": "office", "hours": 8.0, "source": "dataset", "task": "office_real"},
      {"name": "lab", "hours": 0.5, "source": "imu", "files": ["walk1.csv", "rec-dir"]},
      {"name": "sleep", "hours": 7.5, "source": "none"}]}

Sources: ``synthetic`` is the arm-swing generator of :mod:`mgs_mj.motion.human` (tasks
slow_walk, fast_walk, jog; one table per subject, the subject's seed giving the spread),
``dataset`` a real packaged set (walk_real, run_real, still_real, office_real: the same
clips for every subject), ``imu`` recorded tables (imu.csv files or recording
directories, relative to MIX.json), ``none`` no motion (0 W, not simulated).
``location`` is "wrist" (default) or "upper_arm" for synthetic tasks; ``duration_s``
[s] is how much of each table is simulated (default 30 s).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from mgs_mj.motion import human
from mgs_mj.motion.excitation import ImuTable
from mgs_mj.params import read_json_file

SOURCES = ("synthetic", "dataset", "imu", "none")
SYNTHETIC_TASKS = tuple(human.TREADMILL_MPH)
DATASET_TASKS = ("walk_real", "run_real", "still_real", "office_real")
DEFAULT_DURATION_S = 30.0
_KEYS = {"name", "hours", "source", "task", "location", "files", "duration_s"}


class MixError(ValueError):
    """A MIX.json that cannot be used; the message names the file and the key."""


@dataclasses.dataclass(frozen=True)
class Activity:
    """One activity of the day (see the module doc for the fields)."""

    name: str
    hours: float
    source: str
    task: str | None = None
    location: str = "wrist"
    files: tuple[Path, ...] = ()
    duration_s: float = DEFAULT_DURATION_S

    def tables(self, subjects: int, seed: int, held_out: bool = False) -> list[ImuTable]:
        """The housing tables of ``subjects`` subjects (synthetic: subject i with ``seed``;
        real data: the same clips for every subject, so one entry per clip). Real clips are
        split in two: the first half for the search, the second (``held_out``) for the check
        on unseen motion (a single clip serves both)."""
        if self.source == "synthetic":
            return [human.treadmill(self.task, s, self.location, self.duration_s, seed)[1].named(f"{self.name} s{s}")
                    for s in range(subjects)]
        if self.source == "dataset":
            clips = [t.named(label) for label, t in human.task_tables(self.task, self.location)]
        elif self.source == "imu":
            clips = [_read_table(f).named(f.name) for f in self.files]
        else:
            return []
        half = len(clips) // 2
        return clips if half == 0 else (clips[half:] if held_out else clips[:half])

    @property
    def per_subject(self) -> bool:
        """True when each subject has a table of their own (synthetic motion)."""
        return self.source == "synthetic"


def _read_table(path: Path) -> ImuTable:
    from mgs_mj.io.reader import read_imu_csv, read_recording

    if path.is_dir():
        rec = read_recording(path)
        if rec.imu is None:
            raise MixError(f"{path}: a bench-top recording, not an IMU table")
        return rec.imu
    return read_imu_csv(path)


@dataclasses.dataclass(frozen=True)
class Mix:
    """The day: its activities (hours add up to at most 24)."""

    activities: tuple[Activity, ...]
    path: Path | None = None

    @property
    def hours(self) -> float:
        """Hours the mix accounts for."""
        return sum(a.hours for a in self.activities)

    @classmethod
    def from_file(cls, path: str | Path) -> Mix:
        """Read and check MIX.json (raises :class:`MixError` naming the file and the key)."""
        path = Path(path)
        return cls.from_dict(read_json_file(path, "mix file", MixError), path)

    @classmethod
    def from_dict(cls, raw: Any, path: Path | None = None) -> Mix:
        """Build and check a mix from its JSON content."""
        where = str(path) if path else "mix"
        if not isinstance(raw, dict) or set(raw) != {"activities"} or not isinstance(raw["activities"], list):
            raise MixError(f"{where}: needs exactly one key 'activities', a list of activities")
        if not raw["activities"]:
            raise MixError(f"{where}: key 'activities' is empty")
        base = path.parent if path else Path.cwd()
        acts = tuple(_activity(where, i, a, base) for i, a in enumerate(raw["activities"]))
        names = [a.name for a in acts]
        if len(set(names)) != len(names):
            raise MixError(f"{where}: activity names must differ, got {names}")
        total = sum(a.hours for a in acts)
        if total > 24.0 + 1e-9:
            raise MixError(f"{where}: the activities add up to {total:g} h, more than a day (24 h)")
        return cls(acts, path)


def _number(where: str, key: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MixError(f"{where}: key {key!r} must be a finite number, got {value!r}")
    if not low <= value <= high:
        raise MixError(f"{where}: key {key!r} must be in [{low:g}, {high:g}], got {value!r}")
    return float(value)


def _activity(where: str, i: int, a: Any, base: Path) -> Activity:
    at = f"{where}: activities[{i}]"
    if not isinstance(a, dict):
        raise MixError(f"{at}: must be an object")
    unknown = sorted(set(a) - _KEYS)
    if unknown:
        raise MixError(f"{at}: unknown key {unknown[0]!r} (known: {', '.join(sorted(_KEYS))})")
    for key in ("name", "hours", "source"):
        if key not in a:
            raise MixError(f"{at}: key {key!r} is missing")
    if not isinstance(a["name"], str) or not a["name"]:
        raise MixError(f"{at}: key 'name' must be a non-empty string")
    if a["source"] not in SOURCES:
        raise MixError(f"{at}: key 'source' must be one of {', '.join(SOURCES)}, got {a['source']!r}")
    hours = _number(at, "hours", a["hours"], 0.0, 24.0)
    duration = _number(at, "duration_s", a.get("duration_s", DEFAULT_DURATION_S), 1.0, 3600.0)
    task, location, files = a.get("task"), a.get("location", "wrist"), ()
    tasks = {"synthetic": SYNTHETIC_TASKS, "dataset": DATASET_TASKS}.get(a["source"])
    if tasks is not None and task not in tasks:
        raise MixError(f"{at}: key 'task' must be one of {', '.join(tasks)}, got {task!r}")
    if location not in human.LOCATIONS:
        raise MixError(f"{at}: key 'location' must be one of {', '.join(human.LOCATIONS)}, got {location!r}")
    if a["source"] == "imu":
        if not isinstance(a.get("files"), list) or not a["files"]:
            raise MixError(f"{at}: key 'files' must be a non-empty list of imu.csv files or recording directories")
        files = tuple((base / str(f)).resolve() for f in a["files"])
        missing = [str(f) for f in files if not f.exists()]
        if missing:
            raise MixError(f"{at}: key 'files' names a missing file {missing[0]}")
    return Activity(a["name"], hours, a["source"], task, location, files, duration)
