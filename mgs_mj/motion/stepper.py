"""The swing arm's stepper motor: microstep quantisation and rotor following.

The rig's stepper (Section III A) is commanded the sinusoid amp sin(2 pi f t). A
microstepping driver can only hold the shaft at multiples of one microstep
(360 deg / (full_steps_per_rev * microsteps)); the motor's rotor follows the held
position like a stiff, damped spring (natural frequency ``natural_hz``, damping
ratio ``zeta``). With the default 1/256 microstepping of a 200-step motor the
quantum is 0.007 deg and the arm follows the exact sinusoid to well under 0.1 %
of its amplitude; coarser settings (``microsteps=1`` full steps, say) show the
stepping ripple. ``microsteps=None`` drives the exact sinusoid (the recording
format's assumption).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit


@dataclasses.dataclass(frozen=True)
class Stepper:
    """Stepper drive settings.

    Attributes:
        microsteps: microsteps per full step (None: exact, unquantised drive).
        full_steps_per_rev: full steps per revolution (200 for a 1.8 deg motor).
        natural_hz: rotor's natural frequency about a held microstep [Hz].
        zeta: rotor damping ratio about a held microstep.
    """

    microsteps: int | None = 256
    full_steps_per_rev: int = 200
    natural_hz: float = 10.0
    zeta: float = 0.7

    @property
    def microstep_rad(self) -> float:
        """One microstep [rad] (0 for the exact drive)."""
        if self.microsteps is None:
            return 0.0
        return 2 * math.pi / (self.full_steps_per_rev * self.microsteps)

    def follow(self, t0: float, dt: float, n: int, command, state: np.ndarray) -> np.ndarray:
        """Arm (angle, rate, acceleration) for n steps of dt from t0, shape (n, 3).

        ``command(t) -> (th, thd, thdd)`` is the commanded motion (vectorised);
        ``state`` = [angle, rate] is the rotor state at t0, updated in place so
        consecutive calls continue one trajectory. The rotor is integrated with the
        same semi-implicit Euler rule MuJoCo applies to the arm, so the angle and rate
        handed to MuJoCo are consistent with the acceleration.
        """
        t = t0 + dt * np.arange(n)
        th, thd, thdd = command(t)
        if self.microsteps is None:
            state[0], state[1] = command(t0 + n * dt)[:2]
            return np.stack([th, thd, thdd], axis=1)
        q = self.microstep_rad
        wn = 2 * math.pi * self.natural_hz
        n_sub = max(1, math.ceil(dt * self.natural_hz * 50))
        return _follow(t0, dt, n, n_sub, q, command, wn * wn, 2 * self.zeta * wn, state)


def _follow(t0, dt, n, n_sub, q, command, kp, kd, state):
    """Integrate the rotor finely (n_sub sub-steps per step, semi-implicit) toward
    the held microstep; per step return the start angle and rate and the mean
    acceleration over the step, so the arm's step-to-step motion is exact and
    ringing above the step's Nyquist rate is averaged, not aliased."""
    h = dt / n_sub
    tt = t0 + h * np.arange(n * n_sub)
    held = np.round(command(tt)[0] / q) * q
    x, v, xs, vs = _integrate(held, h, kp, kd, state[0], state[1])
    out = np.empty((n, 3))
    out[:, 0] = xs[::n_sub]
    out[:, 1] = vs[::n_sub]
    v_end = np.append(vs[n_sub::n_sub], v)
    out[:, 2] = (v_end - out[:, 1]) / dt
    state[0], state[1] = x, v
    return out


@njit(cache=True)
def _integrate(held, h, kp, kd, x, v):
    xs = np.empty(held.shape[0])
    vs = np.empty(held.shape[0])
    for i in range(held.shape[0]):
        xs[i], vs[i] = x, v
        v += h * (kp * (held[i] - x) - kd * v)
        x += h * v
    return x, v, xs, vs
