"""Do a proof case's halves agree? The time-split test of the true model, and of the diagnosis's explanation.

Makes the recordings of one case of ``experiments/discrepancy_proof.py`` and prints the
time-split statistic D (:mod:`mgs_mj.diagnose.stationarity`; per recording in braces) of the
model they were made with (out of the grammar: the static model the distortion, e.g. a
drifting gain, was applied to); with ``--diagnose`` also the diagnosis's verdict, its named effects
and the D of its explanation (its JSON's ``stationarity``). A true static model's halves agree
(D within the floor); an explanation right in place and form but off in its values, or a
static parameter standing in for a drift, can disagree (docs/diagnosis.md, "It must hold over
the whole run").

    python experiments/split_check.py --seed 5757 --index 3 --mode two-effects --short [--diagnose]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import discrepancy_proof as proof  # noqa: E402

from mgs_mj.diagnose import diagnose  # noqa: E402
from mgs_mj.diagnose.compare import MODEL_STEPS, measure  # noqa: E402
from mgs_mj.diagnose.effects import Model  # noqa: E402
from mgs_mj.diagnose.inputs import load_recordings  # noqa: E402
from mgs_mj.diagnose.stationarity import time_split  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    proof.case_arguments(ap)
    ap.add_argument("--diagnose", action="store_true",
                    help="also diagnose the case (2 workers) and test its explanation")
    args = ap.parse_args()
    spec = proof.case_from(args)
    with tempfile.TemporaryDirectory() as tmp:
        dirs, _ = proof.make_recordings(spec, Path(tmp))
        accepted, _ = load_recordings(dirs)
        measured = [measure(rec, name, i) for i, (name, rec) in enumerate(accepted)]
        st = time_split(measured, [rec for _, rec in accepted], Model(proof.truth_params(spec)), MODEL_STEPS)
        print(f"{args.mode} case {args.index} of seed {args.seed}: {spec['kind']} {spec['truth']}")
        print(f"truth: D {st.statistic:.1f} over {st.n} features, floor {st.floor:.1f} "
              + str({k: round(d, 1) for k, (d, _) in st.per_record.items()}), flush=True)
        if args.diagnose:
            doc = diagnose(dirs, spec["baseline"], effects=proof.named_candidates(spec), workers=2).to_json()
            s = doc["stationarity"]
            print(f"diagnosis: {doc['verdict']} {[e['id'] for e in doc['effects']]} (closest "
                  f"{[c['id'] for c in doc.get('closest', [])]}); its explanation: D {s['statistic']:.1f} over "
                  f"{s['n_features']} features, floor {s['floor']:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
