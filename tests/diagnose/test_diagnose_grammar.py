"""The effect grammar: places from the model x forms, the catalogue as its named members,
generated candidates that the testbench simulates with a closed energy audit."""

import pytest

from mgs_mj.diagnose.effects import CATALOGUE, LEVELS
from mgs_mj.diagnose.grammar import CELLS, FORMS, MODES, PLACE_MODES, by_id, candidates, cell_of, model_bodies, places
from mgs_mj.diagnose.priors import prior_z
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params
from mgs_mj.sim.simulate import run


def test_places_are_the_models_hinged_bodies_plus_rectifier_circuit_and_imu():
    assert set(model_bodies()) == {"weight", "barrel", "rotor"}
    assert list(places())[:3] == list(model_bodies())
    assert {"rectifier", "circuit", "imu"} <= set(places())
    for c in CELLS:
        assert c.place in places() and c.form in FORMS
        assert c.mode == "" or c.mode in PLACE_MODES[c.place]


def test_every_place_moves_in_some_of_the_mechanisms_modes_and_a_mode_cell_says_so_in_its_name():
    assert set(PLACE_MODES) == set(places())
    assert {m for ms in PLACE_MODES.values() for m in ms} == set(MODES)
    e = by_id("ratchet_coulomb")
    assert e.plain == "dry (Coulomb) friction on the ratchet rectifier while it winds the spring"
    assert cell_of("ratchet_coulomb") != cell_of("weight_coulomb")
    assert by_id("weight_coulomb").mode == ""  # the bearing's friction acts in every mode


def test_the_catalogue_entries_are_named_members_of_the_grammar_with_the_same_ids():
    ids = [e.id for e in candidates()]
    assert ids[:len(CATALOGUE)] == [e.id for e in CATALOGUE] and len(set(ids)) == len(ids)
    assert len(ids) > len(CATALOGUE)
    assert by_id("rotor_quadratic_drag").plain == "speed-squared drag on the rotor"
    assert by_id("weight_coulomb").plain == "dry (Coulomb) friction on the oscillating weight"
    assert by_id("weight_coulomb").title == CATALOGUE[0].title  # the hand-written name and source stay
    for e in candidates():
        assert e.level in LEVELS and e.signature and e.source and e.params and e.place and e.form
        assert e.plain in e.line() and "\n" not in e.line()


def test_a_generated_candidate_has_a_plain_name_units_bounds_and_a_prior_where_measured():
    e = by_id("coil_resistance")
    assert e.plain == "resistance on the circuit" and "generated" in e.title
    (p,) = e.params
    base = Params.nominal()
    assert p.unit == "ohm" and p.bounds(base)[0] < base.R_c_ohm < p.bounds(base)[1]
    assert prior_z(base.replace(R_c_ohm=1.1 * base.R_c_ohm), base)["R_c_ohm"] == pytest.approx(2.0, rel=0.05)


def test_the_gear_ratio_cell_is_eq_9s_transmission_priced_by_table_one():
    """eta2 (12:60) carries the spring's torque to the rotor: break-away at T_D / (eta2 k), its
    energy (T_D / eta2)^2 / (2 k), so a single release gives about 1/eta2^2 as much; a 5 % change
    is one sigma of the measured-quantity floor."""
    from mgs_mj.studies.lab import release_energies, steady_twists

    e = by_id("gear_ratio")
    assert e.plain == "transmission ratio on the spring-to-rotor gear train" and e.params[0].name == "eta2"
    base = Params.nominal()
    low = base.replace(eta2=0.8 * base.eta2)
    assert prior_z(base.replace(eta2=1.05 * base.eta2), base)["eta2"] == pytest.approx(1.0)
    assert steady_twists(low)[1] == pytest.approx(steady_twists(base)[1] / 0.8)
    ratio = release_energies(low, 1200.0).mean() / release_energies(base, 1200.0).mean()
    assert ratio == pytest.approx(1 / 0.8**2, rel=0.15)


def test_leave_one_out_drops_the_named_entry_but_keeps_its_cell():
    left = candidates(without=["flux"])
    ids = [e.id for e in left]
    assert "flux" not in ids and "cell_circuit_coupling" in ids and len(left) == len(candidates())
    stand_in = by_id("cell_circuit_coupling")
    coupling = ("circuit", "electromechanical coupling (flux linkage)")
    assert cell_of("cell_circuit_coupling") == cell_of("flux") == coupling
    assert stand_in.params == by_id("flux").params and stand_in.signature == "" and "grammar" in stand_in.source
    assert [e.id for e in candidates(without=["rotor_inertia"])].count("rotor_inertia") == 0
    hidden = [e.id for e in CATALOGUE]
    stand_ins = [e.id for e in candidates(without=hidden)][:len(hidden)]
    assert not set(stand_ins) & set(hidden)  # a stand-in never resolves to the entry it stands in for
    assert all(by_id(s).signature == "" for s in stand_ins)
    with pytest.raises(ValueError, match="unknown effect 'gremlins'"):
        by_id("gremlins")


@pytest.mark.parametrize("effect_id", ["rotor_viscous", "coil_resistance", "rotor_inertia", "weight_inertia",
                                       "weight_eccentricity", "weight_quadratic_drag", "ratchet_coulomb",
                                       "gear_ratio"])
def test_every_generated_candidate_changes_the_simulation_and_the_audit_closes(effect_id):
    base = Params.nominal()
    e = by_id(effect_id)
    (p,) = e.params
    model = e.model(base, {p.name: p.bounds(base)[1]}).params
    a, b = (run(BenchExcitation(1.5, 25.0), m, 550.0, 4.0) for m in (base, model))
    assert abs(b.audit["closure_rel"]) < 0.05
    assert b.audit["load_J"] != pytest.approx(a.audit["load_J"], rel=1e-3)


def test_rival_forms_are_a_family_at_the_same_place_only():
    from mgs_mj.diagnose.grammar import same_family

    def rivals(eid, cands=None):
        return sorted(b.id for b in (cands or candidates()) if same_family(by_id(eid), b))

    assert rivals("weight_viscous") == ["weight_coulomb", "weight_quadratic_drag"]
    assert rivals("rotor_quadratic_drag") == ["rotor_coulomb", "rotor_viscous"]
    assert rivals("ratchet_coulomb") == []  # the rectifier's friction has no other loss form there
    assert rivals("flux") == [] and rivals("spring_stiffness") == []  # in no family
    assert rivals("detent_torque") == ["detent_imbalance"] and rivals("detent_imbalance") == ["detent_torque"]
    from mgs_mj.diagnose.grammar import FAMILIES, FAMILY_CLAUSES
    assert set(FAMILY_CLAUSES) == set(FAMILIES)  # every family says why its forms are hard to tell apart
    left_out = candidates(without=["weight_viscous"])  # the stand-in keeps its place and form
    assert rivals("cell_weight_viscous", left_out) == ["weight_coulomb", "weight_quadratic_drag"]
