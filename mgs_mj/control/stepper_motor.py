"""A stepper motor with limits, for driving the swing arm from a controller.

:mod:`mgs_mj.motion.stepper` makes the arm follow a commanded sinusoid (microstep
quantisation plus a linear rotor lag); this module models what a real motor and
driver do with *any* command, so a controller can fail as it would on the rig:

* **Driver** (step generator): each control interval it is given a target angle
  and moves its commanded position toward it at the rate that would arrive at the
  end of the interval, limited to ``max_rate_rad_s``, to the rate from which it
  can still stop at the target at ``max_accel_rad_s2`` (sqrt(2 a d)), and with the
  rate changing by at most ``max_accel_rad_s2``. The stator field sits at the
  commanded position rounded to a microstep (360 deg / (full steps x microsteps)).
* **Motor**: a two-phase hybrid stepper with ``N_r = full_steps_per_rev / 4``
  rotor teeth. The torque it puts on the shaft is

      T = T_pk(w) sin(N_r (th_field - th)) + b (w_field - w),  |T| <= T_pk(w),
      T_pk(w) = T_hold / sqrt(1 + (w / w_corner)^2)

  (the pull-out torque falls above the corner speed, where the winding's L/R
  limits the current; b damps the oscillation about the field, set by the
  small-signal damping ratio, and like the tooth torque it is electromagnetic, so
  the sum is capped at the pull-out torque). The shaft carries the arm:
  J th'' = T - G sin th with J the rotor plus arm inertia and G the arm's gravity
  moment (:class:`ArmLoad`).
* **Missed steps**: the torque peaks at a quarter tooth pitch of lag (one full
  step, the pull-out point); a rotor pushed past half a tooth pitch falls toward
  the next tooth's equilibrium and is then a whole tooth pitch (4 full steps) off
  the field, and stays so (the driver does not know) unless a later slip takes it
  back. A slip counts once the rotor is
  within a quarter pitch of the new equilibrium (so a rotor that only wobbles
  across the unstable point does not count); each adds 4 missed full steps per
  tooth pitch to the count the state carries.

Pure numpy plus one compiled loop (ordinary Python under ``NUMBA_DISABLE_JIT=1``);
the state is an explicit array (slots ``X_*``) the caller owns. Units SI, angles
in rad from the arm hanging straight down.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

# state slots
X_CMD = 0        # driver's commanded position [rad] (continuous; the field is it rounded to a microstep)
X_RATE = 1       # driver's step rate [rad/s]
X_TH, X_THD = 2, 3   # shaft (= arm) angle [rad] and rate [rad/s]
X_SLIP = 4       # tooth pitches the rotor sits behind the field (signed; + = lagging)
X_MISSED = 5     # full steps missed so far (every slip of one tooth pitch counts 4)
X_SIZE = 6

STEPS_PER_TOOTH = 4  # two-phase hybrid: one tooth pitch = 4 full steps


@dataclasses.dataclass(frozen=True)
class ArmLoad:
    """What the motor shaft carries (the swing arm with the housing).

    Attributes:
        inertia_kg_m2: arm inertia about the pivot [kg m^2] (without the motor's rotor).
        gravity_moment_Nm: m g r_com of the arm [N m]: its gravity torque at 90 deg.
    """

    inertia_kg_m2: float = 0.0227
    gravity_moment_Nm: float = 0.609

    def __post_init__(self) -> None:
        _check_positive("inertia_kg_m2", self.inertia_kg_m2)
        _check_positive("gravity_moment_Nm", self.gravity_moment_Nm, allow_zero=True)


@dataclasses.dataclass(frozen=True)
class StepperMotor:
    """A hybrid stepper (NEMA 23 class) on a microstepping driver.

    Attributes:
        full_steps_per_rev: full steps per revolution (200: 1.8 deg, 50 rotor teeth).
        microsteps: microsteps per full step.
        holding_torque_Nm: peak static torque T_hold [N m] (at a quarter tooth pitch of lag).
        rotor_inertia_kg_m2: the motor's own rotor [kg m^2].
        corner_rad_s: speed at which the pull-out torque has fallen to T_hold/sqrt(2) [rad/s].
        damping_ratio: damping of the small oscillation about a held microstep [-].
        max_rate_rad_s: driver's top speed [rad/s].
        max_accel_rad_s2: driver's acceleration limit [rad/s^2]. A setting: the
            default 200 is above what this motor gives the rig's arm (T_hold / J
            ~ 88 rad/s^2 for 0.023 kg m^2), so a command that asks for it slips, as
            on a rig with a permissive driver; smooth profiles stay well below.
        substep_s: largest integration step of the rotor [s].
    """

    full_steps_per_rev: int = 200
    microsteps: int = 16
    holding_torque_Nm: float = 2.0
    rotor_inertia_kg_m2: float = 4.8e-5
    corner_rad_s: float = 30.0
    damping_ratio: float = 0.1
    max_rate_rad_s: float = 4 * math.pi
    max_accel_rad_s2: float = 200.0
    substep_s: float = 2.5e-4

    def __post_init__(self) -> None:
        for name in ("full_steps_per_rev", "microsteps"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"StepperMotor.{name} must be a positive integer, got {v!r}")
        if self.full_steps_per_rev % STEPS_PER_TOOTH:
            raise ValueError(f"StepperMotor.full_steps_per_rev must be a multiple of {STEPS_PER_TOOTH} "
                             f"(two-phase hybrid), got {self.full_steps_per_rev}")
        for name in ("holding_torque_Nm", "rotor_inertia_kg_m2", "corner_rad_s", "max_rate_rad_s",
                     "max_accel_rad_s2", "substep_s"):
            _check_positive(f"StepperMotor.{name}", getattr(self, name))
        _check_positive("StepperMotor.damping_ratio", self.damping_ratio, allow_zero=True)

    @property
    def rotor_teeth(self) -> int:
        """N_r, rotor teeth (one tooth pitch = 4 full steps)."""
        return self.full_steps_per_rev // STEPS_PER_TOOTH

    @property
    def microstep_rad(self) -> float:
        """One microstep [rad]."""
        return 2 * math.pi / (self.full_steps_per_rev * self.microsteps)

    @property
    def pull_out_lag_rad(self) -> float:
        """Lag at which the torque peaks, a quarter tooth pitch (= one full step) [rad]."""
        return 0.5 * math.pi / self.rotor_teeth

    def damping_Nms(self, load: ArmLoad) -> float:
        """b of the torque law from the damping ratio about a held microstep [N m s/rad]."""
        stiffness = self.holding_torque_Nm * self.rotor_teeth
        return 2 * self.damping_ratio * math.sqrt(stiffness * (self.rotor_inertia_kg_m2 + load.inertia_kg_m2))

    def initial_state(self, angle_rad: float = 0.0) -> np.ndarray:
        """At rest, the field and the shaft at ``angle_rad`` (rounded to a microstep)."""
        x = np.zeros(X_SIZE)
        x[X_CMD] = x[X_TH] = round(angle_rad / self.microstep_rad) * self.microstep_rad
        return x

    def field_rad(self, state: np.ndarray) -> float:
        """The stator field's angle: the commanded position rounded to a microstep [rad]."""
        return field_angle(state[X_CMD], self.microstep_rad)

    def advance(self, state: np.ndarray, target_rad: float, n: int, dt: float, load: ArmLoad,
                out: np.ndarray | None = None) -> np.ndarray:
        """Drive toward ``target_rad`` for n steps of dt [s]; the shaft's motion, shape (n, 3).

        Row k holds the shaft's angle [rad] and rate [rad/s] at the start of step k and
        its mean acceleration over the step [rad/s^2] (so angle and rate advance
        exactly as a semi-implicit integrator of step dt advances them). ``state`` is
        updated in place; ``out`` (any (n, 3) float array view) receives the rows.
        """
        if out is None:
            out = np.empty((n, 3))
        n_sub = max(1, math.ceil(dt / self.substep_s - 1e-9))
        _advance(state, float(target_rad), n, dt, n_sub, self.microstep_rad, float(self.rotor_teeth),
                 self.holding_torque_Nm, self.corner_rad_s, self.damping_Nms(load),
                 self.rotor_inertia_kg_m2 + load.inertia_kg_m2, load.gravity_moment_Nm,
                 self.max_rate_rad_s, self.max_accel_rad_s2, out)
        return out


