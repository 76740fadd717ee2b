"""Design variables: what a designer may change, within physical bounds, with the
couplings made explicit (Section V of the paper: the deadband of Fig. 14 and the
rotor radius of Fig. 15).

=================  ======  ===============  =====================================================
name               unit    default bounds   what changes
=================  ======  ===============  =====================================================
deadband_deg       deg     0 .. 20          the rectifier's backlash window
radius_scale       -       0.8 .. 1.25      the weight's radius at constant thickness: mass ~ s^2,
                                            eccentricity ~ s, inertia about the CoM ~ s^4
                                            (:meth:`Params.scaled`)
k_Nm_per_rad       N m/rad 0.5 .. 2 x nom.  the spiral spring's stiffness, eq. (9)
turns_scale        -       0.6 .. 1.6       coil turns N / N0 (a rewound coil): flux ~ N,
                                            coil resistance ~ N^2
load_ohm           ohm     200 .. 10000     the load resistance R_l (log scale)
=================  ======  ===============  =====================================================

Bounds may be narrowed or moved (``deadband_deg=2:12``) within each variable's
physical range; outside it, or for an unknown name, :class:`DesignError` says which.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

from mgs_mj.params import Params

NOMINAL_LOAD_OHM = 550.0
"""The load of the nominal design [ohm] (the paper's lower test load)."""


class DesignError(ValueError):
    """An unknown design variable or bounds outside its physical range."""


@dataclasses.dataclass(frozen=True)
class Variable:
    """One design variable: bounds [low, high] within the physical range ``limits``.

    ``apply(params, load_ohm, value) -> (params, load_ohm)``; ``nominal(params)`` its
    value in the nominal design; ``log``: searched on a log scale.
    """

    name: str
    unit: str
    low: float
    high: float
    limits: tuple[float, float]
    log: bool
    apply: Callable[[Params, float, float], tuple[Params, float]]
    nominal: Callable[[Params], float]
    doc: str

    def with_bounds(self, low: float, high: float) -> Variable:
        """The variable searched on [low, high] (checked against its physical range)."""
        lo, hi = self.limits
        if not (math.isfinite(low) and math.isfinite(high) and lo <= low < high <= hi):
            raise DesignError(f"{self.name}: bounds {low:g}:{high:g} are outside its physical range "
                              f"{lo:g}:{hi:g} {self.unit} (or not low < high)")
        return dataclasses.replace(self, low=float(low), high=float(high))


def _rewind(p: Params, load: float, n: float) -> tuple[Params, float]:
    return p.replace(Phi_max_Vs=p.Phi_max_Vs * n, R_c_ohm=p.R_c_ohm * n * n), load


_K0 = Params.nominal().k_Nm_per_rad
VARIABLES: dict[str, Variable] = {v.name: v for v in (
    Variable("deadband_deg", "deg", 0.0, 20.0, (0.0, 60.0), False,
             lambda p, r, x: (p.replace(deadband_deg=x), r), lambda p: p.deadband_deg,
             "the rectifier's backlash window (Fig. 14)"),
    Variable("radius_scale", "-", 0.8, 1.25, (0.5, 1.4), False,
             lambda p, r, x: (p.scaled(x), r), lambda p: 1.0,
             "the weight's radius at constant thickness (Fig. 15): mass ~ s^2, L ~ s, I ~ s^4"),
    Variable("k_Nm_per_rad", "N m/rad", 0.5 * _K0, 2.0 * _K0, (0.1 * _K0, 10 * _K0), True,
             lambda p, r, x: (p.replace(k_Nm_per_rad=x), r), lambda p: p.k_Nm_per_rad,
             "the spiral spring's stiffness, eq. (9)"),
    Variable("turns_scale", "-", 0.6, 1.6, (0.25, 4.0), True, _rewind, lambda p: 1.0,
             "coil turns N / N0: flux ~ N, coil resistance ~ N^2"),
    Variable("load_ohm", "ohm", 200.0, 10_000.0, (10.0, 1e6), True,
             lambda p, r, x: (p, x), lambda p: NOMINAL_LOAD_OHM, "the load resistance R_l"),
)}


def parse_vars(spec: str | Sequence[str]) -> list[Variable]:
    """``"deadband_deg,load_ohm=300:3000"`` (or a list of such items) -> the variables."""
    items = [s.strip() for s in (spec.split(",") if isinstance(spec, str) else spec) if s.strip()]
    out: list[Variable] = []
    for item in items:
        name, _, bounds = item.partition("=")
        if name not in VARIABLES:
            raise DesignError(f"unknown design variable {name!r} (known: {', '.join(VARIABLES)})")
        var = VARIABLES[name]
        if bounds:
            lo, sep, hi = bounds.partition(":")
            try:
                var = var.with_bounds(float(lo), float(hi)) if sep else None
            except ValueError as exc:
                raise DesignError(str(exc) if isinstance(exc, DesignError) else
                                  f"{name}: bounds must be LOW:HIGH numbers, got {bounds!r}") from None
            if var is None:
                raise DesignError(f"{name}: bounds must be LOW:HIGH, got {bounds!r}")
        if any(v.name == name for v in out):
            raise DesignError(f"design variable {name!r} given twice")
        out.append(var)
    if not out:
        raise DesignError("no design variables given")
    return out


def build(base: Params, design: dict[str, float]) -> tuple[Params, float]:
    """(params, load_ohm) of ``design`` ({variable: value}) applied to ``base`` in a fixed
    order (radius before the others, so a scaled weight keeps its own deadband)."""
    params, load = base, NOMINAL_LOAD_OHM
    for name in VARIABLES:  # the table's order
        if name in design:
            params, load = VARIABLES[name].apply(params, load, float(design[name]))
    params.validate()
    return params, load


def nominal_design(base: Params, variables: Sequence[Variable]) -> dict[str, float]:
    """The nominal MGS in these variables' coordinates."""
    return {v.name: float(v.nominal(base)) for v in variables}
