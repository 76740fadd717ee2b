"""The Evaluator: searches run side by side on its pool give what they give in turn, and a
run two threads ask for at once is simulated once."""

import numpy as np
import pytest

from mgs_mj.diagnose.compare import measure
from mgs_mj.diagnose.effects import by_id
from mgs_mj.diagnose.evaluate import Evaluator, model_request
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.params import Params

CONDS = (Condition("benchtop", 1.5, 25.0, 550.0, 4.0), Condition("benchtop", 2.0, 18.0, 1200.0, 4.0))


@pytest.fixture(scope="module")
def measured():
    truth = Params.nominal().replace(L_coil_H=0.15)
    return [measure(make_recording(c, truth, noise_v=0.01, seed=i), f"r{i}", i) for i, c in enumerate(CONDS)]


def test_searches_side_by_side_on_the_pool_match_them_in_turn_and_share_each_run(measured):
    base = Params.nominal()
    effect = by_id("coil_inductance").for_baseline(base)
    requests = [model_request(effect, base, np.array([u])) for u in (0.5, 1.0, 1.5, 2.0)]
    with Evaluator(measured, base) as serial:
        in_turn = [serial.one(*r).total() for r in requests]
        runs_in_turn = serial.n_runs
    with Evaluator(measured, base, workers=2) as pooled:
        # every request asked twice, by different threads at once
        side_by_side = pooled.concurrently(lambda r: pooled.one(*r).total(), requests + requests)
        assert pooled.n_runs == runs_in_turn == len(measured) * (1 + len(requests))
    assert side_by_side == in_turn + in_turn  # the same chi^2 and gain, in the order asked
    assert len({round(c, 6) for c, _ in in_turn}) > 1  # the requests differ: the test can tell them apart


def test_a_view_at_another_step_simulates_there_and_shares_the_cache_and_count(measured):
    """Evaluator.at_steps: the baseline at the finer step is a run of its own (counted, cached by
    its step, shared with the evaluator), and it moves chi^2 only by the step error (the baseline
    misfits the hidden inductance at either step)."""
    from mgs_mj.diagnose.compare import FINE_STEPS

    base = Params.nominal()
    with Evaluator(measured, base, finer=FINE_STEPS) as ev:
        coarse = ev.base_eval.total()[0]
        fine = ev.at_steps(ev.finer)
        assert ev.n_runs == fine.n_runs == 2 * len(measured) and fine.finer is None and fine.steps == FINE_STEPS
        assert fine.one(ev.base_eval.model, {}, ()).total()[0] == fine.base_eval.total()[0]
        assert ev.at_steps(FINE_STEPS).base_eval.total()[0] == fine.base_eval.total()[0]
        assert ev.n_runs == 2 * len(measured)  # the same model at the same step: from the shared cache
    assert fine.base_eval.total()[0] != coarse and abs(fine.base_eval.total()[0] - coarse) < 0.2 * coarse
