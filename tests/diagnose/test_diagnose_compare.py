"""Comparing a recording with its re-simulation: residuals, floors, gain nuisance, location."""

import math

import numpy as np
import pytest

from mgs_mj.diagnose.compare import (
    FLOORS,
    GAIN_GRID,
    MISSING_Z,
    RecordSpec,
    Residual,
    describe_location,
    locate,
    measure,
    residuals,
    sim_features,
    simulate_record,
    z_by_gain,
)
from mgs_mj.diagnose.effects import Model
from mgs_mj.diagnose.features import Feature
from mgs_mj.diagnose.synth import Condition, make_recording
from mgs_mj.params import Params


def _f(name, family, value, se=0.0, gp=0):
    return Feature(name, family, "train", value, se, gp)


def test_residual_is_normalised_by_standard_errors_and_the_model_floor():
    rec = {"energy": _f("energy", "energy", 100e-6, 1e-6, 2)}
    sim = {"energy": _f("energy", "energy", 90e-6, 2e-6, 2)}
    (r,) = residuals("a", rec, sim)
    rel, ab = FLOORS["energy"]
    sigma = math.sqrt(1e-12 + 4e-12 + (rel * 100e-6) ** 2 + ab**2)
    assert r.z == pytest.approx(10e-6 / sigma)
    assert r.sigma == pytest.approx(sigma)


def test_missing_feature_counts_as_a_fixed_residual_and_gain_scales_energy_squared():
    rec = {"count": _f("count", "timing", 3, 0.5), "energy": _f("energy", "energy", 1e-4, 1e-6, 2)}
    sim = {"count": _f("count", "timing", 3, 0.5)}
    z = z_by_gain(rec, sim, ["count", "energy"])
    assert np.all(z[:, 0] == 0) and np.all(z[:, 1] == MISSING_Z)
    sim["energy"] = _f("energy", "energy", 1e-4 / 1.04**2, 1e-6, 2)
    z = z_by_gain(rec, sim, ["count", "energy"])
    best = GAIN_GRID[int(np.argmin(np.abs(z[:, 1])))]
    assert best == pytest.approx(1.04, abs=0.003)


@pytest.fixture(scope="module")
def bench_recording():
    cond = Condition("benchtop", 1.5, 25.0, 550.0, 8.0)
    return make_recording(cond, Params.nominal(), noise_v=0.01, seed=4)


def test_a_recording_of_the_baseline_itself_fits_within_its_floor(bench_recording):
    m = measure(bench_recording, "r0")
    assert m.spec.sigma_v == pytest.approx(0.01, rel=0.1)
    assert not m.spec.weak and m.features.n_pulses >= 8
    sim = sim_features(m.spec, simulate_record(m.spec, Model(Params.nominal()))).table()
    z = np.array([r.z for r in residuals("r0", m.table, sim)])
    assert np.max(np.abs(z)) < 2.0


def test_a_left_out_effect_shows_as_large_residuals(bench_recording):
    m = measure(bench_recording, "r0")
    sim = sim_features(m.spec, simulate_record(m.spec, Model(Params.nominal().replace(L_coil_H=0.2)))).table()
    z = np.array([r.z for r in residuals("r0", m.table, sim)])
    assert np.sum(z**2) > 100


def _spec(name, kind="benchtop", weak=False, load=1200.0):
    return RecordSpec(name, kind, None, None, load, 10.0, 2e4, 0.0, 0.01, 0.25, 0, "x", weak)


def test_locate_names_the_group_that_carries_the_mismatch():
    specs = [_spec("a", load=550.0), _spec("b"), _spec("c", kind="imu")]
    res = []
    for s in specs:
        for name, fam, part in (("count", "timing", "train"), ("freq/10-20ms", "frequency", "peak"),
                                ("env/55-80ms", "amplitude", "decay")):
            z = 6.0 if (s.name == "a" and fam == "frequency") else 0.3
            res.append(Residual(s.name, name, fam, part, 1.0, 1.0, 1.0, z))
    loc = locate(res, specs)
    assert loc["recording"]["a"]["excess"] > 20 and loc["recording"]["b"]["excess"] < 0
    assert loc["recording"]["a"]["share"] > 0.9 and loc["recording"]["a"]["n_share"] == pytest.approx(1 / 3)
    assert max(loc["quantity"], key=lambda g: loc["quantity"][g]["share"]) == "frequency"
    assert loc["worst_features"][0]["feature"] == "freq/10-20ms"
    text = describe_location(loc)
    assert "frequency content" in text and "pulse peak" in text and "low-load" in text and "above" in text
