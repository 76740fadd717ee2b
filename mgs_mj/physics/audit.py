"""The energy audit of a run (docs/model.md, section 11), from the mechanism state.

Work of the inertial load on the weight = weight viscous, Coulomb and speed-squared losses + the
ratchet's friction while it winds + rotor losses + coil and load energy + change in stored
energy (weight kinetic, spring, rotor kinetic and detent; the end's minus the start's, which is
the pre-wound spring's energy, 0 for a relaxed one). Two coupling terms are reported but kept out of the
balance, so any coupling error shows in ``closure_rel``: ``ratchet_J`` (the work the
weight did on the ratchet, from MuJoCo's constraint torque) and ``spring_in_J`` (the
work the rectifier did on the spring, from the rotor integration).
"""

import numpy as np

from mgs_mj.physics import layout
from mgs_mj.physics.generator import rotor_energy
from mgs_mj.physics.spring import spring_energy


def energy_audit(S: np.ndarray, P: np.ndarray, phid: float) -> dict[str, float]:
    """The audit of state ``S`` with parameters ``P`` and weight rate ``phid`` [rad/s]; energies in J.
    ``closure_rel`` is the imbalance over the energy the run had: the work in plus the energy
    stored at the start (0 for a relaxed start, so then over the work in)."""
    ke_w = 0.5 * P[layout.P_J] * phid * phid
    e_spring = spring_energy(S[layout.S_BETA], S[layout.S_ALPHA], P[layout.P_K], P[layout.P_ETA2])
    e_rotor = rotor_energy(S[layout.S_ALPHA], S[layout.S_ALPHAD], S[layout.S_I], P)
    stored = ke_w + e_spring + e_rotor - S[layout.S_STORED0]
    mech = S[layout.S_EWV] + S[layout.S_EWC] + S[layout.S_EWQ] + S[layout.S_ERF] + S[layout.S_ERV]
    w_in = S[layout.S_WIN]
    e_in = w_in + S[layout.S_STORED0]  # what the run had to spend: work in + the pre-wound spring's energy
    residual = w_in - (mech + S[layout.S_ELOAD] + S[layout.S_ECOIL] + stored)
    return {
        "work_in_J": float(w_in), "load_J": float(S[layout.S_ELOAD]), "coil_J": float(S[layout.S_ECOIL]),
        "mechanical_losses_J": float(mech), "stored_change_J": float(stored),
        "weight_viscous_J": float(S[layout.S_EWV]), "weight_coulomb_J": float(S[layout.S_EWC]),
        "weight_quadratic_J": float(S[layout.S_EWQ]), "ratchet_friction_J": float(S[layout.S_ERF]),
        "rotor_viscous_J": float(S[layout.S_ERV]), "ratchet_J": float(S[layout.S_WRAT]),
        "spring_in_J": float(S[layout.S_WSPR]), "stored_start_J": float(S[layout.S_STORED0]),
        "closure_rel": float(abs(residual) / e_in) if e_in > 0 else 0.0,
    }
