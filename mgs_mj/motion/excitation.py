"""Excitations: what drives the housing, as the inertial load on the weight.

Both kinds give, at any time t [s], the planar inputs of eq. (5) in the housing
frame (docs/model.md, "Frames and the inertial load"):

    f_x, f_y   specific force at the weight's axis [m/s^2] (raw accelerometer),
    w_z        housing angular rate about the weight's axis [rad/s] (raw gyro),
    wd_z       housing angular acceleration about that axis [rad/s^2],

and the inertial torque on the weight ``A = m L (f_x sin phi - f_y cos phi) - J wd_z``.
The bench excitation is the swing arm th(t) = amp sin(2 pi f t) in closed form; the
IMU excitation interpolates a 6-axis table with C2 cubic splines (so wd_z, the
spline's derivative, is continuous).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from mgs_mj.params import Params
from mgs_mj.physics.weight import inertial_load


@dataclasses.dataclass(frozen=True)
class BenchExcitation:
    """The swing arm of Section III A: th(t) = amp sin(2 pi f t) from the vertical.

    Attributes:
        freq_hz: drive frequency [Hz].
        amp_deg: drive amplitude [deg].

    The rig's geometry (arm length R, gravity g) is not part of the drive: it lives
    in :class:`~mgs_mj.params.Params` (``arm_length_m``, ``g_m_s2``), the one place
    the MJCF mount and the inertial load both read it from.
    """

    freq_hz: float
    amp_deg: float

    @property
    def label(self) -> str:
        """A name for tables and reports (a sweep's run key uses it)."""
        return f"bench {self.freq_hz:g} Hz {self.amp_deg:g} deg"

    def arm(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arm angle [rad], rate [rad/s] and acceleration [rad/s^2] at t."""
        w = 2 * math.pi * self.freq_hz
        a = math.radians(self.amp_deg)
        s, c = np.sin(w * np.asarray(t)), np.cos(w * np.asarray(t))
        return a * s, a * w * c, -a * w * w * s

    def inertial(self, t: np.ndarray | float, rig: Params) -> tuple[np.ndarray, ...]:
        """(f_x, f_y, w_z, wd_z) at t on the rig of ``rig`` (see :func:`swing_arm_inertial`)."""
        return swing_arm_inertial(*self.arm(t), rig.arm_length_m, rig.g_m_s2)


def swing_arm_inertial(th, thd, thdd, arm_length_m: float, g_m_s2: float) -> tuple[np.ndarray, ...]:
    """(f_x, f_y, w_z, wd_z) at the weight's axis of a housing at ``arm_length_m`` on an
    arm at angle th [rad], rate thd [rad/s] and acceleration thdd [rad/s^2] from the
    downward vertical (docs/model.md): f_x = R thdd + g sin th, f_y = R thd^2 + g cos th,
    w_z = thd, wd_z = thdd."""
    return arm_length_m * thdd + g_m_s2 * np.sin(th), arm_length_m * thd**2 + g_m_s2 * np.cos(th), thd, thdd


def float_array(value: Any, name: str, ndim: int, keep_float32: bool = False) -> np.ndarray:
    """``value`` as a float64 array of ``ndim`` dimensions (ValueError naming ``name``
    otherwise); with ``keep_float32`` a float32 array (a memory-mapped voltage) is kept as it is."""
    arr = np.asanyarray(value)  # a memmap stays one
    if arr.dtype != np.float64 and not (keep_float32 and arr.dtype == np.float32):
        arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, got shape {arr.shape}")
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class ImuTable:
    """A raw 6-axis IMU table on the housing (the content of mgs-recording/1 ``imu.csv``),
    and the excitation it makes: C2 cubic splines through it give the inputs of eq. (5).

    Attributes:
        t_s: sample times (N,) [s], uniform and increasing.
        acc: accelerometer specific force (N, 3) [m/s^2], housing frame (reads +9.81 up at rest).
        gyro: gyroscope angular rate (N, 3) [rad/s], housing frame.
        label: a name for tables and reports (not part of equality).

    Only the in-plane specific force (x, y) and the rate about z act on the weight.
    Equality compares the arrays exactly.
    """

    t_s: np.ndarray
    acc: np.ndarray
    gyro: np.ndarray
    label: str = ""

    def __post_init__(self) -> None:
        t = float_array(self.t_s, "ImuTable.t_s", 1)
        acc = float_array(self.acc, "ImuTable.acc", 2)
        gyro = float_array(self.gyro, "ImuTable.gyro", 2)
        if t.size < 2 or acc.shape != (t.size, 3) or gyro.shape != (t.size, 3):
            raise ValueError(f"ImuTable needs t_s (N>=2,), acc (N,3), gyro (N,3); "
                             f"got {t.shape}, {acc.shape}, {gyro.shape}")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "acc", acc)
        object.__setattr__(self, "gyro", gyro)

    @property
    def rate_hz(self) -> float:
        """Mean sample rate [Hz]."""
        return (self.t_s.size - 1) / float(self.t_s[-1] - self.t_s[0])

    @property
    def span_s(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.t_s[-1] - self.t_s[0])

    @functools.cached_property
    def sha256(self) -> str:
        """Digest of the table's arrays (a sweep's run key; computed once: the arrays are not
        to be changed in place)."""
        h = hashlib.sha256()
        for a in (self.t_s, self.acc, self.gyro):
            h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
        return h.hexdigest()[:20]

    def named(self, label: str) -> ImuTable:
        """The same table under another label."""
        return dataclasses.replace(self, label=label)

    @functools.cached_property
    def _splines(self) -> tuple[CubicSpline, ...]:
        t = self.t_s
        wz = CubicSpline(t, self.gyro[:, 2])
        return CubicSpline(t, self.acc[:, 0]), CubicSpline(t, self.acc[:, 1]), wz, wz.antiderivative()

    def heading(self, t: np.ndarray | float) -> np.ndarray:
        """Housing rotation about z since the first sample, the integral of w_z [rad]."""
        return self._splines[3](np.asarray(t) + self.t_s[0])

    def rate(self, t: np.ndarray | float) -> np.ndarray:
        """Housing angular rate w_z at t (t from the first sample) [rad/s]: ``inertial(t)[2]``
        without the other three splines."""
        return self._splines[2](np.asarray(t) + self.t_s[0])

    def inertial(self, t: np.ndarray | float, rig: Params | None = None) -> tuple[np.ndarray, ...]:
        """(f_x, f_y, w_z, wd_z) at t (t from the first sample); the table is the
        housing's own motion, so the rig's geometry (``rig``) does not enter."""
        fx, fy, wz, _ = self._splines
        tt = np.asarray(t) + self.t_s[0]
        return fx(tt), fy(tt), wz(tt), wz(tt, 1)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ImuTable):
            return NotImplemented
        return all(np.array_equal(a, b) for a, b in
                   ((self.t_s, other.t_s), (self.acc, other.acc), (self.gyro, other.gyro)))

    __hash__ = None  # arrays: not hashable


Excitation = BenchExcitation | ImuTable


def inertial_torque(excitation: Excitation, params: Params, t: np.ndarray | float,
                    phi: np.ndarray | float) -> np.ndarray:
    """Inertial torque on the weight of ``params`` about its axis, A of eq. (5) [N m]."""
    fx, fy, _, wdz = excitation.inertial(t, params)
    args = [np.ascontiguousarray(a) for a in np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=float)) for a in (fx, fy, wdz, phi)))]
    A = inertial_load(params.m_kg * params.L_m, params.J_w, *args)
    return A if np.ndim(t) or np.ndim(phi) else float(A[0])
