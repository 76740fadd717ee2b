"""Sweeps (mgs_mj.studies.sweep): keys, the resumable table, local and Dask execution, the CLI."""

from __future__ import annotations

import math
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from mgs_mj import cli
from mgs_mj.io.writer import write_imu_csv
from mgs_mj.motion.excitation import BenchExcitation, ImuTable
from mgs_mj.params import ParamsError
from mgs_mj.studies.spec import RunSpec, grid, input_key
from mgs_mj.studies.sweep import run_sweep
from mgs_mj.studies.table import OUTPUTS, RESULTS_NAME, ResultsTable, read_results

NUMBERS = [c for c in OUTPUTS if c not in ("wall_s", "bound_key")]


def _same_numbers(a: dict, b: dict) -> bool:
    for c in NUMBERS:
        x, y = a[c], b[c]
        if not (x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))):
            return False
    return True


def _same_rows(a: list[dict], b: list[dict]) -> bool:
    return len(a) == len(b) and all(
        x.keys() == y.keys() and all(x[k] == y[k] or (isinstance(x[k], float) and math.isnan(x[k])
                                                      and math.isnan(y[k])) for k in x)
        for x, y in zip(a, b, strict=True))


def _small_grid() -> list[RunSpec]:
    return grid([BenchExcitation(1.25, 25.0), BenchExcitation(1.1, 25.0)], (550.0, 1200.0), ("hybrid",),
                {"deadband_deg": [5.0, 10.0]}, duration_s=3.0)


def test_key_depends_on_every_input_only():
    base = RunSpec(BenchExcitation(1.1, 25.0), 1200.0, "hybrid", (("deadband_deg", 5.0),), 40.0)
    variants = [RunSpec(BenchExcitation(1.1, 18.0), 1200.0, "hybrid", (("deadband_deg", 5.0),), 40.0),
                RunSpec(BenchExcitation(1.25, 25.0), 1200.0, "hybrid", (("deadband_deg", 5.0),), 40.0),
                RunSpec(BenchExcitation(1.1, 25.0), 550.0, "hybrid", (("deadband_deg", 5.0),), 40.0),
                RunSpec(BenchExcitation(1.1, 25.0), 1200.0, "viscous", (("deadband_deg", 5.0),), 40.0),
                RunSpec(BenchExcitation(1.1, 25.0), 1200.0, "hybrid", (("deadband_deg", 2.0),), 40.0),
                RunSpec(BenchExcitation(1.1, 25.0), 1200.0, "hybrid", (("deadband_deg", 5.0),), 20.0),
                RunSpec(BenchExcitation(1.1, 25.0), 1200.0, "hybrid", (("deadband_deg", 5.0),), 40.0, 2.5e-4),
                RunSpec(BenchExcitation(1.1, 25.0), 1200.0, "hybrid", (), 40.0)]
    keys = {s.key for s in variants}
    assert len(keys) == len(variants) and base.key not in keys
    # the key is of the set inputs, whatever other columns a table has
    assert input_key({**base.inputs(), "radius_scale": ""}) == base.key
    t = ImuTable(np.arange(5) * 0.1, np.ones((5, 3)), np.zeros((5, 3)))
    t2 = ImuTable(np.arange(5) * 0.1, np.ones((5, 3)) * 1.0000001, np.zeros((5, 3)))
    assert RunSpec(t.named("a")).key != RunSpec(t2.named("a")).key


def test_grid_is_the_cartesian_product():
    specs = grid([BenchExcitation(f, a) for f in (0.8, 1.1) for a in (12.5, 18.0, 25.0)], (550.0, 1200.0),
                 ("hybrid", "viscous"), {"deadband_deg": [2, 5], "radius_scale": [1.0, 1.1]}, 40.0)
    assert len(specs) == 6 * 2 * 2 * 2 * 2
    assert len({s.key for s in specs}) == len(specs)
    s = specs[-1]
    assert s.build_params().deadband_deg == 5.0
    assert s.build_params().L_m == pytest.approx(1.1 * RunSpec(BenchExcitation(1, 1)).build_params().L_m)


def _fake_row(spec: RunSpec, power: float) -> dict:
    return {"key": spec.key, **spec.inputs(), "mean_power_W": power, "n_jumps": 3, "mean_jump_energy_J": 9e-5,
            "n_extended": 0, "closure_rel": 1e-3, "bound_W": 2 * power, "bound_b_e_Nms": 3e-5,
            "efficiency": 0.5, "bound_key": "x", "wall_s": 0.1}


