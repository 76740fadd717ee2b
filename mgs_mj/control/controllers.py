"""Example controllers for the dm_control environment (:mod:`mgs_mj.control.env`).

* :class:`SinusoidDrive` tracks amp sin(2 pi f t) with the stepper (a raised-cosine
  amplitude ramp at the start, since a motor at rest cannot take the sinusoid's full
  rate at t = 0 without slipping);
* :class:`PerturbObserveLoad` finds the load by perturb and observe on the harvest rate
  between jump ends (maximum power point tracking);
* :func:`compare_loads` rolls out fixed loads and the controller on one excitation.

Used by ``experiments/controller_tracking.py``, ``experiments/controller_load_mppt.py``
and ``experiments/bench_env.py``.
"""

from __future__ import annotations

import math

import numpy as np

from mgs_mj.params import Params


class SinusoidDrive:
    """Policy ``time_step -> [arm_target rad, load_ohm]`` tracking amp sin(2 pi f t).

    Args:
        freq_hz: drive frequency [Hz].
        amp_deg: drive amplitude [deg].
        control_timestep: the environment's control interval [s] (the drive's clock).
        ramp_s: raised-cosine amplitude ramp at the start [s].
        load_ohm: load resistance to hold [ohm].
    """

    def __init__(self, freq_hz: float, amp_deg: float, control_timestep: float, ramp_s: float = 2.0,
                 load_ohm: float = 1200.0):
        self.w = 2 * math.pi * freq_hz
        self.amp = math.radians(amp_deg)
        self.dt, self.ramp_s, self.load_ohm = control_timestep, ramp_s, load_ohm
        self._k = 0

    def reference(self, t: float) -> float:
        """The ramped reference angle at t [s] [rad]."""
        envelope = 0.5 * (1 - math.cos(math.pi * max(t, 0.0) / self.ramp_s)) if t < self.ramp_s else 1.0
        return self.amp * envelope * math.sin(self.w * t)

    def target(self, time_step) -> float:
        """The reference at the end of the coming control step [rad] (advances the clock)."""
        self._k = 0 if time_step.first() else self._k + 1
        return self.reference((self._k + 1) * self.dt)

    @property
    def now(self) -> float:
        """Time of the last time step given to :meth:`target` [s]."""
        return self._k * self.dt

    def __call__(self, time_step) -> np.ndarray:
        return np.array([self.target(time_step), self.load_ohm])


def tracking_error(out: dict[str, np.ndarray], drive: SinusoidDrive) -> np.ndarray:
    """Arm angle minus the reference at each control step of a rollout [rad]."""
    return out["arm_angle"][:, 0] - np.array([drive.reference(t) for t in out["time"]])


def steady_rms(out: dict[str, np.ndarray], drive: SinusoidDrive) -> float:
    """RMS tracking error after the ramp [rad]."""
    sel = out["time"] >= drive.ramp_s
    return float(np.sqrt(np.mean(tracking_error(out, drive)[sel] ** 2)))


class PerturbObserve:
    """Maximum power point tracking of the load by perturb and observe on the harvest
    rate between jump ends; ``update(t, energy, jumps)`` gives the load to hold next.

    Args:
        start_ohm: load until the first measurement [ohm].
        step: first perturbation, in ln(ohm) (0.3: x1.35).
        min_step: smallest perturbation, ln(ohm).
        shrink: the step is multiplied by this at every reversal.
        window_jumps: complete jumps per measurement.
        bounds_ohm: (low, high) loads it may choose [ohm].
    Attributes:
        log: one row per measurement: (time s, load ohm, harvest rate W).
    """

    def __init__(self, start_ohm: float = 1200.0, step: float = 0.3, min_step: float = 0.05, shrink: float = 0.6,
                 window_jumps: int = 2, bounds_ohm: tuple[float, float] = (100.0, 20_000.0)):
        self.start_ohm = start_ohm
        self.step0, self.min_step, self.shrink, self.window = step, min_step, shrink, window_jumps
        self.lo, self.hi = (math.log(b) for b in bounds_ohm)
        self.restart()

    def restart(self) -> None:
        """Back to the start load, nothing measured."""
        self.ln_r, self.step, self.direction = math.log(self.start_ohm), self.step0, 1.0
        self.jumps, self.mark, self.p_prev = 0, None, None
        self.log: list[tuple[float, float, float]] = []

    @property
    def load_ohm(self) -> float:
        """The load it is holding [ohm]."""
        return math.exp(self.ln_r)

    def update(self, t: float, energy_J: float, jumps: int) -> float:
        """After time ``t`` [s] with ``energy_J`` harvested and ``jumps`` completed: the load [ohm]."""
        if jumps > self.jumps:
            self.jumps = jumps
            if self.mark is None:  # the first jump ends the start-up wind; measure from here
                self.mark = (t, energy_J, jumps)
            elif jumps - self.mark[2] >= self.window:
                rate = (energy_J - self.mark[1]) / (t - self.mark[0])
                self.log.append((t, self.load_ohm, rate))
                if self.p_prev is not None and rate < self.p_prev:
                    self.direction = -self.direction
                    self.step = max(self.min_step, self.step * self.shrink)
                self.p_prev = rate
                self.ln_r = min(max(self.ln_r + self.direction * self.step, self.lo), self.hi)
                self.mark = (t, energy_J, jumps)
        return self.load_ohm


class PerturbObserveLoad(PerturbObserve):
    """Policy ``time_step -> [arm_target, load_ohm]`` for the environment: the drive's
    target, and the load of :class:`PerturbObserve` (same arguments, plus ``drive``, a
    :class:`SinusoidDrive` giving the target and the clock)."""

    def __init__(self, drive: SinusoidDrive, start_ohm: float = 1200.0, **kw: float):
        self.drive = drive
        super().__init__(start_ohm, **kw)

    def __call__(self, time_step) -> np.ndarray:
        if time_step.first():
            self.restart()
        target = self.drive.target(time_step)
        obs = time_step.observation
        load = self.update(self.drive.now, float(obs["harvested_energy"][0]), int(obs["jumps"][0]))
        return np.array([target, load])


def rewound(params: Params) -> Params:
    """The same generator with twice the turns: flux x2, coil resistance x4."""
    return params.replace(Phi_max_Vs=2 * params.Phi_max_Vs, R_c_ohm=4 * params.R_c_ohm)


def compare_loads(params, freq_hz: float, amp_deg: float, duration_s: float, fixed_ohm, start_ohm: float = 1200.0,
            seed: int = 0) -> dict:
    """Fixed loads and the load controller on one excitation; rollouts keyed by label."""
    from mgs_mj.control import env as mgs_env

    env = mgs_env.load(params=params, time_limit=duration_s, random=seed)
    runs = {}
    for r in fixed_ohm:
        runs[f"{r:g} ohm fixed"] = (mgs_env.rollout(env, SinusoidDrive(freq_hz, amp_deg, env.control_timestep(),
                                                                       load_ohm=r)), None)
    ctl = PerturbObserveLoad(SinusoidDrive(freq_hz, amp_deg, env.control_timestep()), start_ohm=start_ohm)
    runs["P&O controller"] = (mgs_env.rollout(env, ctl), ctl)
    return runs
