"""The pruned screen (mgs_mj.diagnose.prune) on stand-in scores: the exhaustive screen's leaders
and best points, every forced point complete, and points dropped part-way, on fewer runs."""

import types

import numpy as np
import pytest

from mgs_mj.diagnose.prune import evaluate_pruned


class _StandIn:
    """An evaluator whose "evaluation" of point p on rows R is (p, R): the score of a point on a
    recording is drawn up front, so any run is a table look-up; every (point, row) asked is counted."""

    def __init__(self, scores: np.ndarray, base: np.ndarray):
        self.scores, self.rows, self.asked = scores, list(range(scores.shape[1])), set()
        self.base_eval = types.SimpleNamespace(point=None, rows=self.rows, s=base)

    def evaluate(self, requests):
        return self.evaluate_each(requests, [self.rows] * len(requests))

    def evaluate_each(self, requests, rows_each):
        self.asked |= {(p, r) for p, rows in zip(requests, rows_each, strict=True) for r in rows}
        return [types.SimpleNamespace(point=p, rows=list(rows), s=self.scores[p]) for p, rows in
                zip(requests, rows_each, strict=True)]


def _score(x, rows) -> float:
    assert set(rows) <= set(x.rows)  # a score is only taken over recordings that were simulated
    return float(sum(x.s[r] for r in rows))


@pytest.mark.parametrize("seed", range(6))
def test_the_pruned_screen_has_the_exhaustive_leaders_with_points_dropped_part_way(seed):
    rng = np.random.default_rng(seed)
    n_groups, per_group, n_rows, keep = 12, 7, 5, 3
    # effects of different quality, recordings of different weight: a realistic spread of bounds
    quality = rng.uniform(0.3, 3.0, n_groups)
    scores = rng.gamma(2.0, 1.0, (n_groups * per_group, n_rows)) * np.repeat(quality, per_group)[:, None]
    scores *= rng.uniform(0.5, 2.0, n_rows)
    groups = np.repeat(np.arange(n_groups), per_group).tolist()
    complete = [j == 0 for _ in range(n_groups) for j in range(per_group)]  # each effect's probe
    base = np.full(n_rows, scores.sum(axis=1).max() / n_rows)
    ev = _StandIn(scores, base)
    out = evaluate_pruned(ev, list(range(len(groups))), groups, complete, _score, keep, float(base.sum()))

    total = scores.sum(axis=1)
    best = {g: min(total[i] for i in range(len(groups)) if groups[i] == g) for g in set(groups)}
    leaders = sorted(best, key=best.get)[:keep]
    got = {g: min(total[i] for i, x in enumerate(out) if x is not None and groups[i] == g)
           for g in set(groups) if any(x is not None and groups[i] == g for i, x in enumerate(out))}
    assert sorted(got, key=got.get)[:keep] == leaders and all(got[g] == best[g] for g in leaders)
    assert all(out[i] is not None for i, c in enumerate(complete) if c)
    depth = np.bincount([p for p, _ in ev.asked], minlength=len(groups))
    limit = sorted(got.values())[keep - 1]
    for i, x in enumerate(out):
        if x is None:  # dropped: its bound over the recordings it was simulated on passed the leaders
            seen = sorted(r for p, r in ev.asked if p == i)
            assert len(seen) < n_rows and scores[i, seen].sum() > limit
    assert np.any((depth > 1) & (depth < n_rows))  # some points dropped after more than one recording
    assert len(ev.asked) < 0.8 * scores.size
