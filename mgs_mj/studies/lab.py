"""The scorecard's laboratory: the runs the paper's claims need, each simulated once.

A :class:`Lab` holds one parameter set (a hybrid and a viscous-only damping variant),
the size of the study (:class:`Scale`: the paper's 40-s bench runs and 2-min treadmill
tasks in :data:`FULL`, a reduced :data:`QUICK` for CI), and a cache: the same run asked
for by two claims is simulated once. Runs go one after another in this process (the
simulator is deterministic, so the numbers depend only on the inputs). Each run is
kept as an :class:`Outcome`, its numbers only.

The bench grid of Section III A / Figs. 8-9 and the treadmill tasks of Table II are the
package's constants here, used by ``experiments/benchtop_sweep.py`` too.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mgs_mj.motion import human
from mgs_mj.motion.excitation import BenchExcitation, ImuTable
from mgs_mj.motion.gait_stats import dominant_amplitude
from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.physics.step import mechanism_step
from mgs_mj.sim.coupling import TR_ALPHA, TR_BETA, TR_PHID
from mgs_mj.sim.simulate import DEFAULT_ROTOR_SUBSTEP, DEFAULT_VOLTAGE_RATE_HZ, IMU_TIMESTEP, run

BENCH_FREQS_HZ = (0.8, 0.91, 1.1, 1.25)
"""The bench drive frequencies of Section III A [Hz]."""
BENCH_AMPS_DEG = (12.5, 18.0, 25.0)
"""The bench drive amplitudes of Section III A [deg]."""
BENCH_LOADS_OHM = (550.0, 1200.0)
"""The two load resistances of Sections IV B and IV C [ohm]."""
DAMPINGS = ("hybrid", "viscous")
"""The two weight-damping fits of Section IV B (Fig. 9)."""
HARD_BENCH = ((1.25, 25.0), (1.5, 30.0), (1.75, 30.0), (2.0, 35.0), (2.5, 40.0))
"""(frequency [Hz], amplitude [deg]) from the grid's most vigorous setting upward: where
extended jumps (Fig. 7) are looked for."""
TREADMILL = tuple(human.TREADMILL_MPH)
"""The treadmill tasks of Table II (slow walk, fast walk, jog)."""
PREWOUND_SEED = 13
"""Seed of the pre-wound twins' start twists (:meth:`Lab.prewound_twist`)."""
ZERO_W = 1e-8
"""Power below this [W] is zero: no pulse (the rotor rocking in its well gives ~1e-15 W)."""
UW = 1e6
"""Microwatts (microjoules) per watt (joule), for the texts."""


@dataclasses.dataclass(frozen=True)
class Scale:
    """How big the study is.

    Attributes:
        bench_s: bench run length [s] (the paper's 40 s); long_bench_s: the long bench
            runs of the 0.91 Hz steady-state check [s] (long enough for the first winding
            and a second one: at 0.91 Hz / 25 deg the first release comes after ~7 min).
        human_s: treadmill run length [s] (Table II: 2 min); subjects: synthetic wrist
            subjects per task; arm_subjects: upper-arm subjects per task.
        design_s, design_subjects: run length [s] and subjects of the Fig. 14/15 studies.
        deadbands_deg: deadbands of the Fig. 14 study (the nominal 10 deg last).
        hard_s: length of the bench runs beyond the grid (extended jumps) [s].
        real_clips: clips of each real data set used (None: all of them).
    """

    bench_s: float
    long_bench_s: float
    human_s: float
    subjects: int
    arm_subjects: int
    design_s: float
    design_subjects: int
    deadbands_deg: tuple[float, ...]
    hard_s: float
    real_clips: int | None = None


FULL = Scale(bench_s=40.0, long_bench_s=900.0, human_s=120.0, subjects=10, arm_subjects=5, design_s=60.0,
             design_subjects=5, deadbands_deg=(0.0, 2.0, 5.0, 10.0), hard_s=20.0)
QUICK = Scale(bench_s=20.0, long_bench_s=60.0, human_s=20.0, subjects=3, arm_subjects=3, design_s=20.0,
              design_subjects=3, deadbands_deg=(0.0, 10.0), hard_s=10.0, real_clips=5)


