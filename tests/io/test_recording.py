"""mgs-recording/1 reader/writer: round trips, one test per bad-input class, fuzzing, atomicity.

The fuzz tests run MGS_FUZZ_EXAMPLES examples each (default 400; CI sets 10000).
"""

from __future__ import annotations

import glob
import json
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mgs_mj.io.atomic import atomic_dir, atomic_write_text
from mgs_mj.io.reader import read_imu_csv, read_recording
from mgs_mj.io.recording import FORMAT, BenchtopSpec, Recording, RecordingError
from mgs_mj.io.writer import write_imu_csv, write_recording
from mgs_mj.motion.excitation import ImuTable

FUZZ_EXAMPLES = int(os.environ.get("MGS_FUZZ_EXAMPLES", "400"))
FUZZ = settings(max_examples=FUZZ_EXAMPLES, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))
# A numpy warning inside the reader would be a raw traceback under -W error: fail the fuzz tests on one.
no_warnings = pytest.mark.filterwarnings("error")


# ------------------------------------------------------------------------------------ builders


def bench_rec(duration_s: float = 0.05, fs: float = 20_000.0, arm: bool = True, **kw) -> Recording:
    n = int(round(duration_s * fs)) + 1
    t = np.arange(n) / fs
    v = 0.8 * np.sin(2 * np.pi * 230.0 * t) + 0.05 * np.cos(2 * np.pi * 1700.0 * t)
    arm_data = None
    if arm:
        ta = np.arange(int(round(duration_s * 1000)) + 1) / 1000.0
        arm_data = (ta, np.radians(25.0) * np.sin(2 * np.pi * 1.1 * ta))
    return Recording("benchtop", 1200.0, duration_s, t, v, benchtop=BenchtopSpec(1.1, 25.0, 0.5),
                     arm=arm_data, **kw)


def imu_table(duration_s: float = 0.05, rate: float = 200.0, seed: int = 0) -> ImuTable:
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * rate)) + 1
    t = np.arange(n) / rate
    acc = np.column_stack([0.3 * np.sin(3 * t), 9.81 + 0.2 * np.cos(2 * t), 0.1 * np.ones(n)])
    acc = acc + 0.01 * rng.standard_normal((n, 3))
    gyro = np.column_stack([0.01 * np.ones(n), -0.02 * np.ones(n), 2.0 * np.sin(5 * t)])
    return ImuTable(t, acc, gyro)


def imu_rec(duration_s: float = 0.05, **kw) -> Recording:
    base = bench_rec(duration_s, arm=False)
    return Recording("imu", 800.0, duration_s, base.t_s, base.v_load_V, imu=imu_table(duration_s), **kw)


def csv_text(header: str, *cols: np.ndarray, fmt: str = "%.9g", newline: str = "\n") -> str:
    rows = [",".join(fmt % x for x in row) for row in zip(*cols, strict=True)]
    return newline.join([header, *rows]) + newline


def bench_meta(**over) -> dict:
    meta = {"format": FORMAT, "excitation": "benchtop", "load_ohm": 1200.0, "duration_s": 0.05,
            "benchtop": {"freq_hz": 1.1, "amp_deg": 25.0, "arm_length_m": 0.5}, "label": "bench"}
    meta.update(over)
    return meta


def voltage_text(duration_s: float = 0.05, fs: float = 20_000.0, fmt: str = "%.9g") -> str:
    t = np.arange(int(round(duration_s * fs)) + 1) / fs
    return csv_text("t_s,v_load_V", t, 0.5 * np.sin(2 * np.pi * 200 * t), fmt=fmt)


def imu_text(duration_s: float = 0.05, rate: float = 200.0, acc_scale: float = 1.0,
             gyro_scale: float = 1.0, fmt: str = "%.9g") -> str:
    imu = imu_table(duration_s, rate)
    return csv_text("t_s,ax,ay,az,gx,gy,gz", imu.t_s, *(acc_scale * imu.acc.T), *(gyro_scale * imu.gyro.T),
                    fmt=fmt)


def make_dir(root: Path, meta: dict | str, voltage: str | bytes | None = None,
             imu: str | bytes | None = None, arm: str | bytes | None = None, name: str = "run") -> Path:
    d = Path(root) / name
    d.mkdir(parents=True, exist_ok=True)
    files = {"meta.json": meta if isinstance(meta, str) else json.dumps(meta),
             "voltage.csv": voltage_text() if voltage is None else voltage, "imu.csv": imu, "arm.csv": arm}
    for fname, content in files.items():
        if content is None:
            continue
        if isinstance(content, bytes):
            (d / fname).write_bytes(content)
        else:
            (d / fname).write_text(content, newline="")
    return d


def imu_dir(root: Path, imu: str | None = None, meta_over: dict | None = None, **kw) -> Path:
    meta = bench_meta(excitation="imu", imu={"file": "imu.csv"}, load_ohm=800.0)
    del meta["benchtop"]
    meta.update(meta_over or {})
    return make_dir(root, meta, imu=imu_text() if imu is None else imu, **kw)


def expect_error(d: Path, file: str, *fragments: str) -> str:
    """read_recording(d) raises RecordingError naming `file` and containing all `fragments`."""
    with pytest.raises(RecordingError) as info:
        read_recording(d)
    msg = str(info.value)
    assert "\n" not in msg and "\r" not in msg, msg
    assert file in msg, msg
    assert info.value.path.endswith(file), msg
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} not in {msg!r}"
    return msg


