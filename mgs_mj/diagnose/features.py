"""Physics-carrying features of a load-voltage record, and its noise floor.

A recording's voltage is a train of pulses, one per spring release: a burst of
1-4 V at the electrical frequency p * omega / (2 pi) (0.5-1 kHz near the peak),
decaying over ~0.1 s into the rotor's ~266 Hz ringing in a detent well. This
module turns a voltage record into:

* the noise floor, from the data alone: white voltage noise from the quietest
  stretches (:func:`voltage_noise`), pulse-to-pulse scatter (standard errors of
  every per-pulse mean) and count statistics;
* pulses (:func:`detect_pulses`): onsets where |v| first exceeds a threshold
  after a quiet gap;
* per-pulse features on fixed windows after each onset: energy to the load [J],
  RMS envelope [V] and zero-crossing frequency [Hz] in the time bins of
  :data:`ENV_BINS_S` / :data:`FREQ_BINS_S` (onset, peak, later decay);
* per-record features (:class:`VoltageFeatures`): pulse count, first-pulse time,
  mean interval, mean pulse energy and its pulse-to-pulse scatter, mean
  envelope and frequency profile, mean power (noise-power corrected).

:func:`feature_table` flattens them into named :class:`Feature` values with
standard errors, the unit the comparison works on. Units SI throughout.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

NOISE_WINDOW_S = 0.02
"""Window of the voltage-noise estimate [s]."""
NOISE_QUANTILE = 0.25
"""Quantile of the window noise levels taken as the quiet level (pulses fill < 75 % of a record)."""
ONSET_SIGMAS, ONSET_MIN_V = 10.0, 0.25
"""Pulse onset threshold: max(ONSET_SIGMAS * noise, ONSET_MIN_V) [V]."""
QUIET_GAP_S = 0.06
"""A new pulse needs this long below the onset threshold before it [s]."""
PRE_S = 0.002
"""Window start before the onset [s]."""
WINDOW_S = 0.25
"""Pulse window after the onset (energy, profile) [s]."""
ENV_BINS_S = (0.0, 0.002, 0.005, 0.010, 0.020, 0.035, 0.055, 0.080, 0.120, 0.200)
"""Edges of the envelope bins after the onset [s]."""
FREQ_BINS_S = (0.002, 0.010, 0.020, 0.035, 0.055, 0.080, 0.120)
"""Edges of the frequency bins after the onset [s]."""
PART_OF_BIN = ("onset", "onset", "peak", "peak", "peak", "decay", "decay", "decay", "decay")
"""Which part of a pulse each envelope bin belongs to."""
FREQ_MIN_CROSSINGS = 4
"""Fewest hysteresis zero crossings for a frequency estimate in a bin."""
COUNT_SE = 0.5
"""Standard error of a pulse count: a quasi-periodic train in a window of random phase."""
PRIOR_SCATTER = 0.05
"""Relative pulse-to-pulse scatter assumed when a record has fewer than 3 pulses."""


def voltage_noise(v: np.ndarray, rate_hz: float) -> float:
    """White voltage noise [V rms], from the quiet stretches of ``v``.

    The first difference removes slow signal; its variance over windows of
    NOISE_WINDOW_S is 2 sigma^2 in a quiet window, and the NOISE_QUANTILE
    quantile of the windows' levels is taken (pulses and ringing only add).
    """
    v = np.asarray(v, float)
    n = max(8, int(NOISE_WINDOW_S * rate_hz))
    d = np.diff(v)
    m = d.size // n
    if m < 1:
        return float(np.std(d) / math.sqrt(2))
    lev = np.var(d[: m * n].reshape(m, n), axis=1) / 2.0
    return float(math.sqrt(np.quantile(lev, NOISE_QUANTILE)))


def onset_threshold(sigma_v: float) -> float:
    """Pulse onset threshold for a record with noise ``sigma_v`` [V]."""
    return max(ONSET_SIGMAS * sigma_v, ONSET_MIN_V)


def detect_pulses(v: np.ndarray, rate_hz: float, threshold_v: float) -> np.ndarray:
    """Sample indices of pulse onsets: |v| > threshold after QUIET_GAP_S below it."""
    above = np.flatnonzero(np.abs(np.asarray(v)) > threshold_v)
    if above.size == 0:
        return above
    gap = int(QUIET_GAP_S * rate_hz)
    starts = np.r_[True, np.diff(above) > gap]
    return above[starts]


def _crossing_frequency(seg: np.ndarray, rate_hz: float, hyst: float) -> float:
    """Mean frequency [Hz] from hysteresis zero crossings (linearly interpolated); nan if too few.

    The samples above ``hyst`` are +1, below -``hyst`` -1; a crossing is where that state flips
    between two such samples, placed at the zero interpolated between the last sample of the old
    sign, j (the first sign change at or after the flip's first sample), and the next. Compiled
    (:func:`_crossings`: about 40 calls per recording of every simulation of a diagnosis)."""
    return float(_crossings(np.ascontiguousarray(seg, dtype=np.float64), float(rate_hz), float(hyst),
                            FREQ_MIN_CROSSINGS))


@njit(cache=True)
def _sign(x: float) -> int:
    return 1 if x > 0.0 else -1 if x < 0.0 else 0


@njit(cache=True)
def _crossings(seg, rate_hz, hyst, min_crossings):
    """:func:`_crossing_frequency` in one pass: (crossings - 1) / (2 (last - first crossing time))."""
    n_state, last, last_i, n_flips, t_first, t_last = 0, 0, -1, 0, 0.0, 0.0
    for i in range(seg.size):
        s = 1 if seg[i] > hyst else -1 if seg[i] < -hyst else 0
        if s == 0:
            continue
        n_state += 1
        if last != 0 and s != last:
            j = last_i
            while _sign(seg[j + 1]) == _sign(seg[j]):
                j += 1
            y0, y1 = seg[j], seg[j + 1]
            t = (j + (0.5 if y0 == y1 else y0 / (y0 - y1))) / rate_hz
            t_first = t if n_flips == 0 else t_first
            t_last, n_flips = t, n_flips + 1
        last, last_i = s, i
    if n_state < 2 or n_flips < min_crossings:
        return math.nan
    return (n_flips - 1) / (2.0 * (t_last - t_first))


@dataclasses.dataclass
class Pulses:
    """Per-pulse features of one record (one row per pulse).

    Attributes:
        onset_s: onset times [s].
        energy_J: energy to the load in [onset - PRE_S, onset + WINDOW_S) [J] (noise power removed).
        env_V: RMS envelope per ENV_BINS_S bin (N, 9) [V] (noise removed).
        freq_Hz: zero-crossing frequency per FREQ_BINS_S bin (N, 6) [Hz], nan where too quiet.
        clean: the window is whole (not cut by the record's end or the next pulse).
    """

    onset_s: np.ndarray
    energy_J: np.ndarray
    env_V: np.ndarray
    freq_Hz: np.ndarray
    clean: np.ndarray


def pulse_features(v: np.ndarray, rate_hz: float, load_ohm: float, sigma_v: float,
                   threshold_v: float | None = None) -> Pulses:
    """Detect the pulses of ``v`` [V] sampled at ``rate_hz`` and measure each.

    ``sigma_v`` is the record's white noise [V] (its power is removed from energies
    and envelopes; 0 for a simulation); ``threshold_v`` the onset threshold
    (default :func:`onset_threshold`). Pass the recording's noise and threshold when
    measuring its simulation so both are segmented alike.
    """
    v = np.asarray(v, float)
    thr = onset_threshold(sigma_v) if threshold_v is None else threshold_v
    onsets = detect_pulses(v, rate_hz, thr)
    n = onsets.size
    pre, win = int(PRE_S * rate_hz), int(WINDOW_S * rate_hz)
    eb = (np.asarray(ENV_BINS_S) * rate_hz).astype(int)
    fb = (np.asarray(FREQ_BINS_S) * rate_hz).astype(int)
    energy = np.zeros(n)
    env = np.full((n, eb.size - 1), np.nan)
    freq = np.full((n, fb.size - 1), np.nan)
    clean = np.zeros(n, bool)
    hyst = max(3.0 * sigma_v, 0.02)
    s2 = sigma_v * sigma_v
    for k, i0 in enumerate(onsets):
        nxt = onsets[k + 1] - pre if k + 1 < n else v.size
        lo, hi = max(0, i0 - pre), min(i0 + win, nxt, v.size)
        seg = v[lo:hi]
        energy[k] = (np.sum(seg * seg) - s2 * seg.size) / load_ohm / rate_hz
        clean[k] = (i0 + win <= nxt) and (i0 - pre >= 0)
        for b in range(eb.size - 1):
            a, z = i0 + eb[b], i0 + eb[b + 1]
            if z <= hi:
                ms = float(np.mean(v[a:z] ** 2)) - s2
                env[k, b] = math.sqrt(max(ms, 0.0))
        for b in range(fb.size - 1):
            a, z = i0 + fb[b], i0 + fb[b + 1]
            if z <= hi:
                freq[k, b] = _crossing_frequency(v[a:z], rate_hz, hyst)
    return Pulses(onsets / rate_hz, energy, env, freq, clean)


@dataclasses.dataclass(frozen=True)
class Feature:
    """One named scalar of a record with its standard error.

    Attributes:
        name: ``quantity[/bin]``, e.g. ``"count"``, ``"env/10-20ms"``.
        family: ``timing`` | ``energy`` | ``amplitude`` | ``frequency`` | ``scatter`` | ``power``
            (the mean power, reported but not compared: it is count x pulse energy).
        part: part of a pulse it describes: ``train`` (between pulses), ``onset``, ``peak``, ``decay``.
        value: the value (unit by family: count, s, J, V, Hz, -).
        se: its standard error from the record's own scatter and count statistics.
        gain_power: how it scales with a voltage gain g (value * g**gain_power).
    """

    name: str
    family: str
    part: str
    value: float
    se: float
    gain_power: int


def _mean_se(x: np.ndarray, min_n: int = 1) -> tuple[float, float]:
    x = x[np.isfinite(x)]
    if x.size < min_n:
        return math.nan, math.nan
    m = float(np.mean(x))
    se = float(np.std(x, ddof=1) / math.sqrt(x.size)) if x.size >= 3 else abs(m) * PRIOR_SCATTER
    return m, se


def _bin_label(edges: tuple[float, ...], b: int) -> str:
    return f"{edges[b] * 1e3:g}-{edges[b + 1] * 1e3:g}ms"


@dataclasses.dataclass
class VoltageFeatures:
    """Features of one voltage record.

    Attributes:
        duration_s: record length [s]; rate_hz: sample rate [Hz]; load_ohm [ohm].
        sigma_v: white voltage noise [V]; threshold_v: onset threshold used [V].
        pulses: the per-pulse table.
        mean_power_W: mean load power with the noise power removed [W].
    """

    duration_s: float
    rate_hz: float
    load_ohm: float
    sigma_v: float
    threshold_v: float
    pulses: Pulses
    mean_power_W: float

    @property
    def n_pulses(self) -> int:
        """Pulses detected."""
        return int(self.pulses.onset_s.size)

    def table(self) -> dict[str, Feature]:
        """The named features (see :class:`Feature`); absent ones are left out."""
        p = self.pulses
        out: dict[str, Feature] = {}

        def put(name, family, part, value, se, gp):
            if math.isfinite(value) and math.isfinite(se):
                out[name] = Feature(name, family, part, float(value), float(se), gp)

        put("mean_power", "power", "train", self.mean_power_W, 0.0, 2)
        n = p.onset_s.size
        d = np.diff(p.onset_s)
        jitter = float(np.std(d, ddof=1)) if n >= 3 else PRIOR_SCATTER * float(np.mean(d)) if n == 2 else 0.0
        # a quasi-periodic train counted in a window of random phase: +-1 quantisation
        put("count", "timing", "train", n, COUNT_SE, 0)
        if n >= 1:
            put("first_onset", "timing", "train", p.onset_s[0], jitter, 0)
        if n >= 2:
            put("interval", "timing", "train", float(np.mean(d)), jitter / math.sqrt(d.size), 0)
        c = p.clean
        if c.sum() >= 1:
            m, se = _mean_se(p.energy_J[c])
            put("energy", "energy", "train", m, se, 2)
            if c.sum() >= 4:
                e = p.energy_J[c]
                cv = float(np.std(e, ddof=1) / np.mean(e))
                put("energy_scatter", "scatter", "train", cv, cv / math.sqrt(2 * (e.size - 1)), 0)
            for b in range(p.env_V.shape[1]):
                m, se = _mean_se(p.env_V[c, b])
                put(f"env/{_bin_label(ENV_BINS_S, b)}", "amplitude", PART_OF_BIN[b], m, se, 1)
            for b in range(p.freq_Hz.shape[1]):
                col = p.freq_Hz[c, b]
                if np.isfinite(col).sum() >= max(1, 0.7 * c.sum()):
                    m, se = _mean_se(col)
                    part = "onset" if FREQ_BINS_S[b] < 0.005 else "peak" if FREQ_BINS_S[b] < 0.035 else "decay"
                    put(f"freq/{_bin_label(FREQ_BINS_S, b)}", "frequency", part, m, se, 0)
        return out


def voltage_features(v: np.ndarray, rate_hz: float, load_ohm: float, *, sigma_v: float | None = None,
                     threshold_v: float | None = None, t0_s: float = 0.0) -> VoltageFeatures:
    """All features of a voltage record [V] at ``rate_hz`` across ``load_ohm``.

    ``sigma_v`` (default: estimated by :func:`voltage_noise`) and ``threshold_v``
    (default: :func:`onset_threshold`) let a simulation be measured with the
    recording's noise level and segmentation (pass ``sigma_v=0`` and the
    recording's threshold); ``t0_s`` is the time of the first sample [s].
    """
    v = np.asarray(v, float)
    sig = voltage_noise(v, rate_hz) if sigma_v is None else float(sigma_v)
    thr = onset_threshold(sig) if threshold_v is None else float(threshold_v)
    pulses = pulse_features(v, rate_hz, load_ohm, sig, thr)
    pulses.onset_s += t0_s
    power = (float(np.mean(v * v)) - sig * sig) / load_ohm
    return VoltageFeatures(duration_s=(v.size - 1) / rate_hz, rate_hz=rate_hz, load_ohm=load_ohm,
                           sigma_v=sig, threshold_v=thr, pulses=pulses, mean_power_W=power)
