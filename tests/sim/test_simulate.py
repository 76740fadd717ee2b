"""The testbench end to end: energy audit, convergence, the IMU path, the paper's findings."""

import numpy as np
import pytest

from mgs_mj.io.runs import simulated_imu
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params, ParamsError
from mgs_mj.physics import layout
from mgs_mj.sim.coupling import TR_PHID, TR_T
from mgs_mj.sim.simulate import default_timestep, run

FREQS = (0.8, 0.91, 1.1, 1.25)
AMPS = (12.5, 18.0, 25.0)


@pytest.mark.parametrize("extension", [{"T_cgt_Nm": 1.42e-6}, {"T_cgt_Nm": 5e-6}, {"b_gt2_Nms2": 3e-11},
                                       {"L_coil_H": 0.5}, {"detent_asym": 0.5}, {"b_m2_Nms2": 1e-6},
                                       {"T_r_Nm": 3e-5}])
def test_energy_audit_closes_with_the_model_extensions(extension):
    # the rotor dry friction's smoothed law is a stiff damper at rest: one quiet RK4 step
    # of 5e-4 s across it chattered and the audit was 7 % off at 1.25 Hz / 18 deg / 550 ohm
    res = run(BenchExcitation(1.25, 18.0), Params.nominal().replace(**extension), 550.0, 14.0)
    assert abs(res.audit["closure_rel"]) < 0.01


def test_energy_audit_closes_over_40_s(bench_run_40s):
    a = bench_run_40s.audit
    assert bench_run_40s.n_jumps > 20
    assert a["closure_rel"] < 0.01
    # the two ends of the ratchet agree: the weight's work on it is what the spring got
    assert abs(a["ratchet_J"] - a["spring_in_J"]) < 0.01 * a["spring_in_J"]


@pytest.mark.parametrize("timestep", [1e-3, 5e-4])
def test_audit_books_the_work_mujocos_semi_implicit_step_does(timestep):
    """Forces booked as dt (v0 + v1) / 2 of work: the weight's balance closes at any step, so what
    is left of the closure is the coupling (the weight's work on the ratchet against the spring's
    input). Booked as force x dphi, jogging closed to 3.1 % at 1e-3 s and 1.6 % at 5e-4 s."""
    from mgs_mj.motion.human import treadmill

    _, table = treadmill("jog", 0, "wrist", duration_s=21.0)
    a = run(table, load_ohm=550.0, duration_s=20.0, timestep=timestep).audit
    assert a["spring_in_J"] > 0.05 * a["work_in_J"]
    assert a["closure_rel"] < 1e-3
    assert abs(a["ratchet_J"] - a["spring_in_J"]) < 2e-3 * a["spring_in_J"]


def test_weight_speed_squared_drag_dissipates_its_closed_form_and_converges():
    """The weight's drag b_m2 phid |phid| books its loss as the integral of b_m2 |phid|^3 over
    the run (from the 1-kHz trace, trapezoidal), costs power, and gives the same power and
    jumps under a 4x finer step."""
    c = 5e-7
    p = Params.nominal().replace(b_m2_Nms2=c)
    exc = BenchExcitation(1.5, 25.0)
    res = run(exc, p, 550.0, 12.0)
    w = res.trace[:, TR_PHID]
    loss = np.trapezoid(c * np.abs(w) ** 3, res.trace[:, TR_T])
    assert res.audit["weight_quadratic_J"] == pytest.approx(loss, rel=0.02)
    assert res.audit["weight_quadratic_J"] > 0.1 * res.audit["weight_coulomb_J"]
    assert res.mean_power_W < 0.97 * run(exc, Params.nominal(), 550.0, 12.0).mean_power_W
    fine = run(exc, p, 550.0, 12.0, timestep=res.timestep / 4, rotor_substep=2.5e-5 / 4)
    assert fine.n_jumps == res.n_jumps and fine.mean_power_W == pytest.approx(res.mean_power_W, rel=0.01)


def test_ratchet_friction_is_what_the_weight_loses_to_the_ratchet_beyond_the_spring_and_converges():
    """The ratchet's dry friction T_r while it winds: the weight's work on the ratchet (from
    MuJoCo's constraint torque) exceeds the spring's input by the booked friction loss (T_r times
    the motion beyond the edge); it costs power and the pulse rate, and gives the same power and
    jumps under a 4x finer step."""
    p = Params.nominal().replace(T_r_Nm=3e-5)
    exc = BenchExcitation(1.5, 25.0)
    res = run(exc, p, 550.0, 12.0)
    a = res.audit
    assert a["ratchet_friction_J"] > 0.05 * a["spring_in_J"]
    assert a["ratchet_J"] - a["spring_in_J"] == pytest.approx(a["ratchet_friction_J"], rel=0.03)
    base = run(exc, Params.nominal(), 550.0, 12.0)
    assert res.mean_power_W < 0.95 * base.mean_power_W and res.n_jumps < base.n_jumps
    fine = run(exc, p, 550.0, 12.0, timestep=res.timestep / 4, rotor_substep=2.5e-5 / 4)
    assert fine.n_jumps == res.n_jumps and fine.mean_power_W == pytest.approx(res.mean_power_W, rel=0.01)


