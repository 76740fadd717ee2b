"""What the command does with the user's disk: files it did not write are never deleted
silently, a run that cannot fit is refused up front, and a terminated or killed long
run leaves no scratch behind (issue 15)."""

import os
import signal
import subprocess
import sys
import time

from mgs_mj.io.reader import read_recording


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "mgs_mj.cli", *args], capture_output=True, text=True,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


def test_a_rerun_keeps_what_the_user_put_in_the_run_directory_unless_forced(tmp_path):
    out = tmp_path / "run"
    assert _cli("bench", "--duration", "1", "--out", str(out), "--quiet").returncode == 0
    assert _cli("bench", "--duration", "1", "--out", str(out), "--quiet").returncode == 0  # own files: replaced
    (out / "notes.txt").write_text("my lab notes")
    p = _cli("bench", "--duration", "1", "--out", str(out), "--quiet")
    assert p.returncode == 2 and "notes.txt" in p.stderr and "--force" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert (out / "notes.txt").read_text() == "my lab notes"
    assert _cli("bench", "--duration", "1", "--out", str(out), "--quiet", "--force").returncode == 0
    assert not (out / "notes.txt").exists() and read_recording(out).duration_s == 1.0


def test_a_run_larger_than_the_free_disk_is_refused_before_it_starts(tmp_path):
    t0 = time.perf_counter()
    p = _cli("bench", "--duration", "1e9", "--out", str(tmp_path / "huge"), "--quiet")
    assert p.returncode == 2 and "free" in p.stderr and "--duration" in p.stderr
    assert time.perf_counter() - t0 < 30 and not (tmp_path / "huge").exists()
    assert not any(tmp_path.iterdir())


def _scratch(parent, name):
    return [e for e in os.listdir(parent) if e.startswith(f".{name}.mgs-tmp.")]


def test_sigterm_on_a_long_run_cleans_its_scratch_and_a_killed_ones_is_swept_next_time(tmp_path):
    out = tmp_path / "long"
    cmd = [sys.executable, "-m", "mgs_mj.cli", "bench", "--duration", "3000", "--out", str(out), "--quiet"]
    for sig in (signal.SIGTERM, signal.SIGKILL):
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 60
        while not _scratch(tmp_path, "long") and time.time() < deadline:
            time.sleep(0.05)
        assert _scratch(tmp_path, "long"), "the long run never started streaming"
        time.sleep(0.5)
        proc.send_signal(sig)
        err = proc.communicate(timeout=60)[1]
        if sig == signal.SIGTERM:
            assert proc.returncode == 130 and "interrupted" in err, f"exit {proc.returncode}, stderr: {err[-1500:]}"
            assert _scratch(tmp_path, "long") == [] and not out.exists()
    assert len(_scratch(tmp_path, "long")) == 1  # SIGKILL cannot clean up ...
    assert _cli("bench", "--duration", "1", "--out", str(out), "--quiet").returncode == 0
    assert _scratch(tmp_path, "long") == []  # ... the next run into the same place sweeps it


def test_a_redirected_run_reports_progress_while_it_runs(tmp_path):
    p = subprocess.run([sys.executable, "-m", "mgs_mj.cli", "bench", "--duration", "120", "--out", str(tmp_path / "r")],
                       capture_output=True, text=True, env={**os.environ, "MGS_PROGRESS_EVERY_S": "0.1"})
    assert p.returncode == 0
    lines = [line for line in p.stderr.splitlines() if line.startswith("bench [")]
    assert len(lines) >= 2 and lines[-1].split("]")[1].strip().startswith("100.0%")
    assert "\r" not in p.stderr  # plain lines, not a redrawn bar, when stderr is a file


def test_help_shows_the_defaults_people_ask_for():
    def text(*args):
        return " ".join(_cli(*args, "--help").stdout.split())  # argparse wraps lines

    bench = text("bench")
    assert "default runs/" in bench and "--force" in bench
    sweep = text("sweep")
    assert "comma-separated (1.1)" in sweep and "comma-separated (25)" in sweep
    assert "simulated time [s] (40)" in text("bench-speed")
