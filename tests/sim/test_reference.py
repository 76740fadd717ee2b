"""Checks of the scipy reference integrator (mgs_mj.sim.reference), the accuracy oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params
from mgs_mj.sim.reference import ReferenceSolverError, simulate_reference
from mgs_mj.sim.simulate import run

G = 9.81


class ConstantLoad:
    """A housing at rest in a constant specific force, optionally spinning up at a constant rate."""

    def __init__(self, fx: float = 0.0, fy: float = G, wd_z: float = 0.0):
        self.f = (fx, fy, 0.0, wd_z)

    def inertial(self, t, rig=None):
        return self.f


class Generic:
    """Hides a BenchExcitation behind a plain object (forces the generic inertial path)."""

    def __init__(self, exc):
        self.exc = exc

    def inertial(self, t, rig):
        return self.exc.inertial(t, rig)


@pytest.fixture(scope="module")
def hybrid() -> Params:
    return Params.nominal("hybrid")


@pytest.fixture(scope="module")
def bench_1200(hybrid):
    return simulate_reference(hybrid, BenchExcitation(1.25, 25.0), 1200.0, 6.0, rtol=1e-8)


def _release_twist(p: Params) -> tuple[float, float]:
    """(beta0, alpha0): a rotor at the top of its detent torque, the spring just past breakaway."""
    a0 = math.pi / (4 * p.pole_pairs)
    tw0 = p.T_D_Nm / (p.eta2 * p.k_Nm_per_rad) * (1 + 1e-4)
    return tw0 + p.eta2 * a0, a0


# ---- energy audit and convergence ------------------------------------------------------
def test_energy_audit_closes_on_bench(bench_1200):
    a = bench_1200.audit
    assert a["closure_rel"] < 1e-5
    assert len(bench_1200.jumps) >= 3
    for key in ("load_J", "coil_J", "weight_viscous_J", "weight_coulomb_J", "rotor_viscous_J"):
        assert a[key] > 0, key
    # coil and load carry the same current
    assert a["coil_J"] / a["load_J"] == pytest.approx(320.0 / 1200.0, rel=1e-9)
    assert bench_1200.load_energy_J == pytest.approx(a["load_J"])
    assert bench_1200.mean_power_W == pytest.approx(a["load_J"] / 6.0)


def test_halving_rtol_converges(hybrid, bench_1200):
    fine = simulate_reference(hybrid, BenchExcitation(1.25, 25.0), 1200.0, 6.0, rtol=5e-9)
    assert len(fine.jumps) == len(bench_1200.jumps)
    assert abs(fine.load_energy_J / bench_1200.load_energy_J - 1) < 2e-3
    for (t1, e1), (t2, e2) in zip(bench_1200.jumps, fine.jumps, strict=True):
        assert abs(t1 - t2) < 1e-5
        assert abs(e1 / e2 - 1) < 2e-3


def test_stiff_method_agrees(hybrid, bench_1200):
    """An implicit method (Radau) gives the same answer: the explicit default is converged."""
    r = simulate_reference(hybrid, BenchExcitation(1.25, 25.0), 1200.0, 2.0, rtol=1e-9, method="Radau")
    d = simulate_reference(hybrid, BenchExcitation(1.25, 25.0), 1200.0, 2.0, rtol=1e-8)
    assert len(r.jumps) == len(d.jumps) == 1
    assert abs(r.load_energy_J / d.load_energy_J - 1) < 1e-4


def test_generic_excitation_path_matches_closed_form(hybrid):
    exc = BenchExcitation(1.25, 25.0)
    a = simulate_reference(hybrid, exc, 550.0, 2.0)
    b = simulate_reference(hybrid, Generic(exc), 550.0, 2.0)
    assert a.jumps and len(a.jumps) == len(b.jumps)
    assert abs(a.load_energy_J / b.load_energy_J - 1) < 1e-9


def test_trace_and_invariants(hybrid):
    p = hybrid
    r = simulate_reference(p, BenchExcitation(1.25, 25.0), 1200.0, 2.0, trace_dt=2e-5)
    tr = r.trace
    assert tr["t"][0] == 0.0 and tr["t"][-1] == pytest.approx(2.0)
    assert np.all(np.diff(tr["t"]) > 0)
    assert np.all(np.diff(tr["beta"]) >= -1e-12)           # beta never decreases
    assert tr["phi"][0] == pytest.approx(-math.pi / 2)       # starts hanging at rest
    assert tr["load_J"][-1] == pytest.approx(r.load_energy_J, rel=1e-12)
    # load voltage from the trace integrates to the load energy
    e = np.trapezoid(tr["v_load"] ** 2 / 1200.0, tr["t"])
    assert e == pytest.approx(r.load_energy_J, rel=1e-2)
    assert tr["tau_s"] == pytest.approx(p.k_Nm_per_rad * (tr["beta"] - p.eta2 * tr["alpha"]), abs=1e-12)


def test_restart_guard_raises(hybrid):
    with pytest.raises(ReferenceSolverError, match="restarts"):
        simulate_reference(hybrid, BenchExcitation(1.25, 25.0), 1200.0, 2.0, max_events=5)


@pytest.mark.slow
def test_a_speed_maximum_touching_the_jump_threshold_does_not_chatter(hybrid):
    # 1.5 Hz / 18 deg / 550 ohm reaches, at t = 19.347 s, a rotor-speed maximum within 1e-12 of
    # JUMP_END_SPEED_RAD_S; without the re-arm margin every restart found the same pair of
    # threshold crossings again and the run stopped with "chattering".
    ref = simulate_reference(hybrid, BenchExcitation(1.5, 18.0), 550.0, 20.0, rtol=1e-7)
    assert abs(ref.audit["closure_rel"]) < 1e-5
    mj = run(BenchExcitation(1.5, 18.0), hybrid, 550.0, 20.0)
    assert len(ref.jumps) == len(mj.jumps)
    assert ref.mean_power_W == pytest.approx(mj.mean_power_W, rel=0.01)


# ---- stiction --------------------------------------------------------------------------
@pytest.mark.slow
def test_low_drive_never_jumps(hybrid):
    r = simulate_reference(hybrid, BenchExcitation(0.8, 12.5), 1200.0, 20.0)
    assert r.jumps == []
    assert r.stats["incomplete_jump"] is None
    assert r.audit["closure_rel"] < 1e-5


@pytest.mark.parametrize("tilt_deg", [5.0, 15.0, -15.0])
def test_weight_within_stiction_never_moves(hybrid, tilt_deg):
    """Hanging off its equilibrium with |A| = m L g sin(tilt) <= T_c the weight stays put."""
    p = hybrid
    assert p.m_kg * p.L_m * G * math.sin(math.radians(abs(tilt_deg))) <= p.T_c_Nm
    phi0 = math.radians(-90.0 + tilt_deg)
    r = simulate_reference(p, ConstantLoad(), 1200.0, 2.0, phi0=phi0, trace_dt=0.01)
    assert np.all(r.trace["phi"] == phi0)
    assert r.audit["work_in_J"] == 0.0 and r.load_energy_J == 0.0
    assert r.stats["final_mode"] == "stuck"


def test_weight_beyond_stiction_slides_and_sticks(hybrid):
    p = hybrid
    phi0 = math.radians(-90.0 + 30.0)
    r = simulate_reference(p, ConstantLoad(), 1200.0, 3.0, phi0=phi0, trace_dt=1e-3)
    tr = r.trace
    assert tr["phi"][-1] < phi0 - math.radians(5.0)       # slid back across the window, wound the spring
    assert tr["beta"][-1] > 0
    assert r.stats["restarts"]["stop"] >= 1
    assert r.stats["final_mode"] in ("stuck", "held-")
    # at rest, the torque balance of the final mode holds
    A = -p.m_kg * p.L_m * G * math.cos(tr["phi"][-1])
    if r.stats["final_mode"] == "stuck":
        assert abs(A) <= p.T_c_Nm
    else:
        assert -p.T_c_Nm - tr["tau_s"][-1] / p.eta1 <= A <= p.T_c_Nm
    assert r.audit["closure_rel"] < 1e-6


def test_extension_parameters_rejected(hybrid):
    with pytest.raises(ValueError, match="extension"):
        simulate_reference(hybrid.replace(L_coil_H=1e-3), BenchExcitation(1.25, 25.0), 1200.0, 1.0)


def test_free_slide_closed_form(hybrid):
    """Constant spin-up of the housing: A = -J wd_z constant, so inside the window
    phid = v (1 - exp(-t / tau)), v = (A - T_c) / b_m, tau = J / b_m, until the + edge."""
    p = hybrid
    J, b, Tc, D = p.J_w, p.b_m_Nms, p.T_c_Nm, p.deadband_rad
    A = 3 * Tc
    r = simulate_reference(p, ConstantLoad(0.0, 0.0, -A / J), 1200.0, 0.2, phi0=0.0, trace_dt=2e-4)
    v, tau = (A - Tc) / b, J / b
    t = r.trace["t"]
    phi_exact = v * (t - tau * (1 - np.exp(-t / tau)))
    inside = phi_exact < 0.5 * D - 1e-3
    assert inside.sum() > 20
    assert np.max(np.abs(r.trace["phi"][inside] - phi_exact[inside])) < 1e-8
    # beyond the edge the spring is wound: beta = (phi - D/2) / eta1 while engaged
    eng = r.trace["mode"] == 2
    assert eng.any()
    assert r.trace["beta"][eng] == pytest.approx((r.trace["phi"][eng] - 0.5 * D) / p.eta1, abs=1e-9)


def test_stuck_weight_does_not_move_under_constant_spin(hybrid):
    p = hybrid
    A = 0.9 * p.T_c_Nm
    r = simulate_reference(p, ConstantLoad(0.0, 0.0, -A / p.J_w), 1200.0, 1.0, phi0=0.0)
    assert r.stats["final_mode"] == "stuck" and r.audit["work_in_J"] == 0.0


# ---- the rotor alone -------------------------------------------------------------------
@pytest.mark.parametrize("load_ohm, nominal_uJ", [(550.0, 83.5), (1200.0, 96.5)])
def test_release_from_wound_spring(hybrid, load_ohm, nominal_uJ):
    """The weight held still (no inertial load), the spring just past breakaway: one jump,
    its bookkeeping closes, and it delivers the calibration energy of nominal-params.json."""
    beta0, alpha0 = _release_twist(hybrid)
    r = simulate_reference(hybrid, ConstantLoad(), load_ohm, 0.5, beta0=beta0, alpha0=alpha0)
    a = r.audit
    assert a["work_in_J"] == 0.0
    assert len(r.jumps) == 1 and r.stats["incomplete_jump"] is None
    released = -a["stored_change_J"]
    assert released > 0.9 * 0.5 * hybrid.k_Nm_per_rad * (beta0 - hybrid.eta2 * alpha0) ** 2
    assert abs(released - (a["load_J"] + a["coil_J"] + a["rotor_viscous_J"])) < 1e-6 * released
    assert a["closure_rel"] < 1e-6
    assert a["weight_viscous_J"] == a["weight_coulomb_J"] == 0.0
    assert r.jumps[0][1] == pytest.approx(a["load_J"], rel=1e-3)
    assert r.jumps[0][1] == pytest.approx(nominal_uJ * 1e-6, rel=0.03)


def test_lossless_rotor_conserves_energy(hybrid):
    p = hybrid.replace(b_gt_Nms=0.0)
    beta0 = 7.0
    e0 = 0.5 * p.k_Nm_per_rad * beta0**2
    r = simulate_reference(p, ConstantLoad(), 1e15, 0.010, rtol=1e-9, beta0=beta0, trace_dt=1e-4)
    assert np.max(np.abs(r.trace["alphad"])) > 100          # it really spins
    assert abs(r.audit["stored_change_J"]) < 1e-8 * e0
    assert r.audit["closure_rel"] < 1e-8
    assert r.audit["load_J"] + r.audit["coil_J"] < 1e-10 * e0


# ---- the calibration target on the bench -------------------------------------------------
@pytest.mark.parametrize("load_ohm, nominal_uJ", [(550.0, 83.5), (1200.0, 96.5)])
def test_bench_jump_energy(hybrid, load_ohm, nominal_uJ):
    """About 90 uJ per jump at 1.25 Hz / 25 deg: within 15 % of nominal-params.json's value
    for that load. (On the bench the weight keeps winding during a release, so a jump
    carries some 10 % more than the pure release of the calibration.)"""
    r = simulate_reference(hybrid, BenchExcitation(1.25, 25.0), load_ohm, 8.0)
    assert len(r.jumps) >= 5
    assert r.mean_jump_energy_J == pytest.approx(nominal_uJ * 1e-6, rel=0.15)
    assert r.mean_jump_energy_J == pytest.approx(90e-6, rel=0.20)
    assert r.audit["closure_rel"] < 1e-5
