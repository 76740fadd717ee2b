"""Recordings as real DAQs write them (docs/recording-format.md, "Interoperability"):
rates that are not a whole number of microseconds printed with 6 decimals, CRLF line
ends, a byte-order mark, no final newline, a pre-trigger before t = 0."""

import json

import numpy as np
import pytest

from mgs_mj.io.reader import read_recording
from mgs_mj.io.recording import RecordingError

DURATION_S = 0.5
LOAD_OHM = 1200.0


def _write(tmp_path, rate_hz, *, fmt="%.6f", newline="\n", bom=False, final_newline=True, t0=0.0,
           duration_s=DURATION_S):
    d = tmp_path / f"rec-{rate_hz:g}-{abs(hash((fmt, newline, bom, final_newline, t0))) % 10**6}"
    d.mkdir()
    meta = {"format": "mgs-recording/1", "excitation": "benchtop", "load_ohm": LOAD_OHM, "duration_s": duration_s,
            "benchtop": {"freq_hz": 1.1, "amp_deg": 25.0}}
    (d / "meta.json").write_text(json.dumps(meta))
    n = int(round((duration_s - t0) * rate_hz)) + 1
    t = t0 + np.arange(n) / rate_hz
    v = np.where(t >= 0, 0.5 * np.sin(2 * np.pi * 230 * t), 0.0)
    lines = ["t_s,v_load_V"] + [f"{fmt % a},{b:.9g}" for a, b in zip(t, v, strict=True)]
    text = newline.join(lines) + (newline if final_newline else "")
    (d / "voltage.csv").write_bytes((("\ufeff" if bom else "") + text).encode())
    return d, t, v


@pytest.mark.parametrize("rate_hz", [48_000.0, 51_200.0, 96_000.0])
def test_daq_rates_printed_to_the_microsecond_load_as_a_uniform_grid(tmp_path, rate_hz):
    d, t, v = _write(tmp_path, rate_hz)
    rec = read_recording(d)
    assert rec.sample_rate_hz == pytest.approx(rate_hz, rel=1e-6)
    np.testing.assert_allclose(rec.t_s, t, atol=1e-9)  # the true grid, not the rounded prints
    assert np.all(np.diff(rec.t_s) > 0) and np.ptp(np.diff(rec.t_s)) < 1e-12
    assert any("rounded to 1 us" in note for note in rec.notes), rec.notes
    assert rec.mean_power_W == pytest.approx(np.mean(v**2) / LOAD_OHM, rel=1e-9)


def test_times_printed_with_enough_digits_need_no_note(tmp_path):
    d, t, _ = _write(tmp_path, 48_000.0, fmt="%.10f")
    rec = read_recording(d)
    assert rec.notes == ()
    np.testing.assert_array_equal(rec.t_s, np.array([float(f"{x:.10f}") for x in t]))


def test_a_gap_is_still_refused_at_microsecond_printing(tmp_path):
    d, _, _ = _write(tmp_path, 48_000.0)
    lines = (d / "voltage.csv").read_text().splitlines()
    del lines[1000]
    (d / "voltage.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(RecordingError, match=r"non-uniform sampling.*printed to 1 us"):
        read_recording(d)


@pytest.mark.parametrize("variant", [dict(newline="\r\n"), dict(bom=True), dict(final_newline=False),
                                     dict(newline="\r\n", bom=True, final_newline=False)])
def test_line_ends_bom_and_a_missing_final_newline_read_the_same(tmp_path, variant):
    plain = read_recording(_write(tmp_path, 20_000.0, fmt="%.10g")[0])
    other = read_recording(_write(tmp_path, 20_000.0, fmt="%.10g", **variant)[0])
    np.testing.assert_array_equal(other.t_s, plain.t_s)
    np.testing.assert_array_equal(other.v_load_V, plain.v_load_V)


def test_a_pre_trigger_is_kept_but_not_counted_in_mean_power(tmp_path):
    d, t, v = _write(tmp_path, 20_000.0, fmt="%.10g", t0=-0.2)
    rec = read_recording(d)
    assert rec.t_s[0] == pytest.approx(-0.2)
    assert rec.mean_power_W == pytest.approx(np.mean(v[t >= 0] ** 2) / LOAD_OHM, rel=1e-9)
    assert rec.mean_power_W > np.mean(v**2) / LOAD_OHM  # the zeros before actuation would dilute it
