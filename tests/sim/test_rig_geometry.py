"""The rig's geometry has one home, Params: the MJCF mount and the inertial load of
eq. (5) both read the arm length from it, and diagnose simulates a recording on the
rig it states (issue 11's wrong-answer bug: a 0.3-m arm used to give 0.5-m power)."""

import math

import pytest

from mgs_mj.diagnose import diagnose
from mgs_mj.io.runs import write_run
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params
from mgs_mj.sim.reference import simulate_reference
from mgs_mj.sim.simulate import run

EXC = BenchExcitation(1.5, 25.0)
DURATION_S = 12.0


@pytest.fixture(scope="module")
def nominal_power() -> float:
    return run(EXC, Params.nominal(), 1200.0, DURATION_S).mean_power_W


@pytest.mark.slow
@pytest.mark.parametrize("arm_m", [0.3, 0.7])
def test_another_arm_length_agrees_with_the_reference_and_diagnose_accepts_it(arm_m, nominal_power, tmp_path):
    p = Params.nominal().replace(arm_length_m=arm_m)
    mj = run(EXC, p, 1200.0, DURATION_S)
    ref = simulate_reference(p, EXC, 1200.0, DURATION_S, rtol=1e-7)
    assert mj.n_jumps == len(ref.jumps) > 0
    assert math.isclose(mj.mean_power_W, ref.mean_power_W, rel_tol=0.01)
    assert mj.audit["closure_rel"] < 0.01
    # the arm length really acts: a longer arm swings the weight harder
    assert abs(mj.mean_power_W - nominal_power) > 0.05 * nominal_power
    assert (mj.mean_power_W > nominal_power) == (arm_m > 0.5)
    # a recording of this rig is simulated on this rig: the baseline reproduces it exactly
    rec_dir = write_run(mj, tmp_path / f"arm-{arm_m}")
    d = diagnose([rec_dir], Params.nominal())
    assert d.verdict == "none", d.explanation
