"""Does the pruned screening keep the exhaustive one's leaders? Runs of both on a proof case.

Makes the recordings of one case of ``experiments/discrepancy_proof.py`` and screens every
candidate of the effect grammar twice, each on a fresh evaluator (no shared cache): whole
(every grid point on every recording) and pruned as the diagnosis does (:mod:`mgs_mj.diagnose.prune`,
keeping the ``fit.N_FIT`` leaders). Prints the simulations each took, their ratio, and the
leaders of both with their best grid points and scores, which must be the same.

    python experiments/prune_check.py [--seed 1] [--index 0] [--mode single] [--short] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import discrepancy_proof as proof  # noqa: E402

from mgs_mj.diagnose import search_candidates  # noqa: E402
from mgs_mj.diagnose.evaluate import Evaluator  # noqa: E402
from mgs_mj.diagnose.fit import N_FIT, screen  # noqa: E402
from mgs_mj.params import Params  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    proof.case_arguments(ap)
    ap.add_argument("--workers", type=int, default=2, help="simulation processes (2)")
    args = ap.parse_args()
    spec = proof.case_from(args)
    measured, _ = proof.measured_case(spec)
    base = Params.nominal(spec["baseline"])
    cands = search_candidates(measured, base)
    print(f"{args.mode} case {args.index} of seed {args.seed}: {spec['kind']}, {len(measured)} recordings, "
          f"{len(cands)} candidates")
    leaders, runs = {}, {}
    for keep in (None, N_FIT):
        with Evaluator(measured, base, workers=args.workers) as ev:
            n0 = ev.n_runs
            got = screen(cands, ev, keep=keep)
            runs[keep] = ev.n_runs - n0
        leaders[keep] = [(s.effect.id, tuple(round(float(u), 12) for u in s.u), s.chi2_soft) for s in got[:N_FIT]]
        label = "whole " if keep is None else "pruned"
        print(f"{label}: {runs[keep]} runs; leaders " + "; ".join(
            f"{i} at u={u} (soft chi2 {c:.3f})" for i, u, c in leaders[keep]), flush=True)
    same = leaders[None] == leaders[N_FIT]
    print(f"pruned/whole runs: {runs[N_FIT] / runs[None]:.2f}; leaders, best points and scores the same: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
