"""Forward selection of a second effect: it must buy any implausible change with fit."""

import dataclasses
import math
import types

import numpy as np
import pytest

from mgs_mj.diagnose import second as second_mod
from mgs_mj.diagnose.fit import Fit, Screen
from mgs_mj.diagnose.grammar import by_id
from mgs_mj.params import Params

N = 78
SERIAL = types.SimpleNamespace(concurrently=lambda fn, items: [fn(x) for x in items], finer=None)
"""An evaluator stand-in for best_pair: what it runs side by side, in turn (no finer step to check at)."""


def _search_second(monkeypatch, candidate: Fit, confirmed_fit, roughness: float = 0.0):
    view = types.SimpleNamespace(base=Params.nominal(), concurrently=SERIAL.concurrently, rows=[0], keys=[["a"]])
    ev = types.SimpleNamespace(rebased=lambda best: view, concurrently=SERIAL.concurrently)
    screens = [Screen(candidate.effect, np.zeros(1), {}, 0.0, 0.0, {})]
    monkeypatch.setattr(second_mod, "screen", lambda effects, v, score=None, keep=None: screens)
    monkeypatch.setattr(second_mod, "fitted", lambda start, v: candidate)
    monkeypatch.setattr(second_mod, "fit_effect", lambda effect, v, start: candidate)
    # fitted jointly, the pair fits as the held fit did (no valley between them)
    monkeypatch.setattr(second_mod, "joint_fit", lambda v, f1, f2: (f2, f2, f2.held_out_gain))
    first = dataclasses.replace(confirmed_fit("rotor_coulomb", 190.7, T_cgt_Nm=9e-7), roughness=roughness)
    return second_mod.second_effect(ev, first, screens, ["rotor_coulomb"], N, lambda msg: None)


def test_a_plausible_second_that_validates_is_added(monkeypatch, confirmed_fit):
    cand = confirmed_fit("coil_resistance", 150.0, R_c_ohm=1.02 * Params.nominal().R_c_ohm)
    got = _search_second(monkeypatch, cand, confirmed_fit)
    assert got.fit is not None and got.fit.effect.id == "coil_resistance"


def test_a_second_must_drop_chi2_by_more_than_the_firsts_roughness(monkeypatch, confirmed_fit):
    """A drop of 40.5 (net of a 0.2 prior) passes the detection threshold 25 + ln 78 on top of a
    smooth first, not on top of a first whose chi^2 varies by 30 about its smooth surface (seed
    2718's leave-one-out case 3: a spurious second lowered a rough first by 35.2, roughness 68.5)."""
    cand = confirmed_fit("coil_resistance", 150.0, R_c_ohm=1.02 * Params.nominal().R_c_ohm)
    assert _search_second(monkeypatch, cand, confirmed_fit, roughness=5.0).fit is not None
    got = _search_second(monkeypatch, cand, confirmed_fit, roughness=30.0)
    assert got.fit is None and "lowers chi2 by only 40.5" in got.reason and "roughness 30.0" in got.reason
    # a first that leaves less than the threshold (190.7 < 25 + ln 78 + 170): nothing is screened (tried [])
    got = _search_second(monkeypatch, cand, confirmed_fit, roughness=170.0)
    assert got.fit is None and got.tried == [] and "at most 190.7" in got.reason


def test_an_implausible_second_pays_its_prior_penalty_out_of_its_chi2_drop(monkeypatch, confirmed_fit):
    """R_c x1.32 (6.3 sigma, penalty ~40) for a chi^2 drop of 60: net 20 < 25 + ln 78."""
    cand = confirmed_fit("coil_resistance", 130.7, R_c_ohm=1.32 * Params.nominal().R_c_ohm)
    assert 38 < cand.prior < 42
    got = _search_second(monkeypatch, cand, confirmed_fit)
    assert got.fit is None and "once its prior penalty" in got.reason


