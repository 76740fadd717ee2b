"""The catalogue of candidate left-out effects: physical extensions of the model.

Each :class:`Effect` is a small, named extension of the baseline model with
parameters (unit, bounds, a typical size), the level of the model it acts on and
the signature it is expected to leave in a recording. All but one switch on
fields of :class:`mgs_mj.params.Params` (the paper's parameters and the
simulator's extensions, all 0 = the paper's model); ``imu_offset`` is an
excitation transform implemented here: an IMU at an in-plane offset r from the
weight's axis reads

    f_imu = f_axis + wd_z z x r + w_z z x (w_z z x r)
          = f_axis + wd_z (-r_y, r_x) - w_z^2 (r_x, r_y),

so the recorded table is mapped back to the axis (:func:`axis_table`) before
simulating. :func:`offset_table` is the forward map (used to make test data).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
from scipy.interpolate import CubicSpline

from mgs_mj.motion.excitation import ImuTable
from mgs_mj.params import Params

LEVELS = ("excitation", "waveform", "both")
"""Where an effect acts: on how fast the spring winds (pulse timing), on the release
itself (pulse waveform and energy), or on both."""


@dataclasses.dataclass(frozen=True)
class EffectParam:
    """One fitted parameter of an effect.

    Attributes:
        name: a Params field, or an excitation-transform parameter (``r_x_m``, ``r_y_m``).
        unit: SI unit.
        lo, hi: bounds; multiples of the baseline value when ``relative``.
        ref: typical size of a change (the screening probe), a fraction of the
            baseline value when ``relative``.
        scale: the fit works in u = asinh(value / scale): linear below the scale
            (so 0 and sign changes are reachable), logarithmic above it; a relative
            parameter uses 1e-3 of its baseline (logarithmic).
        relative: bounds and ref are relative to the baseline value.
        only_without: fitted only when the baseline's field of this name is 0 (see the
            ``weight_coulomb`` entry); "" = always fitted.
    """

    name: str
    unit: str
    lo: float
    hi: float
    ref: float
    scale: float = 1.0
    relative: bool = False
    only_without: str = ""

    def baseline(self, base: Params) -> float:
        """The parameter's value in the baseline model."""
        return float(getattr(base, self.name)) if hasattr(base, self.name) else 0.0

    def bounds(self, base: Params) -> tuple[float, float]:
        """Absolute bounds for this baseline."""
        b = self.baseline(base)
        return (self.lo * b, self.hi * b) if self.relative else (self.lo, self.hi)

    def probe(self, base: Params) -> float:
        """The screening probe: the baseline plus a typical change (minus, at the upper bound)."""
        b = self.baseline(base)
        step = self.ref * b if self.relative else self.ref
        return b + step if b + step <= self.bounds(base)[1] else b - step

    def _s(self, base: Params) -> float:
        return 1e-3 * self.baseline(base) if self.relative else self.scale

    def to_u(self, value: float, base: Params) -> float:
        """Fit coordinate of a value, asinh(value / scale)."""
        return math.asinh(value / self._s(base))

    def from_u(self, u: float, base: Params) -> float:
        """Value of a fit coordinate, clipped to the bounds."""
        lo, hi = self.bounds(base)
        return min(hi, max(lo, self._s(base) * math.sinh(u)))

    def u_bounds(self, base: Params) -> tuple[float, float]:
        """Bounds in the fit coordinate."""
        lo, hi = self.bounds(base)
        return self.to_u(lo, base), self.to_u(hi, base)

    def dvalue_du(self, u: float, base: Params) -> float:
        """d value / d u at u."""
        return self._s(base) * math.cosh(u)


@dataclasses.dataclass(frozen=True)
class Model:
    """A model to simulate: parameters plus an IMU offset (the excitation transform).

    Attributes:
        params: mechanism parameters.
        imu_offset_m: (r_x, r_y) of the IMU from the weight's axis [m] in the housing plane.
    """

    params: Params
    imu_offset_m: tuple[float, float] = (0.0, 0.0)


