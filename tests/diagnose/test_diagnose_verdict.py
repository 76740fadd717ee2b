"""The verdict's honesty: the named effects with place and form, ambiguity said as such, and the
plausibility priors on the paper's measured quantities deciding between candidates that fit."""

import json
import math

import numpy as np
import pytest

from mgs_mj.diagnose import Search
from mgs_mj.diagnose.compare import FINE_STEPS, MODEL_STEPS
from mgs_mj.diagnose.effects import Model
from mgs_mj.diagnose.evaluate import Evaluation
from mgs_mj.diagnose.fit import AMBIGUOUS_DCHI2, Fit, penalised, select
from mgs_mj.diagnose.forms import FormRival
from mgs_mj.diagnose.grammar import by_id
from mgs_mj.diagnose.priors import prior_penalty
from mgs_mj.diagnose.report import headline
from mgs_mj.diagnose.second import Second
from mgs_mj.diagnose.verdict import make_diagnosis, unexplained
from mgs_mj.params import Params

N = 100


def _fake(effect_id, chi2, held_out=100.0):
    e = by_id(effect_id)
    values = {p.name: 2.0 * p.ref for p in e.params}
    ev = Evaluation(values, (0.0,) * len(e.params), Model(Params.nominal()), [], [])
    return Fit(e, ev, chi2, 1.0, {p.name: p.ref / 10 for p in e.params}, np.zeros((1, len(e.params))), 0,
               held_out_gain=held_out)


def _search(fits, chi2_0=300.0, proposals=(), second=None, form_rivals=()):
    ev0 = Evaluation({}, (), Model(Params.nominal()), [], [])
    return Search(ev0, chi2_0, N, {"summary": "the pulse waveform"}, [], fits, select(fits, chi2_0, N),
                  {"chi2": chi2_0}, {"chi2": min((f.chi2 for f in fits), default=chi2_0)}, 0,
                  next_experiment=list(proposals), second=second, form_rivals=list(form_rivals))


def _diagnosis(fits, chi2_0=300.0, proposals=(), second=None, form_rivals=()):
    return make_diagnosis(_search(fits, chi2_0, proposals, second, form_rivals), "hybrid", Params.nominal(),
                          [], [], [], 0.0)


@pytest.mark.parametrize("chi2_0, chi2, verdict", [(90.0, None, "none"), (300.0, None, "unexplained"),
                                                   (300.0, 30.0, "missing_physics"), (300.0, 250.0, "unexplained")])
def test_the_search_is_repeated_exactly_when_its_verdict_would_be_unexplained(chi2_0, chi2, verdict):
    """:func:`.verdict.unexplained` (the trigger of the search at the finer step) agrees with the
    verdict: a baseline within the noise floor, an effect that fits within it, or neither."""
    fits = [] if chi2 is None else [_fake("rotor_quadratic_drag", chi2)]
    found = _search(fits, chi2_0)
    d = make_diagnosis(found, "hybrid", Params.nominal(), [], [], [], 0.0)
    assert d.verdict == verdict and unexplained(found) == (verdict == "unexplained")
    assert "repeated at" not in d.explanation and d.to_json()["model_steps_s"] == []
    found.model_steps = [MODEL_STEPS, FINE_STEPS]
    d = make_diagnosis(found, "hybrid", Params.nominal(), [], [], [], 0.0)
    assert d.explanation.endswith("the search was repeated at 0.0005 s, which this verdict comes from.")
    assert d.model_steps == [MODEL_STEPS, FINE_STEPS]


def test_a_rival_within_the_margin_makes_the_verdict_ambiguous_and_says_so():
    best, close = _fake("rotor_quadratic_drag", 30.0), _fake("coil_inductance", 30.0 + 0.8 * AMBIGUOUS_DCHI2)
    proposal = {"excitation": "benchtop", "freq_hz": 2.0, "amp_deg": 18.0, "load_ohm": 550.0, "duration_s": 10.0,
                "separation_chi2": {"coil_inductance": 49.0}, "separation_sigma": {"coil_inductance": 7.0},
                "least_sigma": 7.0}
    d = _diagnosis([close, best], proposals=[proposal])
    doc = json.loads(json.dumps(d.to_json(), allow_nan=False))
    assert doc["verdict"] == "missing_physics" and doc["effect"] == "rotor_quadratic_drag"
    assert [e["id"] for e in doc["effects"]] == ["rotor_quadratic_drag"]
    first = doc["effects"][0]
    assert first["place"] == "rotor" and first["form"] == "speed-squared drag"
    assert first["parameters"]["b_gt2_Nms2"]["unit"] == "N m s^2"
    assert [r["id"] for r in doc["ambiguous_with"]] == ["coil_inductance"]
    rival = doc["ambiguous_with"][0]
    assert rival["instead_of"] == "rotor_quadratic_drag" and not rival["rival_form"]
    assert doc["ambiguous_with"][0]["place"] == "circuit" and doc["ambiguous_with"][0]["parameters"]
    words, _ = headline(d)
    assert words == "Ambiguous" and d.explanation.startswith("Ambiguous")
    assert "speed-squared drag on the rotor" in d.explanation and "inductance on the circuit" in d.explanation
    assert doc["thresholds"]["ambiguous_dchi2"] == AMBIGUOUS_DCHI2
    assert doc["next_experiment"] == [proposal]
    assert ("To tell them apart: a 10 s bench run at 2 Hz, 18 deg, 550 ohm would separate rotor_quadratic_drag "
            "from coil_inductance by 7.0 sigma") in d.explanation


