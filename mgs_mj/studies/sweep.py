"""Sweeps: a grid of runs, a resumable results table, local-process or Dask execution.

A :class:`RunSpec` is one run's full input (excitation, load, damping, parameter
overrides, duration, timestep). :func:`run_sweep` runs every spec not yet in the
table and appends one CSV row per run as it finishes:

- a row is keyed by a hash of its input columns (``key``), written whole in one
  ``write`` and flushed + fsynced; a rerun skips every key already present;
- a half-written last line (a kill in mid-write) has no newline: it is dropped and
  cut off the file before appending, never counted as done;
- one writer at a time: the table is locked (``flock``) while a sweep runs.

Runs go to a local ``ProcessPoolExecutor`` (``workers``, default the usable cores;
each worker loads the compiled hook once in its initializer and dies with the sweep
process, so a killed sweep leaves no orphans) or, with
``cluster="tcp://HOST:PORT"``, to a Dask distributed scheduler through its
``concurrent.futures`` executor. The simulator is deterministic, so both give the
same numbers. Runs keep only numbers (``simulate.run`` directly, no recordings,
unless ``keep_runs``); the harvester bound (:mod:`mgs_mj.physics.bound`) is computed once
per distinct excitation and weight, not per load, and written into each row with
``efficiency = mean_power_W / bound_W``.

CLI: ``mgs-mj sweep --freq 0.8,1.1 --amp 12.5,25 --load 550,1200 --damping hybrid,viscous
--param deadband_deg=2,5,10 --duration 40 --out DIR`` (``--imu FILE ...`` sweeps IMU
tables instead of bench sinusoids; ``--cluster tcp://HOST:PORT`` runs on Dask).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import dataclasses
import fcntl
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.io.recording import ImuTable
from mgs_mj.params import Params, ParamsError
from mgs_mj.progress import Progress

RESULTS_NAME = "results.csv"
BASE_INPUTS = ("excitation", "freq_hz", "amp_deg", "imu_sha256", "load_ohm", "damping", "duration_s", "timestep_s")
"""Input columns every table has, before the parameter-override columns."""
OUTPUTS = ("mean_power_W", "n_jumps", "mean_jump_energy_J", "n_extended", "closure_rel",
           "bound_W", "bound_b_e_Nms", "efficiency", "bound_key", "wall_s")
"""Output columns, after the inputs: SI units; closure_rel is the energy audit's
closure, bound_key what the bound was cached under, wall_s the run's wall time [s]."""
EXTRA_PARAMS = ("radius_scale",)
"""Sweepable names that are not Params fields (radius_scale: ``Params.scaled``)."""
TEXT_COLUMNS = ("key", "excitation", "imu_sha256", "damping", "bound_key")


# ---- run specs ------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Bench:
    """The bench swing arm, th = amp sin(2 pi f t) (arm length and g from the params)."""

    freq_hz: float
    amp_deg: float

    @property
    def label(self) -> str:
        return f"bench {self.freq_hz:g} Hz {self.amp_deg:g} deg"


