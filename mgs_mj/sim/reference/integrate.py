"""The reference's integration: one ``solve_ivp`` call per smooth segment, a restart in
the new mode at every terminal event, and the results (energy audit, trace, stats)."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from mgs_mj.params import Params
from mgs_mj.physics.layout import JUMP_QUIET_RAD_S, JUMP_QUIET_S
from mgs_mj.physics.weight import rest_angle
from mgs_mj.sim.reference.events import FAST, IDLE, SLOW, decide_at_rest, mode_events, monitor_events
from mgs_mj.sim.reference.model import (
    ENGAGED,
    EXTENSIONS,
    FREE,
    HELD,
    I_AL,
    I_ALD,
    I_BETA,
    I_ECOIL,
    I_ELOAD,
    I_EROT,
    I_EWC,
    I_EWV,
    I_PHI,
    I_PHID,
    I_TW,
    I_WIN,
    N_STATE,
    STUCK,
    ReferenceSolverError,
    RefModel,
)

# atol = rtol * scale, per component (rad, rad/s, J)
_ATOL_SCALE = np.array([1.0, 1.0, 1.0, 0.1, 10.0, 1.0] + [1e-6] * 6)
_MODE_CODE = {(FREE, 1): 1, (FREE, -1): -1, (STUCK, 0): 0, (ENGAGED, 1): 2, (ENGAGED, -1): -2,
              (HELD, 1): 3, (HELD, -1): -3}


@dataclasses.dataclass
class ReferenceResult:
    """What :func:`simulate_reference` measured.

    Attributes:
        load_energy_J: energy delivered to R_l over the run [J].
        mean_power_W: load_energy_J / duration_s [W].
        duration_s: simulated time [s].
        jumps: (start time [s], energy to the load [J]) of every completed spring jump.
        audit: energy bookkeeping [J]: work_in_J (integral of A phid), load_J, coil_J,
            weight_viscous_J, weight_coulomb_J, rotor_viscous_J, stored_change_J
            (weight kinetic + spring + rotor kinetic + detent potential, end minus
            start), residual_J and closure_rel = |residual| / max(work_in, initial
            stored energy) (the latter only matters for a pre-wound spring).
        trace: arrays t, phi, beta, alpha, alphad, v_load, tau_s, load_J (cumulative)
            and mode (0 stuck, +-1 free, +-2 engaged, +-3 held; sign = direction or
            edge) on the trace_dt grid plus the end time, or None.
        wall_s: wall-clock time of the run [s].
        stats: segments, restarts per cause, RHS evaluations, solver settings, cpu_s, an
            unfinished jump at the end (start, energy so far) and the time spent
            engaged with a negative spring torque (a corner the model notes leave
            open; reported so it can be seen to be negligible).
    """

    load_energy_J: float
    mean_power_W: float
    duration_s: float
    jumps: list[tuple[float, float]]
    audit: dict
    trace: dict | None
    wall_s: float
    stats: dict = dataclasses.field(default_factory=dict)

    @property
    def mean_jump_energy_J(self) -> float:
        """Mean load energy of the completed jumps [J] (nan if none)."""
        return float(np.mean([e for _, e in self.jumps])) if self.jumps else float("nan")


def simulate_reference(params: Params, excitation, load_ohm: float, duration_s: float,
                       rtol: float = 1e-8, trace_dt: float | None = None, *,
                       method: str = "DOP853", max_step: float | None = None,
                       phi0: float | None = None, beta0: float = 0.0, alpha0: float = 0.0,
                       max_events: int = 2_000_000) -> ReferenceResult:
    """Integrate the MGS model from the notes' start state with scipy and restarts.

    Args:
        params: model parameters.
        excitation: anything with ``inertial(t, rig) -> (f_x, f_y, w_z, wd_z)``; the rig is
            ``params`` (arm length and gravity).
        load_ohm: load resistance R_l [ohm].
        duration_s: simulated time [s].
        rtol: relative tolerance; absolute tolerances are ``rtol`` times a per-state scale.
        trace_dt: if given, also return the trajectory on this time grid.
        method: solve_ivp method (DOP853 by default; Radau/LSODA work too).
        max_step: largest step [s]; default one tenth of the detent ringing period.
        phi0: start angle of the weight (default: rest_angle(excitation)); the weight
            starts at rest in the middle of its window.
        beta0, alpha0: initial spring end and rotor angle (default 0: spring relaxed,
            rotor in the well at 0); used to release a pre-wound spring.
        max_events: restarts allowed before giving up.

    Returns:
        ReferenceResult.
    """
    wall0, cpu0 = time.perf_counter(), time.process_time()
    duration_s = float(duration_s)
    if not duration_s > 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    if not load_ohm > 0:
        raise ValueError(f"load_ohm must be > 0, got {load_ohm}")
    unsupported = {name: getattr(params, name) for name in EXTENSIONS if getattr(params, name, 0.0)}
    if unsupported:
        raise ValueError(f"the reference integrates the paper's model (docs/model.md); "
                         f"extension parameters must be 0, got {unsupported}")
    run = _Integration(RefModel(params, excitation, load_ohm), duration_s, rtol, method, max_step, max_events)
    phi_start = rest_angle(excitation, params) if phi0 is None else float(phi0)
    run.start(phi_start, float(beta0), float(alpha0), trace_dt)
    while run.t < duration_s:
        tag = run.segment()
        if tag is None:
            break
        run.transition(tag)
    return run.result(wall0, cpu0)


class _Integration:
    """The state of one reference integration between restarts."""

    def __init__(self, model: RefModel, duration_s: float, rtol: float, method: str, max_step: float | None,
                 max_events: int) -> None:
        self.model, self.duration_s, self.rtol = model, duration_s, rtol
        self.method, self.max_events = method, max_events
        pp = model.pp
        self.well_step = math.pi / pp          # detent period in alpha
        self.half_well = 0.5 * self.well_step  # the barrier top
        self.elec_period = 2 * math.pi / pp    # every term is periodic in this
        if max_step is None:
            w_detent = math.sqrt(2 * pp * model.T_D / model.I_gt) if model.T_D > 0 else 0.0
            w_spring = model.eta2 * math.sqrt(model.k / model.I_gt)
            max_step = 0.1 * 2 * math.pi / max(w_detent, w_spring)
        self.max_step, self.slow_step = max_step, max_step / 4
        self.atol = rtol * _ATOL_SCALE
        self.causes: dict[str, int] = {}
        self.n_seg = self.stalled = 0
        self.neg_tau_engaged_s = 0.0
        self.jumps: list[tuple[float, float]] = []

    def start(self, phi0: float, beta0: float, alpha0: float, trace_dt: float | None) -> None:
        """The start state: weight at rest at phi0 mid-window, spring end beta0, rotor at alpha0."""
        model = self.model
        y = np.zeros(N_STATE)
        y[I_PHI] = phi0
        y[I_BETA] = beta0
        y[I_TW] = beta0 - model.eta2 * alpha0
        y[I_AL] = alpha0
        self.y, self.centre, self.alpha_off, self.t = y, y[I_PHI], 0.0, 0.0  # alpha = alpha_off + y[I_AL]
        self.mode, self.s = decide_at_rest(model, 0, model.A(0.0, y[I_PHI]), model.k * y[I_TW])
        self.stored0 = model.stored(y)
        self.alpha_well = round(alpha0 / self.well_step) * self.well_step
        self.monitor, self.t_below, self.jump_start, self.e_start = IDLE, 0.0, 0.0, 0.0
        self.grid = None
        if trace_dt is not None:
            grid = np.arange(0.0, self.duration_s + 0.5 * trace_dt, trace_dt)
            self.grid = grid[grid < self.duration_s]  # the end time is appended to every segment's t_eval
            self.tr_t, self.tr_y, self.tr_off, self.tr_mode = [], [], [], []

    def segment(self) -> str | None:
        """Integrate to the next event (its tag) or to the end (None)."""
        self.n_seg += 1
        t, mode, s = self.t, self.mode, self.s
        if self.n_seg > self.max_events:
            raise ReferenceSolverError(f"more than {self.max_events} restarts by t = {t:.6g} s (mode {mode} {s})")
        # keep the integrated rotor angle small: shift by whole electrical periods
        n_shift = round(self.y[I_AL] / self.elec_period)
        if n_shift:
            self.alpha_off += n_shift * self.elec_period
            self.y[I_AL] -= n_shift * self.elec_period
        events = mode_events(self.model, mode, s, self.centre, self.y[I_PHI], t)
        events += monitor_events(self.monitor, self.alpha_well - self.alpha_off, self.half_well,
                                  self.t_below + JUMP_QUIET_S, t)
        t_eval = None
        if self.grid is not None:  # the trace grid, plus the end time so the last state is returned
            grid = self.grid
            t_eval = np.append(grid[(grid >= t)] if self.n_seg == 1 else grid[grid > t], self.duration_s)
        # while waiting for a jump to end, small steps so that a ringing peak just above the
        # threshold (shorter than a step) is not stepped over
        h_max = self.max_step if self.monitor != SLOW else min(self.max_step, self.slow_step)
        res = solve_ivp(self.model.rhs(mode, s), (t, self.duration_s), self.y, method=self.method, rtol=self.rtol,
                        atol=self.atol, max_step=h_max, events=events, t_eval=t_eval)
        if res.status < 0:
            raise ReferenceSolverError(f"solve_ivp failed at t = {t:.6g} s in mode {mode} {s}: {res.message}")
        self._keep_trace(res)
        return self._advance(res, events)

    def _keep_trace(self, res) -> None:
        if self.grid is None:
            return
        n_keep = len(res.t)  # the trace ends with the state at duration_s
        if n_keep > 0:
            self.tr_t.append(np.asarray(res.t))
            self.tr_y.append(np.asarray(res.y).reshape(N_STATE, n_keep))
            self.tr_off.append(np.full(n_keep, self.alpha_off))
            self.tr_mode.append(np.full(n_keep, _MODE_CODE[(self.mode, self.s)]))

    def _advance(self, res, events: list) -> str | None:
        """Move to the segment's end; the tag of the event that ended it (None at the end)."""
        t, y, mode, s = self.t, self.y, self.mode, self.s
        if res.status == 0:
            t_new, y_new, fired = self.duration_s, res.y[:, -1].copy(), None
        else:
            fired = next(i for i, te in enumerate(res.t_events) if te.size)
            t_new = float(res.t_events[fired][0])
            y_new = np.array(res.y_events[fired][0], dtype=float)
        if mode == ENGAGED and self.model.k * min(y[I_TW], y_new[I_TW]) < 0:
            self.neg_tau_engaged_s += t_new - t
        self.stalled = self.stalled + 1 if t_new - t <= 1e-12 * max(1.0, t) else 0
        if self.stalled > 50:
            raise ReferenceSolverError(f"chattering: 50 restarts without progress at t = {t:.9g} s "
                                       f"(mode {mode} {s}, monitor {self.monitor})")
        self.t, self.y = t_new, y_new
        if fired is None:
            return None
        tag = events[fired].tag
        self.causes[tag] = self.causes.get(tag, 0) + 1
        return tag

    def transition(self, tag: str) -> None:
        """The new mode (and jump-monitor state) after the event ``tag``."""
        t, y, mode, s, model = self.t, self.y, self.mode, self.s, self.model
        D = model.D
        if tag == "stop":
            y[I_PHID] = 0.0
            where = 0 if mode == FREE else s
            if where:
                self.centre = y[I_PHI] - s * 0.5 * D
            mode, s = decide_at_rest(model, where, model.A(t, y[I_PHI]), model.k * y[I_TW])
        elif tag in ("edge", "wind"):
            mode = ENGAGED
        elif tag in ("slide+", "slide-"):
            mode, s = FREE, (1 if tag == "slide+" else -1)
        elif tag == "leave":
            self.centre = y[I_PHI] - s * 0.5 * D
            mode, s = FREE, -s
        else:
            self._monitor(tag)
        if mode == ENGAGED:
            self.centre = float("nan")  # the window travels with the weight
        self.mode, self.s = mode, s

    def _monitor(self, tag: str) -> None:
        """The jump monitor's transition after the event ``tag``."""
        t, y = self.t, self.y
        if tag in ("jump+", "jump-"):
            self.jump_start, self.e_start = t, y[I_ELOAD]
            if abs(y[I_ALD]) >= JUMP_QUIET_RAD_S:
                self.monitor = FAST
            else:
                self.monitor, self.t_below = SLOW, t
        elif tag == "slow":
            self.monitor, self.t_below = SLOW, t
        elif tag == "fast":
            self.monitor = FAST
        elif tag == "timer":
            self.jumps.append((float(self.jump_start), float(y[I_ELOAD] - self.e_start)))
            self.alpha_well = round((self.alpha_off + y[I_AL]) / self.well_step) * self.well_step
            self.monitor = IDLE

    def _audit(self) -> dict[str, float]:
        y = self.y
        stored_change = self.model.stored(y) - self.stored0
        work = y[I_WIN]
        losses = y[I_EWV] + y[I_EWC] + y[I_EROT] + y[I_ECOIL] + y[I_ELOAD]
        residual = work - losses - stored_change
        # relative to the work done (the notes' start state stores nothing); a pre-wound spring
        # counts its initial energy as input too
        denom = max(work, self.stored0)
        if not denom > 0:
            denom = max(abs(stored_change), losses, 1e-300)
        return {
            "work_in_J": float(work), "load_J": float(y[I_ELOAD]), "coil_J": float(y[I_ECOIL]),
            "weight_viscous_J": float(y[I_EWV]), "weight_coulomb_J": float(y[I_EWC]),
            "rotor_viscous_J": float(y[I_EROT]), "stored_change_J": float(stored_change),
            "residual_J": float(residual), "closure_rel": float(abs(residual) / denom),
        }

    def _trace(self) -> dict | None:
        if self.grid is None:
            return None
        if self.tr_t:
            tt = np.concatenate(self.tr_t)
            yy = np.concatenate(self.tr_y, axis=1)
            offs = np.concatenate(self.tr_off)
            modes = np.concatenate(self.tr_mode)
        else:
            tt, yy, offs, modes = np.zeros(0), np.zeros((N_STATE, 0)), np.zeros(0), np.zeros(0)
        al = yy[I_AL] + offs
        return {"t": tt, "phi": yy[I_PHI], "beta": yy[I_BETA], "alpha": al, "alphad": yy[I_ALD],
                "v_load": self.model.v_load(yy[I_AL], yy[I_ALD]), "tau_s": self.model.k * yy[I_TW], "mode": modes,
                "load_J": yy[I_ELOAD]}

    def result(self, wall0: float, cpu0: float) -> ReferenceResult:
        """The :class:`ReferenceResult` of the finished integration."""
        y, s = self.y, self.s
        stats = {
            "segments": self.n_seg, "restarts": self.causes, "n_rhs": self.model.n_rhs, "method": self.method,
            "rtol": self.rtol, "max_step_s": self.max_step, "neg_tau_engaged_s": self.neg_tau_engaged_s,
            "final_mode": f"{self.mode}{'+' if s > 0 else '-' if s < 0 else ''}",
            "beta_final": float(y[I_BETA]), "alpha_final": float(self.alpha_off + y[I_AL]),
            "incomplete_jump": ((self.jump_start, float(y[I_ELOAD] - self.e_start)) if self.monitor != IDLE
                                else None),
            "cpu_s": time.process_time() - cpu0,
        }
        load = float(y[I_ELOAD])
        return ReferenceResult(load_energy_J=load, mean_power_W=load / self.duration_s, duration_s=self.duration_s,
                               jumps=self.jumps, audit=self._audit(), trace=self._trace(),
                               wall_s=time.perf_counter() - wall0, stats=stats)
