"""experiments/paired_timing.py: the swapped schedule, the ratio that cancels the cores' speeds,
the baseline tree from git and its errors (the timing itself is the script's, not a test's)."""

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "experiments" / "paired_timing.py"


def _script():
    spec = importlib.util.spec_from_file_location("paired_timing", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_each_pair_of_rounds_runs_both_ways_round_the_cores():
    pt = _script()
    assert pt.schedule(2) == [(0, 1), (1, 0), (0, 1), (1, 0)]


def test_the_pair_ratio_cancels_unequal_cores_and_a_common_drift():
    """Core 1 half again as slow as core 0 and every round's speed drifting: the per-round ratios
    swing from 0.8 to 1.8, the pairs' geometric means are the true 1.2 to round-off."""
    pt = _script()
    rng = np.random.default_rng(3)
    speed, new_s, base_s = (1.0, 1.5), 0.10, 0.12
    new, base = [], []
    for c_new, c_base in pt.schedule(3):
        drift = float(rng.uniform(0.7, 1.4))
        new.append(new_s * speed[c_new] * drift)
        base.append(base_s * speed[c_base] * drift)
    per_round = np.array(base) / np.array(new)
    assert per_round.min() < 0.9 and per_round.max() > 1.7
    s = pt.ratios(new, base)
    assert s["pairs"] == 3
    assert math.isclose(s["median"], 1.2, rel_tol=1e-12)
    assert math.isclose(s["min"], 1.2, rel_tol=1e-12) and math.isclose(s["max"], 1.2, rel_tol=1e-12)


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="needs the git repository the tests run from")
def test_the_baseline_is_a_git_revision_unpacked_aside(tmp_path):
    pt = _script()
    tree = pt.unpack_revision("HEAD", tmp_path)
    head = subprocess.run(["git", "-C", str(ROOT), "show", "HEAD:mgs_mj/params.py"], capture_output=True, text=True)
    assert (tree / "mgs_mj" / "params.py").read_text() == head.stdout
    with pytest.raises(ValueError, match="no-such-revision"):
        pt.unpack_revision("no-such-revision", tmp_path / "other")


def test_an_unknown_revision_is_a_one_line_error_and_exit_2():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--baseline", "no-such-revision"], capture_output=True,
                          text=True, cwd=ROOT)
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "no-such-revision" in err[0] and err[0].startswith("paired_timing:")