@pytest.mark.parametrize("load_ohm", [550.0, 1200.0])
def test_energy_per_jump_on_the_bench_is_about_90_uJ(load_ohm):
    """Section III A: ~90 uJ per spring jump (+-15 %), at 550 and 1200 ohm."""
    r = run(BenchExcitation(1.25, 18.0), load_ohm=load_ohm, duration_s=40.0)
    assert r.n_jumps >= 5
    assert abs(r.mean_jump_energy_J / 90e-6 - 1) < 0.15


@pytest.mark.slow
@pytest.mark.parametrize("freq, amp, load", [(1.1, 25.0, 1200.0), (1.25, 12.5, 1200.0), (1.1, 25.0, 550.0)])
def test_mean_power_converges_under_a_4x_finer_step(freq, amp, load):
    exc = BenchExcitation(freq, amp)
    coarse = run(exc, load_ohm=load, duration_s=40.0)
    fine = run(exc, load_ohm=load, duration_s=40.0, timestep=coarse.timestep / 4, rotor_substep=2.5e-5 / 4)
    assert coarse.n_jumps == fine.n_jumps > 0
    assert abs(coarse.mean_power_W / fine.mean_power_W - 1) < 0.01


def test_imu_path_reproduces_the_bench(bench_run_40s):
    """Replay the arm's own simulated housing IMU through the IMU path (wrist.xml)."""
    imu = simulated_imu(bench_run_40s)
    replay = run(imu, load_ohm=1200.0, duration_s=imu.span_s)
    assert replay.n_jumps == bench_run_40s.n_jumps
    p_bench = bench_run_40s.load_energy_J / bench_run_40s.duration_s
    assert abs(replay.load_energy_J / replay.duration_s / p_bench - 1) < 0.05


def test_same_inputs_give_bit_identical_outputs():
    exc = BenchExcitation(1.25, 25.0)
    a, b = run(exc, duration_s=5.0), run(exc, duration_s=5.0)
    assert np.array_equal(a.v_load, b.v_load) and np.array_equal(a.jumps, b.jumps)
    assert a.audit == b.audit


def test_chunked_and_unchunked_runs_agree():
    """Chunking only changes how the drive table is vectorised (last-bit differences)."""
    exc = BenchExcitation(1.25, 25.0)
    a, b = run(exc, duration_s=12.0, chunk_steps=50_000), run(exc, duration_s=12.0, chunk_steps=777)
    assert a.v_load.size == b.v_load.size == 12 * 20_000 + 1
    np.testing.assert_allclose(a.v_load, b.v_load, atol=1e-6)
    np.testing.assert_allclose(a.jumps, b.jumps, rtol=1e-6)


def test_voltage_is_uniform_20_kHz_from_zero(bench_run_40s):
    r = bench_run_40s
    assert r.voltage_rate_hz == 20_000.0
    assert r.v_load.size == int(round(r.duration_s * r.voltage_rate_hz)) + 1
    assert r.v_load[0] == 0.0
    e_from_v = np.sum(r.v_load**2) / r.load_ohm / r.voltage_rate_hz
    assert abs(e_from_v / r.load_energy_J - 1) < 0.02


@pytest.mark.parametrize("kw, word", [({"load_ohm": 0.0}, "load_ohm"), ({"load_ohm": -5.0}, "load_ohm"),
                                      ({"duration_s": 0.0}, "duration_s"),
                                      ({"duration_s": float("nan")}, "duration_s")])
def test_bad_run_arguments_are_named(kw, word):
    with pytest.raises(ParamsError, match=word):
        run(BenchExcitation(1.1, 25.0), **kw)


@pytest.fixture(scope="module")
def paper_grid():
    """Mean power [W] over the paper's bench grid, 1200 ohm, 40 s, both damping sets."""
    out = {}
    for damping in ("hybrid", "viscous"):
        p = Params.nominal(damping)
        out[damping] = np.array([[run(BenchExcitation(f, a), p, 1200.0, 40.0).mean_power_W for a in AMPS]
                                 for f in FREQS])
    return out


