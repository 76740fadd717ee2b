"""The time-split test (mgs_mj.diagnose.stationarity): a static explanation passes, a
drifting channel gain that a static parameter mimics does not."""

import math

import numpy as np
import pytest

from mgs_mj.diagnose.compare import FLOORS, MODEL_STEPS, cap, measure
from mgs_mj.diagnose.effects import Model
from mgs_mj.diagnose.features import Feature
from mgs_mj.diagnose.fit import noise_floor
from mgs_mj.diagnose.stationarity import split_statistic, time_split
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.params import Params


def _table(scale: float, rel_se: float = 0.02) -> dict[str, Feature]:
    vals = {"energy": ("energy", 8e-5), "env/a": ("amplitude", 1.2), "freq/a": ("frequency", 600.0),
            "count": ("timing", 12.0)}
    return {k: Feature(k, fam, "train", v * scale, v * scale * rel_se, 1) for k, (fam, v) in vals.items()}


def test_split_statistic_cancels_a_static_proportional_misfit_and_sees_a_change():
    rec = (_table(1.0), _table(1.0))
    d_static, m = split_statistic((_table(1.1), _table(1.1)), rec)  # 10 % off in both halves
    assert m == 3 and d_static == pytest.approx(0.0, abs=1e-12)  # the timing family is not compared
    d_change, _ = split_statistic((_table(1.1), _table(0.9)), rec)  # off one way, then the other
    # each ratio ln(1.1 / 0.9) apart, over the four halves' 2 % and each recorded half's model-error floor
    z = [math.log(1.1 / 0.9) / math.sqrt(4 * 0.02**2 + 2 * rel**2 + (ab / (1.1 * v)) ** 2 + (ab / (0.9 * v)) ** 2)
         for rel, ab, v in ((*FLOORS["energy"], 8e-5), (*FLOORS["amplitude"], 1.2), (*FLOORS["frequency"], 600.0))]
    assert d_change == pytest.approx(sum(float(cap(np.array(x))) ** 2 for x in z), rel=1e-12)
    assert d_change > 3 * noise_floor(m)


CONDS = (Condition("benchtop", 1.5, 25, 1200, 10), Condition("benchtop", 2.0, 25, 550, 10))


def _stationarity(truth: Params, model: Params, distort=None):
    recs = [make_recording(c, truth, noise_v=0.01, gain=1.02, seed=7 + j, distort=distort, integrator="fine")
            for j, c in enumerate(CONDS)]
    ms = [measure(r, f"run-{j}", j) for j, r in enumerate(recs)]
    return time_split(ms, recs, Model(model), MODEL_STEPS)


def test_a_static_resistance_change_passes_and_a_gain_drift_it_mimics_fails():
    base = Params.nominal("hybrid")
    rc = base.replace(R_c_ohm=base.R_c_ohm * 1.2)
    static = _stationarity(rc, rc)  # recorded with a 4x finer step than the model's
    assert static.n > 20 and static.passed and static.statistic < static.n
    drift = _stationarity(base, rc, lambda t, v: v * (1.0 - 0.2 * t / t[-1]))
    assert not drift.passed and drift.statistic > 1.5 * drift.floor  # measured: 119.5 against 58.7
    doc = drift.to_json()
    assert doc["passed"] is False and set(doc["per_record"]) == {"run-0", "run-1"}


def _verdict_of(chi2_0: float, stationarity, fits=()):
    from mgs_mj.diagnose import Search
    from mgs_mj.diagnose.evaluate import Evaluation
    from mgs_mj.diagnose.fit import select
    from mgs_mj.diagnose.verdict import make_diagnosis

    base, n = Params.nominal(), 80
    ev0 = Evaluation({}, (), Model(base), [], [])
    found = Search(ev0, chi2_0, n, {"summary": "the pulse waveform"}, [], list(fits), select(fits, chi2_0, n),
                   {"chi2": chi2_0}, None, 0, stationarity=stationarity)
    return make_diagnosis(found, "hybrid", base, [], [], [], 0.0)


def test_a_baseline_that_fits_as_a_whole_but_not_half_by_half_is_not_none():
    from mgs_mj.diagnose.stationarity import Stationarity

    steady = Stationarity(30.0, 40, {"run-0": (30.0, 40)})
    drifting = Stationarity(400.0, 40, {"run-0": (100.0, 20), "run-1": (300.0, 20)})
    assert _verdict_of(70.0, steady).verdict == "none"
    d = _verdict_of(70.0, drifting)
    assert d.verdict == "unexplained" and d.effect is None
    assert "not their first and second halves alike" in d.explanation and "run-1" in d.explanation
    assert d.to_json()["stationarity"]["passed"] is False
    assert _verdict_of(300.0, steady).verdict == "unexplained"  # a misfit is never "none"


def test_an_explanation_that_fits_is_named_and_its_time_split_reported(confirmed_fit):
    """docs/diagnosis.md: the explanation's time-split test is reported, not a verdict (on seed
    4242 it failed a true pair that fits to chi2 5.9); the baseline's is one (above)."""
    from mgs_mj.diagnose.stationarity import Stationarity

    base = Params.nominal()
    rc = confirmed_fit("coil_resistance", 40.0, R_c_ohm=1.02 * base.R_c_ohm)
    drifting = Stationarity(400.0, 40, {"run-0": (100.0, 20), "run-1": (300.0, 20)})
    d = _verdict_of(700.0, drifting, [rc])
    assert d.verdict == "missing_physics" and d.effect == "coil_resistance"
    assert d.to_json()["stationarity"]["passed"] is False


def test_an_implausible_explanation_whose_halves_disagree_is_unexplained(confirmed_fit):
    """A gain falling over the run (out of the grammar) was named R_c x1.31 plus a rotor loss on
    two held-out seeds (docs/diagnosis.md): a static parameter that the paper measured, moved
    by 6 sigma, and halves that disagree. Together they make the verdict "unexplained"; each
    alone does not (the implausible change is named with a warning, the failed halves reported)."""
    from mgs_mj.diagnose.stationarity import Stationarity

    base = Params.nominal()
    rc = confirmed_fit("coil_resistance", 40.0, R_c_ohm=1.31 * base.R_c_ohm)
    drifting = Stationarity(400.0, 40, {"run-0": (100.0, 20), "run-1": (300.0, 20)})
    steady = Stationarity(30.0, 40, {"run-0": (30.0, 40)})
    d = _verdict_of(700.0, drifting, [rc])
    assert d.verdict == "unexplained" and d.effect is None and d.to_json()["effects"] == []
    assert [c["id"] for c in d.to_json()["closest"]] == ["coil_resistance"]
    assert "needs R_c x1.31" in d.explanation and "not their first and second halves alike" in d.explanation
    assert "run-1" in d.explanation
    d = _verdict_of(700.0, steady, [rc])
    assert d.verdict == "missing_physics" and "Beware" in d.explanation