def test_a_runner_up_at_another_place_that_makes_a_better_pair_is_the_story(monkeypatch, confirmed_fit):
    """Weight dry friction wins alone (chi2 380) but nothing completes it; the spring (400
    alone) plus weight viscous loss fits to 20: the pair starting from the runner-up is kept."""
    from mgs_mj.diagnose.fit import select

    base = Params.nominal()
    coulomb = confirmed_fit("weight_coulomb", 380.0, T_c_Nm=1.5 * base.T_c_Nm)
    spring = confirmed_fit("spring_stiffness", 400.0, k_Nm_per_rad=0.75 * base.k_Nm_per_rad)
    viscous = confirmed_fit("weight_viscous", 20.0, b_m_Nms=1e-5)
    sel = select([coulomb, spring], 1200.0, N)
    assert sel.winner is coulomb and sel.confirmed == ["weight_coulomb", "spring_stiffness"]

    def fake_second(ev, first, screens, excluded, n, say):
        if first is coulomb:
            return second_mod.Second(None, "the best second candidate lowers chi2 by only 3", ["spring_stiffness"])
        return second_mod.Second(viscous, "it validates", ["weight_viscous"])

    monkeypatch.setattr(second_mod, "second_effect", fake_second)
    screens = [Screen(spring.effect, np.zeros(1), {}, 0.0, 0.0, {})]  # a candidate at another place
    first, second, why = second_mod.best_pair(SERIAL, sel, screens, N, lambda msg: None)
    assert first is spring and second.fit is viscous
    assert "spring_stiffness + weight_viscous explains the data better than weight_coulomb" in why
    monkeypatch.setattr(second_mod, "second_effect",
                        lambda ev, first, *a: second_mod.Second(None, "", []))  # winner within the floor
    assert second_mod.best_pair(SERIAL, sel, screens, N, lambda msg: None)[0] is coulomb


def test_the_swap_step_replaces_a_stand_in_first_when_the_pair_fits_better(monkeypatch, confirmed_fit):
    """Seed 41's case: the detent imbalance wins alone and weight dry friction completes it to
    chi2 54; with the friction held, the detent torque in the first's place leaves 16 plus a
    prior of 25, and that pair is the story. A swap that fits worse is not made."""
    from mgs_mj.diagnose.fit import select

    base = Params.nominal()
    imbalance = confirmed_fit("detent_imbalance", 238.8, detent_asym=0.43)
    torque = confirmed_fit("detent_torque", 311.4, T_D_Nm=1.3 * base.T_D_Nm)
    coulomb = confirmed_fit("weight_coulomb", 54.0, T_c_Nm=1.7 * base.T_c_Nm)
    sel = select([imbalance, torque], 1336.7, N)
    assert sel.winner is imbalance and "detent_torque" in sel.confirmed
    monkeypatch.setattr(second_mod, "second_effect", lambda ev, first, *a: second_mod.Second(coulomb, "ok", ["x"]))
    tried = []

    def swapped(ev, alt, second, chi2=16.2):
        tried.append(alt.effect.id)
        return second_mod.Second(second.fit, "swapped", second.tried, confirmed_fit("detent_torque", chi2),
                                 whole_prior=25.0)

    monkeypatch.setattr(second_mod, "_swapped", swapped)
    monkeypatch.setattr(second_mod, "from_second", lambda ev, first, second, *a: (first, second, ""))
    first, second, why = second_mod.best_pair(SERIAL, sel, [], N, lambda msg: None)
    assert tried == ["detent_torque"] and first is torque and second.whole_prior == 25.0
    assert second.misfit(first) == (16.2, 25.0) and "detent_torque in place of detent_imbalance" in why
    monkeypatch.setattr(second_mod, "_swapped", lambda ev, alt, second: swapped(ev, alt, second, chi2=60.0))
    assert second_mod.best_pair(SERIAL, sel, [], N, lambda msg: None)[0] is imbalance
    # a candidate whose own search already put this second on top of it is not swapped in again
    tried.clear()
    pair = second_mod.Second(coulomb, "ok", ["x"])
    done = frozenset({("detent_torque", "weight_coulomb")})
    assert second_mod._swap(SERIAL, sel, imbalance, pair, N, lambda msg: None, done)[0] is imbalance and tried == []


def test_a_second_is_looked_for_above_half_the_features_not_only_beyond_the_noise_floor(confirmed_fit):
    """Seed 2027's two-effect case 7: the spring alone leaves chi2 115.4 over 79 features, under
    the noise floor (79 + 3 sqrt(158) = 116.7) but far above what a true single effect leaves."""
    from mgs_mj.diagnose.fit import noise_floor

    spring = confirmed_fit("spring_stiffness", 115.4, k_Nm_per_rad=0.9 * Params.nominal().k_Nm_per_rad)
    assert spring.chi2 + spring.prior < noise_floor(79)
    assert second_mod.look_for_second(spring, 79)
    assert second_mod._second_pool(spring, [Screen(by_id("weight_viscous"), np.zeros(1), {}, 0.0, 0.0, {})],
                                   ["spring_stiffness"], 79)[0]
    assert not second_mod.look_for_second(confirmed_fit("spring_stiffness", 30.0), 79)


