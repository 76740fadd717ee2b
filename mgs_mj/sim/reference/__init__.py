"""The accuracy oracle: the MGS equations as a plain scipy ODE with restarts.

This is the paper's own method (Section II B: "integrations are restarted at the
instances of discontinuity ... two ODE events and a switch-case loop"), written
from the model reading (docs/model.md) alone. It does not import MuJoCo or the main
simulator, so it can be used to check both.

Model (docs/model.md; the paper's eqs. (5)-(14)):

* Weight, angle ``phi`` relative to the housing, inertia ``J = I + m L^2``::

      J phidd = A - b_m phid - T_c sgn(phid) - [engaged] sgn(phid) tau_s / eta1
      A = m L (f_x sin phi - f_y cos phi) - J wd_z

* Rectifier: a backlash window of width ``D`` with centre ``c``; ``u = phi - c`` in
  ``[-D/2, D/2]``. Four weight modes::

      FREE     inside the window, sliding with sign s (Coulomb T_c s, viscous b_m)
      STUCK    inside the window at rest, kept while -T_c <= A <= T_c
      ENGAGED  at the edge s moving with sign s; beta advances by |dphi| / eta1,
               the window travels with the weight
      HELD     at the edge s at rest; at the + edge kept while
               -T_c <= A <= T_c + tau_s / eta1 (mirror at the - edge)

  Leaving a rest mode goes where the torque balance is broken; a reversal at an
  edge (or leaving a held edge backwards) enters the free window.
* Spring ``tau_s = k (beta - eta2 alpha)``; beta never decreases.
* Rotor (eq. (12))::

      I_gt alphadd = eta2 tau_s - T_D sin(2 p alpha) - b_gt alphad + T_em
      e = p Phi sin(p alpha) alphad,  i = e / (R_c + R_l),  T_em = -p Phi sin(p alpha) i

  load voltage ``R_l i``, load power ``R_l i^2`` (eq. (14)).

Numerics. One ``solve_ivp`` call per smooth segment; every rectifier / stiction
transition is a terminal event, located by scipy's root finder on the dense output,
after which the integration restarts in the new mode. The spring twist
``beta - eta2 alpha`` is a state of its own (so the spring torque is not the small
difference of two large angles), the rotor angle is kept near zero by shifting it
by whole electrical periods ``2 pi / p`` at each restart (every term is periodic in
that), and the energy flows are integrated as extra states so the energy audit
closes to the integrator's tolerance. Events are written so that a restarted
segment cannot re-trigger the event that started it (each event has a direction,
the rest-mode balances a tiny torque margin), and a counter of restarts that make
no progress raises :class:`ReferenceSolverError` instead of looping.

Only the paper's model: the Params extensions (coil inductance, extra rotor drag,
detent imbalance) must be 0, or a ValueError says so. A BenchExcitation is evaluated
in closed form (checked against the object at construction); any other excitation
through its ``inertial(t)``.

Spring jumps use the project's one definition (the constants of
:mod:`mgs_mj.physics.layout`) (so they compare one to one with the
main simulator's): a jump starts when
``|alpha - alpha_well| > pi / (2 p)`` (half a detent period; detent wells, the
stable equilibria of ``-T_D sin(2 p alpha)``, are at ``alpha = n pi / p``), and ends
when ``|alphad|`` has stayed below 5 rad/s for 10 ms; then ``alpha_well`` becomes
the well nearest to alpha. These are terminal events too, so the jump energy is
the integrated load energy between two exact times.
"""

from mgs_mj.sim.reference.integrate import ReferenceResult, simulate_reference
from mgs_mj.sim.reference.model import ReferenceSolverError

__all__ = ["ReferenceResult", "ReferenceSolverError", "simulate_reference"]
