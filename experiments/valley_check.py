"""How close does the two-parameter fit of the paper's story get to its valley's floor?

For each seed, the paper's story of the discrepancy proof (case 0: a viscous-only baseline
against recordings made with the hybrid losses, T_c 7.5e-5 N m and b_m 1.5e-6 N m s) is
screened and fitted for weight dry friction alone (``fit.fit_effect``: T_c and b_m, with the
profile stage, docs/diagnosis.md "Two correlated parameters"), and the fit's chi^2 and its
errors against the truth are printed, with the hidden truth's own chi^2 on the same recordings
and the simulations the screen and the fit took.

    python experiments/valley_check.py [--seeds 1 97 2027] [--full] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import discrepancy_proof as proof  # noqa: E402

from mgs_mj.diagnose.compare import measure  # noqa: E402
from mgs_mj.diagnose.effects import Model  # noqa: E402
from mgs_mj.diagnose.evaluate import Evaluator  # noqa: E402
from mgs_mj.diagnose.fit import fit_effect, screen  # noqa: E402
from mgs_mj.diagnose.grammar import by_id  # noqa: E402
from mgs_mj.diagnose.inputs import load_recordings  # noqa: E402
from mgs_mj.params import Params  # noqa: E402


def check(seed: int, short: bool, workers: int) -> str:
    """One seed's paper's-story fit, as a printed line."""
    spec = proof.case_spec(seed, 0, short, "single")
    with tempfile.TemporaryDirectory() as tmp:
        dirs, _ = proof.make_recordings(spec, Path(tmp))
        accepted, _ = load_recordings(dirs)
    measured = [measure(rec, name, i) for i, (name, rec) in enumerate(accepted)]
    base = Params.nominal(spec["baseline"])
    effect = by_id("weight_coulomb").for_baseline(base)
    truth = spec["truth"]
    with Evaluator(measured, base, workers=workers) as ev:
        fit = fit_effect(effect, ev, screen([effect], ev)[0])
        n_runs = ev.n_runs  # the screen's and the fit's simulations, before the truth's
        true_chi2 = ev.one(Model(proof.truth_params(spec)), dict(truth), (0.0, 0.0)).total()[0]
    n = sum(len(k) for k in ev.keys)
    err = ", ".join(f"{k} {100 * (v / truth[k] - 1):+.1f} % (+-{100 * fit.stderr[k] / truth[k]:.1f} %)"
                    for k, v in fit.best.values.items())
    return (f"seed {seed} ({'short' if short else 'full'}, {n} features): chi2 {fit.chi2:.1f} "
            f"({fit.chi2 / n:.2f} n; the truth {true_chi2:.1f}), {err}; {n_runs} simulations")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 97, 2027], help="proof seeds (1 97 2027)")
    ap.add_argument("--full", action="store_true", help="full-size cases (default: --short ones)")
    ap.add_argument("--workers", type=int, default=2, help="simulation processes (2)")
    args = ap.parse_args(argv)
    for seed in args.seeds:
        print(check(seed, not args.full, args.workers), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
