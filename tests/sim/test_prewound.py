"""A run that starts with the spring pre-wound (``run(..., spring_twist0_rad=...)``): the audit
books the stored start energy, and a spring wound near break-away releases under a drive that
from rest takes minutes to wind it."""

import math

import numpy as np
import pytest

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params
from mgs_mj.studies.lab import release_energies, steady_twists

WEAK = BenchExcitation(0.91, 25.0)  # from rest the first release comes after ~7 min (docs/model.md 18)


def _breakaway(p: Params) -> float:
    return p.T_D_Nm / (p.eta2 * p.k_Nm_per_rad)


@pytest.fixture(scope="module")
def weak_runs():
    from mgs_mj.sim.simulate import run

    p = Params.nominal()
    return p, run(WEAK, p, 1200.0, 20.0), run(WEAK, p, 1200.0, 20.0, spring_twist0_rad=0.97 * _breakaway(p))


def test_audit_closes_with_the_pre_wound_spring_booked_as_stored_at_the_start(weak_runs):
    p, _, r = weak_runs
    a = r.audit
    tw = 0.97 * _breakaway(p)
    assert a["stored_start_J"] == pytest.approx(0.5 * p.k_Nm_per_rad * tw * tw, rel=1e-12)
    assert a["stored_start_J"] > 0.2 * a["work_in_J"]  # left out of the balance, closure_rel would be > 0.2
    assert a["closure_rel"] < 0.01
    assert r.spring_twist0_rad == tw and r.summary()["spring_twist0_rad"] == tw


def test_spring_wound_near_break_away_releases_early_under_a_drive_that_from_rest_gives_none(weak_runs):
    """0.91 Hz / 25 deg, 1200 ohm: from rest no pulse in 20 s; pre-wound to 97 % of break-away the
    spring releases within seconds, and that release gives about a normal release's energy."""
    p, rest, pre = weak_runs
    assert rest.n_jumps == 0 and rest.mean_power_W < 1e-8
    assert pre.n_jumps >= 1 and pre.jumps.start_s[0] < 5.0
    single = release_energies(p, 1200.0).mean()
    assert pre.jumps.energy_J[0] == pytest.approx(single, rel=0.15)


def test_residual_twist_lies_between_relaxed_and_break_away():
    """The steady state's bounds: a release leaves the spring partly wound (residual > 0), well
    short of break-away, and break-away is T_D / (eta2 k)."""
    p = Params.nominal()
    lo, hi = steady_twists(p)
    assert hi == pytest.approx(_breakaway(p))
    assert 0.0 < lo < 0.5 * hi


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf"), -math.inf])
def test_bad_start_twist_is_named(bad):
    from mgs_mj.sim.simulate import run

    with pytest.raises(ValueError, match="spring_twist0_rad"):
        run(WEAK, Params.nominal(), 1200.0, 1.0, spring_twist0_rad=bad)


def test_zero_twist_is_the_relaxed_start():
    from mgs_mj.sim.simulate import run

    a = run(BenchExcitation(1.25, 25.0), duration_s=3.0)
    b = run(BenchExcitation(1.25, 25.0), duration_s=3.0, spring_twist0_rad=0.0)
    np.testing.assert_array_equal(a.v_load, b.v_load)
    assert a.audit == b.audit and a.audit["stored_start_J"] == 0.0