def test_every_confirmed_runner_up_at_another_place_starts_a_pair_search(monkeypatch, confirmed_fit):
    """Seed 2027's two-effect case 5: ratchet friction wins alone; weight eccentricity and weight
    dry friction are confirmed runners-up; only the search from dry friction finds its deadband."""
    from mgs_mj.diagnose.fit import select

    base = Params.nominal()
    ratchet = confirmed_fit("ratchet_coulomb", 85.4, T_r_Nm=2.7e-5)
    ecc = confirmed_fit("weight_eccentricity", 86.0)
    coulomb = confirmed_fit("weight_coulomb", 114.2, T_c_Nm=1.5 * base.T_c_Nm)
    deadband = confirmed_fit("deadband", 6.0, deadband_deg=4.0)
    sel = select([ratchet, ecc, coulomb], 170.2, N)
    assert sel.winner is ratchet and set(sel.confirmed) == {"ratchet_coulomb", "weight_eccentricity",
                                                            "weight_coulomb"}
    started = []

    def fake_second(ev, first, screens, excluded, n, say):
        started.append(first.effect.id)
        return second_mod.Second(deadband if first is coulomb else None, "", [])

    monkeypatch.setattr(second_mod, "second_effect", fake_second)
    monkeypatch.setattr(second_mod, "_swap", lambda ev, sel, first, second, *a: (first, second, ""))
    screens = [Screen(by_id(e), np.zeros(1), {}, 0.0, 0.0, {}) for e in ("deadband", "flux")]
    first, second, why = second_mod.best_pair(SERIAL, sel, screens, N, lambda msg: None)
    assert sorted(started) == ["ratchet_coulomb", "weight_coulomb", "weight_eccentricity"]
    assert first is coulomb and second.fit is deadband


def test_a_pair_beyond_the_floor_is_searched_again_from_its_second(monkeypatch, confirmed_fit):
    """Seed 7979's two-effect case 4: a stiffer spring plus rotor dry friction leaves chi2 356.7
    over 78 features (beyond the floor 115.5); the rotor's loss alone, with the coil inductance
    on top, fits to 80: that pair is the story. A pair under the floor but above half the
    features (seed 2718's case 2: 93.0 over 79) is searched again too; one that fits as a true
    explanation does is not. With the second alone not confirmed, or with a worse new pair,
    the pair is kept."""
    base = Params.nominal()
    spring = confirmed_fit("spring_stiffness", 985.7, k_Nm_per_rad=1.2 * base.k_Nm_per_rad)
    rotor = confirmed_fit("rotor_coulomb", 356.7, T_cgt_Nm=2.8e-6)
    pair = second_mod.Second(rotor, "ok", ["rotor_coulomb"])
    alone = confirmed_fit("rotor_coulomb", 900.0, T_cgt_Nm=3e-6)
    inductance = confirmed_fit("coil_inductance", 80.0, L_coil_H=0.27)
    ev = types.SimpleNamespace(base=base, base_eval=types.SimpleNamespace(total=lambda: (1399.0, 0)))
    calls = []
    monkeypatch.setattr(second_mod, "_alone", lambda ev, found: calls.append(found) or alone)
    monkeypatch.setattr(second_mod, "second_effect",
                        lambda ev, first, screens, excluded, n, say: second_mod.Second(inductance, "it validates", []))
    first, second, why = second_mod.from_second(ev, spring, pair, [], N, lambda msg: None)
    assert calls == [rotor] and first is alone and second.fit is inductance
    assert "from rotor_coulomb (its second) alone, coil_inductance on top explains the data better" in why
    band = second_mod.Second(confirmed_fit("rotor_coulomb", 60.0), "ok", [])  # under the floor, above N / 2
    assert second_mod.from_second(ev, spring, band, [], N, lambda msg: None)[1] is band and len(calls) == 2
    within = second_mod.Second(confirmed_fit("rotor_coulomb", 0.4 * N), "ok", [])
    assert second_mod.from_second(ev, spring, within, [], N, lambda msg: None)[1] is within and len(calls) == 2
    monkeypatch.setattr(second_mod, "second_effect",
                        lambda ev, first, *a: second_mod.Second(confirmed_fit("coil_inductance", 400.0), "", []))
    assert second_mod.from_second(ev, spring, pair, [], N, lambda msg: None)[1] is pair
    unconfirmed = dataclasses.replace(alone, held_out_gain=2.0)
    monkeypatch.setattr(second_mod, "_alone", lambda ev, found: unconfirmed)
    assert second_mod.from_second(ev, spring, pair, [], N, lambda msg: None)[0] is spring


