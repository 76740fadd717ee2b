"""Does the explanation hold over the whole run? A time-split test of a named explanation.

Static physics acts alike in the first and the second half of a recording; a drifting
channel gain, a coil warming up or a bearing wearing in does not. No static parameter of
the model can tell a drift from a loss (a gain that falls 24 % over the run is fitted as
a larger coil resistance), but the halves can: the explanation's simulation is split at
each recording's middle, both halves of recording and simulation are measured alike
(the recording's noise level and onset threshold), and for each feature j the
recorded-to-simulated ratio of the first half is compared with the second's:

    d_j = ln(rec1_j / sim1_j) - ln(rec2_j / sim2_j),    D = sum_j cap(d_j / s_j)^2

with s_j^2 the sum of the four relative standard errors squared (the pulse-to-pulse
scatter of each half) plus each half's model-error floor (:data:`.compare.FLOORS`, relative
to the recorded half's value) squared. A static misfit in proportion (a channel gain, a
model error common to the halves) cancels in d_j; the floor covers what does not cancel (a
fitted explanation a little off moves the start from rest and the steady swing apart: a
true coil inductance plus a wider deadband, fitted within 8 %, gave D = 88.5 over 33
features without it, 86.9 of it in one feature-rich 6-s recording). Under a static
explanation D is then at most chi^2 with m degrees of freedom (m features all four halves have),
judged by the same 3-sigma noise floor m + 3 sqrt(2m) as every fit
(:func:`.fit.noise_floor`). The compared families are those of a pulse's size and shape
(:data:`SPLIT_FAMILIES`): a half's pulse count and first pulse depend on where the window
cuts the train, not on the physics. docs/diagnosis.md, "It must hold over the whole run".
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from mgs_mj.diagnose.compare import Measured, RecordSpec, cap, model_floor, simulate_record, with_noise
from mgs_mj.diagnose.effects import Model
from mgs_mj.diagnose.features import Feature, voltage_features
from mgs_mj.diagnose.fit import noise_floor
from mgs_mj.io.recording import Recording

SPLIT_FAMILIES = ("energy", "amplitude", "frequency", "scatter")
"""Feature families the halves are compared on (:mod:`.features`)."""


def halves(v: np.ndarray, spec: RecordSpec, t_first_s: float) -> tuple[dict[str, Feature], dict[str, Feature]]:
    """Feature tables of the first and second half of ``spec``'s duration of voltage ``v`` [V]
    whose first sample is at ``t_first_s`` [s], measured with the recording's noise level and
    onset threshold (the split at t0 + duration / 2, as for the recording)."""
    mid = int(round((spec.t0_s + spec.duration_s / 2 - t_first_s) * spec.rate_hz))
    mid = min(max(mid, 1), v.size - 1)
    kw = dict(sigma_v=spec.sigma_v, threshold_v=spec.threshold_v)
    first = voltage_features(v[:mid], spec.rate_hz, spec.load_ohm, t0_s=t_first_s, **kw)
    second = voltage_features(v[mid:], spec.rate_hz, spec.load_ohm, t0_s=t_first_s + mid / spec.rate_hz, **kw)
    return first.table(), second.table()


def split_statistic(rec: tuple[dict[str, Feature], dict[str, Feature]],
                    sim: tuple[dict[str, Feature], dict[str, Feature]]) -> tuple[float, int]:
    """(D, m) of one recording (see the module doc): the m features of :data:`SPLIT_FAMILIES`
    that all four tables have with positive values."""
    tables = (rec[0], sim[0], rec[1], sim[1])
    keys = sorted(k for k, f in rec[0].items() if f.family in SPLIT_FAMILIES
                  and all(k in t and t[k].value > 0 and t[k].se > 0 for t in tables))
    if not keys:
        return 0.0, 0
    v = np.array([[t[k].value for t in tables] for k in keys])
    rel = np.array([[t[k].se / t[k].value for t in tables] for k in keys])
    floors = np.array([model_floor(rec[0][k]) for k in keys])  # (rel, abs) per feature
    model2 = 2.0 * floors[:, 0] ** 2 + (floors[:, 1] / v[:, 0]) ** 2 + (floors[:, 1] / v[:, 2]) ** 2
    d = np.log(v[:, 0] / v[:, 1]) - np.log(v[:, 2] / v[:, 3])
    z = cap(d / np.sqrt(np.sum(rel**2, axis=1) + model2))
    return float(np.sum(z * z)), len(keys)


@dataclasses.dataclass(frozen=True)
class Stationarity:
    """The time-split test of an explanation.

    Attributes:
        statistic: D summed over the recordings; n: features compared (m).
        per_record: {recording name: (D, m)}.
    """

    statistic: float
    n: int
    per_record: dict[str, tuple[float, int]]

    @property
    def floor(self) -> float:
        """The largest D within the noise floor (3 sigma of chi^2 with n degrees of freedom)."""
        return noise_floor(self.n) if self.n else 0.0

    @property
    def passed(self) -> bool:
        """Whether the halves agree within the noise floor (True when nothing could be compared)."""
        return self.n == 0 or self.statistic <= self.floor

    def worst(self) -> str:
        """The recording whose halves disagree most (by D - m)."""
        return max(self.per_record, key=lambda k: self.per_record[k][0] - self.per_record[k][1])

    def to_json(self) -> dict[str, Any]:
        """Plain-type document (the diagnosis JSON's ``stationarity``)."""
        return {"statistic": self.statistic, "n_features": self.n, "floor": self.floor, "passed": self.passed,
                "per_record": {k: {"statistic": d, "n_features": m} for k, (d, m) in self.per_record.items()}}


def time_split(measured: Sequence[Measured], recordings: Sequence[Recording], model: Model,
               steps: tuple[float | None, float]) -> Stationarity:
    """The time-split test of ``model`` on the ``measured`` recordings (:func:`.compare.measure`
    of each of ``recordings``, in order), simulated with ``steps`` (rigid step, rotor sub-step
    [s]). The simulation's noise is the recording's, as in the fit."""
    per = {}
    for m, rec in zip(measured, recordings, strict=True):
        spec = m.spec
        v_sim = with_noise(spec, simulate_record(spec, model, steps))
        per[spec.name] = split_statistic(halves(rec.v_load_V, spec, float(rec.t_s[0])), halves(v_sim, spec, 0.0))
    return Stationarity(float(sum(d for d, _ in per.values())), int(sum(m for _, m in per.values())), per)