def replace_line(text: str, lineno: int, new: str) -> str:
    lines = text.split("\n")
    lines[lineno - 1] = new
    return "\n".join(lines)


# ---------------------------------------------------------------------------------- round trips


def assert_same(a: Recording, b: Recording) -> None:
    """Equal to the printed precision (9 significant digits)."""
    assert (a.excitation, a.load_ohm, a.duration_s, a.benchtop, a.label) == (
        b.excitation, b.load_ohm, b.duration_s, b.benchtop, b.label)
    np.testing.assert_allclose(a.t_s, b.t_s, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a.v_load_V, b.v_load_V, rtol=1e-8, atol=0)
    assert (a.imu is None) == (b.imu is None) and (a.arm is None) == (b.arm is None)
    if a.imu is not None:
        np.testing.assert_allclose(a.imu.t_s, b.imu.t_s, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a.imu.acc, b.imu.acc, rtol=1e-8, atol=0)
        np.testing.assert_allclose(a.imu.gyro, b.imu.gyro, rtol=1e-8, atol=0)
    if a.arm is not None:
        np.testing.assert_allclose(a.arm[0], b.arm[0], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a.arm[1], b.arm[1], rtol=1e-8, atol=0)


def test_round_trip_benchtop(tmp_path: Path) -> None:
    rec = bench_rec(0.5, label="swing 1.1 Hz", meta={"rig": "bench-A", "operator": {"name": "x"}})
    out = write_recording(tmp_path / "bench", rec)
    got = read_recording(out)
    assert_same(rec, got)
    assert got.path == tmp_path / "bench"
    assert got.meta["rig"] == "bench-A" and got.meta["operator"] == {"name": "x"}
    assert got.meta["format"] == FORMAT
    assert got.sample_rate_hz == pytest.approx(20_000.0)
    np.testing.assert_allclose(got.power_W, got.v_load_V**2 / 1200.0)
    assert got.mean_power_W == pytest.approx(float(np.mean(rec.v_load_V**2)) / 1200.0, rel=1e-7)
    assert read_recording(out) == got  # exact equality of two reads
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bench"]  # no temporaries left
    assert got.to_excitation().freq_hz == 1.1


def test_round_trip_imu(tmp_path: Path) -> None:
    rec = imu_rec(0.5, label="wrist")
    got = read_recording(write_recording(tmp_path / "imu", rec))
    assert_same(rec, got)
    assert got.benchtop is None and got.arm is None
    assert got.imu.rate_hz == pytest.approx(200.0)
    assert json.loads((tmp_path / "imu" / "meta.json").read_text())["imu"] == {"file": "imu.csv"}
    fx, fy, _, _ = got.imu.inertial(0.0)
    assert abs(float(fy) - 10.01) < 0.05  # 9.81 + 0.2 cos(0) + noise


def test_round_trip_long_times_keep_uniform_steps(tmp_path: Path) -> None:
    """Times far from 0 at a high rate still read back as uniform."""
    fs, n = 96_000.0, 2000
    t = 3000.0 + np.arange(n) / fs
    rec = Recording("benchtop", 50.0, (n - 1) / fs, t, np.zeros(n), benchtop=BenchtopSpec(2.0, 10.0))
    got = read_recording(write_recording(tmp_path / "r", rec))
    np.testing.assert_allclose(np.diff(got.t_s), 1 / fs, rtol=1e-4)


def test_imu_csv_round_trip(tmp_path: Path) -> None:
    imu = imu_table(2.0, 50.0)
    write_imu_csv(tmp_path / "imu.csv", imu)
    got = read_imu_csv(tmp_path / "imu.csv")
    np.testing.assert_allclose(got.acc, imu.acc, rtol=1e-8)
    assert got.rate_hz == pytest.approx(50.0)
    with pytest.raises(RecordingError, match="looks like it is in g"):
        write_imu_csv(tmp_path / "imu.csv", ImuTable(imu.t_s, imu.acc / 9.81, imu.gyro))
    assert read_imu_csv(tmp_path / "imu.csv") == got  # the failed write left the old file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["imu.csv"]


def test_lenient_but_valid_inputs(tmp_path: Path) -> None:
    """CRLF, BOM, spaces around header names/values, no trailing newline, default arm length."""
    meta = bench_meta(extra_unknown={"x": [1, 2]})
    del meta["benchtop"]["arm_length_m"]
    volt = "\ufeff t_s , v_load_V \r\n" + voltage_text().split("\n", 1)[1].replace("\n", "\r\n").rstrip()
    volt = volt.replace(",", " , ", 3)
    rec = read_recording(make_dir(tmp_path, meta, voltage=volt))
    assert rec.benchtop == BenchtopSpec(1.1, 25.0, 0.5)
    assert rec.t_s.size == 1001 and rec.meta["extra_unknown"] == {"x": [1, 2]}


@pytest.mark.parametrize("digits", [6, 7, 8, 9])
def test_times_printed_with_6_to_9_digits_pass(tmp_path: Path, digits: int) -> None:
    # 48 kHz over 1 s, and an IMU at 60 Hz (step 0.0166...) over 40 s: steps carry rounding.
    meta = bench_meta(excitation="imu", imu={"file": "imu.csv"}, duration_s=1.0)
    volt = voltage_text(1.0, fs=48_000.0, fmt=f"%.{digits}g")
    d = make_dir(tmp_path, meta, voltage=volt, imu=imu_text(40.0, 60.0, fmt=f"%.{digits}g"))
    rec = read_recording(d)
    assert rec.imu.rate_hz == pytest.approx(60.0, rel=1e-5)


