"""The optimiser end to end on a small problem: reproducible, resumable after a kill
without redoing finished work, and finding the load the physics says is best."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from mgs_mj.design.mix import Mix
from mgs_mj.design.optimise import optimise
from mgs_mj.design.report import to_json, write_report
from mgs_mj.design.variables import parse_vars

JOG = {"activities": [{"name": "jogging", "hours": 0.5, "source": "synthetic", "task": "jog", "duration_s": 6},
                      {"name": "sleep", "hours": 8, "source": "none"}]}


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "mgs_mj.cli", "optimise", *args], capture_output=True, text=True,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("opt")
    res = optimise(Mix.from_dict(JOG), parse_vars("load_ohm=200:5000,deadband_deg=0:20"), out, trials=10, seed=3,
                   subjects=2, holdout=2)
    return out, res


def test_the_search_finds_a_better_load_and_says_what_it_found(small):
    out, res = small
    doc = to_json(res)
    assert len(doc["history"]) == 10 and doc["history"][0]["design"] == {"load_ohm": 550.0, "deadband_deg": 10.0}
    assert doc["best"]["energy_J"] >= doc["nominal"]["energy_J"] > 0
    # jogging power peaks well above the nominal 550 ohm (the coil's 320 ohm plus the generator's reactance)
    assert 700 < doc["best"]["design"]["load_ohm"] < 3000
    assert doc["bound"]["best"]["energy_J"] > doc["best"]["energy_J"]  # the harvester bound is never beaten
    assert 0 < doc["efficiency"]["best"] < 1
    assert set(doc["sensitivities"]) == {"load_ohm", "deadband_deg"}
    assert doc["held_out"]["subjects"] == 2 and doc["held_out"]["seed"] == 1003
    page = write_report(res, out).read_text()
    assert "held-out" in page and page.count("data:image/png;base64,") >= 3


def test_the_same_seed_gives_the_same_search(small, tmp_path):
    _, res = small
    again = optimise(Mix.from_dict(JOG), parse_vars("load_ohm=200:5000,deadband_deg=0:20"), tmp_path, trials=10,
                     seed=3, subjects=2, holdout=2)
    assert again.history == res.history and again.best.energy_J == res.best.energy_J


def _complete_trials(db):
    try:
        with sqlite3.connect(db) as con:
            return con.execute("select count(*) from trials where state = 'COMPLETE'").fetchone()[0]
    except sqlite3.Error:
        return 0


def test_a_killed_optimisation_resumes_without_redoing_finished_runs(tmp_path):
    mix = tmp_path / "mix.json"
    mix.write_text(json.dumps(JOG))
    out = tmp_path / "out"
    args = ["--mix", str(mix), "--vars", "load_ohm,deadband_deg", "--trials", "12", "--subjects", "2",
            "--holdout", "2", "--out", str(out), "--quiet"]
    proc = subprocess.Popen([sys.executable, "-m", "mgs_mj.cli", "optimise", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while _complete_trials(out / "study.db") < 4 and time.time() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    before = _complete_trials(out / "study.db")
    assert 4 <= before < 12, "the kill came before the study had work to keep, or after it ended"
    p = _cli(*args)
    assert p.returncode == 0, p.stderr
    assert _complete_trials(out / "study.db") == 12
    keys = [k for line in (out / "runs.jsonl").read_text().splitlines() if line.strip()
            for k in json.loads(line)]
    assert len(keys) == len(set(keys)), "a run was simulated twice"
    assert json.loads((out / "design.json").read_text())["history"][-1]["trial"] >= 11


@pytest.mark.parametrize("extra, word", [(["--vars", "shoe_size"], "shoe_size"),
                                         (["--vars", "load_ohm=1:5"], "physical range"),
                                         (["--trials", "0"], "--trials")])
def test_bad_input_is_one_line_and_exit_2(tmp_path, extra, word):
    mix = tmp_path / "mix.json"
    mix.write_text(json.dumps(JOG))
    p = _cli("--mix", str(mix), "--out", str(tmp_path / "o"), *extra)
    assert p.returncode == 2 and word in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_a_mix_file_that_is_missing_or_too_long_a_day_is_refused(tmp_path):
    assert "no such mix file" in _cli("--mix", str(tmp_path / "none.json")).stderr
    long = tmp_path / "long.json"
    long.write_text(json.dumps({"activities": [{"name": "a", "hours": 30, "source": "none"}]}))
    p = _cli("--mix", str(long))
    assert p.returncode == 2 and "hours" in p.stderr


def test_two_objectives_give_a_pareto_front_of_energy_against_mass(tmp_path):
    res = optimise(Mix.from_dict(JOG), parse_vars("radius_scale,load_ohm"), tmp_path, trials=8, seed=1, subjects=2,
                   holdout=2, objectives=("energy", "mass"))
    front = [(p["mass_g"], p["energy_J"]) for p in res.pareto]
    assert len(front) >= 2
    for (m1, e1), (m2, e2) in zip(front, front[1:], strict=False):  # sorted by energy: heavier harvests more
        assert e1 > e2 and m1 > m2
    tried = [h["values"] for h in res.history]
    for m, e in front:  # nothing tried beats a front member on both counts
        assert not any(te > e and tm < m for te, tm in tried)


def test_the_load_can_be_the_mppt_controller(tmp_path):
    from mgs_mj.design.variables import DesignError

    res = optimise(Mix.from_dict(JOG), parse_vars("deadband_deg"), tmp_path / "m", trials=3, seed=2, subjects=2,
                   holdout=2, mppt=True)
    fixed = optimise(Mix.from_dict(JOG), parse_vars("deadband_deg"), tmp_path / "f", trials=3, seed=2, subjects=2,
                     holdout=2)
    # the same designs (the nominal and the Sobol start): the controller moves the load off 550 ohm
    assert res.history[0]["design"] == fixed.history[0]["design"]
    assert res.nominal.energy_J > 0 and res.nominal.energy_J != fixed.nominal.energy_J
    assert abs(res.nominal.energy_J / fixed.nominal.energy_J - 1) < 0.2  # it tracks, it does not wreck the harvest
    with pytest.raises(DesignError, match="MPPT"):
        optimise(Mix.from_dict(JOG), parse_vars("load_ohm"), tmp_path / "x", trials=2, mppt=True)
