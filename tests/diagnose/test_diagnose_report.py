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
    assert text.count("data:image/png;base64,") == 4
