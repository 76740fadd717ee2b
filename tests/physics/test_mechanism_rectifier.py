"""The two-ratchet rectifier: deadband, one-way winding, the asymmetric edge band."""

import math

import numpy as np

from mgs_mj.physics.rectifier import advance_window, ratchet_band, ratchet_friction_loss

D = math.radians(10.0)
ETA1 = 28 / 45


def _walk(phis):
    c, beta = 0.0, 0.0
    betas = []
    for phi in phis:
        c, edge, db = advance_window(c, phi, D, ETA1)
        assert db >= 0.0  # the click: beta never decreases
        beta += db
        betas.append(beta)
    return np.array(betas)


def test_motion_inside_the_window_winds_nothing():
    assert _walk(np.linspace(0, 0.49 * D, 50))[-1] == 0.0


def test_motion_beyond_an_edge_winds_by_dphi_over_eta1():
    betas = _walk(np.linspace(0, 1.0, 1001))
    assert math.isclose(betas[-1], (1.0 - D / 2) / ETA1, rel_tol=1e-12)


def test_a_reversal_crosses_the_whole_deadband_before_winding_again():
    up = np.linspace(0, 1.0, 101)
    back = np.linspace(1.0, 1.0 - D, 101)[1:]   # exactly one window back: no winding
    further = np.linspace(1.0 - D, 0.5, 101)[1:]
    betas = _walk(np.r_[up, back, further])
    b_top = (1.0 - D / 2) / ETA1
    assert math.isclose(betas[len(up) + len(back) - 1], b_top, rel_tol=1e-12)
    # the other ratchet then winds the same spring by |dphi| / eta1: rectification
    assert math.isclose(betas[-1], b_top + (1.0 - D - 0.5) / ETA1, rel_tol=1e-12)


def test_edge_band_is_asymmetric_and_symmetric_inside():
    """Sliding with sign s, the hinge feels bias - s * friction_loss."""
    T_c, tau_s = 7.5e-5, 4e-5
    for edge in (1.0, -1.0):
        bias, fl = ratchet_band(edge, tau_s, T_c, ETA1)
        into, away = bias - edge * fl, bias + edge * fl
        assert math.isclose(into, -edge * (T_c + tau_s / ETA1))  # winding: Coulomb + eq. (13)
        assert math.isclose(away, edge * T_c)                    # leaving: Coulomb only
    assert ratchet_band(0.0, tau_s, T_c, ETA1) == (0.0, T_c)
    assert ratchet_band(1.0, -1.0, T_c, ETA1) == (0.0, T_c)  # a slack spring pulls nothing


def test_ratchet_friction_acts_only_while_winding_and_is_booked_only_then():
    """T_r widens the band only against an edge, into it (the winding mode); its loss is T_r
    times the motion beyond the edge, and only for a step that started against that edge."""
    T_c, tau_s, T_r = 7.5e-5, 4e-5, 2e-5
    for edge in (1.0, -1.0):
        bias, fl = ratchet_band(edge, tau_s, T_c, ETA1, T_r)
        assert math.isclose(bias - edge * fl, -edge * (T_c + tau_s / ETA1 + T_r))
        assert math.isclose(bias + edge * fl, edge * T_c)
    assert ratchet_band(0.0, tau_s, T_c, ETA1, T_r) == (0.0, T_c)
    dbeta = 0.01
    assert math.isclose(ratchet_friction_loss(1.0, 1.0, dbeta, ETA1, T_r), T_r * ETA1 * dbeta)
    assert ratchet_friction_loss(0.0, 1.0, dbeta, ETA1, T_r) == 0.0   # arrived this step: band had no T_r
    assert ratchet_friction_loss(1.0, 0.0, 0.0, ETA1, T_r) == 0.0     # left the edge
