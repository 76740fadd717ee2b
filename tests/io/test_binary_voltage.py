"""The binary voltage extension (docs/recording-format.md, "Binary voltage"): a
memory-mappable voltage.npy with its time base in meta.json reads like voltage.csv."""

import json

import numpy as np
import pytest

from mgs_mj.io.reader import read_recording
from mgs_mj.io.recording import BenchtopSpec, Recording, RecordingError
from mgs_mj.io.runs import load_run, write_run
from mgs_mj.io.writer import write_recording, write_recording_streamed
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.sim.simulate import run


def _recording(n=40_001, rate=20_000.0):
    t = np.arange(n) / rate
    v = np.array([float(f"{x:.9g}") for x in 0.8 * np.sin(2 * np.pi * 230 * t) * np.exp(-t)])  # CSV-exact
    return Recording("benchtop", 1200.0, (n - 1) / rate, t, v, benchtop=BenchtopSpec(1.1, 25.0))


def test_binary_and_csv_forms_read_identically(tmp_path):
    rec = _recording()
    head = Recording("benchtop", rec.load_ohm, rec.t_s[1], rec.t_s[:2], rec.v_load_V[:2], benchtop=rec.benchtop)
    csv = read_recording(write_recording_streamed(tmp_path / "csv", head, rec.v_load_V, 20_000.0, rec.duration_s))
    npy = read_recording(write_recording_streamed(tmp_path / "npy", head, rec.v_load_V, 20_000.0, rec.duration_s,
                                                  voltage_dtype="<f8"))
    assert (tmp_path / "npy" / "voltage.npy").exists() and not (tmp_path / "npy" / "voltage.csv").exists()
    assert isinstance(npy.v_load_V, np.memmap)
    np.testing.assert_array_equal(npy.t_s, csv.t_s)
    np.testing.assert_array_equal(npy.v_load_V, csv.v_load_V)
    assert npy.mean_power_W == pytest.approx(csv.mean_power_W, rel=1e-12)
    assert npy == csv == read_recording(write_recording(tmp_path / "plain", rec))


def test_a_long_run_written_as_float32_npy_keeps_its_physics(tmp_path):
    r = run(BenchExcitation(1.25, 25.0), duration_s=4.0)
    a, sa = load_run(write_run(r, tmp_path / "npy", voltage="npy"))
    b, sb = load_run(write_run(r, tmp_path / "csv"))
    assert a.v_load_V.dtype == np.float32 and json.loads((tmp_path / "npy" / "meta.json").read_text())["voltage"]
    np.testing.assert_array_equal(a.t_s, b.t_s)
    np.testing.assert_allclose(a.v_load_V, b.v_load_V, rtol=1e-6, atol=1e-7)
    assert a.mean_power_W == pytest.approx(b.mean_power_W, rel=1e-5) and sa == sb


@pytest.mark.parametrize("change, word", [
    (lambda d, m: m["voltage"].update(format="npy/9"), "voltage.format"),
    (lambda d, m: m["voltage"].update(rate_hz=1000.0), "20 kHz"),
    (lambda d, m: m["voltage"].update(rate_hz=10_000_000.0), "duration_s"),
    (lambda d, m: (d / "voltage.npy").write_bytes(b"not npy"), "not a NumPy .npy file"),
    (lambda d, m: np.save(d / "voltage.npy", np.ones((3, 2))), "1-D float32 or float64"),
    (lambda d, m: np.save(d / "voltage.npy", np.r_[np.zeros(90_000), np.nan]), "sample 90000"),
    (lambda d, m: (d / "voltage.npy").unlink(), "missing"),
])
def test_a_broken_binary_voltage_is_refused_naming_what(tmp_path, change, word):
    r = run(BenchExcitation(1.25, 25.0), duration_s=4.0)
    d = write_run(r, tmp_path / "npy", voltage="npy")
    meta = json.loads((d / "meta.json").read_text())
    change(d, meta)
    (d / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(RecordingError, match=word):
        read_recording(d)