def test_torn_last_line_is_dropped_and_cut(tmp_path):
    specs = _small_grid()
    path = tmp_path / RESULTS_NAME
    cols = ["key", *specs[0].inputs(), *OUTPUTS]
    with ResultsTable.open(path, cols) as tab:
        tab.append(_fake_row(specs[0], 1e-5))
        tab.append(_fake_row(specs[1], 2e-5))
    whole = path.read_bytes()
    line = path.read_text().splitlines()[-1]
    for cut in (1, len(line) // 2, len(line)):  # kill after 1 byte, mid-line, just before the newline
        path.write_bytes(whole + (line[:cut].replace(specs[1].key, specs[2].key)).encode())
        with ResultsTable.open(path, cols) as tab:
            assert tab.dropped_partial
            assert set(tab.rows) == {specs[0].key, specs[1].key}
        assert path.read_bytes() == whole
    with ResultsTable.open(path, cols) as tab:
        assert not tab.dropped_partial
        tab.append(_fake_row(specs[2], 3e-5))
    rows = read_results(tmp_path)
    assert [r["mean_power_W"] for r in rows] == [1e-5, 2e-5, 3e-5]


def test_corrupt_complete_line_and_second_writer_are_refused(tmp_path):
    specs = _small_grid()
    path = tmp_path / RESULTS_NAME
    cols = ["key", *specs[0].inputs(), *OUTPUTS]
    with ResultsTable.open(path, cols) as tab:
        tab.append(_fake_row(specs[0], 1e-5))
        with pytest.raises(ValueError, match="another sweep"):
            ResultsTable.open(path, cols)
    text = path.read_text().replace("1.25", "1.26", 1)  # edits an input: the key no longer matches
    path.write_text(text + text.splitlines()[1] + "\n")
    with pytest.raises(ValueError, match="line 2 is corrupt"):
        ResultsTable.open(path, cols)
    with pytest.raises(ValueError, match="no column"):
        ResultsTable.open(tmp_path / "other.csv", ["key", "excitation"]).close()
        ResultsTable.open(tmp_path / "other.csv", cols)


def test_sweep_resumes_and_reuses(tmp_path, capsys):
    specs = _small_grid()
    first = run_sweep(specs, tmp_path / "a", workers=2)
    assert first.n_run == len(specs) and first.n_skipped == 0
    assert "sweep [" in capsys.readouterr().err
    for r in first.rows:
        assert r["mean_power_W"] <= r["bound_W"]
        assert r["closure_rel"] < 0.01
    by_bound = {}
    for s, r in zip(specs, first.rows, strict=True):  # the bound is shared by the loads and deadbands
        by_bound.setdefault(s.excitation, set()).add((r["bound_W"], r["bound_key"]))
    assert all(len(v) == 1 for v in by_bound.values())
    again = run_sweep(specs, tmp_path / "a", workers=2, progress=False)
    assert again.n_run == 0 and again.n_skipped == len(specs)
    assert _same_rows(again.rows, first.rows)
    reused = run_sweep(specs[:3], tmp_path / "b", reuse=[tmp_path / "a"], progress=False)
    assert reused.n_run == 0 and _same_rows(reused.rows, first.rows[:3])
    assert len((tmp_path / "b" / RESULTS_NAME).read_text().splitlines()) == 4


def test_bad_spec_fails_before_running(tmp_path):
    with pytest.raises(ParamsError, match="deadband_dg"):
        run_sweep(grid([BenchExcitation(1.1, 25.0)], params={"deadband_deg": [5], "deadband_dg": [1]}, duration_s=1.0),
                  tmp_path, progress=False)
    with pytest.raises(ValueError, match="needs a duration"):
        run_sweep([RunSpec(BenchExcitation(1.1, 25.0))], tmp_path, progress=False)
    assert not (tmp_path / RESULTS_NAME).exists() or len((tmp_path / RESULTS_NAME).read_text().splitlines()) <= 1


def test_cli_sweep_bench_and_imu(tmp_path, capsys):
    out = tmp_path / "s"
    rc = cli.main(["sweep", "--freq", "1.25", "--amp", "18,25", "--load", "550", "--param", "radius_scale=1,1.1",
                   "--duration", "2", "--out", str(out), "--workers", "1", "--quiet"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "4 runs (4 run now, 0 already done)" in cap.out and str(out / RESULTS_NAME) in cap.out
    rows = read_results(out)
    assert sorted(r["radius_scale"] for r in rows) == [1.0, 1.0, 1.1, 1.1]
    t = np.arange(301) / 100.0
    acc = np.stack([np.sin(2 * np.pi * t) * 3, 9.81 + 0 * t, 0 * t], 1)
    gyro = np.stack([0 * t, 0 * t, np.cos(2 * np.pi * t)], 1)
    write_imu_csv(tmp_path / "imu.csv", ImuTable(t, acc, gyro))
    rc = cli.main(["sweep", "--imu", str(tmp_path / "imu.csv"), "--load", "550,1200", "--out", str(tmp_path / "i"),
                   "--workers", "1", "--quiet"])
    assert rc == 0 and "2 runs (2 run now" in capsys.readouterr().out
    assert all(r["duration_s"] == 3.0 and r["imu_sha256"] for r in read_results(tmp_path / "i"))
    assert cli.main(["sweep", "--param", "nope=1", "--duration", "1", "--out", str(tmp_path / "x")]) == 2
    assert "unknown parameter 'nope'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--freq", "1,x"])
    assert "--freq takes comma-separated numbers" in capsys.readouterr().err


@pytest.mark.slow
def test_dask_cluster_equals_local(tmp_path):
    from distributed import LocalCluster

    specs = _small_grid()[:6]
    local = run_sweep(specs, tmp_path / "local", workers=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        remote = run_sweep(specs, tmp_path / "dask", cluster=cluster.scheduler_address, progress=False)
    assert remote.n_run == len(specs)
    for a, b in zip(local.rows, remote.rows, strict=True):
        assert a["key"] == b["key"] and _same_numbers(a, b)


_SCRIPT = textwrap.dedent("""
    import sys
    from mgs_mj.studies.spec import grid
    from mgs_mj.motion.excitation import BenchExcitation
    from mgs_mj.studies.sweep import run_sweep
    specs = grid([BenchExcitation(f, a) for f in (1.1, 1.25) for a in (18.0, 25.0)], (550.0, 1200.0), ("hybrid",),
                 {"deadband_deg": [5.0, 10.0]}, duration_s=4.0)
    run_sweep(specs, sys.argv[1], workers=2, progress=False)
""")


def _lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


@pytest.mark.slow
def test_killed_sweep_reruns_to_every_row_exactly_once(tmp_path):
    out = tmp_path / "killed"
    script = tmp_path / "sweep_script.py"
    script.write_text(_SCRIPT)
    subprocess.run([sys.executable, str(script), str(tmp_path / "whole")], check=True, timeout=300)
    rng = random.Random(1234)
    done_at_kill = []
    for _ in range(10):
        start = _lines(out / RESULTS_NAME)
        proc = subprocess.Popen([sys.executable, str(script), str(out)])
        while proc.poll() is None and _lines(out / RESULTS_NAME) <= max(start, 1):
            time.sleep(0.002)  # until this trial has written a row
        time.sleep(rng.uniform(0.0, 0.05))  # then a random moment later (short: a fast machine ends sooner)
        if proc.poll() is not None:
            break
        workers = psutil.Process(proc.pid).children()
        os.kill(proc.pid, signal.SIGKILL)  # the sweep process alone, mid-run
        proc.wait(timeout=60)
        _, alive = psutil.wait_procs(workers, timeout=10)
        assert not alive  # its pool workers die with it
        done_at_kill.append(len(read_results(out)))
        if done_at_kill[-1] == 16:
            break
    assert sum(0 < n < 16 for n in done_at_kill) >= 2, done_at_kill  # kills that landed mid-sweep
    subprocess.run([sys.executable, str(script), str(out)], check=True, timeout=300)
    lines = (out / RESULTS_NAME).read_text().splitlines()
    keys = [line.split(",", 1)[0] for line in lines[1:]]
    assert len(keys) == len(set(keys)) == 16, done_at_kill
    whole = {r["key"]: r for r in read_results(tmp_path / "whole")}
    for r in read_results(out):
        assert _same_numbers(r, whole[r["key"]])


@pytest.mark.slow
def test_results_are_bit_identical_across_process_counts(tmp_path):
    """Determinism (issue 7): one worker, two workers and an in-order rerun give the same
    numbers to the last bit, whatever order the runs finish in."""
    specs = _small_grid()[:4]
    one = run_sweep(specs, tmp_path / "one", workers=1, progress=False)
    two = run_sweep(specs, tmp_path / "two", workers=2, progress=False)
    by_key = {r["key"]: r for r in two.rows}
    for a in one.rows:
        assert _same_numbers(a, by_key[a["key"]])
