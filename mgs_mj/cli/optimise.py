"""``mgs-mj optimise``: the best MGS for a wearer's day (thin; see :mod:`mgs_mj.design`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

DEFAULT_VARS = "deadband_deg,radius_scale,k_Nm_per_rad,load_ohm"


def add_cli(sub: Any) -> None:
    """Add the ``optimise`` sub-command."""
    p = sub.add_parser("optimise", help="design optimiser: the MGS with the most energy for a day's activity mix")
    p.add_argument("--mix", type=Path, required=True, help="MIX.json: activities, hours and motion sources")
    p.add_argument("--vars", default=DEFAULT_VARS,
                   help=f"design variables, NAME or NAME=LOW:HIGH, comma-separated ({DEFAULT_VARS})")
    p.add_argument("--trials", type=int, default=40, help="completed trials wanted; a rerun continues (40)")
    p.add_argument("--objectives", default="energy", help="energy, or energy,mass for a Pareto front (energy)")
    p.add_argument("--subjects", type=int, default=5, help="subjects (seeds) of the search (5)")
    p.add_argument("--holdout", type=int, default=5, help="held-out subjects of the check (5)")
    p.add_argument("--seed", type=int, default=0, help="sampler and subject seed (0)")
    p.add_argument("--workers", type=int, default=1, help="simulation processes (1)")
    p.add_argument("--cluster", help="Dask scheduler address tcp://HOST:PORT (the search's runs go there)")
    p.add_argument("--mppt", action="store_true",
                   help="the load is the MPPT controller (perturb and observe from 550 ohm), not a fixed resistance")
    p.add_argument("--params", type=Path, help="JSON file overriding the base design's parameters")
    p.add_argument("--damping", choices=("hybrid", "viscous"), default="hybrid", help="weight damping set (hybrid)")
    p.add_argument("--out", type=Path, default=Path("out/optimise"), help="output directory (out/optimise)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=_cmd_optimise)


def _cmd_optimise(args: argparse.Namespace) -> int:
    from mgs_mj.design.mix import Mix
    from mgs_mj.design.optimise import optimise
    from mgs_mj.design.report import verdict, write_report
    from mgs_mj.design.variables import parse_vars
    from mgs_mj.params import Params
    from mgs_mj.progress import Progress

    for name in ("trials", "subjects", "holdout", "workers"):
        if getattr(args, name) < 1 or (name in ("subjects", "holdout") and getattr(args, name) < 2):
            raise ValueError(f"--{name} must be >= {2 if name in ('subjects', 'holdout') else 1}, "
                             f"got {getattr(args, name)}")
    mix = Mix.from_file(args.mix)
    spec = args.vars
    if args.mppt and spec == DEFAULT_VARS:  # the controller sets the load
        spec = ",".join(v for v in DEFAULT_VARS.split(",") if v != "load_ohm")
    variables = parse_vars(spec)
    base = Params.from_file(args.params, damping=args.damping) if args.params else Params.nominal(args.damping)
    bar = Progress("optimise", args.trials, "trials", enabled=not args.quiet)
    outcome = optimise(mix, variables, args.out, base=base, trials=args.trials, seed=args.seed,
                       subjects=args.subjects, holdout=args.holdout, workers=args.workers,
                       objectives=[x.strip() for x in args.objectives.split(",")], progress=bar.step,
                       cluster=args.cluster, mppt=args.mppt)
    bar.done()
    page = write_report(outcome, args.out)
    from mgs_mj.design.report import to_json

    print(verdict(to_json(outcome)))
    print(f"  wrote           {args.out / 'design.json'} and {page}")
    return 0
