"""The effect grammar: candidate left-out effects generated from where an effect acts
(a place) x what form it takes there (a form), kept as data.

* :data:`PLACES`: every hinged body of the mechanism's MJCF model (``housing.xml``: the
  oscillating weight, the spring barrel, the rotor), derived from the model file, plus
  the places that are not bodies: the ratchet rectifier between weight and barrel, the
  electrical circuit, the IMU's mounting.
* :data:`MODES`: the mechanism's modes, from its state in :mod:`mgs_mj.physics` (the
  rectifier's window: the weight free inside the deadband or winding the spring against an
  edge, :func:`~mgs_mj.physics.rectifier.advance_window`; the jump detector: the rotor held
  in its detent well or releasing, :func:`~mgs_mj.physics.jumps.update_jump`), and
  :data:`PLACE_MODES`, the modes in which each place moves (so in which a loss there can act):
  a term can act in every mode of its place or in one of them only.
* :data:`FORMS`: families of friction, damping, stiffness, inertia, coupling and
  imperfection a tribology or electrical-machines text lists.
* :data:`CELLS`: the (place, form, mode) triples the simulator can realise, each mapped onto a
  :class:`~mgs_mj.params.Params` field (so it is simulated by the testbench with its own
  energy bookkeeping in the audit; ``b_m2_Nms2``, the weight's speed-squared drag, is a
  term the paper's model does not have, nor ``T_r_Nm``, the rectifier's dry friction in its
  winding mode only), with its unit, bounds and typical size. A cell is
  realised by a hand-written catalogue entry (:mod:`.effects`, the same id, its
  well-sourced name and signature) when there is one, else generated here with a
  plain-language name built from place and form ("viscous damping on the rotor").

To add a place or a form, add it here with a cell that maps it onto a Params field;
the search takes every candidate from :func:`candidates`.
"""

from __future__ import annotations

import dataclasses
import functools
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from mgs_mj.diagnose.effects import CATALOGUE, Effect, EffectParam
from mgs_mj.sim.model import MODELS_DIR

BODY_PLACES = {"weight": "oscillating weight", "barrel": "spring barrel", "rotor": "rotor"}
"""Plain names of the model's hinged bodies (another body is named by its MJCF name)."""
OTHER_PLACES = {"rectifier": "ratchet rectifier", "gear": "spring-to-rotor gear train", "circuit": "circuit",
                "imu": "IMU mounting"}
"""Places that are not bodies: the weight-to-barrel coupling, the barrel-to-rotor coupling (eq. (9)'s
eta2), the coil and load, the sensor."""

MODES = {
    "free": "while the weight swings free in the deadband",
    "winding": "while it winds the spring",
    "held": "while the rotor is held in its detent well",
    "releasing": "while the spring releases",
}
"""Mode id -> the clause a candidate's name takes when it acts in that mode only."""
PLACE_MODES = {"weight": ("free", "winding"), "barrel": ("winding",), "rotor": ("held", "releasing"),
               "rectifier": ("winding",), "gear": ("held", "releasing"), "circuit": ("releasing",),
               "imu": ("free", "winding")}
"""The modes in which each place moves or carries current: the barrel turns, and the ratchet
drives it, only while the weight winds the spring against an edge; the rotor turns, and the
coil carries current, only while the spring releases (held in its well between releases, it
only creeps); the gear train carries the spring's torque to the rotor while it is held and
while it releases; the weight and the IMU move in every mode."""

FORMS = {
    "coulomb": "dry (Coulomb) friction", "viscous": "viscous damping", "quadratic": "speed-squared drag",
    "stiffness": "stiffness", "backlash": "backlash (deadband)", "inertia": "inertia",
    "detent": "detent (magnetic) stiffness", "coupling": "electromechanical coupling (flux linkage)",
    "inductance": "inductance", "resistance": "resistance", "asymmetry": "detent asymmetry",
    "eccentricity": "eccentricity (imbalance)", "offset": "offset (excitation transform)",
    "ratio": "transmission ratio",
}
"""Form id -> plain name."""
FAMILIES = {"loss": ("coulomb", "viscous", "quadratic"), "detent": ("detent", "asymmetry")}
"""Families of forms that, at one place, act through the same part of the motion and that the
recordings' integrated features (pulse rate, count, energy) tell apart only indirectly. Losses
take energy from the same motion and differ only in how it depends on speed (dry friction: not
at all; viscous damping: in proportion; a speed-squared drag: as its square), seen only through
the spread of speeds the recordings cover. The rotor's magnetic detent holds the spring until
its torque passes the well's depth: a deeper detent (eq. (11)'s T_D) and a well-to-well
asymmetry both move that release threshold, one for every well, the other for every second
one (the blind seed 3141's two-effect case 2 named the asymmetry where the depth was hidden,
beside a flux linkage, and never fitted the depth in its place). A named effect's family
members at its place are its rival forms (:mod:`.forms`)."""


