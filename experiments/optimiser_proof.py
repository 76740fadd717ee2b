"""Proof of the design optimiser (issue 16), in two parts, printed.

1. A 2-variable problem small enough to grid exhaustively: deadband x load for a
   walking + jogging day. The grid (``--grid`` points a side, every design simulated) is
   compared with the optimiser given at most a fifth of the grid's simulations: is its
   best within 2 % of the grid's best energy?
2. The full problem: 4 variables (deadband, radius, spring, load) over a 3-activity day
   (walking, jogging, office) with 5 subjects; the optimum is re-evaluated on 5 held-out
   subjects (other seeds) against the nominal MGS: the gain and its standard error.

Blinding: the optimiser was developed on subject seeds 0-2; the reported runs use
``--seed`` (default 7) and held-out subjects at seed + 1000, which it never saw.

    python experiments/optimiser_proof.py [--seed 7] [--grid 9] [--workers 2] [--full-trials 40] [--skip-full]
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mgs_mj.design.mix import Mix
from mgs_mj.design.objective import Evaluator
from mgs_mj.design.optimise import open_study, optimise, search
from mgs_mj.design.report import to_json, verdict, write_report
from mgs_mj.design.variables import parse_vars
from mgs_mj.params import Params

TWO_ACTIVITIES = {"activities": [
    {"name": "walking", "hours": 1.0, "source": "synthetic", "task": "fast_walk", "duration_s": 20},
    {"name": "jogging", "hours": 0.25, "source": "synthetic", "task": "jog", "duration_s": 20}]}
THREE_ACTIVITIES = {"activities": [
    {"name": "walking", "hours": 1.0, "source": "synthetic", "task": "fast_walk", "duration_s": 30},
    {"name": "jogging", "hours": 0.25, "source": "synthetic", "task": "jog", "duration_s": 30},
    {"name": "office", "hours": 8.0, "source": "dataset", "task": "office_real", "duration_s": 20}]}


def grid_part(args: argparse.Namespace, work: Path) -> dict:
    """The exhaustive grid and the optimiser on a fifth of its simulations."""
    mix, base = Mix.from_dict(TWO_ACTIVITIES), Params.nominal()
    variables = parse_vars("deadband_deg=0:20,load_ohm=200:5000")
    db = np.linspace(0.0, 20.0, args.grid)
    load = np.geomspace(200.0, 5000.0, args.grid)
    t0 = time.perf_counter()
    ev = Evaluator(mix, base, args.subjects, args.seed, work / "grid", args.workers)
    try:
        energies = {(d, r): ev.day({"deadband_deg": d, "load_ohm": r}).energy_J
                    for d, r in itertools.product(db, load)}
    finally:
        ev.close()
    runs_per_design = sum(len(t) for t in ev.tables.values())  # one testbench run per table and design
    grid_runs, grid_s = len(energies) * runs_per_design, time.perf_counter() - t0
    (d_best, r_best), e_best = max(energies.items(), key=lambda kv: kv[1])
    budget = (grid_runs // 5) // runs_per_design  # trials whose simulations fit in a fifth of the grid's
    t0 = time.perf_counter()
    study = open_study(work / "opt", ("energy",), args.seed, 2, {"proof": "grid", "seed": args.seed})
    ev = Evaluator(mix, base, args.subjects, args.seed, work / "opt", args.workers)
    try:
        search(study, ev, variables, ("energy",), budget, seed=args.seed)
    finally:
        ev.close()
    found = study.best_trial
    return {"grid_points": len(energies), "grid_runs": grid_runs, "grid_s": grid_s,
            "grid_best": {"deadband_deg": d_best, "load_ohm": r_best, "energy_J": e_best},
            "optimiser_trials": budget, "optimiser_runs": len(study.trials) * runs_per_design,
            "optimiser_s": time.perf_counter() - t0,
            "optimiser_best": {**found.params, "energy_J": found.values[0]},
            "ratio": found.values[0] / e_best}


def full_part(args: argparse.Namespace, work: Path) -> dict:
    """The 4-variable, 3-activity, 5-subject problem with its held-out check."""
    t0 = time.perf_counter()
    out = optimise(Mix.from_dict(THREE_ACTIVITIES), parse_vars("deadband_deg,radius_scale,k_Nm_per_rad,load_ohm"),
                   work / "full", trials=args.full_trials, seed=args.seed, subjects=5, holdout=5,
                   workers=args.workers)
    write_report(out, work / "full")
    doc = to_json(out)
    return {"doc": doc, "verdict": verdict(doc), "wall_s": time.perf_counter() - t0, "report": str(work / "full")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7, help="subject and sampler seed of the reported runs (7)")
    ap.add_argument("--grid", type=int, default=9, help="grid points per variable (9: 81 designs)")
    ap.add_argument("--subjects", type=int, default=3, help="subjects of the 2-variable problem (3)")
    ap.add_argument("--workers", type=int, default=2, help="simulation processes (2)")
    ap.add_argument("--full-trials", type=int, default=40, help="trials of the full problem (40)")
    ap.add_argument("--skip-full", action="store_true", help="only the 2-variable grid part")
    ap.add_argument("--out", type=Path, default=None, help="work directory (default: a new temporary one)")
    args = ap.parse_args()
    work = args.out or Path(tempfile.mkdtemp(prefix="mgs-optimiser-proof-"))
    g = grid_part(args, work)
    ok = g["ratio"] >= 0.98 and g["optimiser_runs"] <= g["grid_runs"] / 5
    print(f"1. grid {args.grid}x{args.grid} = {g['grid_points']} designs, {g['grid_runs']} runs in "
          f"{g['grid_s']:.0f} s: "
          f"best deadband {g['grid_best']['deadband_deg']:.3g} deg, load {g['grid_best']['load_ohm']:.0f} ohm, "
          f"{1e3 * g['grid_best']['energy_J']:.2f} mJ/day")
    print(f"   optimiser: {g['optimiser_trials']} trials, {g['optimiser_runs']} runs "
          f"({100 * g['optimiser_runs'] / g['grid_runs']:.0f} % of the grid's) in {g['optimiser_s']:.0f} s: best "
          f"deadband {g['optimiser_best']['deadband_deg']:.3g} deg, load {g['optimiser_best']['load_ohm']:.0f} ohm, "
          f"{1e3 * g['optimiser_best']['energy_J']:.2f} mJ/day = {100 * g['ratio']:.1f} % of the grid's best "
          f"({'PASS' if ok else 'FAIL'}: >= 98 % in <= 1/5 of the runs)")
    result = {"grid": g}
    if not args.skip_full:
        f = full_part(args, work)
        h = f["doc"]["held_out"]
        print(f"2. full problem, 4 variables, 3 activities, 5 subjects, {args.full_trials} trials: "
              f"{f['doc']['n_runs']} runs in {f['wall_s']:.0f} s")
        print(f"   {f['verdict']}")
        print(f"   held-out gain {1e3 * h['gain_J']:.1f} +- {1e3 * h['gain_se_J']:.1f} mJ/day "
              f"({100 * h['gain_rel']:+.1f} %), {'holds' if h['holds'] else 'does not hold'}; report in {f['report']}")
        result["full"] = {k: v for k, v in f.items() if k != "doc"} | {"held_out": h}
    (work / "proof.json").write_text(json.dumps(result, indent=1, default=float) + "\n")
    print(f"wrote {work / 'proof.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
