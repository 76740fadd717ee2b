"""The Python API: diagnose(recordings, baseline=...) -> Diagnosis, and its JSON document."""

import json

import pytest

from mgs_mj.diagnose import baseline_params, diagnose
from mgs_mj.diagnose.cli import format_diagnosis
from mgs_mj.diagnose.compare import FINE_STEPS, MODEL_STEPS
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.params import Params, ParamsError

CONDS = (Condition("benchtop", 1.5, 25.0, 550.0, 6.0), Condition("benchtop", 2.0, 18.0, 1200.0, 6.0))
KEYS = {"verdict", "effect", "explanation", "parameters", "located", "before", "after", "held_out_gain",
        "runners_up"}


def test_recordings_from_a_finer_integrator_are_not_missing_physics():
    """Small differences between two correct integrators are not an effect."""
    recs = [make_recording(c, Params.nominal(), integrator="fine", noise_v=0.01, seed=i)
            for i, c in enumerate(CONDS)]
    d = diagnose(recs, "hybrid")
    assert d.verdict == "none" and d.effect is None and d.after is None
    assert d.explanation.startswith("No missing physics detected")
    doc = d.to_json()
    assert KEYS <= set(doc)
    json.dumps(doc, allow_nan=False)  # strict JSON
    assert doc["recordings"][0]["voltage_noise_V"] == pytest.approx(0.01, rel=0.1)
    assert doc["model_steps_s"] == [{"rigid": None, "rotor_substep": MODEL_STEPS[1]}]  # searched once


def test_a_hidden_effect_is_named_fitted_and_validated():
    params = Params.nominal().replace(T_cgt_Nm=1e-6)
    recs = [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]
    d = diagnose(recs, "hybrid", effects=["rotor_coulomb", "rotor_quadratic_drag", "coil_inductance"])
    doc = d.to_json()
    assert doc["verdict"] == "missing_physics" and doc["effect"] == "rotor_coulomb"
    p = doc["parameters"]["T_cgt_Nm"]
    # 12 s of data pin T_cgt only to about +-50 % (chi2 within 3 of its minimum from 6e-7 to
    # 1.1e-6 N m, measured), so this asserts that the stated uncertainty covers the truth and
    # that the effect is resolved; the 20 % recovery on 4-6 longer recordings is what
    # experiments/discrepancy_proof.py shows.
    assert p["unit"] == "N m" and 0 < p["stderr"] < p["value"]
    assert abs(p["value"] - 1e-6) <= 2 * p["stderr"]
    assert doc["after"]["chi2"] < 0.2 * doc["before"]["chi2"] and doc["held_out_gain"] > 9
    assert {r["effect"] for r in doc["runners_up"]} == {"rotor_quadratic_drag", "coil_inductance"}
    assert all(r["why_lost"] for r in doc["runners_up"])
    assert "rotor" in doc["explanation"] and "chi2 falls" in doc["explanation"]
    assert doc["located"]["summary"]


def test_baselines_by_name_file_or_object(tmp_path):
    assert baseline_params("viscous").T_c_Nm == 0.0
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"deadband_deg": 12.0}))
    assert baseline_params(f).deadband_deg == 12.0
    p = Params.nominal().replace(k_Nm_per_rad=1e-5)
    assert baseline_params(p) is p
    with pytest.raises(ParamsError, match="no such parameter file"):
        baseline_params(tmp_path / "missing.json")


