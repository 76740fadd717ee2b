"""The friction of a step in which the weight turns (physics.step.reversal_kick, applied by the
hook after each mj_step; its closed-form cases: tests/physics/test_mechanism_step.py): MuJoCo's
implicit friction takes the end rate's sign for the whole step, a first-order loss at every
reversal, which the jogging run (a reversal every stride) shows as a step-dependent mean power."""

import statistics

import pytest

from mgs_mj.motion.human import treadmill
from mgs_mj.params import Params
from mgs_mj.sim.simulate import run

DT = 1e-3  # the IMU step [s]


def test_jogging_power_converges_under_a_4x_finer_step():
    """Subject 0's synthetic jog (wrist, 550 ohm, 30 s): the mean power at the IMU step (over
    three steps a tenth of a percent apart, as a jump at a release threshold is a coin toss)
    within 0.5 % of the 4x finer step's (measured: -0.11 %; without the rule -1.29 %)."""
    _, table = treadmill("jog", 0, "wrist", duration_s=30.0)
    p = Params.nominal()
    coarse = statistics.mean(run(table, p, 550.0, 30.0, timestep=DT * (1 + e)).mean_power_W for e in (0, 1e-3, -1e-3))
    fine = run(table, p, 550.0, 30.0, timestep=DT / 4, rotor_substep=5e-5 / 4).mean_power_W
    assert coarse == pytest.approx(fine, rel=5e-3)
