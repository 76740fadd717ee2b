"""The HTML report: the sentence, parameters, before/after, plots embedded, runners-up."""

import json
import re

import pytest

from mgs_mj.diagnose import diagnose
from mgs_mj.diagnose.report import write_report
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.params import Params

CONDS = (Condition("benchtop", 1.5, 25.0, 550.0, 6.0), Condition("benchtop", 2.0, 18.0, 1200.0, 6.0))


@pytest.fixture(scope="module")
def found():
    params = Params.nominal().replace(L_coil_H=0.15)
    recs = [make_recording(c, params, noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]
    return diagnose(recs, "hybrid", effects=["coil_inductance", "flux"])


def test_report_of_a_detected_effect(found, tmp_path):
    page = write_report(found, tmp_path / "rep")
    text = page.read_text()
    assert found.verdict == "missing_physics"
    assert "Missing physics" in text and "L_coil_H" in text and "Runners-up" in text and "flux" in text
    assert text.count("data:image/png;base64,") == 4  # location, residuals before+after, power, overlays
    assert "<script" not in text
    doc = json.loads((tmp_path / "rep" / "diagnosis.json").read_text())
    assert doc["effect"] == "coil_inductance" and doc["after"] is not None
    # every plotted number is finite: no NaN leaks into the tables
    assert not re.search(r">nan<", text)


def test_report_of_a_clean_baseline(tmp_path):
    recs = [make_recording(c, Params.nominal(), noise_v=0.01, seed=i) for i, c in enumerate(CONDS)]
    d = diagnose(recs, "hybrid")
    text = write_report(d, tmp_path).read_text()
    assert "No missing physics detected" in text and "Fitted parameters" not in text
    assert "What these recordings rule out" in text and "rules out L_coil_H above" in text
    assert text.count("data:image/png;base64,") == 4


def test_an_unconstrained_parameter_says_so():
    from mgs_mj.diagnose.report import uncertainty_text

    assert uncertainty_text(2.0e-4, 1.6e7) == "unconstrained"
    assert uncertainty_text(2.0e-4, float("nan")) == "unconstrained"
    assert uncertainty_text(2.0e-4, None) == "unconstrained"
    assert uncertainty_text(0.0, 3e-5, baseline=0.0) == "unconstrained"
    assert uncertainty_text(7.5e-5, 2.1e-6) == "+- 2.1e-06"


def test_the_verdict_is_said_once_and_the_page_fits_1280_px(found, tmp_path):
    import shutil
    import subprocess
    from pathlib import Path

    import numpy as np
    from PIL import Image

    text = write_report(found, tmp_path / "rep").read_text()
    verdict = re.search(r"<p class='verdict'>(.*?)</p>", text).group(1)
    words = re.sub(r"base64,[A-Za-z0-9+/=]+", "base64,", text)  # the page's text, not its images' bytes
    assert verdict.lower().count("missing physics") == 1 and "+- nan" not in words and "e+07" not in words
    chromium = Path("/usr/bin/chromium")
    if not chromium.exists() or shutil.which("chromium") is None:
        pytest.skip("/usr/bin/chromium is absent")
    shot = tmp_path / "shot.png"
    subprocess.run([str(chromium), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    "--hide-scrollbars", f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}",
                    "--window-size=1280,5000", (tmp_path / "rep" / "report.html").as_uri()],
                   check=True, capture_output=True, timeout=120)
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels[:, -12:].min() > 240 and pixels[:, :12].min() > 240  # margins: nothing runs off the page
