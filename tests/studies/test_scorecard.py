"""The paper scorecard (issue 13): the reduced study asserts the claims the model reproduces,
with physics numbers that could fail; the JSON's structure; the verdict rule."""

import json

import numpy as np
import pytest

from mgs_mj.studies import claims as claims_module
from mgs_mj.studies.lab import BENCH_AMPS_DEG, BENCH_FREQS_HZ, QUICK, ZERO_W
from mgs_mj.studies.scorecard import VERDICTS, as_json, check_out, format_table, new_out_dir, run_scorecard, verdict_of


@pytest.fixture(scope="module")
def quick_card():
    return run_scorecard(quick=True)


@pytest.fixture(scope="module")
def values(quick_card):
    return {r.claim.id: r.values for r in quick_card.rows}


def test_single_release_is_about_90_uJ_at_both_loads(values):
    """Section III A: ~90 uJ per release (550 and 1200 ohm), within 15 %; 1200 ohm takes more."""
    v = values["jump_energy"]
    for load in ("550", "1200"):
        assert abs(v[f"E_{load}_J"] / 90e-6 - 1) <= 0.15
    assert v["E_1200_J"] > v["E_550_J"]


def test_1200_ohm_beats_550_ohm_on_the_bench_grid_slightly(values):
    v = values["bench_loads"]
    assert 1.0 < v["ratio_1200_550"] <= 1.25
    assert v["points_1200_higher"] > v["points_nonzero"] / 2


def test_bench_grid_is_zero_at_low_excitation_and_rises(values):
    """Fig. 8: no pulse at 0.8 Hz nor at the low amplitudes of 0.91 Hz, power at the top; monotone."""
    v = values["grid_zeros"]
    for load in ("550", "1200"):
        g = np.array(v[f"grid_{load}_W"])
        assert g.shape == (len(BENCH_FREQS_HZ), len(BENCH_AMPS_DEG))
        assert np.all(g[0] < ZERO_W) and np.all(g[1, :2] < ZERO_W)  # 0.8 Hz; 0.91 Hz at 12.5 and 18 deg
        assert g[-1, -1] > 20e-6
    assert values["grid_trends"]["falls"] == []


def test_coulomb_torque_holds_the_weight_where_viscous_only_lets_it_swing(values):
    v = values["coulomb_cutoff"]
    assert v["P_hybrid_W"] == 0.0 and v["phid_rms_hybrid"] < 0.5 * v["phid_rms_viscous"]


def test_jogging_power_is_independent_of_the_load_and_the_wrist_moves_as_the_paper_says(values):
    """The human claims the quick study covers: jogging gives tens of uW or more and the load makes
    no significant difference; the wrist's in-plane acceleration is the paper's (walking below
    2 m/s^2, jogging beyond 10) and peaks at the stride frequency, the arm swing."""
    assert values["jog_500"]["P_W"] > 50e-6
    assert all(t["p"] > 0.05 for t in values["human_loads"].values())
    a = values["imu_amplitudes"]
    assert a["slow_walk"]["a_median"] < 2.0 and a["fast_walk"]["a_median"] < 2.0 and a["jog"]["a_max"] > 10.0
    assert a["jog"]["f_median_hz"] == pytest.approx(a["jog"]["stride_hz"], rel=0.1)


def test_every_claim_is_scored_with_its_section_and_the_json_is_strict(quick_card, tmp_path):
    ids = [r.claim.id for r in quick_card.rows]
    assert len(ids) == len(set(ids)) >= 15
    assert all(r.claim.section and r.verdict in VERDICTS for r in quick_card.rows)
    js = as_json(quick_card)
    text = json.dumps(js, allow_nan=False)  # nan/inf became null
    back = json.loads(text)
    assert back["format"] == "mgs-scorecard/1" and back["quick"] is True and back["scale"]["subjects"] == QUICK.subjects
    assert sum(back["counts"].values()) == len(back["claims"]) == len(claims_module.CLAIMS)
    for c in back["claims"]:
        assert set(c) >= {"id", "section", "paper", "rule", "model", "verdict", "values"}
    table = format_table(quick_card)
    assert table.splitlines()[0].split(" | ")[0].strip() == "claim"
    assert all(r.claim.id in table and r.verdict in table for r in quick_card.rows)