def test_writer_refuses_invalid_and_leaves_nothing(tmp_path: Path) -> None:
    rec = bench_rec(0.05)
    bad = Recording("benchtop", 1200.0, 40.0, rec.t_s, rec.v_load_V, benchtop=rec.benchtop)
    with pytest.raises(RecordingError) as info:
        write_recording(tmp_path / "r", bad)
    assert "duration_s=40" in str(info.value) and str(tmp_path / "r" / "voltage.csv") in str(info.value)
    assert list(tmp_path.iterdir()) == []
    nan = Recording("benchtop", 1200.0, 0.05, rec.t_s, np.where(rec.t_s > 0.01, np.nan, 0.0),
                    benchtop=rec.benchtop)
    with pytest.raises(RecordingError, match="not a finite number"):
        write_recording(tmp_path / "r", nan)
    assert list(tmp_path.iterdir()) == []


def test_writer_overwrite_rules(tmp_path: Path) -> None:
    target = tmp_path / "r"
    write_recording(target, bench_rec(0.05, label="old"))
    write_recording(target, imu_rec(0.05, label="new"))
    got = read_recording(target)
    assert got.label == "new" and got.excitation == "imu" and not (target / "arm.csv").exists()
    with pytest.raises(FileExistsError):
        write_recording(target, bench_rec(0.05), overwrite=False)
    assert read_recording(target).label == "new"
    other = tmp_path / "not-a-recording"
    other.mkdir()
    (other / "precious.txt").write_text("keep me")
    with pytest.raises(RecordingError, match="not a recording directory"):
        write_recording(other, bench_rec(0.05))
    assert (other / "precious.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["not-a-recording", "r"]


def test_atomic_dir_and_text(tmp_path: Path) -> None:
    target = tmp_path / "d"
    with atomic_dir(target) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".d.") and not target.exists()
        (tmp / "a.txt").write_text("1")
    assert (target / "a.txt").read_text() == "1"
    with pytest.raises(RuntimeError), atomic_dir(target) as tmp:
        (tmp / "b.txt").write_text("2")
        raise RuntimeError("boom")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"] and not (target / "b.txt").exists()
    with atomic_dir(target) as tmp:
        (tmp / "c.txt").write_text("3")
    assert sorted(p.name for p in target.iterdir()) == ["c.txt"]
    atomic_write_text(tmp_path / "x.txt", "hello\n")
    atomic_write_text(tmp_path / "x.txt", "world\n")
    assert (tmp_path / "x.txt").read_text() == "world\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d", "x.txt"]


def test_error_is_picklable() -> None:
    import pickle

    err = RecordingError("/x/meta.json", "key 'load_ohm'", "must be > 0, got -1.0")
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == str(err) == "/x/meta.json: key 'load_ohm': must be > 0, got -1.0"
    assert isinstance(again, ValueError)


# ------------------------------------------------------------------------- bad input: meta.json


def test_wrong_format_string(tmp_path: Path) -> None:
    expect_error(make_dir(tmp_path, bench_meta(format="mgs-recording/2")), "meta.json", "'format'",
                 "mgs-recording/2")


@pytest.mark.parametrize("key", ["format", "excitation", "load_ohm", "duration_s", "benchtop",
                                 "benchtop.freq_hz", "benchtop.amp_deg"])
def test_missing_key(tmp_path: Path, key: str) -> None:
    meta = bench_meta()
    if "." in key:
        del meta["benchtop"][key.split(".")[1]]
    else:
        del meta[key]
    expect_error(make_dir(tmp_path, meta), "meta.json", f"'{key}'", "missing")


def test_missing_imu_file_key(tmp_path: Path) -> None:
    expect_error(imu_dir(tmp_path, meta_over={"imu": {}}), "meta.json", "'imu.file'", "missing")


@pytest.mark.parametrize(("key", "value", "fragment"), [
    ("load_ohm", -5.0, "> 0"), ("load_ohm", 0, "> 0"), ("duration_s", -1.0, "> 0"),
    ("load_ohm", "1200", "must be a number"), ("load_ohm", True, "must be a number"),
    ("excitation", "shaker", "'benchtop' or 'imu'"), ("label", 42, "string"), ("load_ohm", 1e-300, "absurd"),
    ("load_ohm", 1e20, "absurd"),
])
def test_bad_meta_values(tmp_path: Path, key: str, value, fragment: str) -> None:
    expect_error(make_dir(tmp_path, bench_meta(**{key: value})), "meta.json", f"'{key}'", fragment)


@pytest.mark.parametrize(("key", "value", "fragment"), [
    ("freq_hz", -1.1, "> 0"), ("amp_deg", 0.0, "> 0"), ("amp_deg", 180.0, "< 180"),
    ("arm_length_m", -0.5, "> 0"), ("freq_hz", None, "must be a number"),
])
def test_bad_benchtop_block(tmp_path: Path, key: str, value, fragment: str) -> None:
    meta = bench_meta()
    meta["benchtop"][key] = value
    expect_error(make_dir(tmp_path, meta), "meta.json", f"'benchtop.{key}'", fragment)


