"""Rival forms at one place: every loss form at the named effect's place is fitted in its
context, and the ones within the ambiguity margin that validate are its rivals."""

import numpy as np

from mgs_mj.diagnose import forms
from mgs_mj.diagnose.effects import Model
from mgs_mj.diagnose.evaluate import Evaluation
from mgs_mj.diagnose.fit import AMBIGUOUS_DCHI2, Fit, penalised, select
from mgs_mj.diagnose.forms import FormRival
from mgs_mj.diagnose.grammar import by_id, candidates
from mgs_mj.diagnose.second import Second
from mgs_mj.params import Params

N = 80


class _View:
    """What form_rivals needs of an evaluator: a baseline and a way to run tasks."""

    base = Params.nominal()

    @staticmethod
    def concurrently(fn, items):
        return [fn(x) for x in items]

    def one(self, model, values, u):
        return Evaluation(values, u, model, [], [])

    def rebased(self, on):
        return self


def _fit(effect_id: str, chi2: float, held_out: float = 50.0) -> Fit:
    e = by_id(effect_id)
    ev = Evaluation({}, (0.0,) * len(e.params), Model(Params.nominal()), [], [])
    return Fit(e, ev, chi2, 1.0, {}, np.zeros((1, len(e.params))), 0, held_out_gain=held_out)


def _patch(monkeypatch, chi2: dict[str, float], held_out: dict[str, float] | None = None):
    """Fake the screening and the fit: each effect fits to ``chi2[id]``; records what was fitted."""
    asked = []

    def fake_screen(effects, view):
        return list(effects)

    def fake_fitted(effect, view):
        asked.append(effect.id)
        ev = Evaluation({}, (0.0,) * len(effect.params), Model(view.base), [], [])
        return Fit(effect, ev, chi2[effect.id], 1.0, {}, np.zeros((1, len(effect.params))), 0,
                   held_out_gain=(held_out or {}).get(effect.id, 50.0))

    monkeypatch.setattr(forms, "screen", fake_screen)
    monkeypatch.setattr(forms, "fitted", fake_fitted)
    return asked


def test_a_form_within_the_margin_is_a_rival_and_one_beyond_it_is_not(monkeypatch):
    chi2 = {"weight_quadratic_drag": 30.0, "weight_viscous": 30.0 + 0.8 * AMBIGUOUS_DCHI2,
            "weight_coulomb": 30.0 + 5.0 * AMBIGUOUS_DCHI2, "rotor_viscous": 29.0}
    asked = _patch(monkeypatch, chi2)
    out = forms.form_rivals(_View(), by_id("weight_quadratic_drag"), candidates(), N)
    assert [r.fit.effect.id for r in out] == ["weight_viscous"]
    assert out[0].instead_of == "weight_quadratic_drag" and out[0].held is None
    assert sorted(asked) == ["weight_coulomb", "weight_quadratic_drag", "weight_viscous"]  # its place only
    assert out[0].named_score == 30.0 + np.log(N)  # the penalised chi2: one parameter


def test_an_unvalidated_form_is_no_rival_and_fits_already_made_are_reused(monkeypatch):
    chi2 = {"weight_quadratic_drag": 30.0, "weight_viscous": 30.0, "weight_coulomb": 30.0 + 1.5 * AMBIGUOUS_DCHI2}
    asked = _patch(monkeypatch, chi2, held_out={"weight_viscous": 1.0})
    ev = Evaluation({}, (0.0,), Model(Params.nominal()), [], [])
    named = Fit(by_id("weight_quadratic_drag"), ev, 30.0, 1.0, {}, np.zeros((1, 1)), 0, held_out_gain=50.0)
    out = forms.form_rivals(_View(), named.effect, candidates(), N, known=[named])
    assert "weight_quadratic_drag" not in asked
    assert [r.fit.effect.id for r in out] == []  # weight_viscous does not validate


def test_a_named_effect_without_a_family_costs_nothing(monkeypatch):
    asked = _patch(monkeypatch, {})
    assert forms.form_rivals(_View(), by_id("flux"), candidates(), N) == [] and asked == []


