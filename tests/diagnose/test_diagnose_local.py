"""The profile stage walks a long narrow two-parameter valley that a local search stopped in."""

import numpy as np

from mgs_mj.diagnose.compare import GAIN_GRID
from mgs_mj.diagnose.evaluate import Evaluation, grid_spacing
from mgs_mj.diagnose.grammar import by_id
from mgs_mj.diagnose.local import PROFILE_WALKS, fd_probes, profile, walk_valley
from mgs_mj.params import Params

C, B_STAR = 3.0, 2.0
"""The valley: u_T + u_b / 2 = C (narrow: width 0.01), its floor at u_b = B_STAR (broad: 0.3)."""


class ValleyEvaluator:
    """An evaluator stand-in whose one recording's residuals are a closed-form valley in the
    fit coordinates (u_T, u_b) of weight dry friction against the viscous baseline."""

    base = Params.nominal("viscous")
    rows = [0]

    def __init__(self):
        self.n = 0

    def one(self, model, values, u):
        self.n += 1
        r = np.array([(u[0] + 0.5 * u[1] - C) / 0.01, (u[1] - B_STAR) / 0.3])
        return Evaluation(dict(values), tuple(u), model, [None], [np.tile(r, (GAIN_GRID.size, 1))])

    def evaluate(self, requests):
        return [self.one(*r) for r in requests]

    def concurrently(self, fn, items):
        return [fn(x) for x in items]


def test_the_profile_walks_the_valley_to_its_floor():
    ev = ValleyEvaluator()
    effect = by_id("weight_coulomb").for_baseline(ev.base)
    assert [p.name for p in effect.params] == ["T_c_Nm", "b_m_Nms"]
    stuck = ev.one(None, {}, (C - 0.5 * 2.6, 2.6))  # on the valley's line, 0.6 along it from the floor
    probes = fd_probes(ev, effect, stuck)
    best, seen = profile(ev, effect, stuck, grid_spacing(effect, ev.base), probes)
    assert best.total()[0] < 0.25 * stuck.total()[0]
    assert abs(best.u[1] - B_STAR) < 0.25 and abs(best.u[0] + 0.5 * best.u[1] - C) < 0.01
    assert len(seen) <= 50 and ev.n == len(seen) + 3  # the start, two forward differences, the line searches


def test_profiles_walked_in_turn_reach_a_floor_beyond_one_profiles_reach():
    """Seed 9494's paper's story stopped with b_m 217 % off: further along the valley than the
    +-1 grid spacing one profile holds. Walked in turn, the profiles reach the floor."""
    ev = ValleyEvaluator()
    effect = by_id("weight_coulomb").for_baseline(ev.base)
    spacing = grid_spacing(effect, ev.base)
    far = B_STAR + 2.3 * spacing
    stuck = ev.one(None, {}, (C - 0.5 * far, far))
    probes = fd_probes(ev, effect, stuck)
    once, _ = profile(ev, effect, stuck, spacing, probes)
    assert abs(once.u[1] - B_STAR) > spacing  # one profile stops short
    best, seen, probes_at, n = walk_valley(ev, effect, stuck, spacing, probes)
    # within the broad parameter's width of the floor (the walk stops when a profile gains < 1)
    assert abs(best.u[1] - B_STAR) < 0.3 and best.total()[0] < 2.0 < 0.1 * once.total()[0]
    assert len(probes_at) == 2 and all(np.allclose(p.u, best.u, atol=0.1) for p in probes_at)
    assert len(seen) < n <= PROFILE_WALKS * 60