@pytest.mark.parametrize(("raw", "key"), [
    ('"load_ohm": 1200.0', "load_ohm"), ('"duration_s": 0.05', "duration_s"),
    ('"freq_hz": 1.1', "benchtop.freq_hz"),
])
@pytest.mark.parametrize("bad", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_nan_in_meta(tmp_path: Path, raw: str, key: str, bad: str) -> None:
    text = json.dumps(bench_meta())
    assert raw in text
    text = text.replace(raw, raw.split(":")[0] + ": " + bad)
    expect_error(make_dir(tmp_path, text), "meta.json", f"'{key}'", "finite")


@pytest.mark.parametrize(("text", "fragment"), [
    ('{"format": "mgs-recording/1",\n "load_ohm": 12,,\n}', "line 2 column"),
    ("", "invalid JSON"), ("[1, 2]", "JSON object"), ("[" * 100_000, "invalid JSON"),
    ('{"load_ohm": ' + "1" * 5000 + "}", "invalid JSON"),
    ('{"load_ohm": 1, "load_ohm": 2}', "appears twice"),
])
def test_malformed_meta_json(tmp_path: Path, text: str, fragment: str) -> None:
    expect_error(make_dir(tmp_path, text), "meta.json", fragment)


def test_meta_not_utf8(tmp_path: Path) -> None:
    d = make_dir(tmp_path, bench_meta())
    (d / "meta.json").write_bytes(b'{"format": "mgs\xff"}')
    expect_error(d, "meta.json", "line 1", "UTF-8")


@pytest.mark.parametrize("name", ["../imu.csv", "/etc/passwd", "sub/imu.csv", "..", "a\\b.csv", "C:imu.csv",
                                  ""])
def test_path_traversal_in_imu_file(tmp_path: Path, name: str) -> None:
    expect_error(imu_dir(tmp_path, meta_over={"imu": {"file": name}}), "meta.json", "'imu.file'",
                 "plain file name")


def test_missing_files(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="no such recording directory"):
        read_recording(tmp_path / "nope")
    d = make_dir(tmp_path, bench_meta())
    (d / "voltage.csv").unlink()
    expect_error(d, "voltage.csv", "missing")
    (d / "meta.json").unlink()
    expect_error(d, "meta.json", "missing")
    d2 = imu_dir(tmp_path / "b")
    (d2 / "imu.csv").unlink()
    expect_error(d2, "imu.csv", "missing")
    with pytest.raises(RecordingError, match="not a directory"):
        read_recording(d2 / "meta.json")


# -------------------------------------------------------------------------------- bad input: CSV


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "NaN", "1e999"])
def test_nonfinite_in_voltage(tmp_path: Path, bad: str) -> None:
    volt = replace_line(voltage_text(), 5, f"0.00015,{bad}")
    expect_error(make_dir(tmp_path, bench_meta(), voltage=volt), "voltage.csv", "line 5", "v_load_V",
                 "finite")


def test_nonfinite_in_imu(tmp_path: Path) -> None:
    lines = imu_text().split("\n")
    fields = lines[3].split(",")
    fields[5] = "inf"
    lines[3] = ",".join(fields)
    expect_error(imu_dir(tmp_path, imu="\n".join(lines)), "imu.csv", "line 4", "column gy", "finite")


def test_not_a_number_in_csv(tmp_path: Path) -> None:
    volt = replace_line(voltage_text(), 7, "0.00025,1.2.3")
    expect_error(make_dir(tmp_path, bench_meta(), voltage=volt), "voltage.csv", "line 7", "v_load_V",
                 "not a number")


@pytest.mark.parametrize("header", ["t,v", "v_load_V,t_s", "t_s;v_load_V", "t_s,v_load_V,extra", "",
                                    "0,0.1"])
def test_wrong_header(tmp_path: Path, header: str) -> None:
    volt = header + "\n" + voltage_text().split("\n", 1)[1]
    expect_error(make_dir(tmp_path, bench_meta(), voltage=volt), "voltage.csv", "line 1", "header")


def test_wrong_imu_header_order(tmp_path: Path) -> None:
    text = "t_s,gx,gy,gz,ax,ay,az\n" + imu_text().split("\n", 1)[1]
    expect_error(imu_dir(tmp_path, imu=text), "imu.csv", "line 1", "t_s,ax,ay,az,gx,gy,gz")


def test_truncated_last_row(tmp_path: Path) -> None:
    text = voltage_text()
    lines = text.rstrip("\n").split("\n")
    truncated = text[: text.rindex(",")]  # the last row has lost its voltage
    expect_error(make_dir(tmp_path, bench_meta(), voltage=truncated), "voltage.csv", f"line {len(lines)}",
                 "expected 2")
    cut = text[: text.rindex(",") + 1]  # empty last field
    expect_error(make_dir(tmp_path, bench_meta(), voltage=cut, name="b"), "voltage.csv",
                 f"line {len(lines)}", "v_load_V")


def test_wrong_field_count_mid_file(tmp_path: Path) -> None:
    volt = replace_line(voltage_text(), 30, "0.00145,0.1,0.2")
    expect_error(make_dir(tmp_path, bench_meta(), voltage=volt), "voltage.csv", "line 30", "expected 2")


def test_too_few_rows(tmp_path: Path) -> None:
    expect_error(make_dir(tmp_path, bench_meta(), voltage="t_s,v_load_V\n0,0.1\n"), "voltage.csv",
                 "at least 2")


