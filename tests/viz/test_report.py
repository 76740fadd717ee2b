"""The HTML report (mgs_mj.viz.report): self-contained, complete, readable in headless Chromium."""

from __future__ import annotations

import base64
import io
import json
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mgs_mj.cli import main
from mgs_mj.io.runs import write_run
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.physics import layout
from mgs_mj.sim.simulate import run
from mgs_mj.viz.report import STILL_SIZE, still_times, write_report
from mgs_mj.viz.trace import RunTrace

CHROMIUM = Path("/usr/bin/chromium")
PNG_URI = "data:image/png;base64,"


class _Page(HTMLParser):
    """The page's <img> sources, every other URL-valued attribute, and its text."""

    def __init__(self, text: str):
        super().__init__()
        self.imgs: list[str] = []
        self.urls: list[str] = []
        self.text: list[str] = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src") or "")
        self.urls += [a[k] for k in ("href", "src") if k in a and tag != "img"]

    def handle_data(self, data):
        self.text.append(data)


def _decode(uri: str) -> Image.Image:
    assert uri.startswith(PNG_URI), uri[:40]
    img = Image.open(io.BytesIO(base64.b64decode(uri[len(PNG_URI):], validate=True)))
    img.load()
    return img


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A short real bench run (3 s at 1.25 Hz, 25 deg: two spring jumps) with its report."""
    out = write_run(run(BenchExcitation(1.25, 25.0), duration_s=3.0), tmp_path_factory.mktemp("report") / "bench")
    write_report(out)
    return out


def test_run_report_is_one_file_with_decodable_images(run_dir):
    page = _Page((run_dir / "report.html").read_text())
    assert not page.urls, f"the page refers to other files: {page.urls}"
    imgs = [_decode(src) for src in page.imgs]
    stills = [im for im in imgs if im.size == STILL_SIZE]
    assert len(stills) == len(still_times(RunTrace.load(run_dir))) == 3
    assert len(imgs) - len(stills) >= 3, "time series, jump energies and energy audit plots"
    for im in imgs:
        assert np.asarray(im.convert("L")).std() > 5, "a blank image"


def test_run_report_shows_the_summary_numbers(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    text = " ".join(_Page((run_dir / "report.html").read_text()).text)
    assert f"{summary['mean_power_W'] * 1e6:.4g} uW" in text
    assert f"{summary['mean_jump_energy_J'] * 1e6:.4g} uJ" in text
    assert f"{summary['n_jumps']} ({summary['n_extended_jumps']} extended)" in text
    assert f"{summary['energy_audit']['closure_rel'] * 100:.4g} %" in text
    for jump in summary["jumps"]:
        assert f"{jump['energy_J'] * 1e6:.2f}" in text


def test_one_still_is_during_a_jump(run_dir):
    trace = RunTrace.load(run_dir)
    times = [t for t, _ in still_times(trace)]
    inside = [(j[layout.J_T0] <= t <= j[layout.J_T1]) for t in times for j in trace.jumps]
    assert any(inside)


def test_report_without_gl_has_a_note_instead_of_stills(run_dir, tmp_path, monkeypatch):
    copy = shutil.copytree(run_dir, tmp_path / "run")
    monkeypatch.setenv("MUJOCO_GL", "disable")
    page = _Page(write_report(copy).read_text())
    assert "Stills not rendered" in " ".join(page.text)
    sizes = [_decode(src).size for src in page.imgs]
    assert STILL_SIZE not in sizes and len(sizes) >= 3


def test_sweep_report_embeds_figures_and_sorted_table(tmp_path):
    rows = [("freq_hz", "amp_deg", "mean_power_W"), ("1.5", "25", "3e-5"), ("0.5", "40", "1e-6"),
            ("1.25", "10", "2e-6"), ("1.25", "5", "1e-7")]
    (tmp_path / "results.csv").write_text("\n".join(",".join(r) for r in rows) + "\n")
    pngs = {}
    for name, color in (("b_map.png", (200, 40, 40)), ("a_curve.png", (40, 40, 200))):
        buf = io.BytesIO()
        Image.new("RGB", (60, 40), color).save(buf, format="PNG")
        (tmp_path / name).write_bytes(buf.getvalue())
        pngs[name] = buf.getvalue()
    html_text = write_report(tmp_path).read_text()
    page = _Page(html_text)
    assert [base64.b64decode(s[len(PNG_URI):]) for s in page.imgs] == [pngs["a_curve.png"], pngs["b_map.png"]]
    expected = sorted(rows[1:], key=lambda r: (float(r[0]), float(r[1])))  # numbers sort numerically: 5 < 10
    where = [html_text.index(f"<td>{r[0]}</td><td>{r[1]}</td><td>{r[2]}</td>") for r in expected]
    assert where == sorted(where)


def test_not_a_run_or_sweep(tmp_path):
    with pytest.raises(ValueError, match="neither a run directory"):
        write_report(tmp_path)
    with pytest.raises(FileNotFoundError):
        write_report(tmp_path / "missing")
    assert main(["report", str(tmp_path)]) == 2


def test_cli_report(run_dir, tmp_path, capsys):
    copy = shutil.copytree(run_dir, tmp_path / "run")
    (copy / "report.html").unlink()
    assert main(["report", str(copy)]) == 0
    assert capsys.readouterr().out.strip() == str(copy / "report.html")
    assert (copy / "report.html").exists()


@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is absent (apt-get install -y chromium)")
def test_report_renders_in_headless_chromium(run_dir, tmp_path):
    page = (run_dir / "report.html").resolve()
    flags = [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}"]
    shot = tmp_path / "out.png"
    subprocess.run(flags + [f"--screenshot={shot}", "--window-size=1200,2000", page.as_uri()], check=True,
                   capture_output=True, timeout=120)
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.shape == (2000, 1200)
    assert pixels.std() > 20, "the screenshot is blank"
    assert (pixels < 128).mean() > 0.02, "little but background on the page"
    dom = subprocess.run(flags + ["--dump-dom", page.as_uri()], check=True, capture_output=True, text=True,
                         timeout=120).stdout
    assert len(_Page(dom).imgs) == len(_Page(page.read_text()).imgs) > 0


def test_run_report_carries_the_bound_efficiency_and_jump_physics(run_dir):
    from mgs_mj.params import Params
    from mgs_mj.physics.bound import harvester_bound
    from mgs_mj.viz.figures import jump_release

    summary = json.loads((run_dir / "summary.json").read_text())
    text = " ".join(_Page((run_dir / "report.html").read_text()).text)
    p = Params(**summary["params"])
    bound = harvester_bound(BenchExcitation(1.25, 25.0), p, summary["sim_s"]).power_W
    assert bound > summary["mean_power_W"] > 0  # the MGS never beats the ideal damper on the same weight
    assert f"{bound * 1e6:.4g} uW" in text and f"{100 * summary['mean_power_W'] / bound:.4g} %" in text
    assert "spring stored" not in text and "Spring energy released" in text and "spring work" in text
    released, eff = jump_release(RunTrace.load(run_dir), p)
    # every jump loses at least its coil share R_c / (R_c + R_l) of what reaches the circuit
    assert np.all((eff > 0.3) & (eff < summary["load_ohm"] / (summary["load_ohm"] + p.R_c_ohm)))
    assert np.all(released > 50e-6)  # most of the ~150-uJ break-away energy is released each time
    assert "N m/rad" in text and "kg m^2" in text  # units in the parameter table


@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is absent (apt-get install -y chromium)")
def test_report_fits_a_1280_px_window(run_dir, tmp_path):
    flags = [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", "--hide-scrollbars"]
    shot = tmp_path / "wide.png"
    subprocess.run(flags + [f"--screenshot={shot}", "--window-size=1280,6000", (run_dir / "report.html").as_uri()],
                   check=True, capture_output=True, timeout=120)
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.shape == (6000, 1280)
    # nothing reaches the window's edges: content cut off on the right would touch them
    assert pixels[:, -12:].min() > 240 and pixels[:, :12].min() > 240