@dataclasses.dataclass(frozen=True)
class Effect:
    """A candidate left-out effect.

    Attributes:
        id: catalogue id.
        title: what is missing, as a noun phrase ("coil inductance (neglected in the paper)").
        level: one of :data:`LEVELS`.
        params: the fitted parameters (the first is the primary one).
        signature: what it does to a recording.
        source: where the paper says its model leaves it out or approximates it.
        imu_only: acts only on IMU recordings.
        grid: screening grid points per parameter (0: 8 for one parameter, 5 per axis for two).
        place: where it acts (a body, the rectifier, the circuit, the IMU mounting) and
        form: what form it takes there (dry friction, viscous damping, ...): set by the
            effect grammar (:mod:`.grammar`) from the entry's cell; "" outside it.
        mode: the mechanism's mode it acts in, as a clause ("while it winds the spring"),
            "" when it acts in every mode (see :data:`.grammar.MODES`).
    """

    id: str
    title: str
    level: str
    params: tuple[EffectParam, ...]
    signature: str
    source: str
    imu_only: bool = False
    grid: int = 0
    place: str = ""
    form: str = ""
    mode: str = ""

    @property
    def grid_points(self) -> int:
        """Screening grid points per parameter."""
        return self.grid or (8 if len(self.params) == 1 else 5)

    def model(self, base: Params, values: Mapping[str, float]) -> Model:
        """The baseline with this effect's parameters set to ``values``."""
        fields = {k: v for k, v in values.items() if hasattr(base, k)}
        offset = (float(values.get("r_x_m", 0.0)), float(values.get("r_y_m", 0.0)))
        return Model(base.replace(**fields) if fields else base, offset)

    def for_baseline(self, base: Params) -> Effect:
        """This effect as fitted against ``base``: without the parameters whose
        ``only_without`` field the baseline already has."""
        keep = tuple(p for p in self.params if not (p.only_without and getattr(base, p.only_without)))
        return self if keep == self.params else dataclasses.replace(self, params=keep)

    def baseline_values(self, base: Params) -> dict[str, float]:
        """The parameters' values in the baseline model."""
        return {p.name: p.baseline(base) for p in self.params}

    @property
    def plain(self) -> str:
        """Its plain-language name built from place, form and mode ("speed-squared drag on the
        rotor", "dry (Coulomb) friction on the ratchet rectifier while it winds the spring");
        the title outside the grammar."""
        if not self.place:
            return self.title
        return f"{self.form} on the {self.place}" + (f" {self.mode}" if self.mode else "")

    def line(self) -> str:
        """One line for ``mgs-mj effects``."""
        ps = ", ".join(f"{p.name} [{p.unit}]" for p in self.params)
        where = f" [{self.plain}]" if self.place else ""
        return f"{self.id:22s} {self.title}{where} ({ps}); {self.signature}"