def test_decreasing_time(tmp_path: Path) -> None:
    lines = voltage_text().split("\n")
    lines[10], lines[11] = lines[11], lines[10]
    expect_error(make_dir(tmp_path, bench_meta(), voltage="\n".join(lines)), "voltage.csv", "line 12",
                 "not strictly increasing")


def test_duplicate_time(tmp_path: Path) -> None:
    lines = voltage_text().split("\n")
    lines.insert(20, lines[19])
    expect_error(make_dir(tmp_path, bench_meta(), voltage="\n".join(lines)), "voltage.csv", "line 21",
                 "duplicate time")


def test_non_uniform_time(tmp_path: Path) -> None:
    lines = voltage_text().split("\n")
    del lines[500]  # a dropped sample
    expect_error(make_dir(tmp_path, bench_meta(), voltage="\n".join(lines)), "voltage.csv", "line 501",
                 "non-uniform")
    t = np.arange(1001) / 20_000.0
    t[300] += 0.01 / 20_000.0  # 1 % jitter on one sample, well above rounding at t = 0.015 s
    volt = csv_text("t_s,v_load_V", t, np.zeros_like(t), fmt="%.12g")
    expect_error(make_dir(tmp_path, bench_meta(), voltage=volt, name="b"), "voltage.csv", "line 302",
                 "non-uniform")


def test_voltage_rate_too_slow(tmp_path: Path) -> None:
    volt = voltage_text(fs=10_000.0)
    expect_error(make_dir(tmp_path, bench_meta(), voltage=volt), "voltage.csv", "t_s", "10000 Hz", "20 kHz")


def test_duration_contradiction(tmp_path: Path) -> None:
    msg = expect_error(make_dir(tmp_path, bench_meta(duration_s=40.0)), "voltage.csv",
                       "meta.json says duration_s=40", "spans 0.05 s")
    assert "t_s" in msg
    expect_error(imu_dir(tmp_path / "b", imu=imu_text(0.02)), "imu.csv", "duration_s=0.05", "spans 0.02 s")


def test_duration_within_one_sample_passes(tmp_path: Path) -> None:
    t = np.arange(1000) / 20_000.0  # 1000 samples = 0.05 s, spanning one step less
    volt = csv_text("t_s,v_load_V", t, np.zeros_like(t))
    assert read_recording(make_dir(tmp_path, bench_meta(), voltage=volt)).t_s.size == 1000


def test_imu_in_g(tmp_path: Path) -> None:
    expect_error(imu_dir(tmp_path, imu=imu_text(acc_scale=1 / 9.81)), "imu.csv", "ax,ay,az",
                 "looks like it is in g", "9.81")


def test_gyro_in_deg_per_s(tmp_path: Path) -> None:
    n = 11
    t = np.arange(n) / 200.0
    acc = np.tile([0.0, 9.81, 0.0], (n, 1))
    gyro = np.column_stack([np.zeros(n), np.zeros(n), np.degrees(2.0) * np.ones(n)])  # 115 deg/s
    text = csv_text("t_s,ax,ay,az,gx,gy,gz", t, *acc.T, *gyro.T)
    expect_error(imu_dir(tmp_path, imu=text), "imu.csv", "gx,gy,gz", "deg/s")


@pytest.mark.parametrize(("which", "value", "fragment"), [
    ("voltage", 5000.0, "column v_load_V"), ("acc", 1e4, "column ay"), ("gyro", 500.0, "column gz"),
    ("time", 1.7e9, "column t_s"),
])
def test_absurd_magnitude(tmp_path: Path, which: str, value: float, fragment: str) -> None:
    if which == "voltage":
        d = make_dir(tmp_path, bench_meta(), voltage=replace_line(voltage_text(), 9, f"0.00035,{value}"))
        expect_error(d, "voltage.csv", "line 9", fragment, "absurd")
        return
    if which == "time":
        d = make_dir(tmp_path, bench_meta(), voltage=replace_line(voltage_text(), 2, f"{value},0"))
        expect_error(d, "voltage.csv", "line 2", fragment, "absurd")
        return
    imu = imu_table(0.5, 200.0)  # 101 rows: one spike does not move the 99th percentile
    acc, gyro = imu.acc.copy(), imu.gyro.copy()
    (acc if which == "acc" else gyro)[40, 1 if which == "acc" else 2] = value
    text = csv_text("t_s,ax,ay,az,gx,gy,gz", imu.t_s, *acc.T, *gyro.T)
    d = imu_dir(tmp_path, imu=text, meta_over={"duration_s": 0.5}, voltage=voltage_text(0.5))
    expect_error(d, "imu.csv", "line 42", fragment, "absurd")


def test_bad_arm_csv(tmp_path: Path) -> None:
    ta = np.arange(51) / 1000.0
    text = csv_text("t_s,arm_angle_rad", ta, 25.0 * np.sin(ta * 10))  # degrees
    expect_error(make_dir(tmp_path, bench_meta(), arm=text), "arm.csv", "arm_angle_rad", "degrees")
    expect_error(make_dir(tmp_path, bench_meta(), arm="t_s,angle\n0,0\n1,0\n", name="b"), "arm.csv", "line 1")


def test_csv_not_utf8_and_binary_garbage(tmp_path: Path) -> None:
    raw = voltage_text().encode()
    raw = raw[:200] + b"\xff\xfe\x00" + raw[200:]
    expect_error(make_dir(tmp_path, bench_meta(), voltage=raw), "voltage.csv", "line", "not a number")
    expect_error(make_dir(tmp_path, bench_meta(), voltage=os.urandom(3000), name="b"), "voltage.csv")


