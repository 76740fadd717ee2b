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


def test_each_request_on_its_own_recordings_is_one_batch_of_distinct_runs(measured):
    """Evaluator.evaluate_each: a partial evaluation where a request was not run there (None), the
    residuals of ``evaluate`` where it was, and a run asked twice simulated once."""
    base = Params.nominal()
    effect = by_id("coil_inductance").for_baseline(base)
    a, b = (model_request(effect, base, np.array([u])) for u in (0.5, 1.5))
    with Evaluator(measured, base) as ev:
        n0 = ev.n_runs
        got = ev.evaluate_each([a, b, a], [[0], [1], [0, 1]])
        assert ev.n_runs - n0 == 3  # a on both recordings, b on the second
        whole_a, whole_b = ev.evaluate([a, b])
        assert ev.n_runs - n0 == 4  # only b on the first is new
    assert got[0].z[1] is None and got[1].z[0] is None
    assert np.array_equal(got[0].z[0], whole_a.z[0]) and np.array_equal(got[1].z[1], whole_b.z[1])
    assert got[2].total() == whole_a.total() and got[0].total([0]) == whole_a.total([0])


@pytest.mark.parametrize("workers", [1, 2])
def test_runs_are_counted_by_the_stage_that_ran_them(measured, workers):
    """Evaluator.runs_by_stage: the baseline outside every stage is "other", runs inside
    ``stage`` count under its name, a nested stage's under "outer/inner", the threads that
    ``concurrently`` starts count in their caller's stage, a cached run in none; they sum to n_runs."""
    from mgs_mj.diagnose.evaluate import stage

    base = Params.nominal()
    effect = by_id("coil_inductance").for_baseline(base)
    r = [model_request(effect, base, np.array([u])) for u in (0.5, 1.0, 1.5, 2.0)]
    with Evaluator(measured, base, workers=workers) as ev:
        with stage("a"):
            ev.one(*r[0])
            with stage("b"):
                ev.one(*r[1])
                ev.one(*r[0])  # cached: counted where it ran first
        with stage("c"):
            ev.concurrently(lambda q: ev.one(*q), [r[2], r[3]])
        n = len(measured)
        assert ev.runs_by_stage == {"other": n, "a": n, "a/b": n, "c": 2 * n}
        assert sum(ev.runs_by_stage.values()) == ev.n_runs
