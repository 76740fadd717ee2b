"""The optimiser's inputs: a day's mix and the design variables, with their checks and couplings."""

import json

import pytest

from mgs_mj.design.mix import Mix, MixError
from mgs_mj.design.variables import VARIABLES, DesignError, build, nominal_design, parse_vars
from mgs_mj.params import Params


def _mix(tmp_path, activities, name="mix.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"activities": activities}))
    return path


def test_a_mix_reads_every_source(tmp_path):
    (tmp_path / "rec.csv").write_text("t_s,ax,ay,az,gx,gy,gz\n" + "".join(
        f"{k / 100:.2f},0,9.81,0,0,0,0\n" for k in range(300)))
    mix = Mix.from_file(_mix(tmp_path, [
        {"name": "walk", "hours": 1, "source": "synthetic", "task": "fast_walk", "duration_s": 5},
        {"name": "lab", "hours": 0.5, "source": "imu", "files": ["rec.csv"]},
        {"name": "sleep", "hours": 8, "source": "none"}]))
    assert mix.hours == 9.5
    walk, lab, sleep = mix.activities
    tables = walk.tables(3, seed=0)
    assert len(tables) == 3 and len({t.sha256 for t in tables}) == 3  # three different subjects
    assert walk.tables(3, seed=0)[1] == tables[1] and walk.tables(3, seed=1)[1] != tables[1]  # seeded
    assert len(lab.tables(3, 0)) == 1 and sleep.tables(3, 0) == []


@pytest.mark.parametrize("activities, word", [
    ([{"name": "a", "hours": 20, "source": "none"}, {"name": "b", "hours": 5, "source": "none"}], "25 h"),
    ([{"name": "a", "hours": 1, "source": "imu", "files": ["gone.csv"]}], "gone.csv"),
    ([{"name": "a", "hours": 1, "source": "synthetic", "task": "swim"}], "'task'"),
    ([{"name": "a", "hours": 1, "source": "none", "colour": "red"}], "'colour'"),
    ([{"name": "a", "hours": -1, "source": "none"}], "'hours'"),
    ([{"name": "a", "source": "none"}], "'hours' is missing"),
])
def test_a_bad_mix_is_refused_naming_the_file_and_the_key(tmp_path, activities, word):
    path = _mix(tmp_path, activities)
    with pytest.raises(MixError, match=word) as err:
        Mix.from_file(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_variables_carry_their_couplings():
    base = Params.nominal()
    p, load = build(base, {"turns_scale": 2.0, "radius_scale": 1.1, "load_ohm": 1000.0})
    assert p.Phi_max_Vs == pytest.approx(2 * base.Phi_max_Vs) and p.R_c_ohm == pytest.approx(4 * base.R_c_ohm)
    assert p.m_kg == pytest.approx(1.21 * base.m_kg) and p.L_m == pytest.approx(1.1 * base.L_m)
    assert p.I_cm_kg_m2 == pytest.approx(1.1**4 * base.I_cm_kg_m2) and load == 1000.0
    nominal = nominal_design(base, parse_vars(list(VARIABLES)))
    assert build(base, nominal) == (base, 550.0)  # the nominal design is the nominal MGS


@pytest.mark.parametrize("spec, word", [("deadband_deg=0:90", "physical range"), ("shoe_size", "unknown"),
                                        ("load_ohm=5", "LOW:HIGH"), ("load_ohm=a:b", "LOW:HIGH"),
                                        ("deadband_deg,deadband_deg", "twice"), ("", "no design")])
def test_bad_variables_are_refused(spec, word):
    with pytest.raises(DesignError, match=word):
        parse_vars(spec)
