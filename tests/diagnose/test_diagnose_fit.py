"""Ranking, fitting, held-out validation and selection of candidate effects."""

import math

import numpy as np
import pytest

from mgs_mj.diagnose.compare import measure
from mgs_mj.diagnose.effects import Model, by_id
from mgs_mj.diagnose.evaluate import Evaluation, Evaluator
from mgs_mj.diagnose.fit import (
    DETECT_MIN_DCHI2,
    HOLDOUT_MIN_GAIN,
    Fit,
    cross_validate,
    fit_effect,
    penalised,
    screen,
    select,
)
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.params import Params

L_TRUE = 0.15
CONDS = (Condition("benchtop", 1.5, 25.0, 550.0, 6.0), Condition("benchtop", 2.0, 18.0, 1200.0, 6.0))


@pytest.fixture(scope="module")
def inductance_case():
    params = Params.nominal().replace(L_coil_H=L_TRUE)
    recs = [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]
    ev = Evaluator([measure(r, f"r{i}", i) for i, r in enumerate(recs)], Params.nominal())
    yield ev
    ev.close()


@pytest.fixture(scope="module")
def screened(inductance_case):
    effects = [by_id(e) for e in ("coil_inductance", "rotor_quadratic_drag", "flux", "weight_viscous")]
    return screen(effects, inductance_case)


def test_screen_ranks_the_hidden_effect_first(inductance_case, screened):
    assert screened[0].effect.id == "coil_inductance"
    assert screened[0].chi2 < 0.5 * inductance_case.base_eval.total()[0]
    assert screened[0].signature["freq"] > screened[0].signature["count"]  # a waveform-level effect


def test_a_pruned_screen_keeps_the_leaders_and_their_best_points_with_fewer_runs(inductance_case):
    """Screened keeping one leader: the same leader at the same grid point and score as the
    exhaustive screen, every probe complete, fewer runs (a fresh cache for each)."""
    effects = [by_id(e) for e in ("coil_inductance", "rotor_quadratic_drag", "flux", "weight_viscous", "deadband")]
    counts, screens = [], []
    for keep in (None, 1):
        with Evaluator(inductance_case.measured, Params.nominal()) as ev:
            n0 = ev.n_runs
            screens.append(screen(effects, ev, keep=keep))
            counts.append(ev.n_runs - n0)
    full, pruned = screens
    assert pruned[0].effect is full[0].effect and np.array_equal(pruned[0].u, full[0].u)
    assert pruned[0].chi2_soft == full[0].chi2_soft and pruned[0].chi2 == full[0].chi2
    assert sum(s.pruned for s in pruned) > 0 and all(s.pruned == 0 for s in full)
    assert [s.signature for s in sorted(pruned, key=lambda s: s.effect.id)] == [
        s.signature for s in sorted(full, key=lambda s: s.effect.id)]
    for s in pruned[1:]:  # the others: their best simulated point, never better than the leader
        assert s.chi2_soft >= pruned[0].chi2_soft
        assert s.chi2_soft >= next(f for f in full if f.effect is s.effect).chi2_soft
    assert counts[1] < 0.8 * counts[0]


def test_fit_recovers_the_inductance_with_its_error_and_validates_on_held_out(inductance_case, screened):
    fit = fit_effect(screened[0].effect, inductance_case, screened[0])
    value, se = fit.best.values["L_coil_H"], fit.stderr["L_coil_H"]
    assert value == pytest.approx(L_TRUE, rel=0.2)
    assert 0 < se < 0.2 * L_TRUE and abs(value - L_TRUE) < 4 * se + 0.02 * L_TRUE
    chi2_0 = inductance_case.base_eval.total()[0]
    assert fit.chi2 < 0.1 * chi2_0
    cross_validate(fit, inductance_case)
    assert len(fit.folds) == 2 and fit.held_out_gain > 0.5 * chi2_0


def test_an_effect_only_one_recording_carries_cannot_confirm_itself():
    """IMU offset with one IMU recording: held out, the rest (bench) says nothing about it."""
    imu = Condition("imu", 1.4, 45.0, 550.0, 8.0, mount_deg=0.0)
    recs = [make_recording(CONDS[1], Params.nominal(), noise_v=0.01, seed=1),
            make_recording(imu, Params.nominal(), imu_offset_m=(0.0, 0.08), noise_v=0.01, seed=2)]
    with Evaluator([measure(r, f"r{i}", i) for i, r in enumerate(recs)], Params.nominal()) as ev:
        (s,) = screen([by_id("imu_offset")], ev)
        fit = fit_effect(s.effect, ev, s)
        cross_validate(fit, ev)
    assert fit.chi2 < ev.base_eval.total()[0] - DETECT_MIN_DCHI2  # it does fit ...
    assert fit.held_out_gain < HOLDOUT_MIN_GAIN  # ... but nothing else confirms it


def _fake(effect_id, chi2, held_out, k=1):
    e = by_id(effect_id)
    ev = Evaluation({}, (0.0,) * k, Model(Params.nominal()), [], [])
    return Fit(e, ev, chi2, 1.0, {}, np.zeros((1, k)), 0, held_out_gain=held_out)


def test_select_needs_a_drop_beyond_the_threshold_and_a_held_out_gain():
    n = 100
    small = _fake("flux", 200.0 - DETECT_MIN_DCHI2, 50.0)
    assert select([small], 200.0, n).winner is None
    unconfirmed = _fake("flux", 20.0, HOLDOUT_MIN_GAIN - 1)
    sel = select([unconfirmed], 200.0, n)
    assert sel.winner is None and "held-out" in sel.reasons["flux"]
    good = _fake("coil_inductance", 20.0, 150.0)
    sel = select([unconfirmed, good], 200.0, n)
    assert sel.winner is good


def test_select_penalises_the_extra_parameter_of_a_nested_effect():
    n = 100
    one = _fake("weight_viscous", 30.0, 100.0, k=1)
    two = _fake("weight_coulomb", 28.0, 100.0, k=2)  # 2 less chi2, but ln(100) = 4.6 more penalty
    sel = select([two, one], 300.0, n)
    assert sel.winner is one and "penalised" in sel.reasons["weight_coulomb"]
    assert penalised(two, n) - penalised(one, n) == pytest.approx(math.log(n) - 2.0)
