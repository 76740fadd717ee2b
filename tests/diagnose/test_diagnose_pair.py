"""The joint fit of a pair finds the floor of a narrow diagonal valley that a second fitted with
the first held at its optimum alone cannot reach, and the search uses it to test the second."""

import copy
import math
import types

import numpy as np

from mgs_mj.diagnose import second as second_mod
from mgs_mj.diagnose.compare import GAIN_GRID
from mgs_mj.diagnose.effects import Model
from mgs_mj.diagnose.evaluate import Evaluation, model_request, u_base
from mgs_mj.diagnose.fit import Fit, cross_validate, fit_at
from mgs_mj.diagnose.grammar import by_id
from mgs_mj.diagnose.local import fd_probes
from mgs_mj.diagnose.pair import joint_fit
from mgs_mj.diagnose.priors import prior_penalty
from mgs_mj.params import Params

BASE = Params.nominal()
TORQUE, LOSS = by_id("detent_torque").for_baseline(BASE), by_id("weight_viscous").for_baseline(BASE)
U_T = TORQUE.params[0].to_u(1.05 * BASE.T_D_Nm, BASE)
U_B = LOSS.params[0].to_u(6e-6, BASE)
"""The truth: a detent torque x1.05 and a viscous loss x4 on the weight (fit coordinates)."""


class PairValley:
    """An evaluator stand-in: three recordings whose residuals are a closed-form valley in the two
    effects' fit coordinates, narrow along the torque (width 0.005) and tilted (0.1 of the loss's
    offset); the baseline has the nominal loss, where the torque alone overshoots by 0.13."""

    rows = [0, 1, 2]
    keys = [["a", "b"]] * 3
    measured = [types.SimpleNamespace(spec=types.SimpleNamespace(name=f"rec{i}")) for i in range(3)]

    def __init__(self, base: Params = BASE):
        self.base = base
        self.base_eval = self.one(Model(base), {}, ())

    def _z(self, params: Params) -> np.ndarray:
        x1 = TORQUE.params[0].to_u(params.T_D_Nm, BASE) - U_T
        x2 = LOSS.params[0].to_u(params.b_m_Nms, BASE) - U_B
        return np.tile([(x1 + 0.1 * x2) / 0.005, x2 / 0.5], (GAIN_GRID.size, 1))

    def one(self, model, values, u):
        return Evaluation(dict(values), tuple(u), model, [None] * 3, [self._z(model.params)] * 3)

    def evaluate(self, requests):
        return [self.one(*r) for r in requests]

    def held_out(self, runs):
        return [self._z(m.params) for m, _ in runs]

    def concurrently(self, fn, items):
        return [fn(x) for x in items]

    def rebased(self, on):
        view = copy.copy(self)
        view.base, view.base_eval = on.model.params, on
        return view


def _fit(effect, ev, u) -> Fit:
    at = ev.one(*model_request(effect, ev.base, [u]))
    fit = fit_at(effect, ev, at, [], fd_probes(ev, effect, at), 0)
    cross_validate(fit, ev)
    return fit


def test_the_joint_fit_reaches_the_floor_the_held_second_cannot():
    ev = PairValley()
    u_alone = U_T - 0.1 * (u_base(LOSS, BASE)[0] - U_B)  # the torque's optimum alone: the valley's line
    first = _fit(TORQUE, ev, u_alone)
    view = ev.rebased(first.best)
    held = _fit(LOSS.for_baseline(view.base), view, u_base(LOSS, BASE)[0] + 0.05)
    assert held.chi2 > 0.9 * first.chi2 > 15  # with the torque held, the loss cannot move
    one, two, gain = joint_fit(ev, first, held)
    assert one.chi2 < 1.0 and one.chi2 == two.chi2
    assert math.isclose(two.best.values["b_m_Nms"], 6e-6, rel_tol=0.2)
    assert math.isclose(one.best.values["T_D_Nm"], 1.05 * BASE.T_D_Nm, rel_tol=0.005)
    assert set(one.best.values) == {"T_D_Nm"} and set(two.best.values) == {"b_m_Nms"}
    assert one.best.model is two.best.model  # each part sees the whole pair
    assert gain > 9.0  # the loss validates on held-out recordings, on top of the torque at its joint value
    assert one.prior == 0.0 and math.isclose(two.prior, prior_penalty(two.best.model.params, BASE) - first.prior)


def test_a_second_short_of_the_threshold_held_is_tested_again_jointly(monkeypatch, confirmed_fit):
    first = confirmed_fit("detent_torque", 53.9, T_D_Nm=1.27e-5)
    held = confirmed_fit("weight_viscous", 26.2, b_m_Nms=6.4e-6)
    rival = confirmed_fit("weight_quadratic_drag", 26.5, b_m2_Nms2=1e-9)
    joint = {"weight_viscous": (4.5, 60.0), "weight_quadratic_drag": (26.5, 25.0)}

    def fake_joint(ev, f1, f2):
        chi2, gain = joint[f2.effect.id]
        return (confirmed_fit("detent_torque", chi2, T_D_Nm=1.256e-5), confirmed_fit(f2.effect.id, chi2), gain)

    monkeypatch.setattr(second_mod, "joint_fit", fake_joint)
    ev = types.SimpleNamespace(concurrently=lambda fn, items: [fn(x) for x in items])
    got = second_mod.jointly(ev, first, [held, rival], 25 + math.log(79), 79, [], lambda msg: None)
    assert got is not None and got.joint and got.fit.effect.id == "weight_viscous" and got.final.chi2 == 4.5
    joint["weight_viscous"] = (4.5, 3.0)  # not confirmed on held-out recordings: no pair
    assert second_mod.jointly(ev, first, [held, rival], 25 + math.log(79), 79, [], lambda msg: None) is None
