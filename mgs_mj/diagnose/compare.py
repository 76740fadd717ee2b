"""Compare a recording with its re-simulation, and locate where they disagree.

A recording is re-simulated with its own excitation and load
(:func:`simulate_record`); the simulated voltage gets white noise of the
recording's own level (a fixed seed per recording) and is measured exactly like
the recording (same noise level, same onset threshold), so detection and noise
biases cancel. Every feature of :mod:`.features` is then compared as a
normalised residual

    z = (x_rec - g^n x_sim) / sqrt(se_rec^2 + se_sim^2 + (rel |x_rec|)^2 + abs^2),

where se are the records' own standard errors (pulse-to-pulse scatter, count
statistics), (rel, abs) the model-error floor of the feature's kind
(:data:`FLOORS`: what two correct integrators of the same model may differ by),
and g a voltage-gain nuisance within +-:data:`GAIN_TOL` (the calibration of a
lab's voltage channel), fitted jointly for all recordings (n = 1 for voltages, 2
for energies). A feature present on one side only counts as :data:`MISSING_Z`;
residuals are soft-capped at :data:`Z_CAP`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence

import numpy as np

from mgs_mj.diagnose.effects import Model, axis_table
from mgs_mj.diagnose.features import Feature, VoltageFeatures, voltage_features
from mgs_mj.io.recording import BenchtopSpec, Recording
from mgs_mj.motion.excitation import BenchExcitation, ImuTable
from mgs_mj.sim.simulate import DEFAULT_ROTOR_SUBSTEP, QUICK_TRACE_RATE_HZ, default_timestep, run

FLOORS = {  # feature name or family -> (relative, absolute) model-error floor
    "count": (0.03, 1.0),
    "first_onset": (0.03, 0.25),
    "interval": (0.03, 0.0),
    "energy": (0.03, 0.0),
    "scatter": (0.0, 0.03),
    "amplitude": (0.03, 0.01),
    "frequency": (0.02, 5.0),
}
"""Model-error floor (relative, absolute in the feature's unit) by feature name, else family.
Two correct integrators (a 4x finer step, the scipy reference) differ by a pulse in a
count, a quarter drive period in the first pulse, ~1.5 % in energies (measured at the legacy
5e-4 s step; the model now runs at :data:`MODEL_STEPS`, 1e-3 s, and the proof's controls,
``python experiments/discrepancy_proof.py --mode controls``, check the floors still hold)."""
GAIN_TOL = 0.05
"""Voltage-gain nuisance range (+-, relative)."""
GAIN_GRID = np.linspace(1.0 - GAIN_TOL, 1.0 + GAIN_TOL, 41)
"""The gains the nuisance is profiled over (steps of 0.25 %)."""
MISSING_Z = 2.0
"""Residual of a feature one side has and the other lacks (e.g. an interval with < 2 pulses)."""
Z_CAP = 10.0
"""Soft cap of a normalised residual."""
WEAK_RATE_HZ = 0.5
"""A recording with fewer recorded pulses per second than this counts as weakly excited."""
LOW_LOAD_OHM = 900.0
"""Loads below this count as low (the paper's 550 vs 1200 ohm) when locating a mismatch."""
NOISE_SEED = 20240611
"""Seed of the noise added to simulations (plus the recording's index): reproducible."""


@dataclasses.dataclass(frozen=True)
class RecordSpec:
    """What re-simulating a recording needs (picklable, no voltage data).

    Attributes:
        name: the recording's name in reports (its directory name).
        kind: ``benchtop`` or ``imu``.
        benchtop / imu: the excitation description.
        load_ohm, duration_s, rate_hz, t0_s: load [ohm], length [s], voltage rate [Hz], first sample [s].
        sigma_v, threshold_v: the recording's voltage noise and onset threshold [V].
        seed: noise seed of its simulations.
        condition: a short human description.
        weak: weakly excited (few pulses), see :data:`WEAK_RATE_HZ`.
    """

    name: str
    kind: str
    benchtop: BenchtopSpec | None
    imu: ImuTable | None
    load_ohm: float
    duration_s: float
    rate_hz: float
    t0_s: float
    sigma_v: float
    threshold_v: float
    seed: int
    condition: str
    weak: bool


@dataclasses.dataclass
class Measured:
    """A recording, measured: its spec, features and the feature table."""

    spec: RecordSpec
    features: VoltageFeatures
    table: dict[str, Feature]


def measure(rec: Recording, name: str, index: int = 0) -> Measured:
    """Measure a recording's voltage (noise floor, pulses, features)."""
    rate = rec.sample_rate_hz
    vf = voltage_features(rec.v_load_V, rate, rec.load_ohm, t0_s=float(rec.t_s[0]))
    if rec.excitation == "benchtop":
        b = rec.benchtop
        cond = f"bench {b.freq_hz:g} Hz {b.amp_deg:g} deg, {rec.load_ohm:g} ohm"
    else:
        cond = f"IMU {rec.imu.span_s:.0f} s, {rec.load_ohm:g} ohm"
    weak = vf.n_pulses / rec.duration_s < WEAK_RATE_HZ
    spec = RecordSpec(name=name, kind=rec.excitation, benchtop=rec.benchtop, imu=rec.imu,
                      load_ohm=rec.load_ohm, duration_s=rec.duration_s, rate_hz=rate, t0_s=float(rec.t_s[0]),
                      sigma_v=vf.sigma_v, threshold_v=vf.threshold_v, seed=NOISE_SEED + index,
                      condition=cond, weak=weak)
    return Measured(spec, vf, vf.table())


MODEL_STEPS: tuple[float | None, float] = (None, DEFAULT_ROTOR_SUBSTEP)
"""(rigid-body step, rotor sub-step) [s] the model is re-simulated at: the simulator's own
rigid step (None: :func:`~mgs_mj.sim.simulate.default_timestep`, 1e-3 s) with its default 5e-5 s
rotor sub-step, 1.5x cheaper a run than the legacy 5e-4 s rigid step the diagnosis used before
session 19. The synthetic recordings that stand in for reality stay at
:data:`mgs_mj.diagnose.synth.RECORDING_STEPS` (5e-4 s, 2.5e-5 s sub-steps; ``fine`` 4x finer,
or the scipy reference), so the model's rigid-step error shows against every recording. The true
model's chi^2 stays as low at 1e-3 s (2.6 against 1.0 at 5e-4 s on the paper's story of seed 1,
``python experiments/model_step_check.py --seed 1 --short``; 4.0 against 8.5 on development seed
4711's, full size), but chi^2 has a narrow valley in T_c (x0.933 or x1.067 costs 30-249): the
1e-3 s step was first rejected (session 7, again in 18) because the fit of weight Coulomb friction
from the viscous baseline stopped off that valley's floor (seed 1 named detent imbalance, seed 41
T_c 27 % off). The valley walk's profile with the other narrow parameter
(:func:`.local.walk_valley`) reaches it (seed 1: T_c 0.0 % off, ``python experiments/valley_check.py``).
The price: on strongly excited recordings the step error itself shows (seed 5309's pair case 4,
recordings at 5e-4 s: the truth's chi^2 73.9 at 1e-3 s against 0.2 at 5e-4 s; the blind proof
left that pair ``unexplained``, README "Session 19"); ``diagnose(timestep=5e-4)`` or ``mgs-mj
diagnose --timestep 5e-4`` keeps the legacy step, and a search that explains nothing at this step
is repeated at :data:`FINE_STEPS` (:func:`mgs_mj.diagnose.diagnose`)."""
FINE_STEPS: tuple[float, float] = (5e-4, DEFAULT_ROTOR_SUBSTEP)
"""(rigid-body step, rotor sub-step) [s] of the second search: when the search at
:data:`MODEL_STEPS` leaves the baseline's misfit unexplained (no explanation within the noise
floor), the diagnosis searches again at half the rigid step before it says "unexplained", so
that the model's own step error is never what is left unexplained (the step the diagnosis
used before session 19; the verdict, its runs and its steps come from the second search)."""


def step_words(rigid_s: float | None) -> str:
    """A rigid step [s] in words: "the simulator's default step" for None, else e.g. "0.0005 s"."""
    return "the simulator's default step" if rigid_s is None else f"{rigid_s:g} s"


NEGLIGIBLE_TAU_S = 6e-6
"""A coil time constant L / (R_c + R_l) below this is simulated as L = 0 (phase lag < 0.04 rad
at the 1 kHz peak); above it the rotor sub-step is kept below tau / 1.5 (RK4 stability)."""


def simulate_record(spec: RecordSpec, model: Model,
                    steps: tuple[float | None, float] = MODEL_STEPS) -> np.ndarray:
    """The noise-free load voltage [V] of ``model`` under the recording's excitation and load,
    sampled at the recording's rate from t = 0, with (rigid-body step, rotor sub-step) ``steps`` [s]
    (a rigid step of None: the simulator's default for the excitation)."""
    params = model.params
    timestep, substep = steps
    tau = params.L_coil_H / (params.R_c_ohm + spec.load_ohm)
    if 0 < tau < NEGLIGIBLE_TAU_S:
        params = params.replace(L_coil_H=0.0)
    elif tau > 0:
        substep = min(substep, tau / 1.5)
    if spec.kind == "benchtop":
        b = spec.benchtop
        exc = BenchExcitation(b.freq_hz, b.amp_deg)
        params = params.replace(arm_length_m=b.arm_length_m)  # the recording's rig
        duration = spec.duration_s
    else:
        exc = axis_table(spec.imu, model.imu_offset_m)
        duration = min(spec.duration_s, exc.span_s)
    timestep = default_timestep(exc) if timestep is None else timestep
    res = run(exc, params, spec.load_ohm, duration, timestep=timestep, rotor_substep=min(timestep, substep),
              voltage_rate_hz=spec.rate_hz, trace_rate_hz=QUICK_TRACE_RATE_HZ)  # voltage only: stuck steps skip
    return res.v_load


def with_noise(spec: RecordSpec, v_sim: np.ndarray) -> np.ndarray:
    """A simulated voltage [V] with the recording's white noise added (its seed: the same
    noise for every simulation of this recording)."""
    if spec.sigma_v <= 0:
        return v_sim
    return v_sim + _noise(spec.seed, spec.sigma_v, v_sim.size)


@functools.lru_cache(maxsize=32)
def _noise(seed: int, sigma_v: float, size: int) -> np.ndarray:
    """The white noise of a recording (drawn once per process: every simulation of it adds the same)."""
    noise = np.random.default_rng(seed).normal(0.0, sigma_v, size)
    noise.flags.writeable = False
    return noise


def sim_features(spec: RecordSpec, v_sim: np.ndarray) -> VoltageFeatures:
    """Measure a simulated voltage like the recording: its noise added, its threshold used."""
    return voltage_features(with_noise(spec, v_sim), spec.rate_hz, spec.load_ohm, sigma_v=spec.sigma_v,
                            threshold_v=spec.threshold_v)


@dataclasses.dataclass(frozen=True)
class Residual:
    """One compared feature of one recording.

    Attributes:
        record: recording name; name, family, part: the feature's (see :class:`Feature`).
        rec, sim: recorded and simulated values (sim with the gain applied; nan if absent).
        sigma: the comparison's standard deviation; z: the normalised residual (rec - sim) / sigma.
    """

    record: str
    name: str
    family: str
    part: str
    rec: float
    sim: float
    sigma: float
    z: float


def model_floor(f: Feature) -> tuple[float, float]:
    """(relative, absolute) model-error floor of feature ``f`` (:data:`FLOORS`, by name, else family)."""
    return FLOORS.get(f.name, FLOORS.get(f.family, (0.0, 0.0)))


def residuals(record: str, rec: dict[str, Feature], sim: dict[str, Feature], gain: float = 1.0,
              keys: Sequence[str] | None = None) -> list[Residual]:
    """The residuals (uncapped) of ``keys`` (default: every feature in either table)."""
    out = []
    for name in (compared_keys(rec, sim) if keys is None else keys):
        a, b = rec.get(name), sim.get(name)
        f = a or b
        if f is None:
            continue
        if a is None or b is None:
            z = MISSING_Z if a is not None else -MISSING_Z
            out.append(Residual(record, name, f.family, f.part, a.value if a else math.nan,
                                b.value * gain**b.gain_power if b else math.nan, math.nan, z))
            continue
        rel, ab = model_floor(a)
        s = b.value * gain**b.gain_power
        sigma = math.sqrt(a.se**2 + (b.se * gain**b.gain_power) ** 2 + (rel * abs(a.value)) ** 2 + ab**2)
        z = (a.value - s) / sigma if sigma > 0 else (0.0 if a.value == s else math.copysign(Z_CAP, a.value - s))
        out.append(Residual(record, name, f.family, f.part, a.value, s, sigma, z))
    return out


def capped_chi2(z: np.ndarray) -> float:
    """Sum of squared residuals, each soft-capped at Z_CAP (one wild feature cannot dominate)."""
    zc = cap(np.asarray(z, float))
    return float(np.sum(zc * zc))


def cap(z: np.ndarray) -> np.ndarray:
    """Soft cap of normalised residuals: Z_CAP tanh(z / Z_CAP) (linear for |z| << Z_CAP)."""
    return Z_CAP * np.tanh(z / Z_CAP)


def compared_keys(rec: dict[str, Feature], sim: dict[str, Feature]) -> list[str]:
    """The feature names a recording is compared on: its own and those of its baseline simulation
    (the mean power, count x pulse energy, is reported only)."""
    return sorted(k for k in set(rec) | set(sim) if (rec.get(k) or sim.get(k)).family != "power")


def z_by_gain(rec: dict[str, Feature], sim: dict[str, Feature], keys: Sequence[str]) -> np.ndarray:
    """Residuals (len(GAIN_GRID), len(keys)) of ``keys`` at every gain of GAIN_GRID (not capped).

    A key absent from both tables compares equal (0); absent from one, +-MISSING_Z.
    """
    out = np.zeros((GAIN_GRID.size, len(keys)))
    for j, name in enumerate(keys):
        a, b = rec.get(name), sim.get(name)
        if a is None and b is None:
            continue
        if a is None or b is None:
            out[:, j] = MISSING_Z if a is not None else -MISSING_Z
            continue
        rel, ab = model_floor(a)
        s = b.value * GAIN_GRID**b.gain_power
        sigma = np.sqrt(a.se**2 + (b.se * GAIN_GRID**b.gain_power) ** 2 + (rel * abs(a.value)) ** 2 + ab**2)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(sigma > 0, (a.value - s) / sigma, np.where(a.value == s, 0.0, np.sign(a.value - s) * Z_CAP))
        out[:, j] = z
    return out


def locate(res: Sequence[Residual], specs: Sequence[RecordSpec]) -> dict:
    """Where the mismatch lives: chi^2 per group against its number of features.

    Groups: each recording; excitation kind (bench / IMU); weak vs strong excitation;
    low vs high load; the part of a pulse (train = between pulses, onset, peak,
    decay); the kind of quantity (timing, energy, amplitude, frequency, scatter).
    ``share`` = the group's fraction of the axis's chi^2 (compare ``n_share``, its fraction
    of the features: a group carrying more than its share is where the mismatch is),
    ``excess`` = chi^2 - n, ``mean_z`` the signed
    mean residual (positive: the recording is larger than the model).
    """
    by_name = {s.name: s for s in specs}
    keys = {
        "recording": lambda r: r.record,
        "excitation": lambda r: by_name[r.record].kind,
        "strength": lambda r: "weak" if by_name[r.record].weak else "strong",
        "load": lambda r: "low load" if by_name[r.record].load_ohm < LOW_LOAD_OHM else "high load",
        "pulse_part": lambda r: r.part,
        "quantity": lambda r: r.family,
    }
    out: dict[str, dict] = {}
    for axis, key in keys.items():
        groups: dict[str, list[float]] = {}
        for r in res:
            groups.setdefault(key(r), []).append(r.z)
        tot = sum(capped_chi2(z) for z in groups.values())
        n_tot = sum(len(z) for z in groups.values())
        out[axis] = {g: {"n": len(z), "chi2": capped_chi2(z), "excess": capped_chi2(z) - len(z),
                         "share": capped_chi2(z) / tot if tot > 0 else 0.0, "n_share": len(z) / n_tot,
                         "mean_z": float(np.mean(z))} for g, z in sorted(groups.items())}
    worst = sorted(res, key=lambda r: -abs(r.z))[:8]
    out["worst_features"] = [{"recording": r.record, "feature": r.name, "rec": r.rec, "sim": r.sim,
                              "z": r.z} for r in worst]
    return out


_WORDS = {
    "excitation": {"benchtop": "bench-top", "imu": "IMU-driven"},
    "strength": {"weak": "weakly excited", "strong": "strongly excited"},
    "load": {"low load": "low-load", "high load": "high-load"},
    "pulse_part": {"train": "pulse train", "onset": "pulse onset", "peak": "pulse peak",
                   "decay": "later decay of the pulses"},
    "quantity": {"timing": "count and timing", "energy": "pulse energy", "amplitude": "amplitude",
                 "frequency": "frequency content", "scatter": "pulse-to-pulse scatter"},
}
DOMINANT = 0.6
"""A group is named when it carries this share of its axis's chi^2 (and more than its share of
the features)."""


def describe_location(loc: dict) -> str:
    """A phrase naming where the chi^2 sits, e.g. "the frequency content of the pulse
    peak in low-load recordings (recorded above the model)"."""
    pick: dict[str, tuple[str, float]] = {}
    for axis in _WORDS:
        groups = loc.get(axis, {})
        if not groups:
            continue
        name, g = max(groups.items(), key=lambda kv: kv[1]["share"])
        if g["share"] >= DOMINANT and g["share"] > g["n_share"] and len(groups) > 1:
            pick[axis] = (_WORDS[axis].get(name, name), g["mean_z"])
    if not pick:
        return "all recordings and features alike"
    what = pick.get("quantity", (None, 0.0))[0]
    part = pick.get("pulse_part", (None, 0.0))[0]
    part = None if part is None else part if part.startswith("the ") else f"the {part}"
    feature = (f"the {what} of {part}" if what and part else f"the {what}" if what else part or "all features")
    which = " ".join(pick[a][0] for a in ("strength", "load", "excitation") if a in pick)
    where = f"{which} recordings" if which else "all recordings"
    sign = pick.get("quantity", pick.get("pulse_part", ("", 0.0)))[1]
    side = "recorded above the model" if sign > 0 else "recorded below the model"
    return f"{feature} in {where} ({side})"