@dataclasses.dataclass(frozen=True, eq=False)
class Imu:
    """A named 6-axis IMU table (housing frame, specific force incl. gravity)."""

    label: str
    table: ImuTable

    @property
    def sha256(self) -> str:
        """Digest of the table's arrays (part of the run key)."""
        h = hashlib.sha256()
        for a in (self.table.t_s, self.table.acc, self.table.gyro):
            h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
        return h.hexdigest()[:20]


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run's full input.

    Attributes:
        excitation: a :class:`Bench` sinusoid or an :class:`Imu` table.
        load_ohm: load resistance [ohm].
        damping: ``"hybrid"`` or ``"viscous"`` weight damping set.
        params: overrides ``((name, value), ...)`` applied with ``Params.replace``;
            ``radius_scale`` applies ``Params.scaled`` after them.
        duration_s: simulated time [s]; None = the whole IMU table (bench: required).
        timestep: MuJoCo step [s].
    """

    excitation: Bench | Imu
    load_ohm: float = 1200.0
    damping: str = "hybrid"
    params: tuple[tuple[str, float], ...] = ()
    duration_s: float | None = None
    timestep: float = 5e-4

    def build_params(self) -> Params:
        """The run's Params (raises ParamsError naming a bad override)."""
        over = dict(self.params)
        scale = over.pop("radius_scale", None)
        p = Params.nominal(self.damping).replace(**over)
        return p.scaled(scale) if scale is not None else p

    def build_excitation(self, params: Params):
        """The excitation object the simulator takes."""
        from mgs_mj.motion.excitation import BenchExcitation

        ex = self.excitation
        if isinstance(ex, Bench):
            return BenchExcitation(ex.freq_hz, ex.amp_deg)
        return ex.table.to_excitation()

    @property
    def duration(self) -> float:
        """The resolved simulated time [s]."""
        if self.duration_s is not None:
            return float(self.duration_s)
        if isinstance(self.excitation, Bench):
            raise ValueError(f"{self.excitation.label}: a bench run needs a duration")
        return self.excitation.table.span_s

    def inputs(self) -> dict[str, str]:
        """The row's input columns as the text written to the table ('' = not set)."""
        ex = self.excitation
        bench = isinstance(ex, Bench)
        cols = {"excitation": ex.label, "freq_hz": _text(ex.freq_hz) if bench else "",
                "amp_deg": _text(ex.amp_deg) if bench else "", "imu_sha256": "" if bench else ex.sha256,
                "load_ohm": _text(float(self.load_ohm)), "damping": self.damping,
                "duration_s": _text(self.duration), "timestep_s": _text(float(self.timestep))}
        for name, value in self.params:
            cols[name] = _text(float(value))
        return cols

    @property
    def key(self) -> str:
        """Hash of the input columns that are set (independent of the table's layout)."""
        return input_key(self.inputs())

    def bound_key(self, params: Params) -> str:
        """What the harvester bound depends on: excitation, weight, duration (not load)."""
        from mgs_mj.physics.bound import BOUND_DT, bound_inputs

        spec = {"excitation": self.inputs()["excitation"], "imu": self.inputs()["imu_sha256"],
                "freq": self.inputs()["freq_hz"], "amp": self.inputs()["amp_deg"],
                "arm": params.arm_length_m, "g": params.g_m_s2, "duration": self.duration,
                "dt": BOUND_DT, **bound_inputs(params)}
        return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:20]


def input_key(inputs: dict[str, str]) -> str:
    """The row key: sha256 of the set input columns, in name order."""
    text = "\n".join(f"{k}={v}" for k, v in sorted(inputs.items()) if v != "")
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _text(v: float) -> str:
    """Exact, round-tripping text of a float (repr)."""
    return repr(float(v))


def grid(excitations: Iterable[Bench | Imu], loads: Iterable[float] = (1200.0,),
         dampings: Iterable[str] = ("hybrid",), params: dict[str, Sequence[float]] | None = None,
         duration_s: float | None = None, timestep: float = 5e-4) -> list[RunSpec]:
    """The cartesian product of excitations x loads x dampings x parameter values."""
    params = params or {}
    names = list(params)
    specs = []
    for ex, load, damping, *values in itertools.product(list(excitations), list(loads), list(dampings),
                                                        *(list(params[n]) for n in names)):
        specs.append(RunSpec(ex, float(load), damping, tuple(zip(names, (float(v) for v in values), strict=True)),
                             duration_s, timestep))
    return specs


# ---- work done in the worker processes -------------------------------------------------
def warm_worker() -> None:
    """Load the compiled hook and bound integrator once in this process."""
    from mgs_mj.motion.excitation import BenchExcitation
    from mgs_mj.physics.bound import warm
    from mgs_mj.sim.simulate import run

    run(BenchExcitation(1.0, 10.0), Params.nominal(), 1200.0, 0.01)
    warm()