def test_a_rival_form_at_the_named_place_makes_the_verdict_ambiguous_and_names_what_it_replaces():
    named, other = _fake("weight_quadratic_drag", 30.0), _fake("weight_viscous", 31.0)
    rival = FormRival("weight_quadratic_drag", other, penalised(other, N), penalised(named, N))
    d = _diagnosis([named], form_rivals=[rival])
    doc = json.loads(json.dumps(d.to_json(), allow_nan=False))
    assert doc["verdict"] == "missing_physics" and doc["effect"] == "weight_quadratic_drag" and d.ambiguous
    assert [(r["id"], r["instead_of"], r["rival_form"]) for r in doc["ambiguous_with"]] == [
        ("weight_viscous", "weight_quadratic_drag", True)]
    assert doc["ambiguous_with"][0]["parameters"]["b_m_Nms"]["unit"] == "N m s"
    assert headline(d)[0] == "Ambiguous" and d.explanation.startswith("Ambiguous: the baseline")
    assert "do not pin down the form of speed-squared drag on the oscillating weight" in d.explanation
    assert "viscous damping on the oscillating weight (weight_viscous" in d.explanation


def test_a_rival_beyond_the_margin_leaves_one_confident_name():
    best, far = _fake("rotor_quadratic_drag", 30.0), _fake("coil_inductance", 30.0 + 1.5 * AMBIGUOUS_DCHI2)
    d = _diagnosis([far, best])
    doc = d.to_json()
    assert doc["ambiguous_with"] == [] and not d.ambiguous
    assert d.explanation.startswith("The baseline") and "Ambiguous" not in d.explanation
    assert headline(d)[0] == "Missing physics"


def test_an_unconfirmed_rival_is_not_an_equal_explanation():
    best, unconfirmed = _fake("rotor_quadratic_drag", 30.0), _fake("coil_inductance", 30.0, held_out=1.0)
    assert _diagnosis([unconfirmed, best]).to_json()["ambiguous_with"] == []


def test_the_margin_is_the_likelihood_ratio_e():
    assert math.isclose(math.exp(AMBIGUOUS_DCHI2 / 2), math.e)


def test_an_implausible_change_of_a_measured_quantity_loses_to_a_new_term_that_fits_as_well(confirmed_fit):
    """Phi_max x 0.6 is 8 sigma from Table I: a rotor drag (a new term, no prior) that fits
    2 chi^2 worse still wins, and the flux change is said to need an implausible change."""
    base = Params.nominal()
    flux = confirmed_fit("flux", 28.0, Phi_max_Vs=0.6 * base.Phi_max_Vs)
    drag = confirmed_fit("rotor_quadratic_drag", 30.0, b_gt2_Nms2=5e-12)
    assert drag.prior == 0.0 and flux.prior == pytest.approx(64, rel=0.02)
    sel = select([flux, drag], 300.0, N)
    assert sel.winner is drag and sel.rivals == []
    why = sel.reasons["flux"]
    assert "needs Phi_max x0.60, 8.0 sigma from the paper's measurement (Table I" in why
    assert penalised(flux, N) - penalised(drag, N) == pytest.approx(flux.prior - 2.0)


def test_a_plausible_change_of_a_measured_quantity_still_wins_when_it_fits_better(confirmed_fit):
    base = Params.nominal()
    flux = confirmed_fit("flux", 20.0, Phi_max_Vs=1.05 * base.Phi_max_Vs)  # 1 sigma: P_prior = 1
    drag = confirmed_fit("rotor_quadratic_drag", 30.0, b_gt2_Nms2=5e-12)
    assert select([drag, flux], 300.0, N).winner is flux and flux.implausible == ""


