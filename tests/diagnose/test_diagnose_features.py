"""Features of a load-voltage record: noise floor, pulses, per-pulse physics (synthetic signals)."""

import math

import numpy as np
import pytest

from mgs_mj.diagnose.features import (
    ENV_BINS_S,
    WINDOW_S,
    detect_pulses,
    onset_threshold,
    pulse_features,
    voltage_features,
    voltage_noise,
)

RATE = 20_000.0


def burst_train(onsets, duration=6.0, amp=2.0, f_hz=800.0, tau=0.02, ring=0.3, rng=None, sigma=0.0):
    """Decaying sine bursts (amp, f_hz, tau) with a 266 Hz ringing tail, at the given onsets [s]."""
    t = np.arange(int(duration * RATE) + 1) / RATE
    v = np.zeros_like(t)
    for t0 in onsets:
        s = t - t0
        on = s >= 0
        v[on] += amp * np.exp(-s[on] / tau) * np.sin(2 * math.pi * f_hz * s[on])
        v[on] += ring * np.exp(-s[on] / 0.03) * np.sin(2 * math.pi * 266.0 * s[on]) * (s[on] > 0.04)
    if sigma:
        v = v + (rng or np.random.default_rng(0)).normal(0.0, sigma, v.size)
    return t, v


@pytest.mark.parametrize("sigma", [0.005, 0.02])
def test_voltage_noise_is_estimated_from_the_quiet_stretches(sigma):
    _, v = burst_train([0.5, 1.5, 2.5, 3.5, 4.5], sigma=sigma)
    assert voltage_noise(v, RATE) == pytest.approx(sigma, rel=0.1)


def test_pulse_onsets_are_found_once_per_burst_despite_the_ringing():
    onsets = [0.31, 1.27, 2.05, 3.4]
    _, v = burst_train(onsets, sigma=0.01)
    found = detect_pulses(v, RATE, onset_threshold(0.01)) / RATE
    assert found.size == len(onsets)
    np.testing.assert_allclose(found, onsets, atol=1e-3)


def test_pulse_energy_is_the_load_energy_in_the_window_with_noise_power_removed():
    load = 1200.0
    _, clean = burst_train([1.0, 3.0])
    _, noisy = burst_train([1.0, 3.0], sigma=0.02, rng=np.random.default_rng(3))
    p = pulse_features(noisy, RATE, load, sigma_v=0.02)
    i0 = int(1.0 * RATE) - 40
    exact = np.sum(clean[i0:i0 + 40 + int(WINDOW_S * RATE)] ** 2) / load / RATE
    assert p.energy_J[0] == pytest.approx(exact, rel=0.03)


def test_frequency_and_envelope_profile_follow_the_burst():
    _, v = burst_train([1.0], amp=2.0, f_hz=750.0, tau=0.02, ring=0.0)
    p = pulse_features(v, RATE, 550.0, sigma_v=0.0)
    # frequency where the burst is strong, decaying RMS envelope after the first bins
    assert p.freq_Hz[0, 0] == pytest.approx(750.0, rel=0.01)
    env = p.env_V[0]
    mid = [(ENV_BINS_S[b] + ENV_BINS_S[b + 1]) / 2 for b in range(len(ENV_BINS_S) - 1)]
    b = 4  # 20-35 ms: RMS of a decaying sine ~ amp e^{-t/tau} / sqrt(2)
    assert env[b] == pytest.approx(2.0 * math.exp(-mid[b] / 0.02) / math.sqrt(2), rel=0.15)
    assert np.all(np.diff(env[3:]) < 0)


def test_record_table_counts_and_times_a_periodic_train():
    onsets = np.arange(0.4, 5.8, 0.6)
    _, v = burst_train(onsets, sigma=0.01)
    vf = voltage_features(v, RATE, 1200.0)
    tab = vf.table()
    assert tab["count"].value == onsets.size
    assert tab["interval"].value == pytest.approx(0.6, abs=1e-3)
    assert tab["first_onset"].value == pytest.approx(0.4, abs=1e-3)
    assert tab["energy_scatter"].value < 0.05  # identical bursts
    assert tab["energy"].gain_power == 2 and tab["env/5-10ms"].gain_power == 1


def test_unequal_pulses_raise_the_scatter_feature():
    t, v = burst_train(np.arange(0.4, 5.8, 0.6))
    scale = np.ones_like(v)
    for k, t0 in enumerate(np.arange(0.4, 5.8, 0.6)):
        if k % 2:
            scale[(t >= t0) & (t < t0 + 0.5)] = 0.6
    tab = voltage_features(v * scale, RATE, 1200.0).table()
    assert tab["energy_scatter"].value > 0.3


def test_a_record_without_pulses_has_a_count_only():
    rng = np.random.default_rng(1)
    tab = voltage_features(rng.normal(0, 0.01, 40_000), RATE, 1200.0).table()
    assert tab["count"].value == 0
    assert set(tab) == {"count", "mean_power"}
    assert abs(tab["mean_power"].value) < 0.1 * 0.01**2 / 1200.0  # the noise power is removed


def numpy_crossing_frequency(seg, rate_hz, hyst, min_crossings=4):
    """The zero-crossing frequency as written with numpy before it was compiled (session 23): the
    reference the compiled one must equal bit for bit."""
    state = np.where(seg > hyst, 1, np.where(seg < -hyst, -1, 0))
    idx = np.flatnonzero(state)
    if idx.size < 2:
        return math.nan
    st = state[idx]
    flips = np.flatnonzero(st[1:] != st[:-1])
    if flips.size < min_crossings:
        return math.nan
    sign = np.sign(seg)
    changes = np.flatnonzero(sign[1:] != sign[:-1])
    j = changes[np.searchsorted(changes, idx[flips])]
    y0, y1 = seg[j], seg[j + 1]
    same = y0 == y1
    frac = np.where(same, 0.5, y0 / np.where(same, 1.0, y0 - y1))
    times = (j + frac) / rate_hz
    return float((times.size - 1) / (2.0 * (times[-1] - times[0])))


def test_the_compiled_crossing_frequency_equals_the_numpy_one_bit_for_bit():
    """Noisy decaying sines, exact zeros, plateaus at the hysteresis, too few crossings, a flat
    segment: the same frequency (or nan) to the last bit."""
    from mgs_mj.diagnose.features import _crossing_frequency

    rng = np.random.default_rng(23)
    segs = [np.zeros(50), np.full(40, 0.3), np.array([0.5, -0.5, 0.5]), np.array([0.5, 0.0, 0.0, -0.5] * 5)]
    for _ in range(300):
        n = int(rng.integers(5, 800))
        t = np.arange(n) / RATE
        seg = rng.uniform(0.01, 3) * np.exp(-t / rng.uniform(0.002, 0.05)) * np.sin(
            2 * math.pi * rng.uniform(50, 3000) * t + rng.uniform(0, 6.3)) + rng.normal(0, rng.uniform(0, 0.05), n)
        seg[rng.random(n) < 0.02] = 0.0
        segs.append(seg)
    finite = 0
    for seg in segs:
        for hyst in (0.02, 0.05):
            want, got = numpy_crossing_frequency(seg, RATE, hyst), _crossing_frequency(seg, RATE, hyst)
            assert (math.isnan(want) and math.isnan(got)) or got == want
            finite += math.isfinite(want)
    assert 200 < finite < 2 * len(segs)  # both outcomes tested
