"""``mgs-mj diagnose`` and ``mgs-mj effects``: thin command-line front ends.

    mgs-mj diagnose REC_DIR [REC_DIR ...] [--baseline hybrid|viscous|PARAMS.json]
                    [--json OUT.json] [--report OUT_DIR] [--workers N] [--timestep S]
    mgs-mj effects
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mgs_mj.diagnose import Diagnosis


def add_cli(sub: argparse._SubParsersAction) -> None:
    """Add the ``diagnose`` and ``effects`` sub-commands."""
    d = sub.add_parser("diagnose", help="find the physics a model leaves out, from recordings")
    d.add_argument("recordings", nargs="+", type=Path, help="mgs-recording/1 directories (bench-top and IMU, any mix)")
    d.add_argument("--baseline", default="hybrid",
                   help="baseline model: hybrid (default), viscous, or a parameter JSON file")
    d.add_argument("--json", type=Path, help="write the diagnosis as JSON here")
    d.add_argument("--report", type=Path, help="write report.html (with plots) and diagnosis.json into this directory")
    d.add_argument("--workers", type=int, default=1, help="simulation processes (1)")
    d.add_argument("--effects", help="comma-separated catalogue ids to consider (default: all; see mgs-mj effects)")
    d.add_argument("--timestep", type=float, help="rigid-body step [s] of the model's re-simulations (default: the "
                   "simulator's, 1e-3 s, and 5e-4 s again when nothing explains the misfit at it; a step given "
                   "is the only one searched: 5e-4 s costs 1.5x more a run and shows less of the model's step error)")
    d.add_argument("--quiet", action="store_true", help="no progress messages")
    d.set_defaults(func=_cmd_diagnose)
    e = sub.add_parser("effects", help="list the candidate left-out effects (the catalogue and the effect grammar)")
    e.set_defaults(func=_cmd_effects)


def _cmd_effects(args: argparse.Namespace) -> int:
    from mgs_mj.diagnose.grammar import candidates

    for effect in candidates():
        print(effect.line())
    return 0


def _cmd_diagnose(args: argparse.Namespace) -> int:
    from mgs_mj.diagnose import diagnose

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.timestep is not None and not 0 < args.timestep <= 0.01:
        raise ValueError(f"--timestep must be a step in seconds in (0, 0.01], got {args.timestep:g}")
    baseline = args.baseline
    if baseline not in ("hybrid", "viscous") and not Path(baseline).is_file():
        raise ValueError(f"--baseline must be hybrid, viscous or a parameter JSON file; {baseline!r} is none")
    for path in args.recordings:
        if not path.is_dir():
            raise ValueError(f"{path}: not a recording directory")
    effects = [x.strip() for x in args.effects.split(",") if x.strip()] if args.effects else None

    def say(msg: str) -> None:
        if not args.quiet:
            print(f"  {msg}", file=sys.stderr, flush=True)

    d = diagnose(args.recordings, baseline, effects=effects, workers=args.workers, timestep=args.timestep,
                 progress=say)
    for r in d.rejected:
        print(f"mgs-mj: warning: {r.name} not used: {r.reason}", file=sys.stderr)
    print(format_diagnosis(d))
    if args.json:
        from mgs_mj.io.atomic import atomic_write_text

        atomic_write_text(args.json, json.dumps(d.to_json(), indent=1) + "\n")
        print(f"  wrote           {args.json}")
    if args.report:
        from mgs_mj.diagnose.report import write_report

        print(f"  report          {write_report(d, args.report)}")
    return 0


def format_diagnosis(d: Diagnosis) -> str:
    """The short human summary of a diagnosis."""
    b = d.before
    lines = [f"mgs-mj diagnose: {len(d.measured)} recordings, baseline {d.baseline}",
             f"  verdict         {d.verdict}" + (f" ({d.effect})" if d.effect else ""),
             f"  explanation     {d.explanation}",
             f"  baseline fit    chi2 {b['chi2']:.1f} over {b['n_features']} features"]
    if d.after is not None:
        lines.append(f"  after the fit   chi2 {d.after['chi2']:.1f}; held-out gain {d.held_out_gain:.1f}")
        for name, p in d.parameters.items():
            se = p["stderr"]
            lines.append(f"  {name:15s} {p['value']:.4g} +- {se:.2g} {p['unit']} (baseline {p['baseline']:.4g})"
                         if se is not None else f"  {name:15s} {p['value']:.4g} {p['unit']}")
    for r in d.runners_up[:3]:
        lines.append(f"  runner-up       {r['effect']}: {r['why_lost']}")
    stages = d.stages_text()
    lines.append(f"  time            {d.wall_s:.0f} s ({d.n_runs} simulations{': ' + stages if stages else ''})")
    return "\n".join(lines)
