"""``mgs-mj diagnose`` and ``mgs-mj effects`` on the command line."""

import dataclasses
import json

import pytest

from mgs_mj.cli import main
from mgs_mj.diagnose.effects import CATALOGUE
from mgs_mj.diagnose.grammar import candidates
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.io.reader import read_recording
from mgs_mj.io.recording import BenchtopSpec
from mgs_mj.io.writer import write_recording
from mgs_mj.params import Params

CONDS = (Condition("benchtop", 1.5, 25.0, 550.0, 5.0), Condition("benchtop", 2.0, 18.0, 1200.0, 5.0))
JSON_KEYS = {"verdict", "effect", "explanation", "parameters", "located", "before", "after", "held_out_gain",
             "runners_up"}


@pytest.fixture(scope="module")
def rec_dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("recs")
    return [str(write_recording(root / f"run-{i}", make_recording(c, Params.nominal(), noise_v=0.01, seed=i)))
            for i, c in enumerate(CONDS)]


def test_effects_lists_the_catalogue_one_line_each(capsys):
    assert main(["effects"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(candidates()) > len(CATALOGUE) >= 8
    assert [ln.split()[0] for ln in lines] == [e.id for e in candidates()]


def test_diagnose_writes_json_and_report(rec_dirs, tmp_path, capsys):
    out = tmp_path / "d.json"
    assert main(["diagnose", *rec_dirs, "--json", str(out), "--report", str(tmp_path / "rep"), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "verdict         none" in printed
    doc = json.loads(out.read_text())
    assert JSON_KEYS <= set(doc) and doc["verdict"] == "none" and doc["effect"] is None
    assert (tmp_path / "rep" / "report.html").is_file()


def test_diagnose_with_a_contradicting_recording_warns_and_goes_on(rec_dirs, tmp_path, capsys):
    rec = read_recording(rec_dirs[0])
    other = dataclasses.replace(rec, benchtop=BenchtopSpec(1.5, 25.0, 0.4), meta={}, path=None)
    bad = write_recording(tmp_path / "other-arm", other)
    assert main(["diagnose", *rec_dirs, str(bad), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning: other-arm not used" in err and "arm_length_m" in err


def test_a_malformed_recording_is_a_one_line_error_naming_file_and_field(rec_dirs, tmp_path, capsys):
    bad = write_recording(tmp_path / "bad", make_recording(CONDS[0], Params.nominal()))
    meta = json.loads((bad / "meta.json").read_text())
    del meta["load_ohm"]
    (bad / "meta.json").write_text(json.dumps(meta))
    assert main(["diagnose", rec_dirs[0], str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("mgs-mj: error:")
    assert "meta.json" in err and "load_ohm" in err


@pytest.mark.parametrize("args, word", [(["--baseline", "stiff"], "--baseline"), (["--workers", "0"], "--workers"),
                                        (["--effects", "gremlins"], "gremlins"), (["--timestep=-1e-3"], "--timestep"),
                                        (["--timestep", "nan"], "--timestep")])
def test_bad_options_are_one_line_errors(rec_dirs, args, word, capsys):
    assert main(["diagnose", rec_dirs[0], *args]) == 2
    assert word in capsys.readouterr().err


def test_a_missing_directory_is_an_error(tmp_path, capsys):
    assert main(["diagnose", str(tmp_path / "nope")]) == 2
    assert "nope" in capsys.readouterr().err


@pytest.mark.parametrize("args, step", [([], None), (["--timestep", "5e-4"], 5e-4)])
def test_the_timestep_reaches_the_diagnosis(rec_dirs, args, step, monkeypatch, capsys):
    import mgs_mj.diagnose as diagnose_module

    seen = {}

    def stop(*a, **kw):
        seen.update(kw)
        raise ValueError("stopped before simulating")

    monkeypatch.setattr(diagnose_module, "diagnose", stop)
    assert main(["diagnose", rec_dirs[0], *args, "--quiet"]) == 2
    assert seen["timestep"] == step
