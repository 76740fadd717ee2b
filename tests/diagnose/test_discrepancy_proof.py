"""A small run of experiments/discrepancy_proof.py: the paper's story and a control, blinded."""

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from mgs_mj.diagnose import second

SCRIPT = Path(__file__).resolve().parents[2] / "experiments" / "discrepancy_proof.py"


def _proof():
    if "discrepancy_proof" in sys.modules:
        return sys.modules["discrepancy_proof"]
    spec = importlib.util.spec_from_file_location("discrepancy_proof", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["discrepancy_proof"] = mod  # so its pool workers can pickle its functions by name
    spec.loader.exec_module(mod)
    return mod


def test_cases_are_reproducible_and_independent_of_how_many_are_run():
    proof = _proof()
    assert proof.case_spec(3, 5) == proof.case_spec(3, 5)
    assert proof.case_spec(3, 5) != proof.case_spec(4, 5)
    kinds = [proof.case_spec(1, i)["kind"] for i in range(28)]
    assert kinds[0] == "weight_coulomb" and kinds.count("none") >= 6
    assert set(kinds) - {"none"} == set(proof.EFFECT_KINDS)  # every catalogue effect is hidden somewhere
    story = proof.case_spec(1, 0)
    assert story["baseline"] == "viscous" and story["truth"]["T_c_Nm"] == 7.5e-5


@pytest.mark.slow
def test_the_papers_story_and_a_control(tmp_path, capsys):
    """Viscous baseline vs Coulomb data names Coulomb friction, recovers T_c ~ 7.5e-5 N m and
    fits well enough not to look for a second effect;
    a control from the independent scipy integrator is not missing physics."""
    proof = _proof()
    assert proof.main(["--cases", "2", "--short", "--workers", "2", "--out", str(tmp_path),
                       "--json", str(tmp_path / "all.json")]) == 0
    printed = capsys.readouterr().out
    assert "confusion table" in printed and "single effects: 1/1 = 100 %" in printed
    assert "false positives among 1 controls: 0" in printed
    res = {r["spec"]["index"]: r for r in json.loads((tmp_path / "all.json").read_text())}
    story, control = res[0], res[1]
    assert story["found"] == "weight_coulomb"
    assert story["parameters"]["T_c_Nm"]["value"] == pytest.approx(7.5e-5, rel=0.2)
    assert story["held_out_gain"] > 9
    # the two-parameter fit walks its T_c-b_m valley (local.profile): left at chi2 67.6 without
    # it, it must leave less than a true single effect does (second.look_for_second)
    assert story["chi2_after"] < second.SECOND_LOOK * story["n_features"]
    assert control["spec"]["integrator"] == "reference" and control["found"] == "none"
    # resumable: a second run finds both cases done and runs nothing
    assert proof.main(["--cases", "2", "--short", "--workers", "1", "--out", str(tmp_path)]) == 0
    assert "2 already done, 0 to run" in capsys.readouterr().out


def test_unexplained_and_ambiguous_are_scored_honestly_not_as_none():
    proof = _proof()

    def doc(verdict, effect=None, rivals=(), second=None):
        effects = [{"id": e} for e in (effect, second) if e]
        return {"verdict": verdict, "effect": effect, "effects": effects, "ambiguous_with": [{"id": r} for r in rivals]}

    assert proof.outcome(doc("unexplained")) == ("unexplained", [])
    assert proof.outcome(doc("missing_physics", "flux")) == ("flux", ["flux"])
    found, named = proof.outcome(doc("missing_physics", "flux", ["coil_inductance"]))
    assert found == "ambiguous" and named == ["flux", "coil_inductance"]
    assert proof.score("coil_inductance", found, named) == "honest"
    assert proof.score("rotor_coulomb", found, named) == "confident_wrong"
    assert proof.score("flux", "flux", ["flux"]) == "right"
    assert proof.score("flux", "coil_inductance", ["coil_inductance"]) == "confident_wrong"
    assert proof.score("flux", "unexplained", []) == "honest"
    assert proof.score("flux", "none", []) == "missed"
    assert proof.score("none", "unexplained", []) == "false_alarm"
    assert proof.score("none", "none", []) == "right"
    found, named = proof.outcome(doc("missing_physics", "flux", second="deadband"))
    assert found == "flux+deadband" and named == ["flux", "deadband"]
    assert proof.score("flux", found, named) == "confident_wrong"  # a spurious second is a wrong name


def test_an_ambiguity_is_honest_only_when_every_named_effect_keeps_a_truth_open():
    """A pair named with rivals for its first only: honest when the second is a truth too, a
    confident wrong name when the second (with no rival) is not."""
    proof = _proof()
    doc = {"verdict": "missing_physics", "effect": "weight_coulomb",
           "effects": [{"id": "weight_coulomb"}, {"id": "coil_inductance"}],
           "ambiguous_with": [{"id": "weight_viscous", "instead_of": "weight_coulomb"}]}
    found, named = proof.outcome(doc)
    groups = proof.groups(doc)
    assert found == "ambiguous" and groups == [["weight_coulomb", "weight_viscous"], ["coil_inductance"]]
    assert proof.score("weight_viscous+coil_inductance", found, named, groups) == "honest"
    assert proof.score("weight_viscous+deadband", found, named, groups) == "confident_wrong"
    assert proof.score("weight_viscous+deadband", found, named) == "honest"  # the looser rule without groups
    assert proof.groups({**doc, "ambiguous_with": [{"id": "flux"}]})[0] == ["weight_coulomb", "flux"]


def test_two_effect_and_out_of_grammar_cases_are_scored_by_what_they_hide():
    proof = _proof()
    assert proof.score("coil_inductance+deadband", "deadband+coil_inductance", []) == "right"
    assert proof.score("coil_inductance+deadband", "coil_inductance", ["coil_inductance"]) == "partial"
    assert proof.score("coil_inductance+deadband", "coil_inductance+flux", []) == "confident_wrong"
    assert proof.score("coil_inductance+deadband", "unexplained", []) == "honest"
    assert proof.score("diode_drop", "unexplained", []) == "honest"
    assert proof.score("diode_drop", "ambiguous", ["flux", "coil_resistance"]) == "honest"
    assert proof.score("diode_drop", "rotor_coulomb+coil_resistance", []) == "confident_wrong"
    assert proof.score("diode_drop", "none", []) == "missed"


def test_every_mode_makes_blinded_reproducible_cases_of_its_kind():
    proof = _proof()
    pairs = [proof.case_spec(5, i, mode="two-effects") for i in range(10)]
    for s in pairs:
        a, b = s["kind"].split("+")
        assert proof.cell_of(a)[0] != proof.cell_of(b)[0] and set(s["truth"]) >= {
            proof.by_id(a).params[0].name, proof.by_id(b).params[0].name}
    oog = [proof.case_spec(5, i, mode="out-of-grammar") for i in range(5)]
    assert {s["kind"] for s in oog} == set(proof.OOG_KINDS) | {"gear_ratio"} == set(proof.OOG_MODE_KINDS)
    gear = next(s for s in oog if s["kind"] == "gear_ratio")  # now a grammar cell: scored by place and form
    assert proof.truth_params(gear).eta2 == gear["truth"]["eta2"] != proof.Params.nominal().eta2
    assert proof.score("gear_ratio", "gear_ratio", ["gear_ratio"]) == "right" and proof._primary("gear_ratio") == "eta2"
    assert proof.score("ac_coupling", "spring_stiffness", ["spring_stiffness"]) == "confident_wrong"
    controls = [proof.case_spec(5, i, mode="controls") for i in range(6)]
    assert all(s["kind"] == "none" and s["truth"] == {} for s in controls)
    assert {s["integrator"] for s in controls} >= {"fine", "default"}
    assert proof.case_spec(5, 3, mode="two-effects") == proof.case_spec(5, 3, mode="two-effects")
    loo = proof.case_spec(1, 3, mode="leave-one-out")
    assert proof.case_spec(1, 3) == {k: v for k, v in loo.items() if k != "mode"}
    t = np.linspace(0, 1, 5)
    v = np.array([-1.0, -0.1, 0.0, 0.1, 1.0])
    assert np.allclose(proof.oog_distortion("diode_drop", {"drop_V": 0.15})(t, v), [-0.85, 0, 0, 0, 0.85])
    assert np.allclose(proof.oog_distortion("adc_clip", {"clip_fraction": 0.5})(t, v), [-0.5, -0.1, 0, 0.1, 0.5])
    assert np.allclose(proof.oog_distortion("gain_drift", {"gain_drift": -0.2})(t, v)[[0, -1]], [-1.0, 0.8])
    t = np.arange(200) / 20_000.0  # a first-order high-pass: a step decays as a^(k+1), a = RC / (RC + dt)
    rc = 1 / (2 * np.pi * 200.0)
    a = rc / (rc + t[1])
    step = proof.oog_distortion("ac_coupling", {"corner_hz": 200.0})(t, np.ones_like(t))
    assert np.allclose(step, a ** (1 + np.arange(200)))


@pytest.mark.parametrize("freq_hz,amp_deg,load_ohm", [(1.25, 25.0, 1200.0), (2.0, 18.0, 550.0)])
def test_the_ac_coupled_input_takes_a_clear_share_of_a_bench_runs_load_energy(freq_hz, amp_deg, load_ohm):
    """The out-of-grammar AC coupling is sized to leave a clear signature: its corners' range,
    100-300 Hz, takes 5-10 % and 20-40 % of a 10-s bench run's load energy (the pulses ring near
    a kilohertz and decay through lower frequencies)."""
    from mgs_mj.motion.excitation import BenchExcitation
    from mgs_mj.params import Params
    from mgs_mj.sim.simulate import run

    proof = _proof()
    v = run(BenchExcitation(freq_hz, amp_deg), Params.nominal(), load_ohm, 10.0, voltage_rate_hz=20_000.0,
            trace_rate_hz=10.0).v_load
    t = np.arange(v.size) / 20_000.0
    lost = {fc: 1 - np.sum(proof.oog_distortion("ac_coupling", {"corner_hz": fc})(t, v) ** 2) / np.sum(v**2)
            for fc in (100.0, 300.0)}
    assert 0.05 < lost[100.0] < 0.10 and 0.20 < lost[300.0] < 0.40


def test_leave_one_out_scores_the_grammar_cell_by_place_and_form():
    proof = _proof()
    assert proof.score("flux", "cell_circuit_coupling", ["cell_circuit_coupling"]) == "right"
    assert proof.score("flux", "ambiguous", ["coil_inductance", "cell_circuit_coupling"]) == "honest"
    assert proof.score("flux", "coil_resistance", ["coil_resistance"]) == "confident_wrong"


def test_saved_results_are_read_from_directories_and_json_lists_each_case_once(tmp_path):
    """``--summarise``'s reader: case files under a result directory and a --json list, the same
    case (seed, mode, index) counted once; a missing path is a one-line error, exit 2."""
    proof = _proof()
    rows = [{"spec": {"seed": 5, "mode": m, "index": i}, "found": "none"} for m in ("single", "controls")
            for i in range(2)]
    (tmp_path / "runs" / "short").mkdir(parents=True)
    for r in rows[:3]:
        s = r["spec"]
        (tmp_path / "runs" / "short" / f"case-{s['seed']}-{s['index']:03d}-{s['mode']}.json").write_text(json.dumps(r))
    (tmp_path / "all.json").write_text(json.dumps(rows[1:]))
    got = proof.saved_results([tmp_path / "runs", tmp_path / "all.json"])
    assert sorted((r["spec"]["mode"], r["spec"]["index"]) for r in got) == [
        ("controls", 0), ("controls", 1), ("single", 0), ("single", 1)]
    with pytest.raises(SystemExit) as exc:
        proof.main(["--summarise", str(tmp_path / "missing")])
    assert exc.value.code == 2


def test_the_summary_counts_each_cases_simulations_by_mode():
    """The search's own cost, apart from the machine: the median (model, recording) runs per case,
    over all cases and by mode."""
    proof = _proof()
    runs = {"controls": [300, 340], "two-effects": [2900, 4100, 4400]}
    rows = [{"spec": {"mode": m, "index": i}, "n_runs": n, "diagnose_s": n / 30.0}
            for m, ns in runs.items() for i, n in enumerate(ns)]
    lines = proof._cost(rows)
    assert "simulations per case: median 2900, max 4400" in lines
    assert lines[-1] == "  by mode: controls median 320 (2), two-effects median 4100 (3)"
    assert lines[1] == "  by mode: controls median 11 s (2), two-effects median 137 s (3)"
    assert not any("step error" in line for line in lines)
    rows[2]["second"] = {"reason": "none looked for: refitted at 0.0005 s, ... is the model's own step error"}
    assert any(line.endswith(": 1 of 5 cases") and "step error" in line for line in proof._cost(rows))


def test_the_summary_shares_the_simulations_by_stage_over_the_cases_that_counted_them():
    """The cases saved with their runs by stage: the shares of each top-level stage over all of
    them (a repeated search's stages apart); cases saved before the stages were counted are left out."""
    proof = _proof()
    rows = [{"spec": {"mode": "single", "index": 0}, "n_runs": 100, "diagnose_s": 5.0,
             "runs_by_stage": {"screen": 30, "fits/valley walk": 40, "fits": 10, "detection limits": 20}},
            {"spec": {"mode": "single", "index": 1}, "n_runs": 100, "diagnose_s": 5.0,
             "runs_by_stage": {"screen": 50, "again at 0.0005 s/screen": 50}},
            {"spec": {"mode": "single", "index": 2}, "n_runs": 700, "diagnose_s": 9.0}]
    (line,) = [x for x in proof._cost(rows) if x.startswith("simulations by stage")]
    assert line == ("simulations by stage (2 cases): screen 40 %, fits 25 %, again at 0.0005 s/screen 25 %, "
                    "detection limits 10 %")
