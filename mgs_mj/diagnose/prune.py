"""A screen's leaders, exactly, without simulating every grid point on every recording.

A screen (:func:`.fit.screen`) needs its leaders, the ``keep`` effects whose best grid point
scores lowest, and those points; of the other effects only that they do not lead. Its
ranking scores are sums over the recordings (chi^2) or least-squares residuals over them
(the re-screen's score with the first effect's response projected out), so a point's score
over some of the recordings is a lower bound of its score over all of them.

Every point but the ones that must be complete (the probes, whose signatures are reported)
is simulated first on one recording, the one the baseline misfits most by the screen's own
score; then, PRUNE_BATCH points at a time in the order of their bounds, each is simulated on
one recording more (the next in the order of the baseline's misfit), until every point left
has a bound above the ``keep``-th lowest effect score among complete points (each effect also
holds the baseline's score). Such a point cannot make its effect a leader, nor be a leader's
best point: the leaders, their order and their best points are those of the exhaustive
screen, and so is every decision taken from them. The other effects keep their best complete
point, an upper bound of their grid's best.

Extending a point by one recording at a time (rather than completing it at once) drops a point
as soon as its bound passes the leaders' scores: ``python experiments/prune_check.py --seed 6571
--index 0 --mode single`` (the paper's story, 6 recordings) printed 549 runs against the whole
screening's 1026, the same leaders; 841 when each point was completed at once (the code before).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence

import numpy as np

from mgs_mj.diagnose.evaluate import Evaluation, Evaluator

PRUNE_BATCH = 8
"""Points extended by one recording per round (a round's runs go to the worker pool together)."""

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
    if keep is None or keep >= len(set(groups)) or len(rows) < 2:
        return list(ev.evaluate(requests))
    order = sorted(rows, key=lambda r: -score(ev.base_eval, [r]))
    out: list[Evaluation | None] = [None] * len(requests)
    bound = np.zeros(len(requests))
    depth = [len(rows) if c else 1 for c in complete]  # point i is simulated on order[:depth[i]]
    best = dict.fromkeys(groups, floor)

    def extend(idx: Sequence[int]) -> None:
        evals = ev.evaluate_each([requests[i] for i in idx], [order[:depth[i]] for i in idx])
        for i, x in zip(idx, evals, strict=True):
            bound[i] = score(x, order[:depth[i]])
            if depth[i] == len(rows):
                out[i] = x
                best[groups[i]] = min(best[groups[i]], bound[i])

    extend(range(len(requests)))
    live = [i for i, c in enumerate(complete) if not c]
    while live:
        limit = sorted(best.values())[keep - 1]
        live = sorted((i for i in live if bound[i] <= limit), key=lambda i: bound[i])
        batch = live[:PRUNE_BATCH]
        for i in batch:
            depth[i] += 1
        extend(batch)
        live = [i for i in live if depth[i] < len(rows)]
    return out