def test_verdict_follows_the_rule_and_marks_qualitative_claims():
    base = claims_module.CLAIMS[0]
    yes = claims_module.Claim("x", "I", "p", base.measure, "r", lambda v: v["ok"])
    qual = claims_module.Claim("y", "I", "p", base.measure, "r", lambda v: v["ok"], qualitative=True)
    assert verdict_of(yes, {"ok": True}) == "reproduced" and verdict_of(yes, {"ok": False}) == "not reproduced"
    assert verdict_of(qual, {"ok": True}) == "qualitative" and verdict_of(qual, {"ok": False}) == "not reproduced"


def test_output_directory_is_new_by_default_and_foreign_files_are_kept(tmp_path):
    first = new_out_dir(tmp_path)
    assert first == tmp_path / "scorecard" and not first.exists()
    first.mkdir()
    assert new_out_dir(tmp_path) == tmp_path / "scorecard-2"
    (first / "scorecard.json").write_text("{}")
    check_out(first, force=False)  # only its own file: fine
    (first / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="notes.txt"):
        check_out(first, force=False)
    check_out(first, force=True)
    with pytest.raises(ValueError, match="not a directory"):
        check_out(first / "notes.txt", force=True)


@pytest.mark.slow
def test_occasional_0_91_hz_pulses_are_a_steady_state_effect():
    """Section IV B: at 0.91 Hz a pulse comes only occasionally. From rest a 40-s run has none;
    over 900 s the spring releases, and after that first winding it releases again, rarely."""
    from mgs_mj.params import Params
    from mgs_mj.studies.lab import FULL, Lab

    lab = Lab({"hybrid": Params.nominal()}, FULL)
    assert lab.bench(0.91, 25.0, 1200.0, duration_s=40.0).n_jumps == 0
    m = claims_module.occasional_pulses(lab)
    assert m.values["steady_pulses"]["25.0"] >= 1
    assert 0 < m.values["steady_pulses_per_cycle"]["25.0"] < 0.2
    assert next(c for c in claims_module.CLAIMS if c.id == "pulses_091").holds(m.values)


def test_same_parameters_give_the_same_numbers():
    from mgs_mj.params import Params
    from mgs_mj.studies.lab import Lab

    a, b = (claims_module.jump_energy_load(Lab({"hybrid": Params.nominal()}, QUICK)) for _ in range(2))
    assert a.values == b.values and a.model == b.model


def test_the_claims_table_of_the_model_page_is_the_claims_data():
    """docs/model.md section 18 lists every claim with its section, statement and rule as in CLAIMS."""
    from pathlib import Path

    page = (Path(__file__).resolve().parents[2] / "docs" / "model.md").read_text()
    for c in claims_module.CLAIMS:
        rule = c.rule + (" (qualitative)" if c.qualitative else "")
        assert f"| `{c.id}` | {c.section} | {c.paper} | {rule} |" in page, c.id


def test_refitting_k_restores_90_uJ_per_release_for_another_flux_linkage():
    """Section 13's calibration repeated: at the nominal flux linkage the refit k is the nominal one
    (within 1 %); at 1.0e-3 V s the releases average 90 uJ again with a wider 550/1200-ohm split."""
    from mgs_mj.params import Params
    from mgs_mj.studies.lab import refit_k, release_energies

    nominal = Params.nominal()
    assert refit_k(nominal).k_Nm_per_rad == pytest.approx(nominal.k_Nm_per_rad, rel=0.01)
    p = refit_k(nominal.replace(Phi_max_Vs=1.0e-3))
    e = [release_energies(p, r).mean() for r in (550.0, 1200.0)]
    assert np.mean(e) == pytest.approx(90e-6, rel=0.01)
    assert e[1] - e[0] > 1.2 * (release_energies(nominal, 1200.0).mean() - release_energies(nominal, 550.0).mean())


def test_pre_wound_twins_start_in_the_steady_band_and_are_paired_per_subject():
    """Each synthetic subject's twin starts at a reproducible twist between the residual and the
    break-away twist, keyed by task and subject only (so both loads, every deadband and radius
    share it), and the subjects' draws differ."""
    from mgs_mj.params import Params
    from mgs_mj.studies.lab import TREADMILL, Lab

    a, b = (Lab({"hybrid": Params.nominal()}, QUICK) for _ in range(2))
    lo, hi = a.steady_twists()
    draws = [a.prewound_twist(t, i) for t in TREADMILL for i in range(5)]
    assert all(lo <= d <= hi for d in draws) and len(set(draws)) == len(draws)
    assert draws == [b.prewound_twist(t, i) for t in TREADMILL for i in range(5)]
    assert np.ptp(draws) > 0.5 * (hi - lo)  # spread over the band, not bunched at one end