@functools.cache
def model_bodies() -> tuple[str, ...]:
    """Names of the hinged bodies of the mechanism (``models/common/housing.xml``)."""
    root = ET.parse(MODELS_DIR / "common" / "housing.xml").getroot()
    return tuple(b.get("name") for b in root.iter("body") if b.find("joint") is not None and b.get("name"))


def places() -> dict[str, str]:
    """Place id -> plain name: the model's hinged bodies, then the places that are not bodies."""
    return {**{b: BODY_PLACES.get(b, b) for b in model_bodies()}, **OTHER_PLACES}


@dataclasses.dataclass(frozen=True)
class Cell:
    """One realisable (place, form, mode) triple.

    Attributes:
        place, form: ids in :func:`places` and :data:`FORMS`.
        mode: a mode id of :data:`PLACE_MODES` ``[place]`` when the term acts in that mode
            only; "" when in every mode of the place.
        id: the candidate's id (a catalogue id when a hand-written entry realises it).
        level: where it shows (see :data:`.effects.LEVELS`).
        params: its fitted parameters (unused when a catalogue entry realises it).
        signature: what it does to a recording (generated cells).
    """

    place: str
    form: str
    id: str
    level: str = "both"
    params: tuple[EffectParam, ...] = ()
    signature: str = ""
    mode: str = ""


def _rel(name: str, unit: str, lo: float = 0.5, hi: float = 2.0) -> tuple[EffectParam, ...]:
    return (EffectParam(name, unit, lo, hi, 0.15, relative=True),)


CELLS: tuple[Cell, ...] = (
    Cell("weight", "coulomb", "weight_coulomb"), Cell("weight", "viscous", "weight_viscous"),
    Cell("rectifier", "backlash", "deadband"), Cell("barrel", "stiffness", "spring_stiffness"),
    Cell("rotor", "detent", "detent_torque"), Cell("circuit", "coupling", "flux"),
    Cell("circuit", "inductance", "coil_inductance"), Cell("rotor", "quadratic", "rotor_quadratic_drag"),
    Cell("rotor", "coulomb", "rotor_coulomb"), Cell("rotor", "asymmetry", "detent_imbalance"),
    Cell("imu", "offset", "imu_offset"),
    Cell("rotor", "viscous", "rotor_viscous", "waveform", _rel("b_gt_Nms", "N m s", 0.2, 5.0),
         "rotor damping proportional to speed: the whole pulse decays faster, peak voltage lower"),
    Cell("circuit", "resistance", "coil_resistance", "waveform", _rel("R_c_ohm", "ohm"),
         "less (more) current per volt of EMF: electrical damping and load voltage change, more so at small loads"),
    Cell("rotor", "inertia", "rotor_inertia", "waveform", _rel("I_gt_kg_m2", "kg m^2"),
         "the detent ringing frequency scales as 1/sqrt(I_gt); the pulse lasts longer"),
    Cell("weight", "inertia", "weight_inertia", "excitation", _rel("I_cm_kg_m2", "kg m^2"),
         "the weight responds more slowly to the swing: pulse rate changes, most at fast drives"),
    Cell("weight", "eccentricity", "weight_eccentricity", "excitation", _rel("L_m", "m", 0.7, 1.4),
         "the inertial torque m L a scales with L: the pulse rate and the excitation threshold move"),
    Cell("weight", "quadratic", "weight_quadratic_drag", "excitation",
         (EffectParam("b_m2_Nms2", "N m s^2", 0.0, 2e-6, 2e-7, 2e-8),),
         "a loss that grows with the square of the weight's speed (air drag on the sector, a bearing): "
         "the pulse rate falls most at fast, large swings and hardly at slow ones; waveform unchanged"),
    Cell("gear", "ratio", "gear_ratio", "both", _rel("eta2", "-", 0.5, 2.0),
         "the rotor gets eta2 of the spring's torque (eq. (9)): the break-away energy (T_D/eta2)^2/(2k) scales "
         "as 1/eta2^2 but the wind-up per pulse, so the pulse interval, as 1/eta2 (a stiffer or softer spring "
         "moves both as 1/k); the detent ringing is unchanged"),
    Cell("rectifier", "coulomb", "ratchet_coulomb", "excitation",
         (EffectParam("T_r_Nm", "N m", 0.0, 1.5e-4, 2e-5, 2e-6),),
         "the weight must push harder to wind the spring (the pawl on its wheel, the barrel's bearing), "
         "but swings as freely as before inside the deadband: fewer pulses at every drive, no new "
         "excitation threshold for the swing itself; waveform unchanged", mode="winding"),
)