def test_a_pairs_rival_form_is_compared_as_a_whole_pair_once_the_other_effect_is_refitted_on_it(monkeypatch):
    """Seed 6161's story: detent imbalance + a weight speed-squared drag named (chi2 24.6); the
    hidden viscous loss fits worse with the imbalance held where the drag put it, but as well
    once the imbalance is refitted on top of it; dry friction does not, even refitted."""
    first, drag = _fit("detent_imbalance", 122.5), _fit("weight_quadratic_drag", 24.6)
    partial = {"weight_viscous": 32.3, "weight_coulomb": 27.0, "detent_torque": 140.0}
    refitted = {"weight_viscous": 24.0, "weight_coulomb": 30.0, "detent_torque": 60.0}
    asked = _patch(monkeypatch, partial)
    monkeypatch.setattr(forms, "refit_first", lambda ev, other, on: _fit(other.effect.id, refitted[on.effect.id]))
    out = forms.pair_rivals(_View(), first, Second(drag, "added", []), candidates(), N)
    assert [(r.fit.effect.id, r.instead_of, r.held) for r in out] == [
        ("weight_viscous", "weight_quadratic_drag", "detent_imbalance")]
    assert out[0].score < out[0].named_score + AMBIGUOUS_DCHI2 and out[0].fit.chi2 == 32.3
    assert sorted(asked) == ["detent_torque", "weight_coulomb", "weight_viscous"]  # the imbalance's: far worse


def _selection(winner: Fit):
    return select([winner], 300.0, N)


def test_a_better_rival_form_of_a_single_effect_takes_its_place_and_a_far_one_is_not_kept():
    named, better = _fit("weight_quadratic_drag", 30.0), _fit("weight_viscous", 25.0)
    rivals = [FormRival("weight_quadratic_drag", better, penalised(better, N), penalised(named, N))]
    sel, second, out = forms.adopt_better(_View(), _selection(named), Second(None, "", []), rivals, N)
    assert sel.winner is better and "weight_viscous, a rival form at its place" in sel.reasons["weight_quadratic_drag"]
    assert out == []  # the drag is 5 worse: beyond the margin, no longer a rival
    close = _fit("weight_quadratic_drag", 26.0)
    _, _, out = forms.adopt_better(_View(), _selection(close), Second(None, "", []), [
        FormRival("weight_quadratic_drag", better, penalised(better, N), penalised(close, N))], N)
    assert [(r.fit.effect.id, r.instead_of) for r in out] == [("weight_quadratic_drag", "weight_viscous")]


def test_a_better_rival_form_of_a_pairs_second_becomes_the_second_with_the_first_refitted_on_it():
    first, drag = _fit("detent_imbalance", 122.5), _fit("weight_quadratic_drag", 24.6)
    viscous, refit = _fit("weight_viscous", 32.3), _fit("detent_imbalance", 20.0)
    ref = 24.6 + 2 * np.log(N)
    rival = FormRival("weight_quadratic_drag", viscous, 20.0 + 2 * np.log(N), ref, "detent_imbalance", refit)
    sel, second, out = forms.adopt_better(_View(), _selection(first), Second(drag, "added", ["x"]), [rival], N)
    assert sel.winner is first and second.fit is viscous and second.final is refit and second.tried == ["x"]
    assert "it replaced weight_quadratic_drag" in second.reason
    assert second.misfit(first) == (20.0, 0.0)
    assert out == []  # the drag is 4.6 worse as a pair


def test_a_worse_rival_form_changes_nothing():
    named, worse = _fit("weight_quadratic_drag", 30.0), _fit("weight_viscous", 31.0)
    rivals = [FormRival("weight_quadratic_drag", worse, penalised(worse, N), penalised(named, N))]
    sel0 = _selection(named)
    sel, _, out = forms.adopt_better(_View(), sel0, Second(None, "", []), rivals, N)
    assert sel is sel0 and out == rivals


def test_the_next_experiment_is_asked_to_tell_the_whole_explanation_from_each_rival_pair(monkeypatch):
    import types

    import mgs_mj.diagnose as diagnose_pkg

    seen = {}
    monkeypatch.setattr(diagnose_pkg, "next_experiment",
                        lambda named, rivals, noise: seen.update(named=named, rivals=rivals, noise=noise) or ["ok"])
    first, drag, viscous, refit = (_fit("detent_imbalance", 120.0), _fit("weight_quadratic_drag", 24.6),
                                   _fit("weight_viscous", 25.0), _fit("detent_imbalance", 24.0))
    refit.best = Evaluation({}, (0.0,), Model(Params.nominal().replace(detent_asym=0.3)), [], [])
    assert refit.best.model != viscous.best.model
    rival = FormRival("weight_quadratic_drag", viscous, 30.0, 29.0, "detent_imbalance", refit)
    ev = types.SimpleNamespace(measured=[types.SimpleNamespace(spec=types.SimpleNamespace(sigma_v=0.02))])
    explained = drag.best
    out = diagnose_pkg._proposals(ev, _selection(first), [rival], explained, lambda msg: None)
    assert out == ["ok"] and seen["named"] == ("weight_quadratic_drag", explained.model)
    assert seen["rivals"] == [("weight_viscous", refit.best.model)] and seen["noise"] == 0.02