@dataclasses.dataclass(frozen=True)
class Outcome:
    """One run's numbers (SI).

    Attributes:
        mean_power_W: load power from rest [W]; steady_power_W: after the first completed
            jump [W], 0 without one (``Result.steady_power_W``); steady_from_s: when that
            jump ended [s] (nan without one).
        n_jumps, n_extended: completed and extended spring jumps.
        mean_jump_energy_J: mean load energy per jump [J] (nan without jumps).
        phid_rms_rad_s: RMS speed of the weight relative to the housing [rad/s].
        wound_frac: the largest spring moment over the break-away moment T_D / eta2 [-].
        prewound_power_W: load power of the run's pre-wound twin [W] (the same input with the
            spring starting at :meth:`Lab.prewound_twist`, the steady state; nan without a twin);
            prewound_n_jumps: its completed jumps; twist0_frac: its start twist over the
            break-away twist [-] (nan without a twin).
    """

    mean_power_W: float
    steady_power_W: float
    steady_from_s: float
    n_jumps: int
    n_extended: int
    mean_jump_energy_J: float
    phid_rms_rad_s: float
    wound_frac: float
    prewound_power_W: float = math.nan
    prewound_n_jumps: int = 0
    twist0_frac: float = math.nan


@dataclasses.dataclass(frozen=True)
class Measured:
    """What a measurement found: ``values`` (numbers, SI unless the name says), a short
    ``model`` text for the table, and a ``note`` with numbers (what it would take)."""

    values: dict[str, Any]
    model: str
    note: str = ""


class Lab:
    """Runs of one parameter set, cached by their inputs.

    Args:
        params: the parameter set per damping (``{"hybrid": P, "viscous": P}``).
        scale: the study's size.
        on_run: called after each simulated run (progress).
    """

    def __init__(self, params: dict[str, Params], scale: Scale, on_run: Callable[[], None] | None = None):
        self.params, self.scale, self.on_run = params, scale, on_run
        self._runs: dict[tuple, Any] = {}
        self._tables: dict[tuple, list[ImuTable]] = {}
        self.n_runs = 0

    def run(self, excitation: BenchExcitation | ImuTable, load_ohm: float, duration_s: float,
            damping: str = "hybrid", *, twist0_rad: float = 0.0, **changes: float) -> Outcome:
        """One run (cached); ``changes`` are parameter overrides, ``radius_scale`` scales the weight;
        ``twist0_rad`` [rad] pre-winds the spring (``simulate.run``'s ``spring_twist0_rad``)."""
        ex_key = ((excitation.freq_hz, excitation.amp_deg) if isinstance(excitation, BenchExcitation)
                  else excitation.sha256)
        key = (ex_key, float(load_ohm), float(duration_s), damping, tuple(sorted(changes.items())),
               float(twist0_rad))
        if key not in self._runs:
            over = dict(changes)
            scale = over.pop("radius_scale", None)
            p = self.params[damping].replace(**over) if over else self.params[damping]
            p = p.scaled(scale) if scale is not None else p
            r = run(excitation, p, load_ohm, duration_s, spring_twist0_rad=twist0_rad)
            tw = r.trace[:, TR_BETA] - p.eta2 * r.trace[:, TR_ALPHA]
            self._runs[key] = Outcome(
                mean_power_W=r.mean_power_W,
                steady_power_W=r.steady_power_W if r.n_jumps else 0.0, steady_from_s=r.steady_from_s,
                n_jumps=r.n_jumps, n_extended=int(r.jumps[:, layout.J_EXT].sum()) if r.n_jumps else 0,
                mean_jump_energy_J=r.mean_jump_energy_J,
                phid_rms_rad_s=float(np.sqrt(np.mean(r.trace[:, TR_PHID] ** 2))),
                wound_frac=float(np.max(np.abs(tw))) / breakaway_twist(p))
            self.n_runs += 1
            if self.on_run is not None:
                self.on_run()
        return self._runs[key]

    def releases(self, load_ohm: float) -> np.ndarray:
        """Single-release energies [J] into ``load_ohm`` (:func:`release_energies`, hybrid set)."""
        key = ("release", float(load_ohm))
        if key not in self._runs:
            self._runs[key] = release_energies(self.params["hybrid"], load_ohm)
        return self._runs[key]

    def bench(self, freq_hz: float, amp_deg: float, load_ohm: float = 1200.0, damping: str = "hybrid",
              duration_s: float | None = None) -> Outcome:
        """A bench swing-arm run (``scale.bench_s`` long unless told)."""
        return self.run(BenchExcitation(freq_hz, amp_deg), load_ohm, duration_s or self.scale.bench_s, damping)

    def grid(self, load_ohm: float, damping: str = "hybrid") -> np.ndarray:
        """Bench-grid power from rest [W], shape (len(BENCH_FREQS_HZ), len(BENCH_AMPS_DEG))."""
        return np.array([[self.bench(f, a, load_ohm, damping).mean_power_W for a in BENCH_AMPS_DEG]
                         for f in BENCH_FREQS_HZ])

    def tables(self, task: str, location: str, n: int, duration_s: float) -> list[ImuTable]:
        """The housing IMU tables of a task (synthetic subjects 0..n-1 or the real clips)."""
        key = (task, location, n, duration_s)
        if key not in self._tables:
            tables = [t for _, t in human.task_tables(task, location, n, duration_s)]
            self._tables[key] = tables if task in human.TREADMILL_MPH else tables[:self.scale.real_clips]
        return self._tables[key]

    def amplitudes(self, task: str, location: str = "wrist") -> np.ndarray:
        """(frequency [Hz], amplitude [m/s^2]) rows of :func:`dominant_amplitude` for a task's tables."""
        n = self.scale.subjects if location == "wrist" else self.scale.arm_subjects
        return np.array([dominant_amplitude(t) for t in self.tables(task, location, n, self.scale.human_s)])

    def group(self, task: str, location: str = "wrist", load_ohm: float = 550.0, *, design: bool = False,
              **changes: float) -> list[Outcome]:
        """One outcome per subject (or real clip) of a task; ``design`` uses the Fig. 14/15 size."""
        s = self.scale
        n, dur = (s.design_subjects, s.design_s) if design else (
            (s.subjects if location == "wrist" else s.arm_subjects), s.human_s)
        tables = self.tables(task, location, n, dur)
        if task not in human.TREADMILL_MPH:
            return [self.run(t, load_ohm, t.span_s, **changes) for t in tables]
        return [self._with_twin(task, i, t, load_ohm, dur, changes) for i, t in enumerate(tables)]

    def _with_twin(self, task: str, subject: int, table: ImuTable, load_ohm: float, duration_s: float,
                   changes: dict[str, float]) -> Outcome:
        """The from-rest outcome of a synthetic subject with its pre-wound twin's numbers."""
        twist = self.prewound_twist(task, subject)
        rest = self.run(table, load_ohm, duration_s, **changes)
        twin = self.run(table, load_ohm, duration_s, twist0_rad=twist, **changes)
        return dataclasses.replace(rest, prewound_power_W=twin.mean_power_W, prewound_n_jumps=twin.n_jumps,
                                   twist0_frac=twist / self.steady_twists()[1])

    def steady_twists(self) -> tuple[float, float]:
        """(residual, break-away) twists [rad] of the hybrid set (:func:`steady_twists`, cached)."""
        key = ("steady_twists",)
        if key not in self._runs:
            self._runs[key] = steady_twists(self.params["hybrid"])
        return self._runs[key]

    def prewound_twist(self, task: str, subject: int) -> float:
        """The start twist [rad] of a synthetic subject's pre-wound twin: a uniform draw between the
        residual and the break-away twist (the steady state, :func:`steady_twists`), seeded by
        :data:`PREWOUND_SEED`, the task and the subject, so it is the same for both loads, every
        deadband and radius and both placements of that subject (paired comparisons)."""
        lo, hi = self.steady_twists()
        u = np.random.default_rng((PREWOUND_SEED, TREADMILL.index(task), subject)).uniform()
        return lo + float(u) * (hi - lo)


