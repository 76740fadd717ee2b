"""The spring-jump detector on synthetic rotor motion."""

import math

import numpy as np

from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.physics.jumps import update_jump


def _feed(alphas, h, e_load_rate=1e-3, wind_rate=0.0):
    P = layout.pack_params(Params.nominal(), 1200.0, h)
    S = layout.initial_state(0.0)
    jlog = np.zeros((8, layout.J_SIZE))
    for k in range(1, len(alphas)):
        S[layout.S_ELOAD] += e_load_rate * h
        S[layout.S_WSPR] += wind_rate * h
        update_jump(S, P, k * h, alphas[k], (alphas[k] - alphas[k - 1]) / h, h, jlog)
    return jlog[: int(S[layout.S_NJ])], S


def test_ringing_in_the_well_is_not_a_jump():
    h = 1e-5
    t = np.arange(0, 0.2, h)
    jumps, _ = _feed(0.2 * math.pi / 7 * np.sin(2 * math.pi * 266 * t) * np.exp(-t / 0.05), h)
    assert len(jumps) == 0


def test_a_release_is_one_jump_with_its_energy_and_well():
    h = 1e-5
    t = np.arange(0, 0.3, h)
    turns = 4 * 2 * math.pi
    alpha = np.where(t < 0.05, 0.0, turns * np.clip((t - 0.05) / 0.06, 0, 1))  # 4 turns in 60 ms
    jumps, S = _feed(alpha, h)
    assert len(jumps) == 1
    j = jumps[0]
    assert 0.05 < j[layout.J_T0] < 0.052
    assert math.isclose(j[layout.J_T1], 0.11 + 0.010, abs_tol=2 * h)  # quiet for 10 ms after stopping
    assert math.isclose(j[layout.J_E], 1e-3 * (j[layout.J_T1] - j[layout.J_T0]), rel_tol=1e-6)
    assert math.isclose(j[layout.J_PEAK], turns / 0.06, rel_tol=1e-6)
    assert j[layout.J_EXT] == 0.0
    assert math.isclose(S[layout.S_WELL], turns, abs_tol=1e-9)  # resting in the well it stopped in


def test_rewinding_during_the_release_marks_an_extended_jump():
    h = 1e-5
    t = np.arange(0, 0.3, h)
    alpha = 50.0 * np.clip(t - 0.01, 0, 0.1)
    jumps, _ = _feed(alpha, h, wind_rate=1e-3)  # ~0.1 mJ rewound: most of the 154 uJ at break-away
    assert len(jumps) == 1 and jumps[0, layout.J_EXT] == 1.0
