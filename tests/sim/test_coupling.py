"""The MuJoCo coupling: the weight feels exactly the inertial load of docs/model.md."""

import mujoco
import numpy as np

from mgs_mj.motion.excitation import BenchExcitation, ImuTable, inertial_torque
from mgs_mj.params import Params
from mgs_mj.physics.weight import rest_angle
from mgs_mj.sim import coupling as pl
from mgs_mj.sim import model as mdl
from mgs_mj.sim.loop import Coupled, fill_bench_excitation
from mgs_mj.sim.simulate import run
from mgs_mj.sim.sinks import MemorySink


def _check_inertial_load(exc, p, duration, at=0.0):
    """With no losses and the spring never engaged, J phidd = A(t, phi) (eq. (5)), the drive
    taken ``at`` steps into each step (an IMU table's force is held at its mid-step value)."""
    # lossless: the audit's work in nets to ~0, so its relative bound means nothing here
    r = run(exc, p, duration_s=duration, trace_rate_hz=1 / r_dt(), timestep=r_dt(), audit_bound=float("inf"))
    tr = r.trace
    t, phi, phid = tr[:, pl.TR_T], tr[:, pl.TR_PHI], tr[:, pl.TR_PHID]
    # semi-implicit Euler: phid[k+1] = phid[k] + dt * phidd(t_k, phi_k)
    phidd = np.diff(phid) / np.diff(t)
    A = inertial_torque(exc, p, t[:-1] + at * r_dt(), phi[:-1])
    assert np.ptp(phi) > 0.5  # the weight really swings
    # to the armature coupling (weight reaction / 100 kg m^2 armature): ~1e-5 of the load
    np.testing.assert_allclose(p.J_w * phidd, A, atol=5e-5 * np.max(np.abs(A)))


def r_dt():
    return 5e-4


def test_bench_weight_feels_model_notes_inertial_load():
    p = Params.nominal().replace(T_c_Nm=0.0, b_m_Nms=0.0, deadband_deg=359.0)
    _check_inertial_load(BenchExcitation(1.25, 25.0), p, 3.0)


def test_imu_weight_feels_model_notes_inertial_load():
    t = np.linspace(0, 3, 601)
    acc = np.stack([3 * np.sin(7 * t), 9.81 + 2 * np.cos(5 * t), 0 * t], axis=1)
    gyro = np.stack([0 * t, 0 * t, 2 * np.sin(4 * t)], axis=1)
    p = Params.nominal().replace(T_c_Nm=0.0, b_m_Nms=0.0, deadband_deg=359.0)
    _check_inertial_load(ImuTable(t, acc, gyro), p, 2.9, at=0.5)


def test_skipping_the_steps_of_a_stuck_weight_changes_nothing_but_the_work_done():
    """A stuck weight's step is known without MuJoCo (the drive is prescribed): skipping
    those steps, traced ones too (the default 1-kHz trace traces every step), gives the same
    weight motion, drive angle, jumps and power as stepping them all."""
    exc, p = BenchExcitation(1.1, 25.0), Params.nominal()
    kw = dict(load_ohm=550.0, duration_s=20.0)
    every, skipped = run(exc, p, skip_stuck=False, **kw), run(exc, p, skip_stuck=True, **kw)
    assert every.steps_skipped == 0 and skipped.steps_skipped > 0.2 * int(20.0 / skipped.timestep)
    assert skipped.n_jumps == every.n_jumps >= 2
    np.testing.assert_allclose(skipped.jumps.start_s, every.jumps.start_s, atol=2 * skipped.timestep)
    assert abs(skipped.mean_power_W / every.mean_power_W - 1) < 1e-3
    np.testing.assert_allclose(skipped.trace[:, pl.TR_PHI], every.trace[:, pl.TR_PHI], atol=1e-6)
    np.testing.assert_allclose(skipped.trace[:, pl.TR_DRIVE], every.trace[:, pl.TR_DRIVE], atol=1e-9)


def test_the_traces_imu_columns_are_what_mujocos_sensors_on_the_housing_read():
    """The trace takes the housing accelerometer and gyro from the drive table (the step's
    specific force and rate, eq. (5)) instead of MuJoCo's sensor stage: stepped one step at a
    time with the MJCF's sensors on, they agree to the armature feed-forward's residual."""
    exc, p, dt, n = BenchExcitation(1.25, 25.0), Params.nominal(), 1e-3, 400
    m = mdl.load_model("benchtop", p, dt)
    d = mujoco.MjData(m)
    rig = Coupled(m, d, p, (mdl.ARM_JOINT,), load_ohm=1200.0, timestep=dt, rotor_substep=5e-5, tr_every=1,
                  chunk_steps=1, skip_stuck=False, sensor_every=1)
    rig.place_weight(rest_angle(exc, p))
    sink, read = MemorySink(), []
    for k in range(n):
        rig.table[0] = rig.table[1] if k else 0.0
        row = rig.rows(1)
        row[:, :3] = np.array(exc.arm(k * dt)).T
        fill_bench_excitation(row, p)
        rig.steps(1, k > 0, k == n - 1)
        rig.drain(sink)
        read.append(d.sensordata[[*range(rig.sensor_adr[0], rig.sensor_adr[0] + 3),
                                  *range(rig.sensor_adr[1], rig.sensor_adr[1] + 3)]].copy())
    imu = sink.arrays()[1][1:, pl.TR_ACC:pl.TR_ACC + 6]  # row k + 1: the step of row k just ended
    mujoco_read = np.array(read)
    assert np.ptp(mujoco_read[:, 0]) > 5 and np.ptp(mujoco_read[:, 5]) > 5  # the arm really swings
    np.testing.assert_allclose(imu, mujoco_read, rtol=0, atol=1e-4)  # of ~10 m/s^2, ~10 rad/s


def test_a_weight_with_nothing_to_hold_it_is_never_skipped():
    """No Coulomb friction and no ratchet within reach: the weight passes through rest
    (phid = 0) but nothing holds it there, so every step goes through MuJoCo."""
    p = Params.nominal().replace(T_c_Nm=0.0, deadband_deg=359.0)
    r = run(BenchExcitation(1.1, 25.0), p, load_ohm=550.0, duration_s=5.0, trace_rate_hz=10.0)
    assert np.ptp(r.trace[:, pl.TR_PHI]) > 0.5 and r.steps_skipped == 0