def test_large_file_reads_fast(tmp_path: Path) -> None:
    n = 450_000  # ~10 MB voltage.csv
    rec = Recording("benchtop", 1000.0, (n - 1) / 20_000.0, np.arange(n) / 20_000.0,
                    np.sin(np.arange(n) * 1e-3), benchtop=BenchtopSpec(1.0, 20.0))
    d = write_recording(tmp_path / "big", rec)
    assert (d / "voltage.csv").stat().st_size > 9e6
    t0 = time.perf_counter()
    got = read_recording(d)
    elapsed = time.perf_counter() - t0
    assert got.t_s.size == n
    assert elapsed < 1.0, elapsed


# ------------------------------------------------------------------------------------------ fuzz


def _assert_valid(rec: Recording) -> None:
    """Everything read_recording promises about a Recording it returns."""
    assert isinstance(rec, Recording) and rec.excitation in ("benchtop", "imu")
    assert math.isfinite(rec.load_ohm) and rec.load_ohm > 0
    assert math.isfinite(rec.duration_s) and rec.duration_s > 0
    assert rec.t_s.shape == rec.v_load_V.shape and rec.t_s.size >= 2
    assert np.isfinite(rec.t_s).all() and np.isfinite(rec.v_load_V).all()
    assert (np.diff(rec.t_s) > 0).all() and np.abs(rec.v_load_V).max() <= 1000
    assert rec.sample_rate_hz >= 20_000 * 0.999
    step = 1 / rec.sample_rate_hz
    assert rec.t_s[-1] - rec.t_s[0] >= rec.duration_s - max(1.001 * step, 0.01 * rec.duration_s)
    assert np.isfinite(rec.mean_power_W)
    if rec.excitation == "benchtop":
        assert isinstance(rec.benchtop, BenchtopSpec) and rec.imu is None
        assert 0 < rec.benchtop.amp_deg < 180 and rec.benchtop.freq_hz > 0 and rec.benchtop.arm_length_m > 0
        if rec.arm is not None:
            assert np.isfinite(rec.arm[1]).all() and (np.diff(rec.arm[0]) > 0).all()
    else:
        imu = rec.imu
        assert isinstance(imu, ImuTable) and rec.benchtop is None and rec.arm is None
        assert imu.acc.shape == (imu.t_s.size, 3) and imu.gyro.shape == (imu.t_s.size, 3)
        assert np.isfinite(imu.acc).all() and np.isfinite(imu.gyro).all()
        assert np.abs(imu.acc).max() <= 2000 and np.abs(imu.gyro).max() <= 200
        assert (np.diff(imu.t_s) > 0).all()


def _read_or_recording_error(d: Path) -> None:
    try:
        rec = read_recording(d)
    except RecordingError as e:
        msg = str(e)
        assert str(d) in msg and "\n" not in msg, msg
        return
    _assert_valid(rec)


FUZZ_DURATION = 0.002  # 41 voltage rows at 20 kHz: small files keep 10000 examples quick

NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.sampled_from(["nan", "NaN", "inf", "-inf", "Infinity", "1e300", "-1e300", "1e-300", "1e999", "", " ",
                     "0x10", "1_0", "+", "-", ".", "1e", "\u0663", "9.81", "0", "-0", "1" * 400, "0.001"]),
    st.text(max_size=6),
)


@st.composite
def mutated_csv(draw, base: str) -> bytes:
    """A valid CSV text with 1-3 random corruptions applied."""
    return _corrupt(draw, base.encode())


CSV_OPS = ["truncate", "flip", "insert", "delete", "number", "shuffle", "duplicate", "drop_row", "swap",
           "random", "crlf", "scale"]
INSERT_BYTES = st.binary(min_size=1, max_size=8) | st.sampled_from([b",", b"\n", b"\r", b"-", b"e", b"\xff"])
GARBAGE = st.binary(max_size=200) | st.text(max_size=200).map(str.encode)
SCALES = [1 / 9.81, 57.2958, 1e3, 1e6, -1.0, 0.0, 1e-9]


def _corrupt(draw, raw: bytes) -> bytes:
    """Apply 1-3 random corruptions (byte, field and row level) to `raw`, drawing with `draw`.

    Each operation draws its kind and one seed for its positions (a hypothesis draw costs ~0.1 ms,
    so positions come from random.Random(seed)); payloads (bytes, number texts) are drawn.
    """
    data = bytearray(raw)
    for op in draw(st.lists(st.sampled_from(CSV_OPS), min_size=1, max_size=3)):
        r = random.Random(draw(st.integers(0, 2**32 - 1)))
        lines = bytes(data).split(b"\n")
        if op == "truncate":
            del data[r.randint(0, len(data)):]
        elif op == "flip" and data:
            data[r.randrange(len(data))] ^= 1 << r.randrange(8)
        elif op == "insert":
            i = r.randint(0, len(data))
            data[i:i] = draw(INSERT_BYTES)
        elif op == "delete" and data:
            i = r.randrange(len(data))
            del data[i:i + r.randint(1, 8)]
        elif op == "number":
            li = r.randrange(len(lines))
            fields = lines[li].split(b",")
            fields[r.randrange(len(fields))] = draw(NUMBER_TEXT).encode("utf-8", "replace")
            lines[li] = b",".join(fields)
            data = bytearray(b"\n".join(lines))
        elif op == "shuffle" and len(lines) > 2:
            body = lines[1:]
            r.shuffle(body)
            data = bytearray(b"\n".join([lines[0], *body]))
        elif op in ("duplicate", "drop_row", "swap") and len(lines) > 2:
            i = r.randint(1, len(lines) - 2)
            if op == "duplicate":
                lines.insert(i, lines[i])
            elif op == "drop_row":
                del lines[i]
            else:
                lines[i], lines[i + 1] = lines[i + 1], lines[i]
            data = bytearray(b"\n".join(lines))
        elif op == "random":
            data = bytearray(draw(GARBAGE))
        elif op == "crlf":
            data = bytearray(bytes(data).replace(b"\n", b"\r\n"))
        elif op == "scale" and len(lines) > 2:
            factor, col = r.choice(SCALES), r.randrange(7)
            out = [lines[0]]
            for line in lines[1:]:
                fields = line.split(b",")
                if col < len(fields):
                    try:
                        fields[col] = repr(float(fields[col]) * factor).encode()
                    except ValueError:
                        pass
                out.append(b",".join(fields))
            data = bytearray(b"\n".join(out))
    return bytes(data)