def _pool_worker(parent_pid: int) -> None:
    """Local pool initializer: die with the sweep process (a SIGKILLed sweep leaves no
    orphans running on; Linux PR_SET_PDEATHSIG), then warm up."""
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        ctypes.CDLL(None).prctl(1, int(signal.SIGKILL))  # 1 = PR_SET_PDEATHSIG
        if os.getppid() != parent_pid:  # the parent died before the prctl
            os._exit(1)
    warm_worker()


def simulate_spec(spec: RunSpec, keep_dir: str | None = None) -> dict[str, float]:
    """Run one spec; the numbers of its row (outputs but the bound)."""
    from mgs_mj.physics.layout import J_EXT
    from mgs_mj.sim.simulate import run

    params = spec.build_params()
    try:
        res = run(spec.build_excitation(params), params, spec.load_ohm, spec.duration, timestep=spec.timestep)
    except Exception as exc:  # re-raised plain: the simulator's errors carry state that need not pickle
        raise ValueError(f"{type(exc).__name__}: {exc}") from None
    if keep_dir is not None:
        from mgs_mj.io.runs import write_run

        write_run(res, Path(keep_dir) / spec.key, extra_summary={"sweep_inputs": spec.inputs()})
    return {"mean_power_W": res.mean_power_W, "n_jumps": res.n_jumps,
            "mean_jump_energy_J": res.mean_jump_energy_J,
            "n_extended": int(res.jumps[:, J_EXT].sum()) if res.n_jumps else 0,
            "closure_rel": res.audit["closure_rel"], "wall_s": res.wall_s}


def bound_spec(spec: RunSpec) -> dict[str, float]:
    """The harvester bound of a spec's excitation and weight."""
    from mgs_mj.physics.bound import harvester_bound

    params = spec.build_params()
    b = harvester_bound(spec.build_excitation(params), params, spec.duration)
    return {"bound_W": b.power_W, "bound_b_e_Nms": b.b_e_Nms}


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
            header, rows, keep, dropped = _parse_table(path, _read_all(fd))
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
    return _text(float(v))


def _parse_table(path: Path, data: bytes):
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
    _, rows, _, _ = _parse_table(path, path.read_bytes())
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


# ---- the driver ---------------------------------------------------------------------------
@dataclasses.dataclass
class SweepResult:
    """What a sweep did.

    Attributes:
        rows: one typed row per spec, in spec order.
        path: the results table.
        n_run: runs simulated now; n_skipped: rows already in the table (or reused).
        wall_s: wall time of the whole sweep [s].
    """

    rows: list[dict[str, Any]]
    path: Path
    n_run: int
    n_skipped: int
    wall_s: float


