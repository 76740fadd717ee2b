"""Scaffolding shared by the scripts in ``experiments/``: the common arguments and a
sweep that prints where it wrote."""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path

from mgs_mj.studies.spec import RunSpec, grid
from mgs_mj.studies.sweep import SweepResult, run_sweep
from mgs_mj.studies.table import RESULTS_NAME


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
    tasks = {task: [t.named(label) for label, t in human.task_tables(task, "wrist", args.subjects, args.duration)]
             for task in human.TREADMILL_MPH}
    specs = {task: grid(src, (args.load,), ("hybrid",), {param: values}) for task, src in tasks.items()}
    res = experiment_sweep([s for v in specs.values() for s in v], args)
    return args, specs, {r["key"]: r for r in res.rows}
