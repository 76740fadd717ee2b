"""Run directories: written whole or not at all, read back through the one reader."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from mgs_mj.io.reader import read_recording
from mgs_mj.io.recording import RecordingError
from mgs_mj.io.runs import load_run, simulated_imu, to_recording, write_run
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.sim.coupling import TRACE_COLUMNS
from mgs_mj.sim.simulate import run


@pytest.fixture(scope="module")
def short_run():
    return run(BenchExcitation(1.25, 25.0), duration_s=3.0)


def test_write_and_load_round_trip(tmp_path, short_run):
    out = write_run(short_run, tmp_path / "r")
    rec, summary = load_run(out)
    np.testing.assert_allclose(rec.v_load_V, short_run.v_load, rtol=1e-8, atol=1e-12)
    assert summary["n_jumps"] == short_run.n_jumps
    assert rec.to_excitation() == short_run.excitation
    with np.load(out / "trace.npz") as z:
        np.testing.assert_array_equal(z["trace"], short_run.trace)
        np.testing.assert_array_equal(z["jumps"], short_run.jumps)
        assert list(z["columns"]) == list(TRACE_COLUMNS) and float(z["trace_rate_hz"]) == short_run.trace_rate_hz


def test_simulated_imu_is_uniform_from_zero(short_run):
    imu = simulated_imu(short_run)
    assert imu.t_s[0] == 0.0 and np.allclose(np.diff(imu.t_s), 1 / short_run.trace_rate_hz)
    assert abs(np.median(imu.acc[:, 1]) - 9.81) < 3.0  # the arm's f_y: g plus centripetal
    to_recording(short_run)  # a valid Recording


def test_killed_run_never_leaves_a_partial_directory(tmp_path):
    """SIGKILL `mgs-mj bench` at random moments: the run directory is complete or absent."""
    rng = np.random.default_rng(7)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "mgs_mj.cli", "bench", "--duration", "4", "--out", str(out), "--quiet"]
    t_full = None
    outcomes = {"absent": 0, "complete": 0}
    for _ in range(20):
        if out.exists():
            subprocess.run(["rm", "-rf", str(out)], check=True)
        start = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if t_full is None:
            p.wait()
            t_full = time.perf_counter() - start
            subprocess.run(["rm", "-rf", str(out)], check=True)
            p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.3, 1.1) * t_full)
        p.send_signal(signal.SIGKILL)
        p.wait()
        if not out.exists():
            outcomes["absent"] += 1
            continue
        rec = read_recording(out)  # must load, whole
        summary = json.loads((out / "summary.json").read_text())
        assert summary["sim_s"] == 4.0 and rec.duration_s == 4.0
        outcomes["complete"] += 1
        stray = [p for p in tmp_path.iterdir() if p.name != "run"]
        for s in stray:  # leftovers are hidden temp dirs: they load whole or not at all
            assert s.name.startswith(".")
            try:
                assert read_recording(s).duration_s == 4.0
            except RecordingError:
                pass
    assert outcomes["absent"] > 0 and outcomes["complete"] > 0, outcomes


def test_disk_streamed_run_writes_the_same_recording(tmp_path):
    """A DiskSink run (long-run mode) streams voltage.csv and reads back like an in-memory one."""
    from mgs_mj.sim.simulate import DiskSink

    exc = BenchExcitation(1.25, 25.0)
    streamed = run(exc, duration_s=3.0, sink=DiskSink(tmp_path / "sink"))
    assert isinstance(streamed.v_load, np.memmap)
    write_run(streamed, tmp_path / "a")
    write_run(run(exc, duration_s=3.0), tmp_path / "b")
    a, sa = load_run(tmp_path / "a")
    b, sb = load_run(tmp_path / "b")
    assert a.duration_s == b.duration_s == 3.0
    np.testing.assert_array_equal(a.v_load_V, b.v_load_V)
    np.testing.assert_array_equal(a.t_s, b.t_s)
    assert sa["n_jumps"] == sb["n_jumps"]