def test_an_implausible_winner_is_named_with_a_warning(confirmed_fit):
    base = Params.nominal()
    d = _diagnosis([confirmed_fit("detent_torque", 30.0, T_D_Nm=1.5 * base.T_D_Nm)])
    assert d.effect == "detent_torque" and "Beware" in d.explanation and "needs T_D x1.50" in d.explanation
    assert d.to_json()["parameters"]["T_D_Nm"]["prior_z"] == pytest.approx(0.5 / 0.0565, rel=0.01)


def test_an_implausible_second_effect_is_named_with_a_warning_too(confirmed_fit):
    """Out of the grammar (a 0.15-V diode drop in the load circuit, applied to synthetic
    recordings) the search named rotor dry friction plus R_c x1.33, 6.5 sigma from Table I:
    the second effect's implausible change is said beside it, in prose and JSON."""
    base = Params.nominal()
    first = confirmed_fit("rotor_coulomb", 190.0, T_cgt_Nm=9e-7)
    second = confirmed_fit("coil_resistance", 86.0, R_c_ohm=1.33 * base.R_c_ohm)
    d = _diagnosis([first], second=Second(second, "it validates", ["coil_resistance"]))
    assert "A second effect is missing too" in d.explanation
    assert "Beware: the second needs R_c x1.33" in d.explanation
    assert "Table I" in d.to_json()["second_effect_search"]["implausible"]
    plausible = confirmed_fit("coil_resistance", 86.0, R_c_ohm=1.02 * base.R_c_ohm)
    d = _diagnosis([first], second=Second(plausible, "it validates", ["coil_resistance"]))
    assert "Beware" not in d.explanation and d.to_json()["second_effect_search"]["implausible"] is None


def test_the_paper_story_costs_nothing_the_hybrid_pair_is_the_papers_measurement():
    v = Params.nominal("viscous")
    assert prior_penalty(v.replace(T_c_Nm=7.5e-5, b_m_Nms=1.5e-6), v) == pytest.approx(0.0)


def test_an_explanation_that_needs_an_implausible_change_to_fit_is_unexplained_not_named(confirmed_fit):
    """The paper's measurements count as data: the diode-drop story (rotor dry friction plus
    R_c x1.33, 6.5 sigma from Table I) leaves chi^2 110 + prior penalty 42 over 100 features,
    beyond the noise floor 142.4, so the verdict is "unexplained" with that pair as the closest;
    the same chi^2 with a plausible R_c (x1.02) is a named two-effect explanation."""
    base = Params.nominal()
    first = confirmed_fit("rotor_coulomb", 190.0, T_cgt_Nm=9e-7)
    second = confirmed_fit("coil_resistance", 110.0, R_c_ohm=1.33 * base.R_c_ohm)
    d = _diagnosis([first], second=Second(second, "it validates", ["coil_resistance"]))
    doc = d.to_json()
    assert doc["verdict"] == "unexplained" and doc["effect"] is None and doc["effects"] == []
    assert doc["after"] is None  # nothing is named, so the report draws no "with ..." series
    assert [c["id"] for c in doc["closest"]] == ["rotor_coulomb", "coil_resistance"]
    assert doc["closest"][1]["prior_penalty"] == pytest.approx(second.prior) and second.prior > 40
    assert d.explanation.startswith("Unexplained misfit") and "needs R_c x1.33" in d.explanation
    assert "beyond the noise floor 142.4" in d.explanation and headline(d)[0] == "Unexplained misfit"
    plausible = confirmed_fit("coil_resistance", 110.0, R_c_ohm=1.02 * base.R_c_ohm)
    d = _diagnosis([first], second=Second(plausible, "it validates", ["coil_resistance"]))
    assert d.verdict == "missing_physics" and [e["id"] for e in d.to_json()["effects"]] == \
        ["rotor_coulomb", "coil_resistance"]


def test_a_single_effect_is_judged_with_its_prior_too(confirmed_fit):
    """A flux change of x0.6 (8 sigma, penalty 64) with chi^2 90 over 100 features: 154 > 142.4."""
    base = Params.nominal()
    d = _diagnosis([confirmed_fit("flux", 90.0, Phi_max_Vs=0.6 * base.Phi_max_Vs)])
    assert d.verdict == "unexplained" and d.to_json()["closest"][0]["implausible"].startswith("needs Phi_max x0.60")
    d = _diagnosis([confirmed_fit("flux", 70.0, Phi_max_Vs=0.6 * base.Phi_max_Vs)])  # 134: it fits, with a warning
    assert d.verdict == "missing_physics" and "Beware" in d.explanation