def release_energies(params: Params, load_ohm: float, rate_rad_s: float = 0.5, duration_s: float = 20.0,
                     dt: float = IMU_TIMESTEP) -> np.ndarray:
    """Load energy of each spring release [J] when the weight is turned steadily at ``rate_rad_s``
    [rad/s] with no inertial load: the spring is wound quasi-statically and released alone, the
    single jump of Section III A (the compiled mechanism step of every run, without MuJoCo), with
    the runs' rotor sub-step and voltage rate and a rigid step ``dt`` [s] (the IMU runs')."""
    return quasi_static_releases(params, load_ohm, rate_rad_s, duration_s, dt)[:, 0]


def quasi_static_releases(params: Params, load_ohm: float, rate_rad_s: float = 0.5, duration_s: float = 20.0,
                          dt: float = IMU_TIMESTEP) -> np.ndarray:
    """The single-release protocol of :func:`release_energies`, one row per completed release:
    (load energy [J], the spring's twist beta - eta2 alpha at the end of the rigid step in which
    the release ended [rad])."""
    v_dt = 1.0 / DEFAULT_VOLTAGE_RATE_HZ
    P = layout.pack_params(params, load_ohm, DEFAULT_ROTOR_SUBSTEP, v_dt)
    S = layout.initial_state(0.0)
    jumps = np.zeros((64, layout.J_SIZE))
    volts = np.zeros(int(duration_s / v_dt) + 10)
    twists = []
    for k in range(1, int(duration_s / dt) + 1):
        n = int(S[layout.S_NJ])
        mechanism_step(S, P, k * dt * rate_rad_s, rate_rad_s, 0.0, 0.0, dt, volts, jumps)
        if int(S[layout.S_NJ]) > n:
            twists.append(S[layout.S_BETA] - params.eta2 * S[layout.S_ALPHA])
    n = int(S[layout.S_NJ])
    return np.column_stack([jumps[:n, layout.J_E], np.array(twists[:n], dtype=float)])