def run_sweep(specs: Sequence[RunSpec], out_dir: str | os.PathLike[str], *, workers: int | None = None,
              cluster: str | None = None, keep_runs: bool = False,
              reuse: Sequence[str | os.PathLike[str]] = (), progress: bool = True,
              table_name: str = RESULTS_NAME) -> SweepResult:
    """Run every spec not yet in ``out_dir/table_name``; return all their rows.

    Args:
        specs: the runs (duplicates run once).
        out_dir: directory of the results table (and ``runs/`` with ``keep_runs``).
        workers: local worker processes (default: usable cores).
        cluster: a Dask scheduler address ``tcp://HOST:PORT``; runs go there instead.
        keep_runs: also write each run's recording directory to ``out_dir/runs/KEY``.
        reuse: other results tables (files or directories) whose rows with matching
            keys are copied instead of recomputed.
        progress: progress bar and ETA on stderr.
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    specs = list({s.key: s for s in specs}.values())
    built = {s.key: _checked(s) for s in specs}  # fail early on a bad override or duration
    param_cols = sorted({name for s in specs for name, _ in s.params})
    for name in param_cols:
        if name in BASE_INPUTS:
            raise ParamsError(f"{name} is a sweep axis of its own, not a --param")
    columns = ["key", *BASE_INPUTS, *param_cols, *OUTPUTS]
    with ResultsTable.open(out_dir / table_name, columns) as table:
        _copy_reused(table, specs, reuse)
        todo = [s for s in specs if s.key not in table.rows]
        n_skipped = len(specs) - len(todo)
        if todo:
            _execute(table, todo, built, workers, cluster, str(out_dir / "runs") if keep_runs else None,
                     Progress("sweep", len(todo), "runs", enabled=progress))
        rows = [typed_row(table.rows[s.key]) for s in specs]
    return SweepResult(rows, out_dir / table_name, len(todo), n_skipped, time.perf_counter() - t0)


def _checked(spec: RunSpec) -> Params:
    params = spec.build_params()
    if not (math.isfinite(spec.duration) and spec.duration > 0):
        raise ValueError(f"{spec.excitation.label}: duration must be > 0, got {spec.duration}")
    for name, v in (("load_ohm", spec.load_ohm), ("timestep", spec.timestep)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {v}")
    return params


def _copy_reused(table: ResultsTable, specs: Sequence[RunSpec], reuse: Sequence[str | os.PathLike[str]]) -> None:
    wanted = {s.key: s for s in specs if s.key not in table.rows}
    for src in reuse:
        src = Path(src)
        src = src / RESULTS_NAME if src.is_dir() else src
        if not wanted or not src.exists() or src.resolve() == table.path.resolve():
            continue
        _, rows, _, _ = _parse_table(src, src.read_bytes())
        for key in [k for k in wanted if k in rows]:
            spec = wanted.pop(key)
            table.append({**spec.inputs(), **{c: rows[key].get(c, "") for c in OUTPUTS}, "key": key})


def _execute(table: ResultsTable, todo: list[RunSpec], built: dict[str, Params], workers: int | None,
             cluster: str | None, keep_dir: str | None, progress: Progress) -> None:
    """Submit bounds and runs; append each row once both its run and its bound are done."""
    bound_of = {s.key: s.bound_key(built[s.key]) for s in todo}
    known = {row["bound_key"]: {"bound_W": float(row["bound_W"]), "bound_b_e_Nms": float(row["bound_b_e_Nms"])}
             for row in table.rows.values() if row.get("bound_key")}  # bounds of finished rows
    executor, close = _executor(workers, cluster)
    try:
        futures: dict[cf.Future, tuple[str, Any]] = {}
        for bk in dict.fromkeys(bound_of.values()):
            if bk not in known:
                spec = next(s for s in todo if bound_of[s.key] == bk)
                futures[executor.submit(bound_spec, spec)] = ("bound", bk)
        for s in todo:
            futures[executor.submit(simulate_spec, s, keep_dir)] = ("run", s)
        waiting: list[tuple[RunSpec, dict[str, float]]] = []
        for fut in cf.as_completed(futures):
            kind, what = futures.pop(fut)
            try:
                out = fut.result()
            except Exception as exc:
                label = what.excitation.label if kind == "run" else "bound"
                raise ValueError(f"sweep {kind} failed ({label}; the finished rows are kept): {exc}") from exc
            if kind == "bound":
                known[what] = out
            else:
                waiting.append((what, out))
            for spec, res in [w for w in waiting if bound_of[w[0].key] in known]:
                waiting.remove((spec, res))
                b = known[bound_of[spec.key]]
                eff = res["mean_power_W"] / b["bound_W"] if b["bound_W"] > 0 else math.nan
                table.append({"key": spec.key, **spec.inputs(), **res, **b, "efficiency": eff,
                              "bound_key": bound_of[spec.key]})
                progress.step()
    finally:
        close()
        progress.done()


def _executor(workers: int | None, cluster: str | None) -> tuple[cf.Executor, Callable[[], None]]:
    if cluster is not None:
        from distributed import Client

        try:
            client = Client(cluster, timeout="20s")
        except OSError as exc:
            raise ValueError(f"cannot reach the Dask scheduler at {cluster!r}: {exc}") from None
        client.run(warm_worker)
        ex = client.get_executor(pure=False)

        def close() -> None:
            ex.shutdown(wait=False)
            client.close()
        return ex, close
    n = workers or len(os.sched_getaffinity(0))
    if n < 1:
        raise ValueError(f"workers must be >= 1, got {n}")
    pool = cf.ProcessPoolExecutor(max_workers=n, initializer=_pool_worker, initargs=(os.getpid(),))
    return pool, lambda: pool.shutdown(wait=True, cancel_futures=True)


# ---- CLI ------------------------------------------------------------------------------------
def _floats(name: str) -> Callable[[str], list[float]]:
    def parse(text: str) -> list[float]:
        try:
            vals = [float(v) for v in text.split(",") if v.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} takes comma-separated numbers, got {text!r}") from None
        if not vals or not all(math.isfinite(v) for v in vals):
            raise argparse.ArgumentTypeError(f"{name} takes finite comma-separated numbers, got {text!r}")
        return vals
    return parse


def _param(text: str) -> tuple[str, list[float]]:
    name, sep, values = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"--param takes NAME=v1,v2,..., got {text!r}")
    return name.strip(), _floats(f"--param {name}")(values)


def add_cli(subparsers: Any) -> None:
    """Add ``mgs-mj sweep``."""
    p = subparsers.add_parser("sweep", help="grid of runs into a resumable results table (local or Dask)")
    p.add_argument("--freq", type=_floats("--freq"), help="bench drive frequencies [Hz], comma-separated")
    p.add_argument("--amp", type=_floats("--amp"), help="bench drive amplitudes [deg], comma-separated")
    p.add_argument("--imu", nargs="+", type=Path, help="imu.csv files or mgs-recording/1 dirs (instead of bench)")
    p.add_argument("--load", type=_floats("--load"), default=[1200.0], help="load resistances [ohm] (1200)")
    p.add_argument("--damping", default="hybrid", help="comma-separated damping sets: hybrid, viscous (hybrid)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=v1,v2",
                   help="sweep a parameter (any Params field, or radius_scale); repeatable")
    p.add_argument("--duration", type=_floats("--duration"), help="simulated time [s] (bench: 40; imu: whole table)")
    p.add_argument("--timestep", type=float, default=5e-4, help="rigid-body step [s] (5e-4)")
    p.add_argument("--out", type=Path, default=Path("out/sweep"), help="output directory (out/sweep)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    p.add_argument("--cluster", help="Dask scheduler address tcp://HOST:PORT (runs there instead)")
    p.add_argument("--keep-runs", action="store_true", help="also write every run's recording to OUT/runs/")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    specs = specs_from_args(args)
    res = run_sweep(specs, args.out, workers=args.workers, cluster=args.cluster, keep_runs=args.keep_runs,
                    progress=not args.quiet)
    print(format_rows(res.rows))
    print(f"mgs-mj sweep: {len(res.rows)} runs ({res.n_run} run now, {res.n_skipped} already done) "
          f"in {res.wall_s:.1f} s")
    print(f"  wrote {res.path}")
    return 0


def specs_from_args(args: argparse.Namespace) -> list[RunSpec]:
    """The specs of a ``mgs-mj sweep`` command line."""
    dampings = [d.strip() for d in args.damping.split(",") if d.strip()]
    params = {}
    for name, values in args.param:
        if name in params:
            raise ValueError(f"--param {name} given twice")
        params[name] = values
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.imu:
        if args.freq or args.amp:
            raise ValueError("give either --imu or --freq/--amp, not both")
        excitations = [_imu_source(p) for p in args.imu]
        durations = args.duration or [None]
    else:
        excitations = [Bench(f, a) for f in (args.freq or [1.1]) for a in (args.amp or [25.0])]
        durations = args.duration or [40.0]
    return [s for d in durations
            for s in grid(excitations, args.load, dampings, params, d, args.timestep)]


def _imu_source(path: Path) -> Imu:
    from mgs_mj.io.reader import read_imu_csv, read_recording

    if path.is_dir():
        rec = read_recording(path)
        if rec.imu is None:
            raise ValueError(f"{path}: recording excitation is {rec.excitation!r}, not 'imu'")
        return Imu(path.name, rec.imu)
    return Imu(path.name, read_imu_csv(path))


def format_rows(rows: Sequence[dict[str, Any]], limit: int = 60) -> str:
    """A short text table of sweep rows (power, bound, efficiency)."""
    params = sorted({k for r in rows for k in r if k not in BASE_INPUTS and k not in OUTPUTS and k != "key"})
    head = f"{'excitation':<34} {'load':>6} {'damping':<8}" + "".join(f" {p:>12}" for p in params) + \
        f" {'P [uW]':>9} {'jumps':>5} {'bound [uW]':>10} {'eff':>6}"
    lines = [head]
    for r in rows[:limit]:
        eff = r["efficiency"]
        lines.append(f"{r['excitation'][:34]:<34} {r['load_ohm']:6g} {r['damping']:<8}"
                     + "".join(f" {r[p]:12g}" if r.get(p) is not None else f" {'-':>12}" for p in params)
                     + f" {r['mean_power_W'] * 1e6:9.3f} {r['n_jumps']:5d} {r['bound_W'] * 1e6:10.3f} "
                     + (f"{eff:6.3f}" if eff is not None and math.isfinite(eff) else f"{'-':>6}"))
    if len(rows) > limit:
        lines.append(f"... {len(rows) - limit} more rows in the table")
    return "\n".join(lines)


# ---- the experiments' shared command line ----------------------------------------------------
def experiment_parser(name: str, description: str) -> argparse.ArgumentParser:
    """The options every ``experiments/*.py`` script takes (output into out/<name>/)."""
    ap = argparse.ArgumentParser(prog=f"experiments/{name}.py", description=description)
    ap.add_argument("--out", type=Path, default=Path("out") / name, help=f"output directory (out/{name})")
    ap.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    ap.add_argument("--cluster", help="Dask scheduler address tcp://HOST:PORT (runs there instead)")
    ap.add_argument("--fresh", action="store_true", help="discard this experiment's results table first")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    return ap


def experiment_sweep(specs: Sequence[RunSpec], args: argparse.Namespace,
                     reuse: Sequence[str | os.PathLike[str]] = ()) -> SweepResult:
    """Run an experiment's specs as its command line says, and print what was done."""
    table = Path(args.out) / RESULTS_NAME
    if args.fresh and table.exists():
        table.unlink()
    res = run_sweep(specs, args.out, workers=args.workers, cluster=args.cluster, reuse=reuse,
                    progress=not args.quiet)
    print(f"sweep: {len(res.rows)} runs ({res.n_run} run now, {res.n_skipped} already in the table) "
          f"in {res.wall_s:.1f} s -> {res.path}")
    return res


def treadmill_study(name: str, description: str, param: str, values: Sequence[float]):
    """The shared body of the treadmill design studies (Figs. 14, 15): synthetic wrist
    subjects of the three treadmill tasks swept over ``param``.

    Returns (args, {task: specs}, {key: row}) after running the sweep.
    """
    from mgs_mj.motion import human

    ap = experiment_parser(name, description)
    ap.add_argument("--subjects", type=int, default=5, help="synthetic wrist subjects per task (5)")
    ap.add_argument("--duration", type=float, default=60.0, help="run length [s] (60)")
    ap.add_argument("--load", type=float, default=550.0, help="load resistance [ohm] (550)")
    args = ap.parse_args()
    tasks = {task: [Imu(label, t) for label, t in human.task_tables(task, "wrist", args.subjects, args.duration)]
             for task in human.TREADMILL_MPH}
    specs = {task: grid(src, (args.load,), ("hybrid",), {param: values}) for task, src in tasks.items()}
    res = experiment_sweep([s for v in specs.values() for s in v], args)
    return args, specs, {r["key"]: r for r in res.rows}
