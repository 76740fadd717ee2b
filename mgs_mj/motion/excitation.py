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
import math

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


@dataclasses.dataclass(frozen=True)
class ImuExcitation:
    """A raw 6-axis IMU table on the housing (mgs-recording/1 ``imu.csv``).

    Attributes:
        t_s: sample times [s], uniform, increasing.
        acc: specific force (N, 3) [m/s^2] in the housing frame.
        gyro: angular rate (N, 3) [rad/s] in the housing frame.
    Only the in-plane specific force (x, y) and the rate about z act on the weight.
    """

    t_s: np.ndarray
    acc: np.ndarray
    gyro: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, float)
        object.__setattr__(self, "_fx", CubicSpline(t, np.asarray(self.acc)[:, 0]))
        object.__setattr__(self, "_fy", CubicSpline(t, np.asarray(self.acc)[:, 1]))
        object.__setattr__(self, "_wz", CubicSpline(t, np.asarray(self.gyro)[:, 2]))
        object.__setattr__(self, "_thz", self._wz.antiderivative())

    @property
    def duration_s(self) -> float:
        """Time covered by the table [s]."""
        return float(self.t_s[-1] - self.t_s[0])

    def heading(self, t: np.ndarray | float) -> np.ndarray:
        """Housing rotation about z since the first sample, the integral of w_z [rad]."""
        return self._thz(np.asarray(t) + self.t_s[0])

    def inertial(self, t: np.ndarray | float, rig: Params | None = None) -> tuple[np.ndarray, ...]:
        """(f_x, f_y, w_z, wd_z) at t (t from the first sample); the table is the
        housing's own motion, so the rig's geometry (``rig``) does not enter."""
        tt = np.asarray(t) + self.t_s[0]
        return self._fx(tt), self._fy(tt), self._wz(tt), self._wz(tt, 1)


Excitation = BenchExcitation | ImuExcitation


def rest_angle(excitation: Excitation, rig: Params) -> float:
    """The weight's start angle: at rest at the equilibrium of the initial specific
    force, phi0 = atan2(-f_y, -f_x) (-90 deg on the bench) [rad]."""
    fx, fy, _, _ = excitation.inertial(0.0, rig)
    return math.atan2(-float(fy), -float(fx))


def inertial_torque(excitation: Excitation, params: Params, t: np.ndarray | float,
                    phi: np.ndarray | float) -> np.ndarray:
    """Inertial torque on the weight of ``params`` about its axis, A of eq. (5) [N m]."""
    fx, fy, _, wdz = excitation.inertial(t, params)
    args = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in (fx, fy, wdz, phi)))
    A = inertial_load(params.m_kg * params.L_m, params.J_w, *args)
    return A if np.ndim(t) or np.ndim(phi) else float(A[0])
