"""Is the diagnosis's model step accurate enough? chi^2 of the true model against a proof case's recordings.

Makes the recordings of one case of ``experiments/discrepancy_proof.py`` (at the synthetic
recordings' own step, :data:`mgs_mj.diagnose.synth.RECORDING_STEPS`, or the case's
integrator), then evaluates, at each model step, the chi^2 (profiled over the gain; per
recording in brackets) of the model the recordings were made with and of that model with
each hidden parameter scaled by 1 -+ ``--rel``: a low chi^2 at the truth means the model
step is accurate there; the rise off it shows how narrow the valley a fit must find is.

    python experiments/model_step_check.py [--seed 1] [--index 0] [--mode single] [--short] [--rel 0.067]

With ``--mode two-effects`` it shows whether a pair the diagnosis missed fits at its true values.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import discrepancy_proof as proof  # noqa: E402

from mgs_mj.diagnose.compare import FINE_STEPS, MODEL_STEPS  # noqa: E402
from mgs_mj.diagnose.effects import Model  # noqa: E402
from mgs_mj.diagnose.evaluate import Evaluator  # noqa: E402
from mgs_mj.params import Params  # noqa: E402

STEPS = (MODEL_STEPS, FINE_STEPS, (5e-4, 2.5e-5))
"""(rigid step [s] or None for the simulator's default, rotor sub-step [s]) compared: the
default step (the diagnosis's MODEL_STEPS since session 19), the legacy rigid step with the
default sub-step (FINE_STEPS: the diagnosis's before session 19, and its second search since
session 20), the legacy step."""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    proof.case_arguments(ap)
    ap.add_argument("--rel", type=float, default=0.067, help="relative change of each hidden parameter (0.067)")
    args = ap.parse_args()
    spec = proof.case_from(args)
    truth = proof.truth_params(spec)
    hidden = {k: v for k, v in spec["truth"].items() if hasattr(truth, k)}
    models = {"truth": truth}
    for k, v in hidden.items():
        for f in (1 - args.rel, 1 + args.rel):
            models[f"{k} x{f:.3f}"] = truth.replace(**{k: v * f})
    measured, used = proof.measured_case(spec)
    print(f"{args.mode} case {args.index} of seed {args.seed} ({'short' if args.short else 'full'}): {spec['kind']}, "
          f"hidden {hidden}, {len(measured)} recordings made by {sorted(set(used))}; the diagnosis runs at "
          f"{MODEL_STEPS}, then at {FINE_STEPS} when nothing explains the misfit")
    for steps in STEPS:
        with Evaluator(measured, Params.nominal(spec["baseline"]), steps=steps) as ev:
            cells = []
            for name, params in models.items():
                e = ev.one(Model(params), {}, ())
                chi2, gi = e.total()
                cells.append(f"{name} {chi2:.1f} [" + " ".join(f"{c:.0f}" for c in e.chi2()[:, gi]) + "]")
        print(f"model step {steps}: " + "; ".join(cells), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
