"""The friction of a step in which the weight turns (physics.step.reversal_kick, applied by the
hook after each mj_step): MuJoCo's implicit friction takes the end rate's sign for the whole
step, a first-order loss at every reversal, which the jogging run (a reversal every stride)
shows as a step-dependent mean power."""

import statistics

import pytest

from mgs_mj.motion.human import treadmill
from mgs_mj.params import Params
from mgs_mj.physics.step import reversal_kick
from mgs_mj.sim.simulate import run

J, FL, DT = 4.34e-7, 7.5e-5, 1e-3  # the nominal weight's inertia about its hinge, T_c, the IMU step


def test_a_stop_and_a_start_from_rest_stay_mujocos():
    # a slow weight the smooth torque cannot turn: MuJoCo stopped it (v1 = 0, |f_c| < fl)
    assert reversal_kick(0.01, 0.0, -J * 0.01 / DT, FL, J, 0.0, DT) == (0.0, -J * 0.01 / DT)
    assert reversal_kick(0.0, 0.3, -FL, FL, J, 0.0, DT) == (0.3, -FL)  # from rest: nothing turned


def test_a_weight_that_turns_late_in_the_step_keeps_the_old_directions_friction():
    """v0 = 0.05 rad/s under a smooth torque of -3 T_c: with the old direction's friction (-T_c)
    the rate change over the step is -4 T_c dt / J = -0.69 rad/s, so the rate at the step's start
    time, v0 + dv1 / 2, is already negative: the new direction's friction (+T_c) stands, as MuJoCo
    applied it. At v0 = 0.5 rad/s the weight has not turned by then: the old direction's friction
    acts over the whole step, the end rate 2 T_c dt / J lower than MuJoCo's."""
    tau = -3 * FL
    for v0, switched in ((0.05, True), (0.5, False)):
        v1 = v0 + DT * (tau + FL) / J  # MuJoCo: the end rate is negative, friction +T_c
        v, f = reversal_kick(v0, v1, FL, FL, J, 0.0, DT)
        assert f == (FL if switched else -FL)
        assert v == pytest.approx(v1 if switched else v1 - 2 * FL * DT / J, rel=1e-12)


def test_jogging_power_converges_under_a_4x_finer_step():
    """Subject 0's synthetic jog (wrist, 550 ohm, 30 s): the mean power at the IMU step (over
    three steps a tenth of a percent apart, as a jump at a release threshold is a coin toss)
    within 0.5 % of the 4x finer step's (measured: -0.11 %; without the rule -1.29 %)."""
    _, table = treadmill("jog", 0, "wrist", duration_s=30.0)
    p = Params.nominal()
    coarse = statistics.mean(run(table, p, 550.0, 30.0, timestep=DT * (1 + e)).mean_power_W for e in (0, 1e-3, -1e-3))
    fine = run(table, p, 550.0, 30.0, timestep=DT / 4, rotor_substep=5e-5 / 4).mean_power_W
    assert coarse == pytest.approx(fine, rel=5e-3)