def breakaway_twist(params: Params) -> float:
    """The spring twist [rad] whose moment k x twist is the rotor's detent over the gear ratio,
    T_D / eta2: beyond it the rotor leaves its well, T_D / (eta2 k)."""
    return params.T_D_Nm / (params.eta2 * params.k_Nm_per_rad)


def steady_twists(params: Params, loads_ohm: Sequence[float] = BENCH_LOADS_OHM) -> tuple[float, float]:
    """(residual, break-away) spring twists [rad] that bound the spring's steady state.

    Break-away: :func:`breakaway_twist` (``Outcome.wound_frac`` is measured against it).
    Residual: the twist a completed release leaves, measured with the scorecard's single-release
    protocol (:func:`quasi_static_releases`, the weight turned quasi-statically): the mean over
    its releases of the twist right after each, averaged over
    ``loads_ohm`` (one pair for all loads, so runs at two loads start from the same twist).
    A spring wound at a constant rate spends equal time at every twist between the two, so a
    steady-state start is a uniform draw between them (:meth:`Lab.prewound_twist`)."""
    breakaway = breakaway_twist(params)
    after = [quasi_static_releases(params, r)[:, 1] for r in loads_ohm]
    if any(a.size == 0 for a in after):
        raise ValueError("the single-release protocol completed no release: no residual twist")
    return float(np.mean([a.mean() for a in after])), float(breakaway)


POWER_KINDS = {"rest": "mean_power_W", "steady": "steady_power_W", "prewound": "prewound_power_W"}
"""The powers an :class:`Outcome` holds: from rest, after the first completed jump, pre-wound twin."""


def powers(outcomes: Sequence[Outcome], kind: str = "rest") -> np.ndarray:
    """The outcomes' power [W] of ``kind`` (:data:`POWER_KINDS`), 0 below :data:`ZERO_W`."""
    return zeroed(np.array([getattr(o, POWER_KINDS[kind]) for o in outcomes]))


def zeroed(p: np.ndarray) -> np.ndarray:
    """Power [W] with values below :data:`ZERO_W` set to 0 (no pulse)."""
    return np.where(p < ZERO_W, 0.0, p)


def cv(p: np.ndarray) -> float:
    """Coefficient of variation (population std / mean) [-]; nan for a zero mean."""
    m = float(np.mean(p))
    return float(np.std(p)) / m if m > 0 else math.nan


RELEASE_TARGET_J = 90e-6
"""Section III A's single-jump energy [J], the calibration target of k (docs/model.md section 13)."""


def refit_k(params: Params, target_J: float = RELEASE_TARGET_J, loads_ohm: Sequence[float] = BENCH_LOADS_OHM,
            bracket: tuple[float, float] = (0.5, 2.5), iterations: int = 20) -> Params:
    """``params`` with the spring stiffness k [N m/rad] that makes the mean single-release energy
    over ``loads_ohm`` equal ``target_J`` (bisection on log k within ``bracket`` x the given k):
    how section 13 calibrated k, repeated for another flux linkage, rotor damping or damping split.
    A stiffer spring stores less at break-away, (T_D / eta2)^2 / (2 k), so the energy falls with k."""
    def mean_release(k: float) -> float:
        p = params.replace(k_Nm_per_rad=k)
        return float(np.mean([release_energies(p, r).mean() for r in loads_ohm]))

    lo, hi = (math.log(params.k_Nm_per_rad * b) for b in bracket)
    if not mean_release(math.exp(hi)) < target_J < mean_release(math.exp(lo)):
        raise ValueError(f"no k within x{bracket[0]:g}-{bracket[1]:g} of {params.k_Nm_per_rad:g} N m/rad gives "
                         f"{target_J * UW:g} uJ per release")
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mean_release(math.exp(mid)) > target_J else (lo, mid)
    return params.replace(k_Nm_per_rad=math.exp(0.5 * (lo + hi)))