CATALOGUE: tuple[Effect, ...] = (
    Effect("weight_coulomb", "Coulomb (dry) friction on the oscillating weight", "excitation",
           (EffectParam("T_c_Nm", "N m", 0.0, 3e-4, 4e-5, 1e-5),
            # Against a viscous-only baseline (T_c = 0), adding dry friction splits the fitted
            # viscous loss into a dry and a smaller viscous part (the paper's hybrid set, eq. (5),
            # Fig. 9), so b_m is refitted too. A baseline that already has T_c > 0 keeps its b_m:
            # a changed b_m there is the separate weight_viscous effect, and fitting both would
            # make T_c and b_m trade off against each other on short recordings.
            EffectParam("b_m_Nms", "N m s", 0.0, 1e-4, 1e-5, 1e-6, only_without="T_c_Nm")),
           "an excitation threshold: weak drives lose their pulses, the pulse rate drops most where the "
           "weight moves least; pulse waveform unchanged",
           "Section II B eq. (5) and Fig. 9: hybrid viscous + Coulomb bearing losses vs viscous only"),
    Effect("weight_viscous", "a viscous bearing loss of the weight off its nominal value", "excitation",
           (EffectParam("b_m_Nms", "N m s", 0.0, 1e-4, 1e-5, 1e-6),),
           "pulse rate changes most at fast (strong) drives, no cut-off; waveform unchanged",
           "Section IV A: damping parameters from a manual fit"),
    Effect("deadband", "a rectifier backlash (deadband) off its nominal 10 deg", "excitation",
           (EffectParam("deadband_deg", "deg", 0.0, 30.0, 5.0, 5.0),),
           "each reversal wastes more (less) swing: pulse rate drops most at small amplitudes, "
           "threshold moves; waveform unchanged",
           "Section II B: 'a backlash deadband of approximately 10 deg'; Fig. 14"),
    Effect("spring_stiffness", "a spiral-spring stiffness off its calibrated value", "both",
           (EffectParam("k_Nm_per_rad", "N m/rad", 0.4, 2.5, 0.2, relative=True),),
           "break-away energy (T_D/eta2)^2/(2k): pulse energy and pulse interval scale together as 1/k; "
           "detent ringing unchanged",
           "not given in the paper (calibrated, docs/model.md)"),
    Effect("detent_torque", "a maximum detent torque off its nominal value", "both",
           (EffectParam("T_D_Nm", "N m", 0.4, 2.5, 0.15, relative=True),),
           "pulse energy and interval scale as T_D^2, the detent ringing frequency as sqrt(T_D)",
           "Section II B eq. (11): sinusoidal approximation of the detent, T_D measured"),
    Effect("flux", "a rotor flux linkage Phi_max off its nominal value", "waveform",
           (EffectParam("Phi_max_Vs", "V s", 0.4, 2.5, 0.15, relative=True),),
           "stronger electrical damping: slower rotor (lower frequency at the peak), shorter pulses, "
           "pulse timing unchanged",
           "Table I prints 7.0e-3 V s, the project uses 7.0e-4 (docs/model.md)"),
    Effect("coil_inductance", "coil inductance (neglected in the paper)", "waveform",
           (EffectParam("L_coil_H", "H", 0.0, 1.0, 0.1, 0.02),),
           "current lags the EMF at the 0.5-1 kHz peak: less electrical damping, lower peak voltage at "
           "higher frequency, more so at small loads; timing unchanged",
           "Section II B: 'the inductance of the coil is neglected'; Section III A: optimal load above R_c"),
    Effect("rotor_quadratic_drag", "speed-squared (aerodynamic or gear) drag on the rotor", "waveform",
           (EffectParam("b_gt2_Nms2", "N m s^2", 0.0, 3e-11, 3e-12, 5e-13),),
           "damping that grows with speed: lower peak voltage and frequency at the pulse peak, little "
           "change in the later decay",
           "Section IV A, Fig. 6: 'nonlinear time-varying damping pattern that exists in the later decay'"),
    Effect("rotor_coulomb", "dry friction on the rotor and gear train", "waveform",
           (EffectParam("T_cgt_Nm", "N m", 0.0, 5e-6, 5e-7, 1e-7),),
           "a constant drag that matters when the rotor is slow: the later decay and ringing die early, "
           "the pulse peak is unchanged",
           "Section IV A, Fig. 6: the later decay is not matched by a viscous rotor damper"),
    Effect("detent_imbalance", "a well-to-well detent imbalance (a manufacturing imperfection)", "waveform",
           (EffectParam("detent_asym", "-", 0.0, 0.8, 0.2, 0.04),),
           "break-away torque depends on the rotor's resting well: pulse energies split into two "
           "levels (pulse-to-pulse scatter up), mean energy up",
           "Section III A: 'significant inconsistency ... manufacturing imperfections ... the maximum "
           "detent torque may depend on the resting position of the magnetic rotor'"),
    Effect("imu_offset", "an IMU offset from the weight's axis", "excitation",
           (EffectParam("r_x_m", "m", -0.1, 0.1, 0.02, 0.01), EffectParam("r_y_m", "m", -0.1, 0.1, 0.02, 0.01)),
           "only IMU-driven recordings disagree (pulse rate and count); bench-top recordings fit",
           "Section IV C: 'the IMU is placed on the top of the Kinetron MGS, and therefore experiences a "
           "slightly different excitation'", imu_only=True, grid=7),
)


def by_id(effect_id: str) -> Effect:
    """The catalogue entry ``effect_id`` (ValueError naming the known ids otherwise)."""
    for e in CATALOGUE:
        if e.id == effect_id:
            return e
    raise ValueError(f"unknown effect {effect_id!r} (known: {', '.join(e.id for e in CATALOGUE)})")


def _planar_terms(table: ImuTable) -> tuple[np.ndarray, np.ndarray]:
    """(w_z, wd_z) at the table's samples, wd_z from the same C2 spline the simulator uses."""
    spline = CubicSpline(table.t_s, table.gyro[:, 2])
    return table.gyro[:, 2], spline(table.t_s, 1)


def offset_table(table: ImuTable, r_m: tuple[float, float]) -> ImuTable:
    """What an IMU at in-plane offset ``r_m`` [m] reads, given the table at the weight's axis."""
    rx, ry = r_m
    w, wd = _planar_terms(table)
    acc = table.acc.copy()
    acc[:, 0] += -wd * ry - w * w * rx
    acc[:, 1] += wd * rx - w * w * ry
    return ImuTable(table.t_s, acc, table.gyro)


def axis_table(table: ImuTable, r_m: tuple[float, float]) -> ImuTable:
    """The specific force at the weight's axis from an IMU at in-plane offset ``r_m`` [m]
    (the inverse of :func:`offset_table`; the gyro of a rigid body is the same everywhere)."""
    rx, ry = r_m
    if rx == 0.0 and ry == 0.0:
        return table
    w, wd = _planar_terms(table)
    acc = table.acc.copy()
    acc[:, 0] -= -wd * ry - w * w * rx
    acc[:, 1] -= wd * rx - w * w * ry
    return ImuTable(table.t_s, acc, table.gyro)
