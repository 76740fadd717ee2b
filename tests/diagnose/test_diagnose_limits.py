"""Detection limits: the smallest size of each effect the recordings would have revealed, and
that an effect hidden well above its limit is found while one well below is not."""

import json

import numpy as np
import pytest

from mgs_mj.diagnose import diagnose
from mgs_mj.diagnose.grammar import by_id
from mgs_mj.diagnose.limits import LIMIT_RTOL, _Direction, limit_sentence
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.params import Params

CONDS = (Condition("benchtop", 1.5, 25.0, 550.0, 6.0), Condition("benchtop", 2.0, 18.0, 1200.0, 6.0))


def _recs(params):
    return [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]


@pytest.fixture(scope="module")
def clean():
    return diagnose(_recs(Params.nominal()), "hybrid", effects=["coil_inductance", "flux"])


def test_every_candidate_gets_a_limit_in_each_direction_it_can_move(clean):
    doc = json.loads(json.dumps(clean.to_json(), allow_nan=False))
    assert doc["verdict"] == "none"
    lims = {(x["effect"], x["direction"]): x for x in doc["detection_limits"]}
    assert set(lims) == {("coil_inductance", "above"), ("flux", "above"), ("flux", "below")}
    ind = lims[("coil_inductance", "above")]
    assert ind["unit"] == "H" and 0 < ind["limit"] < ind["bound"] and ind["evaluations"] <= 4
    assert lims[("flux", "below")]["limit"] < Params.nominal().Phi_max_Vs < lims[("flux", "above")]["limit"]
    assert limit_sentence(ind).startswith("inductance on the circuit: rules out L_coil_H above ")


@pytest.mark.parametrize("factor, found", [(3.0, True), (0.3, False)])
def test_an_effect_at_3x_its_limit_is_detected_and_at_0_3x_it_is_not(clean, factor, found):
    limit = next(x["limit"] for x in clean.detection_limits if x["effect"] == "coil_inductance")
    d = diagnose(_recs(Params.nominal().replace(L_coil_H=factor * limit)), "hybrid", effects=["coil_inductance"])
    assert (d.verdict == "missing_physics" and d.effect == "coil_inductance") is found
    if not found:
        assert d.verdict == "none"


def test_a_size_just_short_of_the_threshold_is_the_limit_and_one_far_short_is_none():
    """The search stops at a signal within LIMIT_RTOL of the threshold; from below, that size is
    the limit (it had been dropped for want of a point above); far below there is none."""
    d = _Direction(by_id("coil_inductance"), 1, 1.0, points=[(0.02, 0.01), (0.04, (1 - 0.5 * LIMIT_RTOL) * 29.0)])
    assert d.next_size(29.0) is None and d.limit(29.0) == 0.04
    d.points = [(0.02, 0.01), (0.04, 0.3 * 29.0)]
    assert d.limit(29.0) is None and d.next_size(29.0) > 0.04


def test_a_size_stopped_part_way_is_above_the_threshold_and_the_limit_comes_from_exact_signals():
    """A size simulated on some recordings only (its signal there above the threshold already) is
    reported as a lower bound: on every recording its signal is larger; the point the limit is
    drawn through is exact, so the limit is the one the signals on every recording give."""
    import math

    from mgs_mj.diagnose.compare import measure
    from mgs_mj.diagnose.evaluate import Evaluator, model_request, u_base
    from mgs_mj.diagnose.limits import limit_search

    base, threshold = Params.nominal(), 29.0
    measured = [measure(r, f"r{i}", i) for i, r in enumerate(_recs(base))]
    effects = [by_id(e).for_baseline(base) for e in ("spring_stiffness", "flux", "rotor_quadratic_drag")]
    bounded = 0
    with Evaluator(measured, base) as ev:
        docs = limit_search(effects, ev, threshold)()
        _, gi = ev.base_eval.total()
        r0 = ev.base_eval.vector(ev.rows, gi)
        for doc in docs:
            e = next(x for x in effects if x.id == doc["effect"])
            p, sign = e.params[0], 1 if doc["direction"] == "above" else -1
            exact = []
            for (value, signal), lower in zip(doc["signal_dchi2"], doc["signal_lower_bound"], strict=True):
                u = u_base(e, base)
                u[0] = p.to_u(value, base)
                x = ev.one(*model_request(e, base, u))
                d = float(np.sum((x.vector(ev.rows, gi) - r0) ** 2))
                assert (signal >= threshold and d > signal) if lower else math.isclose(d, signal, rel_tol=1e-9)
                exact.append((sign * (value - doc["baseline"]), d))
                bounded += lower
            truth = _Direction(e, sign, abs(doc["bound"] - doc["baseline"]), points=exact).limit(threshold)
            assert (doc["limit"] is None) is (truth is None)
            if truth is not None:
                assert math.isclose(sign * (doc["limit"] - doc["baseline"]), truth, rel_tol=1e-9)
    assert bounded > 0  # the test saw sizes stopped part-way
