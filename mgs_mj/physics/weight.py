"""The oscillating weight, eq. (5), and where each of its terms is computed.

    J phidd = A(t, phi) - b_m phid - T_c sgn(phid) - s tau_s / eta1   (s = 1 against a ratchet edge)

    A = m L (f_x sin phi - f_y cos phi) - J wd_z                        (the inertial load)

with J = I + m L^2, f_x, f_y the in-plane specific force at the weight's axis and
wd_z the housing's angular acceleration (the excitation's ``inertial(t, rig)``).

Where each term lives (one place each):

* ``m``, ``L``, ``I`` (so J): the MJCF body ``weight`` in ``models/common/housing.xml``,
  overwritten from :class:`~mgs_mj.params.Params` by :func:`mgs_mj.sim.model.load_model`;
* ``A``: MuJoCo itself, because the housing is moved as the drive prescribes and the
  weight feels the resulting inertial load; :func:`inertial_load` below is the same A
  in closed form, used to book its work in the energy audit and by the bound;
* ``b_m``: the damping of the MJCF joint ``weight_hinge`` (from Params, by ``load_model``);
* ``T_c`` and the ratchet reaction ``tau_s / eta1``: MuJoCo's friction constraint on
  ``weight_hinge``, given each step the band of
  :func:`mgs_mj.physics.rectifier.ratchet_band` (through :func:`mgs_mj.physics.step.weight_band`);
* the extension ``b_m2`` (a speed-squared drag -b_m2 phid |phid|, not in eq. (5)): added to that
  band's bias by :func:`mgs_mj.physics.step.weight_drag`.

The scipy reference (:mod:`mgs_mj.sim.reference`) writes eq. (5) out again on purpose:
it is the independent check of this split.
"""

import math
from typing import Any, Protocol

import numpy as np
from numba import njit


class Inertial(Protocol):
    """What drives the housing, as eq. (5) needs it (implemented in :mod:`mgs_mj.motion.excitation`)."""

    def inertial(self, t: Any, rig: Any) -> tuple:
        """(f_x [m/s^2], f_y [m/s^2], w_z [rad/s], wd_z [rad/s^2]) at time t [s] on the rig ``rig``."""
        ...


def rest_angle(excitation: Inertial, rig: Any) -> float:
    """The weight's start angle: at rest at the equilibrium of the initial specific
    force, phi0 = atan2(-f_y, -f_x) (-90 deg on the bench) [rad]; ``rig`` gives the
    arm length and g (a :class:`~mgs_mj.params.Params`)."""
    fx, fy, _, _ = excitation.inertial(0.0, rig)
    return math.atan2(-float(fy), -float(fx))


@njit(cache=True)
def specific_force_torque(m_L: float, fx, fy, phi):
    """m L (f_x sin phi - f_y cos phi): the specific force's torque on the weight [N m]
    (m_L = m L [kg m]; scalars or arrays)."""
    return m_L * (fx * np.sin(phi) - fy * np.cos(phi))


@njit(cache=True)
def inertial_load(m_L: float, J: float, fx, fy, wdz, phi):
    """A of eq. (5) [N m]: the specific force's torque less J wd_z (J = I + m L^2 [kg m^2])."""
    return specific_force_torque(m_L, fx, fy, phi) - J * wdz
