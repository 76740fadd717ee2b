"""A screen's leaders, exactly, without simulating every grid point on every recording.

A screen (:func:`.fit.screen`) needs its leaders, the ``keep`` effects whose best grid point
scores lowest, and those points; of the other effects only that they do not lead. Its
ranking scores are sums over the recordings (chi^2) or least-squares residuals over them
(the re-screen's score with the first effect's response projected out), so a point's score
over some of the recordings is a lower bound of its score over all of them.

Every point but the ones that must be complete (the probes, whose signatures are reported)
is simulated first on one recording, the one the baseline misfits most by the screen's own
score; the points are then completed (simulated on the others) in the order of that bound,
PRUNE_BATCH at a time, until every point left has a bound above the ``keep``-th lowest
effect score among complete points (each effect also holds the baseline's score). Such a
point cannot make its effect a leader, nor be a leader's best point: the leaders, their
order and their best points are those of the exhaustive screen, and so is every decision
taken from them. The other effects keep their best complete point, an upper bound of their
grid's best. ``python experiments/prune_check.py --seed 41 --index 0 --mode single --short``
printed 453 runs against the whole screening's 648, the same leaders; on development seed 7979's
pair cases the whole diagnosis ran 13-15 % fewer simulations with the same results
(``docs/diagnosis.md``, "What the search simulates").
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence

import numpy as np

from mgs_mj.diagnose.evaluate import Evaluation, Evaluator

PRUNE_BATCH = 4
"""Points completed per round (a round's runs go to the worker pool together)."""

Score = Callable[[Evaluation, Sequence[int]], float]
"""A ranking score of an evaluation over the recordings ``rows`` (lower is better; over fewer
recordings never higher)."""


def evaluate_pruned(ev: Evaluator, requests: Sequence, groups: Sequence[Hashable], complete: Sequence[bool],
                    score: Score, keep: int | None, floor: float) -> list[Evaluation | None]:
    """Evaluate a screen's ``requests`` (see the module doc): each point's evaluation on every
    recording, or None where the point was pruned. ``groups`` names each point's effect,
    ``complete`` marks the points that must be evaluated whatever their bound, ``floor`` is the
    score every effect starts from (its baseline point's) and ``keep`` the number of leaders
    (None: every effect, nothing pruned)."""
    rows = ev.rows
    n_groups = len(set(groups))
    if keep is None or keep >= n_groups or len(rows) < 2:
        return list(ev.evaluate(requests))
    out: list[Evaluation | None] = [None] * len(requests)
    bound = np.zeros(len(requests))
    best = dict.fromkeys(groups, floor)

    def done(idx: Sequence[int], evals: Sequence[Evaluation]) -> None:
        for i, x in zip(idx, evals, strict=True):
            out[i], bound[i] = x, score(x, rows)
            best[groups[i]] = min(best[groups[i]], bound[i])

    whole = [i for i, c in enumerate(complete) if c]
    done(whole, ev.evaluate([requests[i] for i in whole]))
    first = max(rows, key=lambda r: score(ev.base_eval, [r]))
    part = [i for i, c in enumerate(complete) if not c]
    for i, x in zip(part, ev.evaluate([requests[i] for i in part], rows=[first]), strict=True):
        bound[i] = score(x, [first])
    live = sorted(part, key=lambda i: bound[i])
    while live:
        limit = sorted(best.values())[keep - 1]
        live = [i for i in live if bound[i] <= limit]
        batch, live = live[:PRUNE_BATCH], live[PRUNE_BATCH:]
        done(batch, ev.evaluate([requests[i] for i in batch]))
    return out