@njit(cache=True)
def field_angle(cmd: float, mu: float) -> float:
    """The stator field for commanded position ``cmd`` [rad]: the nearest microstep ``mu``."""
    return mu * round(cmd / mu)


@njit(cache=True)
def _advance(x, target, n, dt, n_sub, mu, n_r, t_hold, w_corner, b, inertia, grav, v_max, a_max, out):
    h = dt / n_sub
    dv_max = a_max * h
    d = target - x[X_CMD]
    v_goal = min(abs(d) / (n * dt), v_max, math.sqrt(2.0 * a_max * abs(d)))
    v_goal = v_goal if d >= 0.0 else -v_goal
    two_pi = 2.0 * math.pi
    for k in range(n):
        out[k, 0], out[k, 1] = x[X_TH], x[X_THD]
        for _ in range(n_sub):
            # driver: rate toward the goal within the acceleration limit
            x[X_RATE] += min(max(v_goal - x[X_RATE], -dv_max), dv_max)
            x[X_CMD] += x[X_RATE] * h
            field = field_angle(x[X_CMD], mu)
            # motor: sinusoidal tooth torque, falling with speed, damped about the field
            w = x[X_THD]
            t_pk = t_hold / math.sqrt(1.0 + (w / w_corner) ** 2)
            em = t_pk * math.sin(n_r * (field - x[X_TH])) + b * (x[X_RATE] - w)
            em = min(max(em, -t_pk), t_pk)
            x[X_THD] = w + h * (em - grav * math.sin(x[X_TH])) / inertia
            x[X_TH] += h * x[X_THD]
            # slips: the rotor has reached the stable region of another tooth's equilibrium
            lag = n_r * (field - x[X_TH])
            slip = float(round(lag / two_pi))
            if slip != x[X_SLIP] and abs(lag - two_pi * slip) < 0.5 * math.pi:
                x[X_MISSED] += STEPS_PER_TOOTH * abs(slip - x[X_SLIP])
                x[X_SLIP] = slip
        out[k, 2] = (x[X_THD] - out[k, 1]) / dt


def _check_positive(name: str, value: float, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {bound}, got {value!r}")
