"""The profile stage walks a long narrow two-parameter valley that a local search stopped in."""

import numpy as np

from mgs_mj.diagnose.compare import GAIN_GRID
from mgs_mj.diagnose.evaluate import Evaluation, grid_spacing
from mgs_mj.diagnose.grammar import by_id
from mgs_mj.diagnose.local import PROFILE_BUDGET, PROFILE_WALKS, fd_probes, profile, walk_valley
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
    best, seen, lines = profile(ev, effect, stuck, grid_spacing(effect, ev.base), probes)
    assert best.total()[0] < 0.25 * stuck.total()[0]
    assert abs(best.u[1] - B_STAR) < 0.25 and abs(best.u[0] + 0.5 * best.u[1] - C) < 0.01
    assert len(seen) <= 50 and ev.n == len(seen) + 3  # the start, two forward differences, the line searches
    assert len(lines) == 5 and {j for j, _ in lines} == {0}  # five lines of the narrow u_T


def test_profiles_walked_in_turn_reach_a_floor_beyond_one_profiles_reach():
    """Seed 9494's paper's story stopped with b_m 217 % off: further along the valley than the
    +-1 grid spacing one profile holds. Walked in turn, the profiles reach the floor."""
    ev = ValleyEvaluator()
    effect = by_id("weight_coulomb").for_baseline(ev.base)
    spacing = grid_spacing(effect, ev.base)
    far = B_STAR + 2.3 * spacing
    stuck = ev.one(None, {}, (C - 0.5 * far, far))
    probes = fd_probes(ev, effect, stuck)
    once, _, _ = profile(ev, effect, stuck, spacing, probes)
    assert abs(once.u[1] - B_STAR) > spacing  # one profile stops short
    best, seen, probes_at, n = walk_valley(ev, effect, stuck, spacing, probes)
    # within the broad parameter's width of the floor (the walk stops when a profile gains < 1)
    assert abs(best.u[1] - B_STAR) < 0.3 and best.total()[0] < 2.0 < 0.1 * once.total()[0]
    assert len(probes_at) == 2 and all(np.allclose(p.u, best.u, atol=0.1) for p in probes_at)
    assert len(seen) < n <= PROFILE_WALKS * 60


def test_a_walk_searches_each_line_once():
    """Each profile after a move holds the broad parameter at values the last one held too (it
    moves by whole held steps); those lines are not searched again, so no held value of the broad
    u_b carries more points than one line search evaluates."""
    ev = ValleyEvaluator()
    seen_u = []
    one = ev.one

    def logged(model, values, u):
        seen_u.append(tuple(u))
        return one(model, values, u)

    ev.one = logged
    effect = by_id("weight_coulomb").for_baseline(ev.base)
    spacing = grid_spacing(effect, ev.base)
    far = B_STAR + 2.3 * spacing
    stuck = ev.one(None, {}, (C - 0.5 * far, far))
    best, _, _, _ = walk_valley(ev, effect, stuck, spacing, fd_probes(ev, effect, stuck))
    per_value: dict[float, int] = {}
    for u in seen_u:
        key = round((u[1] - far) / spacing * 2, 6)  # in held steps from the start
        per_value[key] = per_value.get(key, 0) + 1
    on_grid = {k: c for k, c in per_value.items() if abs(k - round(k)) < 1e-6}
    assert len(on_grid) >= 7  # the walk moved: more held values than one profile's five
    assert max(on_grid.values()) <= PROFILE_BUDGET + 1  # one line each (+ a start point on it)
    assert abs(best.u[1] - B_STAR) < 0.3


class CappedValleyEvaluator(ValleyEvaluator):
    """The valley with its narrow residual capped (as :data:`~mgs_mj.diagnose.compare.Z_CAP`
    caps a feature's): off the floor by more than the cap, chi^2 is flat in u_T."""

    def one(self, model, values, u):
        self.n += 1
        r = np.array([np.clip((u[0] + 0.5 * u[1] - C) / 0.01, -10.0, 10.0), (u[1] - B_STAR) / 0.3])
        return Evaluation(dict(values), tuple(u), model, [None], [np.tile(r, (GAIN_GRID.size, 1))])


def test_a_walk_stuck_with_the_wrong_narrow_parameter_tries_the_other():
    """Off the floor the forward differences see only u_b move the residuals and pick it as the
    narrow parameter; its profiles stall above the floor. The walk then profiles u_T and reaches it."""
    ev = CappedValleyEvaluator()
    effect = by_id("weight_coulomb").for_baseline(ev.base)
    spacing = grid_spacing(effect, ev.base)
    u_b = B_STAR + spacing
    stuck = ev.one(None, {}, (C - 0.5 * u_b + 0.4, u_b))
    probes = fd_probes(ev, effect, stuck)
    first, _, lines = profile(ev, effect, stuck, spacing, probes)
    assert {j for j, _ in lines} == {1} and first.total()[0] > 40.0  # u_b narrow: stalls high
    best, _, _, _ = walk_valley(ev, effect, stuck, spacing, probes)
    assert best.total()[0] < 1.0 and abs(best.u[1] - B_STAR) < 0.3