def test_the_pairs_error_bars_are_joint_not_each_conditional_on_the_other(confirmed_fit):
    """Two effects whose signatures overlap (residual columns at 60 degrees): each fit's own
    curvature gives 1 / |j|^2, the joint problem 1 / (|j|^2 sin^2 60): the error bars widen by
    1 / sin 60. Orthogonal signatures leave them as they are."""
    a = np.array([[1.0], [0.0], [0.0]])
    b = np.array([[0.5], [math.sqrt(3) / 2], [0.0]])
    assert second_mod.inflation(a, b) == pytest.approx([2 / math.sqrt(3)] * 2, rel=1e-12)
    assert second_mod.inflation(a, np.array([[0.0], [1.0], [0.0]])) == pytest.approx([1.0, 1.0])
    assert np.all(np.isinf(second_mod.inflation(a, 2 * a)))  # the same signature: not told apart
    first = confirmed_fit("detent_imbalance", 60.0)
    refit = dataclasses.replace(confirmed_fit("detent_imbalance", 20.0), jacobian=a, stderr={"detent_asym": 0.002})
    wet = dataclasses.replace(confirmed_fit("weight_viscous", 18.0, b_m_Nms=8e-6), jacobian=b,
                              stderr={"b_m_Nms": 1e-7})
    pair = second_mod.joint_errors(first, second_mod.Second(wet, "it validates", [], refit))
    assert pair.first_refit.stderr["detent_asym"] == pytest.approx(0.002 * 2 / math.sqrt(3))
    assert pair.fit.stderr["b_m_Nms"] == pytest.approx(1e-7 * 2 / math.sqrt(3))
    assert refit.stderr["detent_asym"] == 0.002 and pair.fit.chi2 == 18.0  # copies; the values kept


def test_the_rescreen_ranks_with_the_first_effects_linear_response_projected_out(confirmed_fit):
    """A residual r = 3 J + e (e orthogonal to the first's Jacobian J) scores |e|^2: what is left
    once the first moves; the best gain is taken; a degenerate Jacobian gives no score."""
    rng = np.random.default_rng(5)
    J = rng.normal(size=(40, 1))
    e = rng.normal(size=40)
    e -= J[:, 0] * (J[:, 0] @ e) / (J[:, 0] @ J[:, 0])
    first = dataclasses.replace(confirmed_fit("detent_imbalance", 150.0, detent_asym=0.45), jacobian=J)
    score = second_mod.projected(first, [40])
    at = types.SimpleNamespace(vector=lambda rows, gi: 3.0 * J[:, 0] + e * (1.0 + abs(gi - 20)))
    assert score(at, [0]) == pytest.approx(float(e @ e))
    assert np.sum((3.0 * J[:, 0] + e) ** 2) > 5 * score(at, [0])  # held at its optimum, the first's part counts
    assert second_mod.projected(confirmed_fit("detent_imbalance", 150.0), [40]) is None


def test_the_projected_score_over_some_recordings_bounds_it_over_all(confirmed_fit):
    """Two recordings (25 + 15 features): each one's least-squares residual is at most the
    whole's, and the two add up to no more than it (what the pruned re-screen relies on)."""
    rng = np.random.default_rng(11)
    J, r = rng.normal(size=(40, 2)), rng.normal(size=40)
    first = dataclasses.replace(confirmed_fit("weight_viscous", 18.0, b_m_Nms=8e-6), jacobian=J)
    score = second_mod.projected(first, [25, 15])
    at = types.SimpleNamespace(vector=lambda rows, gi: np.concatenate([r[:25] if i == 0 else r[25:] for i in rows]))
    whole, a, b = score(at, [0, 1]), score(at, [0]), score(at, [1])
    x = np.linalg.lstsq(J, r, rcond=None)[0]
    assert whole == pytest.approx(float(np.sum((r - J @ x) ** 2)))
    assert 0 < a < whole and 0 < b < whole and a + b <= whole + 1e-9
    xa = np.linalg.lstsq(J[:25], r[:25], rcond=None)[0]
    assert a == pytest.approx(float(np.sum((r[:25] - J[:25] @ xa) ** 2)))


