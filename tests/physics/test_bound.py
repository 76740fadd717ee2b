"""The generalized rotational harvester bound (mgs_mj.physics.bound)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mgs_mj.motion import human
from mgs_mj.motion.excitation import BenchExcitation, inertial_torque
from mgs_mj.params import Params
from mgs_mj.physics.bound import damper_power, harvester_bound
from mgs_mj.physics.weight import rest_angle
from mgs_mj.studies.spec import grid
from mgs_mj.studies.sweep import run_sweep


def _reference_power(exc, p: Params, b_e: float, duration: float) -> float:
    """Eq. (3) with b_m + b_e (no Coulomb) by DOP853; P = b_e phid^2 averaged."""
    def rhs(t, y):
        phi, w, _ = y
        A = float(inertial_torque(exc, p, t, phi))
        return [w, (A - (p.b_m_Nms + b_e) * w) / p.J_w, b_e * w * w]

    sol = solve_ivp(rhs, (0, duration), [rest_angle(exc, p), 0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-13)
    return sol.y[2, -1] / duration


def test_viscous_damper_power_matches_solve_ivp():
    p = Params.nominal("viscous")
    exc = BenchExcitation(1.1, 25.0)
    ours = damper_power(exc, p, 4e-5, 10.0)
    ref = _reference_power(exc, p, 4e-5, 10.0)
    assert ours == pytest.approx(ref, rel=3e-3)


def test_hybrid_integration_converges_at_first_order():
    p = Params.nominal("hybrid")
    exc = BenchExcitation(1.25, 18.0)
    P = [damper_power(exc, p, 3e-5, 20.0, dt) for dt in (4e-4, 2e-4, 1e-4)]
    d1, d2 = abs(P[0] - P[1]), abs(P[1] - P[2])
    assert d2 < 0.7 * d1
    assert d2 / P[2] < 2e-3


def test_bound_is_the_best_damper():
    p = Params.nominal("hybrid")
    exc = BenchExcitation(1.25, 25.0)
    b = harvester_bound(exc, p, 20.0)
    assert b.power_W > 0
    for factor in (0.5, 0.8, 0.95, 1.05, 1.25, 2.0):
        assert damper_power(exc, p, b.b_e_Nms * factor, 20.0) <= b.power_W * (1 + 1e-9)
    # a damper-free weight harvests nothing, and eq. (4)'s power is never negative
    assert damper_power(exc, p, 0.0, 20.0) == 0.0


def test_stuck_weight_harvests_nothing_only_with_coulomb():
    exc = BenchExcitation(0.8, 12.5)
    hyb = Params.nominal("hybrid")
    t = np.linspace(0, 10, 20001)
    torque = inertial_torque(exc, hyb, t, rest_angle(exc, hyb))
    assert np.max(np.abs(torque)) < hyb.T_c_Nm  # stiction holds the weight at rest all along
    assert harvester_bound(exc, hyb, 10.0).power_W == 0.0
    assert harvester_bound(exc, Params.nominal("viscous"), 10.0).power_W > 0.0


def test_bound_rejects_bad_input():
    with pytest.raises(ValueError, match="b_e_Nms"):
        damper_power(BenchExcitation(1.0, 10.0), Params.nominal(), -1.0, 1.0)
    with pytest.raises(ValueError, match="duration_s"):
        harvester_bound(BenchExcitation(1.0, 10.0), Params.nominal(), 1e-6)


@pytest.mark.slow
def test_bound_never_below_mgs_power(tmp_path):
    """The whole bench-top grid (48 runs, 40 s) and activity runs: MGS <= bound."""
    bench = grid([BenchExcitation(f, a) for f in (0.8, 0.91, 1.1, 1.25) for a in (12.5, 18.0, 25.0)],
                 (550.0, 1200.0), ("hybrid", "viscous"), duration_s=40.0)
    tables = [human.treadmill(a, s, loc, 40.0) for a in human.TREADMILL_MPH for s in (0, 1) for loc in human.LOCATIONS]
    try:
        tables += human.basicmotions("Walking")[:2] + human.basicmotions("Running")[:2] + human.watch_physio(1)
    except FileNotFoundError:  # the real data packages are optional
        pass
    acts = grid([t.named(label) for label, t in tables], (550.0,), ("hybrid",))
    res = run_sweep(bench + acts, tmp_path, workers=2, progress=False)
    assert len(res.rows) == len(bench) + len(acts)
    assert sum(r["mean_power_W"] > 0 for r in res.rows) > 20
    for r in res.rows:
        assert r["mean_power_W"] <= r["bound_W"], r["excitation"]
        if r["bound_W"] > 0:
            assert 0 <= r["efficiency"] <= 1
        assert math.isfinite(r["bound_b_e_Nms"])