@pytest.mark.slow
def test_no_pulses_at_0_8_hz_with_hybrid_damping(paper_grid):
    assert np.all(paper_grid["hybrid"][0] == 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("damping", ["hybrid", "viscous"])
def test_power_does_not_fall_as_excitation_rises(paper_grid, damping):
    g = paper_grid[damping]
    assert np.all(np.diff(g, axis=0) >= 0), g  # frequency up
    assert np.all(np.diff(g, axis=1) >= 0), g  # amplitude up
    assert g[-1, -1] > 0


@pytest.mark.slow
def test_viscous_only_gives_more_where_hybrid_gives_little(paper_grid):
    """Fig. 9: the Coulomb term holds the weight at weak excitation; viscous-only
    over-predicts there."""
    h, v = paper_grid["hybrid"], paper_grid["viscous"]
    weak = (h < 0.25 * h.max()) & (v > 0)
    assert weak.sum() >= 2
    assert np.all(v[weak] > h[weak]), (h, v)


@pytest.mark.slow
def test_extended_jumps_need_more_than_the_bench_grid():
    """Fig. 7's extended jumps: none on the paper's most vigorous bench setting (the
    weight rewinds only ~1/6 of the break-away energy during a release), but they
    appear and are counted once the arm swings harder."""
    mild = run(BenchExcitation(1.25, 25.0), duration_s=20.0)
    hard = run(BenchExcitation(2.0, 35.0), duration_s=20.0)
    assert mild.n_jumps > 5 and mild.jumps[:, layout.J_EXT].sum() == 0
    assert hard.jumps[:, layout.J_EXT].sum() >= hard.n_jumps // 2 > 0
    # an extended jump lasts as long or longer and delivers more than a plain one
    assert hard.jumps[hard.jumps[:, layout.J_EXT] == 1, layout.J_E].mean() > mild.jumps[:, layout.J_E].mean()


@pytest.mark.slow
def test_agrees_with_the_reference_integrator(bench_run_40s):
    """Against scipy solve_ivp with restarts at every event (mgs_mj.sim.reference), at
    1.25 Hz / 25 deg / 1200 ohm over 40 s: power within 3 %, jump energy within 2 %."""
    from mgs_mj.sim.reference import simulate_reference

    ref = simulate_reference(Params.nominal(), BenchExcitation(1.25, 25.0), 1200.0, 40.0)
    assert abs(bench_run_40s.mean_power_W / ref.mean_power_W - 1) < 0.03
    assert abs(bench_run_40s.mean_jump_energy_J / ref.mean_jump_energy_J - 1) < 0.02


@pytest.mark.slow
def test_same_whole_jumps_as_the_reference_at_weak_excitation():
    """1.25 Hz / 12.5 deg: power comes in a few whole jumps, so friction creep or a
    soft stiction model would show as an extra or a missing jump."""
    from mgs_mj.sim.reference import simulate_reference

    exc = BenchExcitation(1.25, 12.5)
    ref = simulate_reference(Params.nominal(), exc, 1200.0, 40.0)
    ours = run(exc, load_ohm=1200.0, duration_s=40.0)
    assert ours.n_jumps == len(ref.jumps) > 0
    # and each within one drive period of the reference's (a release may fall on the
    # neighbouring stroke: break-away is a threshold crossing)
    np.testing.assert_allclose(ours.jumps[:, layout.J_T0], [j[0] for j in ref.jumps], atol=1 / 1.25)


def test_a_load_controller_in_the_loop():
    from mgs_mj.params import ParamsError

    exc = BenchExcitation(1.25, 25.0)
    fixed = run(exc, load_ohm=1200.0, duration_s=8.0, chunk_steps=round(0.05 / default_timestep(exc)))  # 0.05-s chunks
    held = run(exc, load_ohm=1200.0, duration_s=8.0, load_control=lambda t, e, n: 1200.0)
    np.testing.assert_array_equal(held.v_load, fixed.v_load)  # holding the load changes nothing

    def switch(t, e, n):
        return 1200.0 if t < 4.0 else 550.0

    both = run(exc, load_ohm=1200.0, duration_s=8.0, load_control=switch)
    assert both.audit["closure_rel"] < 0.01  # eq. (14)'s R_l may change between steps: the audit still closes
    low = run(exc, load_ohm=550.0, duration_s=8.0)
    half = int(4.0 * both.voltage_rate_hz)
    np.testing.assert_array_equal(both.v_load[:half], fixed.v_load[:half])
    assert not np.array_equal(both.v_load[half + 4000:], fixed.v_load[half + 4000:])
    assert both.mean_power_W != low.mean_power_W != fixed.mean_power_W
    with pytest.raises(ParamsError, match="load controller"):
        run(exc, load_ohm=1200.0, duration_s=1.0, load_control=lambda t, e, n: -5.0)


def test_steady_state_power_discards_the_first_winding(bench_run_40s):
    """Steady state (docs/model.md): the load energy after the first completed jump over the time
    after it. The first winding from a relaxed spring delivers nothing, so the steady power
    exceeds the from-rest mean; after the first jump nearly all load energy comes in jumps."""
    r = bench_run_40s
    j = r.jumps
    assert r.n_jumps >= 5 and r.steady_from_s == j.end_s[0]
    assert r.steady_power_W > r.mean_power_W
    from_jumps = j.energy_J[1:].sum() / (r.duration_s - j.end_s[0])
    assert r.steady_power_W == pytest.approx(from_jumps, rel=0.02)
    s = r.summary()
    assert s["steady_power_W"] == r.steady_power_W and s["steady_from_s"] == r.steady_from_s


def test_steady_state_power_is_undefined_without_a_jump():
    r = run(BenchExcitation(0.8, 12.5), load_ohm=1200.0, duration_s=2.0)
    assert r.n_jumps == 0
    assert np.isnan(r.steady_power_W) and np.isnan(r.steady_from_s)