@pytest.mark.parametrize("pair_chi2, kept", [(25.0, "alone"), (3.0, "pair")])
def test_a_runner_ups_pair_replaces_the_winner_alone_only_past_the_second_effect_threshold(confirmed_fit, pair_chi2,
                                                                                             kept):
    """The winner alone (chi^2 60, roughness 20) against a pair reached from a runner-up: the
    pair's penalised score is lower in both cases, but it must also lower chi^2 + prior penalty
    by 25 + ln 78 + 20 = 49.4 to replace the single effect (35 does not, 57 does)."""
    w = dataclasses.replace(confirmed_fit("coil_inductance", 60.0, L_coil_H=0.15), roughness=20.0)
    alone = second_mod.Second(None, "", [])
    wide = 1.02 * Params.nominal().deadband_deg
    runner = confirmed_fit("deadband", 300.0, deadband_deg=wide)
    on_top = confirmed_fit("coil_inductance", pair_chi2, L_coil_H=0.15, deadband_deg=wide)
    pair = second_mod.Second(dataclasses.replace(on_top, prior=0.0), "added", [])
    assert second_mod._total(runner, pair, N) < second_mod._total(w, alone, N)
    said = []
    first, second = second_mod._occam([(w, alone), (runner, pair)], N, said.append)
    if kept == "alone":
        assert first is w and second.fit is None and "threshold 49.4" in second.reason and said
    else:
        assert first is runner and second is pair and not said


def _at_finer(monkeypatch, refit: Fit, asked: list):
    """An evaluator stand-in with a finer step (5e-4 s) at which the first refits to ``refit``;
    it notes each step a view was asked at."""
    view = types.SimpleNamespace(steps=(5e-4, 5e-5))
    monkeypatch.setattr(second_mod, "fit_effect", lambda effect, v, start: refit if v is view else None)

    def at_steps(steps):
        asked.append(steps)
        return view
    return types.SimpleNamespace(concurrently=SERIAL.concurrently, finer=(5e-4, 5e-5), steps=(None, 5e-5),
                                 at_steps=at_steps)


def test_a_misfit_the_finer_step_does_not_keep_is_step_error_and_no_second_is_looked_for(monkeypatch, confirmed_fit):
    """Seed 6571's leave-one-out case 2: the detent imbalance left chi2 134 over 98 features at
    1e-3 s (above 0.5 n: a second would be looked for); refitted at 5e-4 s the truth leaves 6.8."""
    from mgs_mj.diagnose.fit import select

    imbalance = confirmed_fit("detent_imbalance", 134.4, detent_asym=0.247)
    sel = select([imbalance], 2000.0, 98)
    assert sel.winner is imbalance and second_mod.look_for_second(imbalance, 98)

    def no_search(*a):
        raise AssertionError("a second effect was looked for")

    monkeypatch.setattr(second_mod, "second_effect", no_search)
    asked, fine = [], confirmed_fit("detent_imbalance", 6.8, detent_asym=0.258)
    first, second, why = second_mod.best_pair(_at_finer(monkeypatch, fine, asked), sel, [], 98, lambda msg: None)
    assert first is imbalance and second.fit is None and second.tried == [] and why == ""
    assert asked == [(5e-4, 5e-5)] and "chi2 6.8" in second.reason and "step error" in second.reason
    # refitted at the finer step it still misfits (a second effect's signature): the search runs
    still = confirmed_fit("detent_imbalance", 80.0, detent_asym=0.25)
    monkeypatch.setattr(second_mod, "second_effect", lambda ev, first, *a: second_mod.Second(None, "searched", ["x"]))
    ev = _at_finer(monkeypatch, still, asked)
    assert second_mod.best_pair(ev, sel, [], 98, lambda msg: None)[1].reason == "searched"
    assert second_mod.step_error(ev, imbalance, 98) is None
    # a first within the line is not refitted; nor is any without a finer step to check at
    asked.clear()
    ev = _at_finer(monkeypatch, fine, asked)
    assert second_mod.step_error(ev, confirmed_fit("detent_imbalance", 30.0, detent_asym=0.25), 98) is None
    assert asked == [] and second_mod.step_error(SERIAL, imbalance, 98) is None