def _plain(cell: Cell) -> tuple[str, str, str]:
    """(place name, form name, "form on the place[ while in its mode]") of a cell."""
    place, form = places()[cell.place], FORMS[cell.form]
    return place, form, f"{form} on the {place}" + (f" {MODES[cell.mode]}" if cell.mode else "")


def _generated(cell: Cell) -> Effect:
    place, form, name = _plain(cell)
    return Effect(cell.id, name + " (generated from the effect grammar)", cell.level, cell.params, cell.signature,
                  "the effect grammar (place x form); not singled out by the paper", place=place, form=form,
                  mode=MODES[cell.mode] if cell.mode else "")


def _stand_in(cell: Cell, named: Effect) -> Effect:
    """A left-out catalogue entry's cell as the grammar generates it: the same Params field
    and bounds (the simulator's only realisation of that cell), none of its hand-written
    name, signature or source, and the id ``cell_place_form``."""
    _, _, name = _plain(cell)
    return dataclasses.replace(named, id=f"cell_{cell.place}_{cell.form}", title=name + " (generated from the effect "
                               "grammar)", signature="", source="the effect grammar (place x form)")


def candidates(without: Sequence[str] = ()) -> list[Effect]:
    """Every candidate effect of the grammar (catalogue entries first). A catalogue id in
    ``without`` is left out of the named list but its cell stays, as :func:`_stand_in`
    (the leave-one-out proof); a generated id in ``without`` is left out."""
    return list(_candidates(tuple(sorted(without))))


@functools.cache
def _candidates(without: tuple[str, ...]) -> tuple[Effect, ...]:
    named = {e.id: e for e in CATALOGUE}
    out = []
    for c in CELLS:
        if c.id in named:
            place, form, _ = _plain(c)
            named[c.id] = dataclasses.replace(named[c.id], place=place, form=form)
            out.append(_stand_in(c, named[c.id]) if c.id in without else named[c.id])
        elif c.id not in without:
            out.append(_generated(c))
    return tuple(out)


def by_id(effect_id: str) -> Effect:
    """The grammar's candidate ``effect_id``: a catalogue id, a generated cell's id, or the
    ``cell_place_form`` id of a catalogue entry's stand-in; ValueError naming the known ids otherwise."""
    for e in (*candidates(), *candidates(without=[e.id for e in CATALOGUE])):
        if e.id == effect_id:
            return e
    raise ValueError(f"unknown effect {effect_id!r} (known: {', '.join(e.id for e in candidates())})")


FAMILY_CLAUSES = {
    "loss": "the forms take energy from the same motion and differ only in how the loss grows with speed",
    "detent": ("both move the torque the spring must pass to release the rotor, the depth at every well and the "
               "asymmetry at every other one"),
}
"""Family -> why its forms are hard to tell apart, as a report says it."""


def family_of(effect: Effect) -> str | None:
    """The family of :data:`FAMILIES` an effect's form belongs to (None: none)."""
    return next((name for name, forms in FAMILIES.items() if effect.form in {FORMS[f] for f in forms}), None)


def same_family(a: Effect, b: Effect) -> bool:
    """Whether ``b`` is a rival form of ``a``: another candidate at the same place whose form
    is in the same family of :data:`FAMILIES` (the forms compared by their plain names)."""
    return a.id != b.id and a.place == b.place and family_of(a) is not None and family_of(a) == family_of(b)


def cell_of(effect_id: str) -> tuple[str, str]:
    """(place, form) names of a candidate: what the proof compares a named effect by."""
    e = by_id(effect_id)
    return e.place, e.form
