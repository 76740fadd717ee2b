import json
import math

import pytest

from mgs_mj.params import Params, ParamsError


def test_nominal_matches_table_one_and_notes():
    p = Params.nominal()
    assert (p.m_kg, p.I_cm_kg_m2, p.L_m) == (4.0e-3, 2.6e-7, 6.6e-3)
    assert p.pole_pairs == 7 and p.T_D_Nm == 1.1e-5 and p.R_c_ohm == 320.0
    assert p.Phi_max_Vs == 7.0e-4  # the Table I correction of nominal-params.json
    assert math.isclose(p.eta1, 28 / 45) and math.isclose(p.eta2, 12 / 60)
    assert (p.b_m_Nms, p.T_c_Nm) == (1.5e-6, 7.5e-5)
    v = Params.nominal("viscous")
    assert (v.b_m_Nms, v.T_c_Nm) == (3e-5, 0.0)
    assert math.isclose(p.J_w, 2.6e-7 + 4e-3 * 6.6e-3**2)


def test_replace_switches_damping_set():
    p = Params.nominal().replace(damping="viscous")
    assert (p.b_m_Nms, p.T_c_Nm) == (3e-5, 0.0)


@pytest.mark.parametrize("override, word", [
    ({"no_such": 1.0}, "no_such"),
    ({"k_Nm_per_rad": float("nan")}, "k_Nm_per_rad"),
    ({"R_c_ohm": -1.0}, "R_c_ohm"),
    ({"T_c_Nm": -1e-5}, "T_c_Nm"),
    ({"pole_pairs": 6.5}, "pole_pairs"),
    ({"m_kg": "heavy"}, "m_kg"),
    ({"damping": "sticky"}, "damping"),
])
def test_bad_overrides_name_the_key(override, word):
    with pytest.raises(ParamsError, match=word):
        Params.nominal().replace(**override)


def test_from_file_overrides_subset_and_names_file(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"damping": "viscous", "b_m_Nms": 2e-5, "deadband_deg": 5}))
    p = Params.from_file(f)
    assert (p.damping, p.b_m_Nms, p.T_c_Nm, p.deadband_deg) == ("viscous", 2e-5, 0.0, 5.0)
    f.write_text('{"k_Nm_per_rad": Infinity}')
    with pytest.raises(ParamsError, match=r"p\.json.*k_Nm_per_rad"):
        Params.from_file(f)
    f.write_text("{not json")
    with pytest.raises(ParamsError, match="not valid JSON"):
        Params.from_file(f)
    with pytest.raises(ParamsError, match="no such"):
        Params.from_file(tmp_path / "missing.json")


def test_scaled_radius_keeps_thickness():
    p = Params.nominal()
    s = p.scaled(1.1)
    assert math.isclose(s.m_kg, p.m_kg * 1.21)
    assert math.isclose(s.L_m, p.L_m * 1.1)
    assert math.isclose(s.I_cm_kg_m2, p.I_cm_kg_m2 * 1.1**4)
    with pytest.raises(ParamsError):
        p.scaled(0.0)


def test_round_trip_as_dict():
    p = Params.nominal().replace(T_D_Nm=1.2e-5)
    assert Params.nominal().replace(**p.as_dict()) == p


FUZZ_EXAMPLES = int(__import__("os").environ.get("MGS_FUZZ_EXAMPLES", "400"))


def test_fuzzed_parameter_files_load_or_fail_cleanly(tmp_path_factory):
    """Any bytes in a parameter file: a Params or a ParamsError naming the file, nothing else."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    names = [f.name for f in __import__("dataclasses").fields(Params)]
    values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**20, 10**20),
                       st.text(max_size=5), st.booleans(), st.none(), st.lists(st.floats(), max_size=2))
    objects = st.dictionaries(st.one_of(st.sampled_from(names), st.text(max_size=8)), values, max_size=4)
    docs = st.one_of(objects.map(json.dumps), st.binary(max_size=40).map(lambda b: b.decode("latin-1")),
                     objects.map(lambda o: json.dumps(o)[: max(1, len(json.dumps(o)) // 2)]))
    path = tmp_path_factory.mktemp("fuzz") / "p.json"

    @settings(max_examples=FUZZ_EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
    @given(docs)
    def check(text):
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        try:
            p = Params.from_file(path)
        except ParamsError as exc:
            assert "p.json" in str(exc) and "\n" not in str(exc)
        else:
            p.validate()

    check()
