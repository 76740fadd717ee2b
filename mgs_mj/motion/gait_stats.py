"""Arm-swing statistics that a wrist IMU shows, computed the same way on real and synthetic data.

The real walking and running clips (BasicMotions, ``motion.human``) are 10 s at 10 Hz with
gravity removed; so the synthetic tables are cut into 10-s clips, sampled at 10 Hz, and
their gravity-free acceleration is used. Per clip:

- ``stride_hz``: the frequency of the largest spectral line of the rate about the face
  normal (gyro z) above 0.3 Hz: the arm swings once per stride;
- ``swing_deg``: the amplitude of the swing angle about the face normal, gyro z amplitude
  at ``stride_hz`` over 2 pi ``stride_hz``;
- ``acc1``, ``acc2``: the in-plane (x, y) gravity-free acceleration amplitude at ``stride_hz``
  and at twice it [m/s^2] (the larger of x and y): the arm's tangential swing, and the
  trunk's bounce plus the swing's centripetal part;
- ``swing_cv``, ``centre_deg``: the swing's stride-to-stride variation, :func:`swing_variation`
  (the coefficient of variation of its half-swing amplitude [-], the rms of its centre [deg]);
- ``dominant``: the paper's reading (Section IV C) of the raw accelerometer (with gravity),
  :func:`dominant_amplitude` [m/s^2].
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from mgs_mj.motion import human
from mgs_mj.motion.excitation import ImuTable

CLIP_S, CLIP_HZ = 10.0, 10.0
"""Length [s] and rate [Hz] of the real clips, to which the synthetic tables are cut."""
STATS = ("stride_hz", "swing_deg", "acc1", "acc2", "swing_cv", "centre_deg")
"""The per-clip statistics of :func:`clip_stats`, in their order."""


def dominant_amplitude(table: ImuTable, band_hz: tuple[float, float] = (0.3, 5.0)) -> tuple[float, float]:
    """(frequency [Hz], amplitude [m/s^2]) of the in-plane accelerometer (x, y) at its dominant
    frequency, as Section IV C reads its IMU data: the spectral peak of |X| + |Y| within
    ``band_hz``, and there the larger of the x and y sine amplitudes 2 |X_k| / N."""
    a = table.acc[:, :2] - table.acc[:, :2].mean(axis=0)
    spec = np.abs(np.fft.rfft(a, axis=0)) * 2.0 / a.shape[0]
    f = np.fft.rfftfreq(a.shape[0], 1.0 / table.rate_hz)
    ok = (f >= band_hz[0]) & (f <= band_hz[1])
    k = np.flatnonzero(ok)[int(np.argmax(spec[ok].sum(axis=1)))]
    return float(f[k]), float(spec[k].max())


def clip_stats(acc_lin: np.ndarray, gyro: np.ndarray, rate_hz: float) -> np.ndarray:
    """:data:`STATS` of one clip: gravity-free acceleration [m/s^2] and rates [rad/s], (N, 3) each."""
    n = acc_lin.shape[0]
    f = np.fft.rfftfreq(n, 1.0 / rate_hz)
    amp = lambda x: np.abs(np.fft.rfft(x - x.mean(axis=0), axis=0)) * 2.0 / n  # noqa: E731
    w, a = amp(gyro[:, 2]), amp(acc_lin[:, :2])
    ok = np.flatnonzero(f >= 0.3)
    k = int(ok[np.argmax(w[ok])])
    k2 = min(2 * k, f.size - 1)
    return np.array([f[k], math.degrees(w[k] / (2 * math.pi * f[k])), a[k].max(), a[k2].max(),
                     *swing_variation(gyro[:, 2], rate_hz, float(f[k]))])


def swing_variation(rate_z: np.ndarray, rate_hz: float, stride_hz: float, upsample: int = 10) -> tuple[float, float]:
    """(CV [-], centre rms [deg]) of the swing about the face normal from stride to stride.

    The swing angle is the rate ``rate_z`` [rad/s] less its mean (a constant gyro bias) integrated,
    band-passed to 0.15-2.5 x ``stride_hz`` [Hz] (what drifts slower than a few strides is gone:
    integration and bias drift) and interpolated ``upsample`` times (FFT);
    its extremes are those between the zero crossings of its part above 0.5 x the stride. For each
    pair of consecutive extremes (a half swing) the amplitude is half their difference, and at each
    extreme the centre is (e_prev + 2 e + e_next) / 4 (which cancels an amplitude changing evenly
    from swing to swing): the CV of the amplitudes and the standard deviation of the centres.
    """
    n = rate_z.size
    ang = np.degrees(np.cumsum(rate_z - rate_z.mean()) / rate_hz)
    spec = np.fft.rfft(ang - ang.mean())
    f = np.fft.rfftfreq(n, 1.0 / rate_hz)
    smooth = np.fft.irfft(np.where((f >= 0.15 * stride_hz) & (f <= 2.5 * stride_hz), spec, 0.0),
                          n * upsample) * upsample
    carrier = np.fft.irfft(np.where((f >= 0.5 * stride_hz) & (f <= 2.5 * stride_hz), spec, 0.0), n * upsample)
    z = np.flatnonzero(np.diff(np.sign(carrier)) != 0)
    ext = np.array([smooth[i:j + 1][np.argmax(np.abs(carrier[i:j + 1]))]
                    for i, j in zip(z[:-1], z[1:], strict=True)])
    if ext.size < 4:
        return math.nan, math.nan
    amp = np.abs(np.diff(ext)) / 2.0
    return float(amp.std() / amp.mean()), float(((ext[:-2] + 2.0 * ext[1:-1] + ext[2:]) / 4.0).std())


def real_stats(activity: str) -> np.ndarray:
    """:data:`STATS` rows of the 20 BasicMotions clips of ``activity`` (as recorded: 10 Hz, no gravity)."""
    return np.array([clip_stats(arr[:3].T, arr[3:].T, CLIP_HZ) for label, arr in human.read_basicmotions()
                     if label == activity])


def synthetic_clips(swing: human.Swing, location: str = "wrist", clips: int = 2) -> list[tuple[np.ndarray, ...]]:
    """(gravity-free acceleration, rates) of ``clips`` consecutive 10-s, 10-Hz clips of a synthetic swing."""
    table = human.arm_swing_imu(swing, location, clips * CLIP_S, CLIP_HZ)
    m = human.device_motion(swing, location, table.t_s)
    lin, _ = human.to_housing(swing, location, m, m["acc"])
    n = int(CLIP_S * CLIP_HZ)
    return [(lin[i * n:(i + 1) * n], table.gyro[i * n:(i + 1) * n]) for i in range(clips)]


def synthetic_stats(task: str, subjects: int, location: str = "wrist", seed: int = 0) -> np.ndarray:
    """:data:`STATS` rows of the synthetic treadmill ``task``: two 10-s clips per subject."""
    swings = [human.subject_swing(human.TREADMILL_MPH[task], s, seed) for s in range(subjects)]
    return np.array([clip_stats(a, g, CLIP_HZ) for sw in swings for a, g in synthetic_clips(sw, location)])


def synthetic_dominant(task: str, subjects: int, duration_s: float = 20.0, seed: int = 0) -> np.ndarray:
    """(frequency [Hz], amplitude [m/s^2]) rows of :func:`dominant_amplitude` of synthetic wrist tables."""
    return np.array([dominant_amplitude(human.treadmill(task, s, "wrist", duration_s, seed)[1])
                     for s in range(subjects)])


CALIBRATION = (("slow_walk", "Walking"), ("jog", "Running"))
"""(synthetic task, BasicMotions activity) pairs whose statistics are matched: BasicMotions'
walkers swing once per 1.25-1.7 s (0.6-0.8 Hz, at or below the 2.5-mph cadence), its runners
at 1.0-1.2 Hz (a jog)."""


def summary(rows: np.ndarray) -> dict[str, tuple[float, float, float]]:
    """{statistic: (median, min, max)} of :data:`STATS` rows."""
    spread = _spread(list(rows))
    return {name: tuple(float(v) for v in spread[:, i]) for i, name in enumerate(STATS)}


def calibration_table(subjects: int = 10, seed: int = 0) -> dict[str, dict[str, tuple[float, float, float]]]:
    """{source: {statistic: (median, min, max)}} for the real walking and running clips and the
    synthetic treadmill tasks at the wrist and on the upper arm; plus ``paper:<task>`` rows with
    the dominant amplitude of Section IV C [m/s^2] of the synthetic wrist as ``dominant``."""
    out = {}
    for _, activity in CALIBRATION:
        out[f"real {activity}"] = summary(real_stats(activity))
    for task in human.TREADMILL_MPH:
        for loc in human.LOCATIONS:
            out[f"synthetic {task} {loc}"] = summary(synthetic_stats(task, subjects, loc, seed))
        d = synthetic_dominant(task, subjects, seed=seed)[:, 1]
        out[f"synthetic {task} wrist"]["dominant"] = (float(np.median(d)), float(d.min()), float(d.max()))
    return out


DRIVER = ("amplitude", "slow_rms", "fast_rms", "stride_rms", "amplitude_detrended")
"""The columns of :func:`driver_stats`, in their order (all in degrees)."""


def driver_stats(table: ImuTable, stride_hz: float) -> np.ndarray:
    """:data:`DRIVER` of psi, the direction of the in-plane specific force in the housing frame,
    atan2(f_y, f_x): what turns the weight relative to the housing [deg]. The amplitude is sqrt(2) x
    its standard deviation; the rms parts are the spectrum's below 0.75 x ``stride_hz`` (slow
    drift), above 3.5 x (impacts) and in between (the swing and its first harmonics); the last is
    the amplitude after psi's linear trend is removed (what a constant gyro bias adds to a
    gravity-restored clip, ``human.restore_gravity``)."""
    psi = np.degrees(np.unwrap(np.arctan2(table.acc[:, 1], table.acc[:, 0])))
    n = psi.size
    spec = np.abs(np.fft.rfft(psi - psi.mean())) * 2.0 / n
    f = np.fft.rfftfreq(n, 1.0 / table.rate_hz)
    band = lambda ok: float(np.sqrt(np.sum(spec[ok] ** 2) / 2.0))  # noqa: E731
    trend = np.polyval(np.polyfit(table.t_s, psi, 1), table.t_s)
    return np.array([math.sqrt(2.0) * float(np.std(psi)), band((f > 0) & (f < 0.75 * stride_hz)),
                     band(f > 3.5 * stride_hz), band((f >= 0.75 * stride_hz) & (f <= 3.5 * stride_hz)),
                     math.sqrt(2.0) * float(np.std(psi - trend))])


def as_recorded(table: ImuTable) -> ImuTable:
    """``table`` as the real clips come: sampled at :data:`CLIP_HZ` and splined back to its rate
    (``human.basicmotions``), so what a 10-Hz recording cannot hold is gone from both."""
    t10 = np.arange(int(round(table.span_s * CLIP_HZ)) + 1) / CLIP_HZ
    idx = np.searchsorted(table.t_s, t10)
    t = table.t_s[table.t_s <= t10[-1]]
    return ImuTable(t, CubicSpline(t10, table.acc[idx])(t), CubicSpline(t10, table.gyro[idx])(t))


def driver_table(subjects: int = 10, seed: int = 0) -> dict[str, np.ndarray]:
    """{source: (3, len(:data:`DRIVER`)) array: the median, min and max of :func:`driver_stats`} for
    the real walking and running clips (gravity restored, ``human.basicmotions``: 10 s) and 10-s
    synthetic wrist tables sampled as the clips are (:func:`as_recorded`) [deg]."""
    out = {}
    for _, activity in CALIBRATION:
        rows = []
        for (_, t), (_, arr) in zip(human.basicmotions(activity),
                                    (s for s in human.read_basicmotions() if s[0] == activity), strict=True):
            rows.append(driver_stats(t, clip_stats(arr[:3].T, arr[3:].T, CLIP_HZ)[0]))
        out[f"real {activity}"] = _spread(rows)
    for task in human.TREADMILL_MPH:
        sw = [human.subject_swing(human.TREADMILL_MPH[task], s, seed) for s in range(subjects)]
        out[f"synthetic {task} wrist"] = _spread(
            [driver_stats(as_recorded(human.arm_swing_imu(s, "wrist", CLIP_S)), s.cadence_hz) for s in sw])
    return out


def _spread(rows: list[np.ndarray]) -> np.ndarray:
    """Rows' (median, min, max) per column, shape (3, columns)."""
    return np.stack([np.median(rows, axis=0), np.min(rows, axis=0), np.max(rows, axis=0)])


def without_slow_turn(table: ImuTable, stride_hz: float) -> ImuTable:
    """``table`` with the slow part of psi (below 0.75 x ``stride_hz``, :func:`driver_stats`) turned
    out of the in-plane specific force: each sample's (f_x, f_y) rotated back by the low-passed
    deviation of psi from its mean. What is left of the weight's driver is the swing and faster."""
    psi = np.unwrap(np.arctan2(table.acc[:, 1], table.acc[:, 0]))
    f = np.fft.rfftfreq(psi.size, 1.0 / table.rate_hz)
    spec = np.fft.rfft(psi - psi.mean())
    spec[f >= 0.75 * stride_hz] = 0.0
    slow = np.fft.irfft(spec, psi.size)
    c, s = np.cos(-slow), np.sin(-slow)
    acc = table.acc.copy()
    acc[:, 0], acc[:, 1] = c * table.acc[:, 0] - s * table.acc[:, 1], s * table.acc[:, 0] + c * table.acc[:, 1]
    return ImuTable(table.t_s, acc, table.gyro)
