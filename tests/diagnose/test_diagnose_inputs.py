"""Loading the recordings of a diagnosis: malformed files fail naming the file and field,
contradictory metadata are rejected (reported), not used."""

import json

import numpy as np
import pytest

from mgs_mj.diagnose.inputs import load_recordings
from mgs_mj.io.recording import BenchtopSpec, Recording, RecordingError
from mgs_mj.io.writer import write_recording
from mgs_mj.motion.excitation import ImuTable


def _rec(freq=1.25, amp=25.0, arm=0.5, label="", seed=0, arm_csv=None):
    rng = np.random.default_rng(seed)
    t = np.arange(20_001) / 20_000.0
    return Recording("benchtop", 1200.0, 1.0, t, rng.normal(0, 0.01, t.size), label=label,
                     benchtop=BenchtopSpec(freq, amp, arm), arm=arm_csv)


def test_consistent_recordings_are_all_accepted(tmp_path):
    dirs = [write_recording(tmp_path / f"r{i}", _rec(freq=f, seed=i)) for i, f in enumerate((1.1, 1.25))]
    accepted, rejected = load_recordings(dirs)
    assert [n for n, _ in accepted] == ["r0", "r1"] and rejected == []


def test_same_condition_with_another_arm_length_is_rejected_both_ways(tmp_path):
    a = write_recording(tmp_path / "a", _rec(arm=0.5, seed=1))
    b = write_recording(tmp_path / "b", _rec(arm=0.45, seed=2))
    c = write_recording(tmp_path / "c", _rec(freq=1.5, seed=3))
    accepted, rejected = load_recordings([a, b, c])
    assert [n for n, _ in accepted] == ["c"]
    reasons = {r.name: r.reason for r in rejected}
    assert set(reasons) == {"a", "b"} and "arm_length_m 0.5 vs 0.45" in reasons["a"]


def test_same_label_different_excitation_is_rejected(tmp_path):
    a = write_recording(tmp_path / "a", _rec(label="trial 7", seed=1))
    t = np.arange(20_001) / 20_000.0
    imu = ImuTable(np.linspace(0, 1, 51), np.tile([0.0, 9.81, 0.0], (51, 1)), np.zeros((51, 3)))
    b = write_recording(tmp_path / "b", Recording("imu", 1200.0, 1.0, t, np.zeros(t.size), imu=imu, label="trial 7"))
    c = write_recording(tmp_path / "c", _rec(freq=1.5, seed=3))
    _, rejected = load_recordings([a, b, c])
    assert {r.name for r in rejected} == {"a", "b"}
    assert all("excitation benchtop vs imu" in r.reason or "excitation imu vs benchtop" in r.reason for r in rejected)


def test_arm_log_that_contradicts_the_commanded_swing_is_rejected(tmp_path):
    t = np.linspace(0, 1, 1001)
    wrong = np.radians(12.0) * np.sin(2 * np.pi * 1.25 * t)  # the rig swung 12 deg, meta says 25
    right = np.radians(25.0) * np.sin(2 * np.pi * 1.25 * t)
    a = write_recording(tmp_path / "a", _rec(seed=1, arm_csv=(t, wrong)))
    b = write_recording(tmp_path / "b", _rec(freq=1.5, seed=2,
                                             arm_csv=(t, np.radians(25.0) * np.sin(2 * np.pi * 1.5 * t))))
    accepted, rejected = load_recordings([a, b])
    assert [n for n, _ in accepted] == ["b"]
    assert "arm.csv deviates" in rejected[0].reason
    c = write_recording(tmp_path / "c", _rec(seed=3, arm_csv=(t, right)))
    assert load_recordings([c])[1] == []


def test_the_same_recording_twice_is_used_once(tmp_path):
    a = write_recording(tmp_path / "a", _rec(seed=1))
    accepted, rejected = load_recordings([a, a])
    assert len(accepted) == 1 and "given twice" in rejected[0].reason


def test_nothing_usable_is_an_error(tmp_path):
    a = write_recording(tmp_path / "a", _rec(arm=0.5, seed=1))
    b = write_recording(tmp_path / "b", _rec(arm=0.4, seed=2))
    with pytest.raises(ValueError, match="no usable recordings"):
        load_recordings([a, b])


def test_a_broken_recording_names_the_file_and_field(tmp_path):
    a = write_recording(tmp_path / "a", _rec(seed=1))
    meta = json.loads((a / "meta.json").read_text())
    meta["load_ohm"] = -5
    (a / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(RecordingError) as err:
        load_recordings([a])
    assert "meta.json" in str(err.value) and "load_ohm" in str(err.value)


def test_duration_that_contradicts_the_data_is_an_error_naming_it(tmp_path):
    a = write_recording(tmp_path / "a", _rec(seed=1))
    meta = json.loads((a / "meta.json").read_text())
    meta["duration_s"] = 5.0
    (a / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(RecordingError, match="duration_s"):
        load_recordings([a])
