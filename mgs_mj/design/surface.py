"""Response-surface proposals for the search: the maximiser, within the bounds, of the
quadratic least-squares fit to the best trials so far (in unit coordinates, log where a
variable is searched on a log scale).

The day's energy is a smooth function of the design variables (power changes smoothly
with the load, the deadband, the spring and the weight's size; the discreteness of jump
counts averages out over a day's runs), so once there are enough trials a quadratic
model points at the optimum far faster than TPE's density estimate alone. The search
alternates: a surface proposal when it is new, TPE otherwise (and while there are too
few trials to fit).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import minimize

from mgs_mj.design.variables import Variable

MIN_DISTANCE = 0.02
"""A proposal closer than this (unit coordinates) to a tried design is not new."""


def to_unit(v: Variable, x: float) -> float:
    """``x`` in ``v``'s bounds as a coordinate in [0, 1] (log-scaled when ``v.log``)."""
    if v.log:
        return (math.log(x) - math.log(v.low)) / (math.log(v.high) - math.log(v.low))
    return (x - v.low) / (v.high - v.low)


def from_unit(v: Variable, z: float) -> float:
    """The inverse of :func:`to_unit`."""
    z = min(1.0, max(0.0, float(z)))
    x = math.exp(math.log(v.low) + z * (math.log(v.high) - math.log(v.low))) if v.log else v.low + z * (v.high - v.low)
    return float(min(v.high, max(v.low, x)))  # exp(log(high)) may round just past high


def _features(z: np.ndarray, full: bool = True) -> np.ndarray:
    """1, z_i, and z_i z_j (all pairs when ``full``, squares only otherwise)."""
    n = z.shape[1]
    cols = [np.ones(z.shape[0])] + [z[:, i] for i in range(n)]
    pairs = itertools.combinations_with_replacement(range(n), 2) if full else ((i, i) for i in range(n))
    cols += [z[:, i] * z[:, j] for i, j in pairs]
    return np.column_stack(cols)


def n_coefficients(n_vars: int) -> int:
    """Coefficients of a full quadratic in ``n_vars`` variables."""
    return 1 + n_vars + n_vars * (n_vars + 1) // 2


def proposal(designs: Sequence[dict[str, float]], energies: Sequence[float],
             variables: Sequence[Variable]) -> dict[str, float] | None:
    """The surface's maximiser, or None when there are too few trials or it is not new.

    With fewer trials than a full quadratic needs, the surface has no cross terms."""
    n = len(variables)
    full = len(designs) > n_coefficients(n)
    k = n_coefficients(n) if full else 1 + 2 * n
    if len(designs) < k + 1:
        return None
    z = np.array([[to_unit(v, d[v.name]) for v in variables] for d in designs])
    e = np.asarray(energies, dtype=float)
    keep = np.argsort(-e)[: max(k + 1, min(len(e), 2 * k))]  # the better trials: a local fit
    scale = max(float(np.max(np.abs(e[keep]))), 1e-300)
    coef, *_ = np.linalg.lstsq(_features(z[keep], full), e[keep] / scale, rcond=None)
    res = minimize(lambda x: -float((_features(x[None, :], full) @ coef)[0]), z[keep[0]], method="L-BFGS-B",
                   bounds=[(0.0, 1.0)] * n)
    best = np.clip(res.x, 0.0, 1.0)
    if np.min(np.linalg.norm(z - best[None, :], axis=1)) < MIN_DISTANCE:
        return None
    return {v.name: from_unit(v, x) for v, x in zip(variables, best, strict=True)}
