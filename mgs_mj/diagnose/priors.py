"""Plausibility priors on the quantities the paper measured (see docs/diagnosis.md).

The paper prints its measured values without error bars: Table I to two significant
figures, the rectifier's deadband as "approximately 10 deg" (Section II B), the
damping pair (b_m, T_c) of each damping model from a manual fit (Section IV A, Fig. 9).
Each gets a prior whose width is the value's stated precision: the rounding of the
printed value (a uniform interval of one unit of the last printed digit, standard
deviation half a unit / sqrt(3)) combined with :data:`MEASURED_FLOOR` for a measured
quantity; a manually fitted loss is known to a factor (log-normal). A candidate's
prior penalty is sum(z^2) over the priors, relative to the baseline's own, z the
number of standard deviations from the paper's value; it enters the penalised
likelihood of :func:`mgs_mj.diagnose.fit.penalised`.
"""

from __future__ import annotations

import dataclasses
import math

from mgs_mj.params import Params

MEASURED_FLOOR = 0.05
"""Least relative standard deviation of a quantity the paper measured (it states none)."""
FIT_FACTOR_TC = 2.0
"""A manually fitted Coulomb torque T_c is known to this factor (one log-normal sigma)."""
FIT_FACTOR_BM = 3.0
"""A manually fitted viscous loss b_m is known to this factor: within the hybrid model it
carries a small part of the loss (the viscous-only fit is 20x larger), so it is loosely pinned."""
LOG_FLOOR = 1e-2
"""A log-normal prior's value is floored at this fraction of its centre (a loss switched off
counts as 100x below the paper's), so a zero value has a finite penalty."""


def _digit_sigma(centre: float, unit: float) -> float:
    """Standard deviation of a printed value: the rounding (one ``unit`` of its last
    printed digit, uniform) combined with the measured-quantity floor."""
    return math.hypot(0.5 * unit / math.sqrt(3.0), MEASURED_FLOOR * centre)


@dataclasses.dataclass(frozen=True)
class Prior:
    """A prior on one Params field.

    Attributes:
        name: the Params field; symbol: its symbol in the paper.
        sigma: standard deviation (field units; Gaussian) or, when ``log``, of ln(value).
        log: log-normal (a value known to a factor) instead of Gaussian.
        source: where the paper states the value.
    """

    name: str
    symbol: str
    sigma: float
    log: bool
    source: str

    def centre(self, model: Params) -> float:
        """The paper's value for this model: a damping pair belongs to its damping model
        (the hybrid fit when the model has dry friction T_c > 0, else the viscous-only fit)."""
        damping = "hybrid" if model.T_c_Nm > 0 else "viscous"
        return float(getattr(Params.nominal(damping), self.name))

    def z(self, model: Params) -> float:
        """Standard deviations of ``model``'s value from the paper's (0 where the prior does not apply)."""
        c, v = self.centre(model), float(getattr(model, self.name))
        if self.log:
            return math.log(max(v, LOG_FLOOR * c) / c) / self.sigma if c > 0 else 0.0
        return (v - c) / self.sigma


_HYB = Params.nominal("hybrid")
PRIORS: tuple[Prior, ...] = (
    Prior("Phi_max_Vs", "Phi_max", _digit_sigma(_HYB.Phi_max_Vs, 0.1e-4), False,
          "Table I (7.0 x 10^-3 printed; 7.0 x 10^-4 in this project, docs/model.md)"),
    Prior("T_D_Nm", "T_D", _digit_sigma(_HYB.T_D_Nm, 0.1e-5), False,
          "Table I and Section II B eq. (11): T_D 'experimentally obtained', 1.1 x 10^-5 N m"),
    Prior("R_c_ohm", "R_c", _digit_sigma(_HYB.R_c_ohm, 0.1e2), False, "Table I: coil resistance 3.2 x 10^2 ohm"),
    Prior("I_gt_kg_m2", "I_gt", _digit_sigma(_HYB.I_gt_kg_m2, 0.1e-11), False,
          "Table I: rotor inertia 5.5 x 10^-11 kg m^2"),
    Prior("I_cm_kg_m2", "I", _digit_sigma(_HYB.I_cm_kg_m2, 0.1e-7), False,
          "Table I: weight inertia about its centre of mass 2.6 x 10^-7 kg m^2"),
    Prior("L_m", "L", _digit_sigma(_HYB.L_m, 0.1e-3), False, "Table I: eccentricity 6.6 x 10^-3 m"),
    Prior("eta2", "eta2", _digit_sigma(_HYB.eta2, 0.0), False,
          "Table I: spring to microgenerator ratio 12:60 (a ratio of tooth counts; the measured-quantity floor "
          "stands for another build of the train)"),
    Prior("deadband_deg", "deadband", 5.0 / math.sqrt(3.0), False,
          "Section II B: 'a backlash deadband of approximately 10 deg' (to the nearest 10 deg)"),
    Prior("T_c_Nm", "T_c", math.log(FIT_FACTOR_TC), True,
          "Section IV A, Fig. 9: the hybrid damping fit, T_c = 7.5e-5 N m (manual fit)"),
    Prior("b_m_Nms", "b_m", math.log(FIT_FACTOR_BM), True,
          "Section IV A, Fig. 9: b_m = 1.5e-6 N m s (hybrid) or 3e-5 N m s (viscous only), manual fits"),
)


def _applies(p: Prior, model: Params) -> bool:
    return not (p.name == "T_c_Nm" and model.T_c_Nm == 0)  # a viscous-only model has no T_c to measure


def prior_z(model: Params, base: Params) -> dict[str, float]:
    """{field: z} of the measured quantities ``model`` changes from ``base``."""
    return {p.name: p.z(model) for p in PRIORS
            if _applies(p, model) and getattr(model, p.name) != getattr(base, p.name)}


def prior_sum(model: Params) -> float:
    """-2 ln prior of ``model`` up to a constant: the sum of z^2 over the priors that apply to it."""
    return sum(p.z(model) ** 2 for p in PRIORS if _applies(p, model))


def prior_penalty(model: Params, base: Params) -> float:
    """-2 ln prior of ``model`` relative to ``base``: sum of z^2 over the priors, minus the baseline's
    (never below -:func:`prior_sum` of ``base``)."""
    return prior_sum(model) - prior_sum(base)


def implausibility(model: Params, base: Params, min_z: float = 2.0) -> str:
    """Plain words for the measured quantities ``model`` moves by at least ``min_z`` sigma
    ("needs Phi_max x0.60, 8.0 sigma from the paper's measurement (Table I ...)"), or ""."""
    parts = []
    for name, z in prior_z(model, base).items():
        if abs(z) >= min_z:
            p = next(q for q in PRIORS if q.name == name)
            ratio = float(getattr(model, name)) / p.centre(model)
            parts.append(f"needs {p.symbol} x{ratio:.2f}, {abs(z):.1f} sigma from the paper's measurement "
                         f"({p.source})")
    return "; ".join(parts)
