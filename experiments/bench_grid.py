"""Issue 14's grid numbers: the 48-run bench grid of Figs. 8/9 on 2 workers, default vs legacy step.

Times, in one run, (1) the grid through the sweep machinery at the default step (the path
of ``mgs-mj sweep`` and ``experiments/benchtop_sweep.py``: a fresh results table in a
temporary directory, worker start-up included), against (2) the same 48 runs mapped over
the same kind of pool at the legacy step (:data:`mgs_mj.sim.simulate.LEGACY_STEP`, full
1-kHz trace, as the sweep ran before). With ``--accuracy`` it also runs every point
against a 4x finer step, for the default and for the legacy step, and prints the points
whose mean power differs by more than 1 % (of the finer step's, plus a 10-nW floor: the
zero-jump runs' rotor creep is nanowatts) or whose jump count differs. With ``--jitter SEED
...`` it checks the default step the same way on grids whose every point has its frequency and amplitude
moved by a seeded uniform +-1 %: how often a point that is not one of the 48 misses (a point
near a switch between two kinds of jump misses at every step; ``experiments/grid_outlier.py``).

    python experiments/bench_grid.py [--workers 2] [--accuracy] [--jitter SEED ...]
"""

from __future__ import annotations

import argparse
import itertools
import tempfile
import time

import numpy as np

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params
from mgs_mj.sim.simulate import BENCH_TIMESTEP, DEFAULT_ROTOR_SUBSTEP, LEGACY_STEP, run
from mgs_mj.studies.executor import open_executor
from mgs_mj.studies.lab import BENCH_AMPS_DEG as AMPS
from mgs_mj.studies.lab import BENCH_FREQS_HZ as FREQS
from mgs_mj.studies.lab import BENCH_LOADS_OHM as LOADS
from mgs_mj.studies.lab import DAMPINGS
from mgs_mj.studies.spec import grid
from mgs_mj.studies.sweep import run_sweep

POINTS = list(itertools.product(FREQS, AMPS, LOADS, DAMPINGS))
TARGET_S = 5.0
FLOOR_W = 1e-8
DEFAULT_STEP = {"timestep": BENCH_TIMESTEP, "rotor_substep": DEFAULT_ROTOR_SUBSTEP}


def _one(job) -> tuple[float, int]:
    """(mean power [W], jumps) of one grid point at one step."""
    (freq, amp, load, damping), step = job
    res = run(BenchExcitation(freq, amp), Params.nominal(damping), load, 40.0, **step)
    return res.mean_power_W, res.n_jumps


JITTER = 0.01
"""The relative half-width of ``--jitter``'s uniform moves of each point's frequency and amplitude."""


def jittered(seed: int) -> list[tuple[float, float, float, str]]:
    """The grid's points with frequency and amplitude each times 1 + U(-JITTER, JITTER) (seeded)."""
    rng = np.random.default_rng(seed)
    return [(f * (1 + rng.uniform(-JITTER, JITTER)), a * (1 + rng.uniform(-JITTER, JITTER)), r, d)
            for f, a, r, d in POINTS]


def _mapped(step: dict, workers: int, points: list = POINTS) -> tuple[float, list]:
    """Wall [s] (pool start-up included) and results of the grid's ``points`` at ``step``."""
    t0 = time.perf_counter()
    ex, close = open_executor(workers)
    try:
        out = list(ex.map(_one, [(p, step) for p in points]))
    finally:
        close()
    return time.perf_counter() - t0, out


def _accuracy(name: str, step: dict, workers: int, points: list = POINTS) -> list:
    """Print the ``points`` where ``step`` and a 4x finer step disagree; return those points."""
    fine = {k: v / 4 for k, v in step.items() if k in ("timestep", "rotor_substep")}
    _, coarse = _mapped(step, workers, points)
    _, finer = _mapped({**step, **fine}, workers, points)
    off = [(p, a, b) for p, a, b in zip(points, coarse, finer, strict=True)
           if abs(a[0] - b[0]) > 0.01 * b[0] + FLOOR_W or a[1] != b[1]]
    worst = max(abs(a[0] - b[0]) / b[0] for a, b in zip(coarse, finer, strict=True) if b[1] > 0)
    print(f"accuracy, {name} step vs 4x finer: {len(points) - len(off)}/{len(points)} points within 1 % "
          f"and the same jump count; worst power difference where jumps happen {100 * worst:.2f} %")
    for (f, a, load, d), (p, n), (q, m) in off:
        print(f"    {f:.4g} Hz {a:.4g} deg {load:g} ohm {d}: {p * 1e6:.3f} vs {q * 1e6:.3f} uW, {n} vs {m} jumps")
    return [p for p, _, _ in off]


def _jitter(seeds: list[int], workers: int) -> None:
    """The default step's accuracy on the jittered grids of ``seeds``, and the misses by damping."""
    missed = [p for s in seeds for p in _accuracy(f"default (jitter seed {s})", DEFAULT_STEP, workers, jittered(s))]
    by = {d: sum(1 for p in missed if p[3] == d) for d in DAMPINGS}
    print(f"jittered grids: {len(missed)} of {len(seeds) * len(POINTS)} points miss ("
          + ", ".join(f"{d} {n}" for d, n in by.items()) + ")")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--accuracy", action="store_true", help="also check every point against a 4x finer step")
    ap.add_argument("--jitter", type=int, nargs="+", metavar="SEED",
                    help="also check the default step on grids jittered by +-1 %% with these seeds")
    args = ap.parse_args()
    specs = grid([BenchExcitation(f, a) for f in FREQS for a in AMPS], LOADS, DAMPINGS, duration_s=40.0)
    with tempfile.TemporaryDirectory() as tmp:
        res = run_sweep(specs, tmp, workers=args.workers, progress=False)
    legacy_wall, _ = _mapped(LEGACY_STEP, args.workers)
    verdict = "meets" if res.wall_s < TARGET_S else "misses"
    print(f"grid    : {len(specs)} runs of 40 s through the sweep at the default step on {args.workers} workers in "
          f"{res.wall_s:.2f} s wall ({verdict} the < {TARGET_S:g} s target)")
    print(f"legacy  : the same runs at the legacy step in {legacy_wall:.2f} s -> {legacy_wall / res.wall_s:.2f}x")
    if args.accuracy:
        _accuracy("default", DEFAULT_STEP, args.workers)
        _accuracy("legacy", LEGACY_STEP, args.workers)
    if args.jitter:
        _jitter(args.jitter, args.workers)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
