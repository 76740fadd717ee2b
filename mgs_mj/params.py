"""The one parameters object of mgs-mj.

Defaults come from ``data/nominal-params.json`` (Table I of the paper, the values it
leaves out, and the Phi_max correction; see ``docs/model.md``). Every
field is SI and named as the paper names it. ``Params.from_file`` and
``Params.replace`` accept any subset of overrides; an unknown key, a non-finite or a
non-physical value raises :class:`ParamsError` naming it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

DAMPING_MODELS = ("hybrid", "viscous")
EXTENSION_FIELDS = ("L_coil_H", "b_gt2_Nms2", "T_cgt_Nm", "detent_asym", "b_m2_Nms2", "T_r_Nm")
"""Params fields beyond the paper's model (0 reproduces the paper's), see :class:`Params`."""


class ParamsError(ValueError):
    """A parameter file or override that cannot be used (names the key and value)."""


@dataclasses.dataclass(frozen=True)
class Params:
    """Nominal MGS parameters (SI units; equation numbers refer to the paper).

    Oscillating weight, eqs. (3), (5), (13):
        m_kg: weight mass [kg].
        I_cm_kg_m2: weight inertia about its centre of mass [kg m^2].
        L_m: eccentricity, axis to centre of mass [m].
        b_m_Nms: viscous bearing loss [N m s].
        T_c_Nm: Coulomb bearing torque [N m] (0 for the viscous-only set).
    Rectifier:
        deadband_deg: total backlash window of the two ratchets [deg].
        eta1: weight-to-spring ratio (28:45); beta advances by |dphi|/eta1.
    Spring, eq. (9):
        k_Nm_per_rad: spiral spring stiffness [N m/rad].
    Generator, eqs. (7)-(12), (14):
        I_gt_kg_m2: rotor inertia [kg m^2]; pole_pairs: p; Phi_max_Vs: flux [V s];
        T_D_Nm: maximum detent torque [N m]; R_c_ohm: coil resistance [ohm];
        eta2: spring-to-rotor ratio (12:60); b_gt_Nms: rotor viscous loss [N m s].
    Rig:
        arm_length_m: swing-arm radius to the weight's axis [m]; g_m_s2: gravity.
    Extensions (not in the paper; 0 reproduces it):
        L_coil_H: coil inductance [H] (the paper neglects it, Section II B);
        b_gt2_Nms2: quadratic rotor drag, T = -b_gt2 alphad |alphad| [N m s^2];
        T_cgt_Nm: rotor Coulomb friction [N m];
        detent_asym: well-to-well detent imbalance e, T_d = -T_D (1 + e cos p alpha)
            sin 2 p alpha (manufacturing imperfection, Section III A) [-];
        b_m2_Nms2: speed-squared drag on the oscillating weight (air drag on the
            sector, or a bearing whose loss grows with speed), T = -b_m2 phid |phid| [N m s^2];
        T_r_Nm: dry friction of the ratchet while it winds the spring (the pawl on its
            wheel, the barrel's bearing) [N m]: it acts on the weight only against an edge,
            moving into it (the rectifier's winding mode, docs/model.md section 7).
    """

    m_kg: float
    I_cm_kg_m2: float
    L_m: float
    b_m_Nms: float
    T_c_Nm: float
    deadband_deg: float
    eta1: float
    k_Nm_per_rad: float
    I_gt_kg_m2: float
    pole_pairs: int
    Phi_max_Vs: float
    T_D_Nm: float
    R_c_ohm: float
    eta2: float
    b_gt_Nms: float
    arm_length_m: float
    g_m_s2: float
    damping: str = "hybrid"
    # Extensions beyond the paper's model (0 = the paper's model); the discrepancy
    # catalogue (mgs_mj/diagnose) switches them on.
    L_coil_H: float = 0.0
    b_gt2_Nms2: float = 0.0
    T_cgt_Nm: float = 0.0
    detent_asym: float = 0.0
    b_m2_Nms2: float = 0.0
    T_r_Nm: float = 0.0

    # ---- construction -------------------------------------------------------------
    @classmethod
    def nominal(cls, damping: str = "hybrid") -> Params:
        """The nominal parameters with the paper's ``hybrid`` or ``viscous`` damping."""
        raw = json.loads(resources.files("mgs_mj").joinpath("data/nominal-params.json").read_text())
        return cls.from_nested(raw, damping=damping)

    @classmethod
    def from_nested(cls, raw: dict[str, Any], damping: str = "hybrid") -> Params:
        """Build from the nested mgs-params/1 layout of nominal-params.json."""
        _check_damping(damping)
        w, r, s = raw["oscillating_weight"], raw["rectifier"], raw["spring"]
        gen, rig = raw["generator"], raw["rig"]
        d = w["damping"][damping]
        p = cls(
            m_kg=w["m_kg"], I_cm_kg_m2=w["I_cm_kg_m2"], L_m=w["L_m"],
            b_m_Nms=d["b_m_Nms"], T_c_Nm=d["T_c_Nm"],
            deadband_deg=r["deadband_deg"], eta1=r["eta1"],
            k_Nm_per_rad=s["k_Nm_per_rad"],
            I_gt_kg_m2=gen["I_gt_kg_m2"], pole_pairs=gen["pole_pairs"],
            Phi_max_Vs=gen["Phi_max_Vs"], T_D_Nm=gen["T_D_Nm"], R_c_ohm=gen["R_c_ohm"],
            eta2=gen["eta2"], b_gt_Nms=gen["b_gt_Nms"],
            arm_length_m=rig["arm_length_m"], g_m_s2=rig["g_m_s2"], damping=damping,
        )
        p.validate()
        return p

    @classmethod
    def from_file(cls, path: str | Path, damping: str = "hybrid") -> Params:
        """Nominal parameters overridden by a JSON file of flat ``{name: value}`` pairs.

        A ``"damping"`` key in the file selects the damping set before the other
        overrides apply, so ``{"damping": "viscous", "b_m_Nms": 2e-5}`` works.
        """
        path = Path(path)
        raw = read_json_file(path, "parameter file", ParamsError)
        if not isinstance(raw, dict):
            raise ParamsError(f"{path}: expected a JSON object of parameter overrides")
        raw = {k: v for k, v in raw.items() if k not in ("format", "about") and not k.endswith("_note")}
        damping = raw.pop("damping", damping)
        try:
            return cls.nominal(_check_damping(damping)).replace(**raw)
        except ParamsError as exc:
            raise ParamsError(f"{path}: {exc}") from None

    def replace(self, **overrides: Any) -> Params:
        """A copy with ``overrides`` applied and validated.

        Changing ``damping`` alone switches b_m and T_c to that nominal set unless
        they are given too.
        """
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise ParamsError(f"unknown parameter {unknown[0]!r} (known: {', '.join(sorted(names))})")
        if "damping" in overrides and overrides["damping"] != self.damping:
            base = Params.nominal(_check_damping(overrides["damping"]))
            overrides.setdefault("b_m_Nms", base.b_m_Nms)
            overrides.setdefault("T_c_Nm", base.T_c_Nm)
        clean = {}
        for key, value in overrides.items():
            clean[key] = _coerce(key, value, type(getattr(self, key)))
        p = dataclasses.replace(self, **clean)
        p.validate()
        return p

    def scaled(self, radius_scale: float) -> Params:
        """The weight scaled in radius at constant thickness (Section V, Fig. 15).

        Mass goes with area (s^2), eccentricity with s, inertia about the centre of
        mass with s^4; the generator is unchanged, as in the paper.
        """
        s = _coerce("radius_scale", radius_scale, float)
        if s <= 0:
            raise ParamsError(f"radius_scale must be > 0, got {s}")
        return self.replace(m_kg=self.m_kg * s**2, L_m=self.L_m * s, I_cm_kg_m2=self.I_cm_kg_m2 * s**4)

    # ---- derived quantities ---------------------------------------------------------
    @property
    def deadband_rad(self) -> float:
        """Backlash window width [rad]."""
        return math.radians(self.deadband_deg)

    @property
    def J_w(self) -> float:
        """Weight inertia about its axis, I + m L^2 [kg m^2] (denominator of eq. (5))."""
        return self.I_cm_kg_m2 + self.m_kg * self.L_m**2

    def as_dict(self) -> dict[str, Any]:
        """Flat ``{name: value}``: what ``from_file`` reads back."""
        return dataclasses.asdict(self)

    def validate(self) -> None:
        """Raise :class:`ParamsError` on a non-finite or non-physical value."""
        _check_damping(self.damping)
        positive = ("m_kg", "I_cm_kg_m2", "L_m", "eta1", "k_Nm_per_rad", "I_gt_kg_m2",
                    "Phi_max_Vs", "R_c_ohm", "eta2", "arm_length_m")
        nonneg = ("b_m_Nms", "T_c_Nm", "deadband_deg", "T_D_Nm", "b_gt_Nms", "g_m_s2", *EXTENSION_FIELDS)
        for name in positive + nonneg:
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ParamsError(f"{name} must be finite, got {v}")
            if name in positive and v <= 0:
                raise ParamsError(f"{name} must be > 0, got {v}")
            if v < 0:
                raise ParamsError(f"{name} must be >= 0, got {v}")
        if self.pole_pairs < 1:
            raise ParamsError(f"pole_pairs must be a positive integer, got {self.pole_pairs}")
        if self.detent_asym >= 1:
            raise ParamsError(f"detent_asym must be < 1, got {self.detent_asym}")
        if self.deadband_deg >= 360:
            raise ParamsError(f"deadband_deg must be < 360, got {self.deadband_deg}")


def _check_damping(damping: str) -> str:
    if damping not in DAMPING_MODELS:
        raise ParamsError(f"damping must be one of {DAMPING_MODELS}, got {damping!r}")
    return damping


def _show(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _coerce(key: str, value: Any, kind: type) -> Any:
    if kind is str:
        if not isinstance(value, str):
            raise ParamsError(f"{key} must be a string, got {_show(value)}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamsError(f"{key} must be a number, got {_show(value)}")
    try:
        as_float = float(value)
    except OverflowError:
        raise ParamsError(f"{key} is out of range, got {_show(value)}") from None
    if not math.isfinite(as_float):
        raise ParamsError(f"{key} must be finite, got {as_float}")
    if kind is int:
        if as_float != int(as_float):
            raise ParamsError(f"{key} must be an integer, got {_show(value)}")
        return int(as_float)
    return as_float


# The unit each field's name ends in (the names are the paper's symbols plus their SI unit).
_UNIT_SUFFIXES = (("_kg_m2", "kg m^2"), ("_Nm_per_rad", "N m/rad"), ("_Nms2", "N m s^2"), ("_Nms", "N m s"),
                  ("_Nm", "N m"), ("_m_s2", "m/s^2"), ("_Vs", "V s"), ("_ohm", "ohm"), ("_deg", "deg"),
                  ("_kg", "kg"), ("_m", "m"), ("_H", "H"))


def unit_of(name: str) -> str:
    """The unit of the Params field ``name`` ("-" for ratios, counts and labels)."""
    return next((unit for suffix, unit in _UNIT_SUFFIXES if name.endswith(suffix)), "-")


def read_json_file(path: Path, what: str, error: type[ValueError]) -> Any:
    """The JSON content of ``path``; ``error`` (a one-line message naming the file) when
    it is missing or not JSON. ``what`` names the kind of file ("parameter file")."""
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{path}: not valid JSON ({exc})") from None