JSON_LEAVES = st.one_of(
    st.sampled_from([None, True, False, 0, -1, 1, 1e300, -1e300, 1e-300, 10**400, float("nan"), float("inf"),
                     "", "imu.csv", "../imu.csv", "/etc/passwd", "benchtop", "imu", FORMAT, 179.9, 180, 0.5]),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**20), 10**20), st.text(max_size=6),
)
# Not st.recursive: a flat mix of leaves, short lists and small objects generates much faster.
JSON_VALUES = st.one_of(
    JSON_LEAVES, st.lists(JSON_LEAVES, max_size=3),
    st.dictionaries(st.sampled_from(["file", "freq_hz", "amp_deg", "x"]), JSON_LEAVES, max_size=3),
)
META_KEYS = ["format", "excitation", "load_ohm", "duration_s", "benchtop", "imu", "label", "unknown"]
BLOCK_KEYS = ["freq_hz", "amp_deg", "arm_length_m", "file", "other"]
META_OPS = ([("set", k) for k in META_KEYS] + [("delete", k) for k in META_KEYS]
            + [("set_block", k) for k in BLOCK_KEYS] + [("delete_block", k) for k in BLOCK_KEYS])
META_TOKENS = ["NaN", "Infinity", "-Infinity", "1e999", "1" * 5000, "[" * 3000, "{}", "null", '"x"', "-0", "true"]
META_TARGETS = ["1200.0", "0.002", "1.1", "25.0", "0.5", '"imu.csv"']


@st.composite
def mutated_meta(draw, base: dict) -> bytes:
    """meta.json: 0-3 key-level edits, then plain / indented / byte-corrupted / a raw token spliced in."""
    meta = json.loads(json.dumps(base))
    for op, key in draw(st.lists(st.sampled_from(META_OPS), max_size=3)):
        block = meta.get("benchtop") if isinstance(meta.get("benchtop"), dict) else meta.get("imu")
        if op == "set":
            meta[key] = draw(JSON_VALUES)
        elif op == "delete":
            meta.pop(key, None)
        elif isinstance(block, dict):
            if op == "set_block":
                block[key] = draw(JSON_VALUES)
            else:
                block.pop(key, None)
    how = draw(st.sampled_from(["plain", "indent", "corrupt", "token"]))
    text = json.dumps(meta, indent=2 if how == "indent" else None)
    if how == "corrupt":
        return _corrupt(draw, text.encode())  # byte-level corruption of the JSON text
    if how == "token":
        token, target = draw(st.tuples(st.sampled_from(META_TOKENS), st.sampled_from(META_TARGETS)))
        text = text.replace(target, token, 1)
    return text.encode()


def _bench_files() -> dict[str, str]:
    rec = bench_rec(FUZZ_DURATION, arm=True)
    ta, aa = rec.arm
    return {"meta.json": json.dumps(bench_meta(duration_s=FUZZ_DURATION)),
            "voltage.csv": csv_text("t_s,v_load_V", rec.t_s, rec.v_load_V),
            "arm.csv": csv_text("t_s,arm_angle_rad", ta, aa)}


def _imu_files() -> dict[str, str]:
    meta = bench_meta(excitation="imu", imu={"file": "imu.csv"}, duration_s=FUZZ_DURATION)
    del meta["benchtop"]
    return {"meta.json": json.dumps(meta), "voltage.csv": _bench_files()["voltage.csv"],
            "imu.csv": imu_text(FUZZ_DURATION, rate=2500.0)}


BENCH_FILES = _bench_files()
IMU_FILES = _imu_files()


_SCRATCH: dict[str, Path] = {}
_SCRATCH_ROOT: list[tempfile.TemporaryDirectory] = []


def _fuzz_one(files: dict[str, str], name: str, content: bytes, slot: str) -> None:
    """Read a recording made of `files` with `name` replaced by `content`.

    Each (test, base) slot has its own directory inside one TemporaryDirectory, written in full once;
    an example then rewrites only the mutated file (cheap enough for 10000 examples).
    """
    if not _SCRATCH_ROOT:
        _SCRATCH_ROOT.append(tempfile.TemporaryDirectory(prefix="mgs-fuzz-"))
    d = _SCRATCH.get(slot)
    if d is None:
        d = _SCRATCH[slot] = Path(_SCRATCH_ROOT[0].name) / slot / "rec"
        d.mkdir(parents=True)
        for fname, text in files.items():
            (d / fname).write_text(text)
    target = d / name
    target.unlink(missing_ok=True)  # a fresh file: ext4 flushes a truncated-and-rewritten one on close
    target.write_bytes(content)
    _read_or_recording_error(d)