def test_a_misfit_nothing_tried_explains_is_unexplained_not_none():
    """Physics outside the candidates (here a detent torque twice the nominal, with only the
    weight's viscous loss allowed) must never be reported as "no missing physics"."""
    params = Params.nominal().replace(T_D_Nm=2 * Params.nominal().T_D_Nm)
    recs = [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]
    d = diagnose(recs, "hybrid", effects=["weight_viscous"])
    doc = d.to_json()
    assert doc["verdict"] == "unexplained" and doc["effect"] is None
    assert doc["before"]["chi2"] > 3 * doc["before"]["n_features"]  # a clear misfit
    assert d.explanation.startswith("Unexplained misfit") and "No missing physics" not in d.explanation
    assert "closest" in d.explanation and "mostly in" in d.explanation
    # nothing explained it at the default step, so the search was repeated at the finer one
    assert doc["model_steps_s"] == [{"rigid": r, "rotor_substep": sub} for r, sub in (MODEL_STEPS, FINE_STEPS)]
    assert "repeated at 0.0005 s" in d.explanation
    # the runs by stage of the search, both searches' (the second's prefixed), sum to n_runs
    stages = doc["runs_by_stage"]
    assert sum(stages.values()) == doc["n_runs"] and min(stages.values()) > 0
    for name in ("baseline", "screen", "fits/local searches and design", "fits/cross-validation"):
        assert name in stages and f"again at 0.0005 s/{name}" in stages
    assert f"({d.n_runs} simulations: " in format_diagnosis(d) and "again at 0.0005 s/screen" in format_diagnosis(d)
    again = diagnose(recs, "hybrid", effects=["weight_viscous"], timestep=FINE_STEPS[0])
    assert again.verdict == "unexplained" and again.model_steps == [FINE_STEPS]  # a step given: that one only
    assert again.n_runs < d.n_runs  # the repeated search's runs are counted with the first's


def test_a_new_term_beats_a_change_of_a_measured_quantity_and_the_report_says_why():
    """Hidden rotor quadratic drag, the catalogue also offering a flux-linkage change (Table I)
    that lowers the pulse peak too: the verdict is the drag, and the flux change is said to
    need a change of a measured quantity, in standard deviations of the paper's value."""
    params = Params.nominal().replace(b_gt2_Nms2=6e-12)
    recs = [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]
    doc = diagnose(recs, "hybrid", effects=["flux", "rotor_quadratic_drag"]).to_json()
    assert doc["verdict"] == "missing_physics" and doc["effect"] == "rotor_quadratic_drag"
    assert doc["effects"][0]["place"] == "rotor" and doc["effects"][0]["form"] == "speed-squared drag"
    assert doc["parameters"]["b_gt2_Nms2"]["prior_z"] is None  # a new term: no prior, only its k ln n
    (flux,) = [r for r in doc["runners_up"] if r["effect"] == "flux"]
    assert flux["prior_penalty"] > 4 and "sigma from the paper's measurement (Table I" in flux["why_lost"]
    assert doc["ambiguous_with"] == []


@pytest.mark.slow
def test_two_hidden_effects_at_different_places_are_both_named():
    """Coil inductance (circuit) and a wider deadband (rectifier): the first named leaves a misfit,
    forward selection adds the second only because it validates on held-out recordings."""
    conds = (*CONDS, Condition("benchtop", 1.1, 25.0, 1200.0, 6.0))
    params = Params.nominal().replace(L_coil_H=0.15, deadband_deg=18.0)
    recs = [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(conds)]
    doc = diagnose(recs, "hybrid", effects=["coil_inductance", "deadband", "flux", "weight_viscous"]).to_json()
    assert doc["verdict"] == "missing_physics" and doc["effect"] == "coil_inductance"
    assert [e["id"] for e in doc["effects"]] == ["coil_inductance", "deadband"]
    assert [e["place"] for e in doc["effects"]] == ["circuit", "ratchet rectifier"]
    second = doc["second_effect_search"]
    assert second["held_out_gain"] > 9 and second["parameters"]["deadband_deg"]["value"] == pytest.approx(18, rel=0.2)
    assert doc["after"]["chi2"] == pytest.approx(second["chi2"])
    assert "A second effect is missing too" in doc["explanation"]


def test_one_effect_that_explains_the_data_gets_no_second():
    params = Params.nominal().replace(L_coil_H=0.15)
    recs = [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]
    doc = diagnose(recs, "hybrid", effects=["coil_inductance", "deadband"]).to_json()
    assert [e["id"] for e in doc["effects"]] == ["coil_inductance"]
    second = doc["second_effect_search"]
    assert second is None or (second["effect"] is None and second["reason"])  # looked for, or not worth it
