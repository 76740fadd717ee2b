"""The reference's model: constants, the inertial load and the right-hand side of every
mode of the weight (see :mod:`mgs_mj.sim.reference` for the equations).

Independent on purpose: eq. (5)'s inertial load and eq. (12)'s rotor are written out
again here rather than imported from :mod:`mgs_mj.physics`, so that the reference checks
the testbench's formulas instead of sharing their mistakes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import EXTENSION_FIELDS, Params

# weight modes
FREE, STUCK, ENGAGED, HELD = "free", "stuck", "engaged", "held"

# state vector layout (independent of the testbench's on purpose)
STATE = ("phi", "phid", "twist", "alpha", "alphad", "beta", "e_load", "e_coil", "e_rotor", "e_weight_viscous",
         "e_weight_coulomb", "work_in")
(I_PHI, I_PHID, I_TW, I_AL, I_ALD, I_BETA, I_ELOAD, I_ECOIL, I_EROT, I_EWV, I_EWC, I_WIN) = range(len(STATE))
N_STATE = len(STATE)

EXTENSIONS = EXTENSION_FIELDS
"""Params fields beyond the paper's model (0 = the paper): the reference does not model them."""


class ReferenceSolverError(RuntimeError):
    """The reference integration failed (solver error or chattering transitions)."""


class RefModel:
    """Constants, the inertial load and the right-hand sides for every mode."""

    def __init__(self, p: Params, excitation: Any, load_ohm: float):
        self.m_L = p.m_kg * p.L_m
        self.J = p.J_w
        self.b_m = p.b_m_Nms
        self.T_c = p.T_c_Nm
        self.D = p.deadband_rad
        self.eta1 = p.eta1
        self.eta2 = p.eta2
        self.k = p.k_Nm_per_rad
        self.I_gt = p.I_gt_kg_m2
        self.pp = int(p.pole_pairs)
        self.pPhi = p.pole_pairs * p.Phi_max_Vs
        self.T_D = p.T_D_Nm
        self.R_c = p.R_c_ohm
        self.R_l = float(load_ohm)
        self.R_sum = p.R_c_ohm + self.R_l
        self.b_gt = p.b_gt_Nms
        # torque margin for the rest-mode balances: far below any physical torque,
        # large enough that an event function is never identically zero
        self.eps_A = 1e-12 * max(self.m_L * p.g_m_s2, self.T_c, self.T_D)
        self.excitation = excitation
        self.inertial = self._make_inertial(excitation, p)
        self.n_rhs = 0
        self._rhs_cache: dict[tuple[str, int], Any] = {}

    @staticmethod
    def _make_inertial(exc: Any, rig: Params):
        """(f_x, f_y, wd_z) at t as floats: closed form for the bench, else the object."""
        if type(exc) is BenchExcitation:
            w = 2 * math.pi * exc.freq_hz
            a = math.radians(exc.amp_deg)
            r, g = rig.arm_length_m, rig.g_m_s2
            sin, cos = math.sin, math.cos

            def bench(t: float) -> tuple[float, float, float]:
                st, ct = sin(w * t), cos(w * t)
                th, thd, thdd = a * st, a * w * ct, -a * w * w * st
                return r * thdd + g * sin(th), r * thd * thd + g * cos(th), thdd

            for t in (0.0, 0.123, 1.7, 13.9):  # the fast path must be the same function
                ref = exc.inertial(t, rig)
                got = bench(t)
                if not all(math.isclose(got[i], float(ref[j]), rel_tol=1e-12, abs_tol=1e-12)
                           for i, j in ((0, 0), (1, 1), (2, 3))):
                    raise ReferenceSolverError("closed-form bench excitation disagrees with BenchExcitation")
            return bench

        def generic(t: float) -> tuple[float, float, float]:
            fx, fy, _, wdz = exc.inertial(t, rig)
            return float(fx), float(fy), float(wdz)

        return generic

    def A(self, t: float, phi: float) -> float:
        fx, fy, wdz = self.inertial(t)
        return self.m_L * (fx * math.sin(phi) - fy * math.cos(phi)) - self.J * wdz

    def rhs(self, mode: str, s: int):
        key = (mode, s)
        if key in self._rhs_cache:
            return self._rhs_cache[key]
        m_L, J, b_m, T_c, eta1, eta2, k = self.m_L, self.J, self.b_m, self.T_c, self.eta1, self.eta2, self.k
        I_gt, pp, pPhi, T_D, R_c, R_l, R_sum, b_gt = (self.I_gt, self.pp, self.pPhi, self.T_D, self.R_c,
                                                      self.R_l, self.R_sum, self.b_gt)
        inertial = self.inertial
        sin, cos = math.sin, math.cos
        moving = mode in (FREE, ENGAGED)
        engaged = mode == ENGAGED
        sTc = s * T_c
        model = self

        def f(t, y):
            model.n_rhs += 1
            phi, phid, tw, al, ald = y[0], y[1], y[2], y[3], y[4]
            fx, fy, wdz = inertial(t)
            A = m_L * (fx * sin(phi) - fy * cos(phi)) - J * wdz
            tau = k * tw
            sa = sin(pp * al)
            cur = pPhi * sa * ald / R_sum
            aldd = (eta2 * tau - T_D * sin(2 * pp * al) - b_gt * ald - pPhi * sa * cur) / I_gt
            if moving:
                torque = A - b_m * phid - sTc
                if engaged:
                    betad = s * phid / eta1
                    torque -= s * tau / eta1
                else:
                    betad = 0.0
                phidd = torque / J
            else:
                phid = phidd = betad = 0.0
            return [phid, phidd, betad - eta2 * ald, ald, aldd, betad,
                    R_l * cur * cur, R_c * cur * cur, b_gt * ald * ald,
                    b_m * phid * phid, sTc * phid, A * phid]

        self._rhs_cache[key] = f
        return f

    # ---- energies ---------------------------------------------------------------
    def stored(self, y: np.ndarray) -> float:
        """Weight kinetic + spring + rotor kinetic + detent potential [J]."""
        return (0.5 * self.J * y[I_PHID] ** 2 + 0.5 * self.k * y[I_TW] ** 2
                + 0.5 * self.I_gt * y[I_ALD] ** 2
                + self.T_D * (1.0 - math.cos(2 * self.pp * y[I_AL])) / (2 * self.pp))

    def v_load(self, al, ald):
        return self.R_l * self.pPhi * np.sin(self.pp * al) * ald / self.R_sum