@pytest.fixture(scope="module", autouse=True)
def _remove_fuzz_scratch():
    yield
    for tmp in _SCRATCH_ROOT:
        tmp.cleanup()
    _SCRATCH_ROOT.clear()
    _SCRATCH.clear()


def test_fuzz_bases_are_valid() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for i, files in enumerate((BENCH_FILES, IMU_FILES)):
            d = Path(tmp) / str(i)
            d.mkdir()
            for fname, text in files.items():
                (d / fname).write_text(text)
            _assert_valid(read_recording(d))


@no_warnings
@FUZZ
@given(st.data())
def test_fuzz_meta_json(data: st.DataObject) -> None:
    kind = data.draw(st.sampled_from(["bench", "imu"]))
    files = BENCH_FILES if kind == "bench" else IMU_FILES
    _fuzz_one(files, "meta.json", data.draw(mutated_meta(json.loads(files["meta.json"]))), f"meta-{kind}")


@no_warnings
@FUZZ
@given(mutated_csv(BENCH_FILES["voltage.csv"]))
def test_fuzz_voltage_csv(content: bytes) -> None:
    _fuzz_one(BENCH_FILES, "voltage.csv", content, "voltage")


@no_warnings
@FUZZ
@given(mutated_csv(IMU_FILES["imu.csv"]))
def test_fuzz_imu_csv(content: bytes) -> None:
    _fuzz_one(IMU_FILES, "imu.csv", content, "imu")


@no_warnings
@settings(FUZZ, max_examples=max(FUZZ_EXAMPLES // 4, 50))  # same parser as the others, fewer rules
@given(mutated_csv(BENCH_FILES["arm.csv"]))
def test_fuzz_arm_csv(content: bytes) -> None:
    _fuzz_one(BENCH_FILES, "arm.csv", content, "arm")


# ------------------------------------------------------------------------------------ atomicity

WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    from mgs_mj.io.recording import BenchtopSpec, Recording
    from mgs_mj.io.writer import write_recording
    z = np.load(sys.argv[2])
    rec = Recording("benchtop", 1200.0, float(z["duration"]), z["t"], z["v"],
                    benchtop=BenchtopSpec(1.1, 25.0), arm=(z["ta"], z["aa"]), label="new")
    print("ready", flush=True)
    while True:
        write_recording(sys.argv[1], rec)
""")


def test_killed_writer_never_leaves_a_partial_recording(tmp_path: Path) -> None:
    duration, fs = 5.0, 20_000.0  # ~2.2 MB voltage.csv, ~0.1 s per write (with the read-back)
    t = np.arange(int(duration * fs) + 1) / fs
    v = 0.7 * np.sin(2 * np.pi * 180 * t)
    ta = np.arange(int(duration * 100) + 1) / 100.0
    aa = 0.4 * np.sin(2 * np.pi * 1.1 * ta)
    npz = tmp_path / "data.npz"
    np.savez(npz, t=t, v=v, ta=ta, aa=aa, duration=duration)
    new = Recording("benchtop", 1200.0, duration, t, v, benchtop=BenchtopSpec(1.1, 25.0), arm=(ta, aa),
                    label="new")
    old = bench_rec(0.05, label="old")
    t0 = time.perf_counter()
    expect_new = read_recording(write_recording(tmp_path / "ref-new", new))
    write_s = time.perf_counter() - t0
    expect_old = read_recording(write_recording(tmp_path / "ref-old", old))

    rng = random.Random(20240607)
    outcomes = {"absent": 0, "old": 0, "new": 0}
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    for trial in range(20):
        parent = tmp_path / f"trial{trial}"
        parent.mkdir()
        target = parent / "run"
        had_old = trial % 3 != 0
        if had_old:
            write_recording(target, old)
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target), str(npz)], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, env=env)
        try:
            assert proc.stdout.readline().strip() == b"ready", proc.stderr.read().decode()
            time.sleep(rng.uniform(0.0, 2.0 * write_s))  # the writer loops: any phase
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
            proc.stdout.close()
            proc.stderr.close()
        if not target.exists():
            assert not had_old or sys.platform != "linux", "an existing recording vanished"
            outcomes["absent"] += 1
        else:
            got = read_recording(target)
            if got == expect_new:
                outcomes["new"] += 1
            else:
                assert had_old and got == expect_old, "target is neither the old nor the new recording"
                outcomes["old"] += 1
        # leftovers are hidden temporaries only: never found by a */meta.json scan
        found = [Path(p).parent.name for p in glob.glob(str(parent / "*" / "meta.json"))]
        assert found == (["run"] if target.exists() else [])
        for p in parent.iterdir():
            assert p.name == "run" or p.name.startswith(".run.mgs-tmp."), p.name
        # the next write sweeps the dead writer's temporaries
        write_recording(target, old)
        assert sorted(p.name for p in parent.iterdir()) == ["run"]
    assert outcomes["new"] >= 1, outcomes
    assert outcomes["old"] + outcomes["absent"] >= 1, outcomes
