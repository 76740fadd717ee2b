"""The run report's figures (matplotlib, no pyplot state) and the physics derived for
them from a run's trace: the spring's stored energy, each jump's released spring energy
and efficiency, a one-pulse zoom."""

from __future__ import annotations

from typing import Any

import numpy as np

from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.physics.spring import spring_energy

PLOT_BINS = 2000
"""Time bins of the voltage and power plots (min/max envelope, mean power per bin)."""


def time_series(rec: Any, run: Any, params: Params | None) -> Any:
    """Stacked panels: drive, weight angle, spring stored energy (trace) and voltage, power, energy."""
    from matplotlib.figure import Figure

    t, v = np.asarray(rec.t_s), np.asarray(rec.v_load_V)
    panels = 6 if run is not None else 3
    fig = Figure(figsize=(11, 1.9 * panels), layout="constrained")
    axes = fig.subplots(panels, 1, sharex=True)
    if run is not None:
        tt = run.col("t_s")
        drive = "arm angle" if run.scene == "benchtop" else "base yaw"
        axes[0].plot(tt, np.degrees(run.col("drive_rad")), color="C0")
        axes[0].set_ylabel(f"{drive} [deg]")
        axes[1].plot(tt, np.degrees(run.col("phi_rad")), color="C1")
        axes[1].set_ylabel("weight angle phi [deg]")
        if params is not None:
            axes[2].plot(tt, spring_energy_J(run, params) * 1e6, color="C2")
            axes[2].set_ylabel("spring stored\nenergy [uJ]")
        else:
            axes[2].plot(tt, np.degrees(run.wind()), color="C4")
            axes[2].set_ylabel("spring wind\nbeta - eta2 alpha [deg]")
        for ax in axes:
            for t0 in run.jumps[:, layout.J_T0]:
                ax.axvline(t0, color="0.6", lw=0.7, ls=":")
    tc, lo, hi, p = _binned(t, v, rec.load_ohm)
    ax_v, ax_p, ax_e = axes[-3:]
    ax_v.fill_between(tc, lo, hi, color="C3", lw=0)
    ax_v.set_ylabel("load voltage [V]")
    ax_p.plot(tc, p * 1e3, color="C5")
    ax_p.set_ylabel(f"power [mW]\n(mean per {(tc[1] - tc[0]) * 1e3 if tc.size > 1 else 0:.3g} ms)")
    bin_s = (t[-1] - t[0]) / tc.size if tc.size else 0.0
    ax_e.plot(tc, np.cumsum(p) * bin_s * 1e6, color="C2")  # from the bins: flat memory on hour-long runs
    ax_e.set_ylabel("energy to load [uJ]")
    ax_e.set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def _binned(t: np.ndarray, v: np.ndarray, load_ohm: float) -> tuple[np.ndarray, ...]:
    """Per time bin: centre [s], min and max voltage [V], mean power v^2/R [W]."""
    n = max(1, min(PLOT_BINS, v.size))
    k = v.size // n
    vv, tt = v[:n * k].reshape(n, k), t[:n * k].reshape(n, k)
    return tt.mean(axis=1), vv.min(axis=1), vv.max(axis=1), np.einsum("ij,ij->i", vv, vv) / k / load_ohm


def jump_energies(jumps: np.ndarray) -> Any:
    """Each jump's energy to the load against its start time, and their histogram
    (a scatter, so thousands of jumps stay readable)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.2), layout="constrained")
    ax, hist = fig.subplots(1, 2, sharey=True, width_ratios=(4, 1))
    if jumps.shape[0]:
        ext = jumps[:, layout.J_EXT] > 0
        t0, e = jumps[:, layout.J_T0], jumps[:, layout.J_E] * 1e6
        size = 12 if e.size <= 200 else 4
        ax.scatter(t0[~ext], e[~ext], s=size, color="C0", label="jump")
        if ext.any():
            ax.scatter(t0[ext], e[ext], s=size, color="C3", label="extended jump")
        ax.axhline(e.mean(), color="k", ls="--", lw=1, label=f"mean {e.mean():.1f} uJ ({e.size} jumps)")
        hist.hist(e, bins=min(60, max(5, e.size // 5)), orientation="horizontal", color="C0")
        ax.legend(loc="lower right", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no spring jumps in this run", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("jump start [s]")
    ax.set_ylabel("energy to load [uJ]")
    hist.set_xlabel("jumps")
    for a in (ax, hist):
        a.grid(alpha=0.3)
    return fig


def spring_energy_J(run: Any, params: Params) -> np.ndarray:
    """The spring's stored energy k (beta - eta2 alpha)^2 / 2 at each trace row [J], eq. (9)."""
    return spring_energy(run.col("beta_rad"), run.col("alpha_rad"), params.k_Nm_per_rad, params.eta2)


def jump_release(run: Any, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Per jump: the spring energy released [J] and the jump efficiency (energy to the load
    over it). Released = stored at the jump's start - stored at its end + the spring work
    during the jump (the work the rectifier did on the spring meanwhile, the weight winding
    it as it unwinds; trace interpolated at the jump's ends)."""
    if not run.jumps.shape[0]:
        return np.zeros(0), np.zeros(0)
    tt, stored = run.col("t_s"), spring_energy_J(run, params)
    j = run.jumps
    released = np.interp(j[:, layout.J_T0], tt, stored) - np.interp(j[:, layout.J_T1], tt, stored) \
        + j[:, layout.J_WIND]
    with np.errstate(divide="ignore", invalid="ignore"):
        eff = np.where(released > 0, j[:, layout.J_E] / released, np.nan)
    return released, eff


def pulse_zoom(run: Any, window_s: float = 0.06) -> Any:
    """The jump of median energy on a millisecond axis: load voltage and rotor speed."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.4), layout="constrained")
    ax_v = fig.subplots()
    j = run.jumps[np.argsort(run.jumps[:, layout.J_E])[run.jumps.shape[0] // 2]]
    t0 = j[layout.J_T0]
    sel = (run.t_v >= t0 - 0.005) & (run.t_v <= t0 + window_s)
    ax_v.plot((run.t_v[sel] - t0) * 1e3, run.v_load[sel], color="C3", lw=0.7)
    ax_v.set_ylabel("load voltage [V]", color="C3")
    ax_v.set_xlabel(f"time from the jump's start at {t0:.3f} s [ms]")
    tt = run.col("t_s")
    st = (tt >= t0 - 0.005) & (tt <= t0 + window_s)
    ax_w = ax_v.twinx()
    ax_w.plot((tt[st] - t0) * 1e3, np.abs(run.col("alphad_rad_s")[st]), color="C0", lw=1.2)
    ax_w.set_ylabel("|rotor speed| [rad/s] (1-kHz trace)", color="C0")
    ax_v.set_title(f"one pulse: {j[layout.J_E] * 1e6:.1f} uJ to the load, peak rotor {j[layout.J_PEAK]:.0f} rad/s, "
                   f"jump ends at {(j[layout.J_T1] - t0) * 1e3:.0f} ms", fontsize=10)
    ax_v.grid(alpha=0.3)
    return fig


def audit_bar(a: dict[str, float]) -> Any:
    """Work in (top bar) against what it went to (bottom bar, stacked), in uJ."""
    from matplotlib.figure import Figure

    parts = [("load", a.get("load_J")), ("coil", a.get("coil_J")),
             ("weight viscous", a.get("weight_viscous_J")), ("weight Coulomb", a.get("weight_coulomb_J")),
             ("weight speed-squared", a.get("weight_quadratic_J")), ("ratchet friction", a.get("ratchet_friction_J")),
             ("rotor viscous", a.get("rotor_viscous_J")),
             ("stored change", a.get("stored_change_J"))]
    parts = [(name, float(v) * 1e6) for name, v in parts if v is not None]
    w_in = float(a.get("work_in_J") or 0.0) * 1e6
    parts.append(("residual", w_in - sum(v for _, v in parts)))
    fig = Figure(figsize=(11, 2.6), layout="constrained")
    ax = fig.subplots()
    ax.barh(1, w_in, color="0.5")
    left = 0.0
    for i, (name, v) in enumerate(parts):
        ax.barh(0, v, left=left, color=f"C{i}", label=f"{name} {v:.3g} uJ ({100 * v / w_in if w_in else 0:.1f} %)")
        left += v
    ax.set_yticks([0, 1], ["went to", f"work in\n{w_in:.4g} uJ"])
    ax.set_xlabel("energy [uJ]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    return fig


def jump_table(jumps: np.ndarray, released: np.ndarray | None = None, eff: np.ndarray | None = None) -> str:
    """The jump log as a collapsible HTML table (with released spring energy and efficiency when given)."""
    if not jumps.shape[0]:
        return ""
    extra = released is not None and eff is not None
    head = "<tr><th>#</th><th>start [s]</th><th>duration [ms]</th><th>energy [uJ]</th>" \
           "<th>peak rotor [rad/s]</th><th>spring work [uJ]</th>" + \
           ("<th>spring released [uJ]</th><th>efficiency</th>" if extra else "") + "<th>extended</th></tr>"
    lo, rows = layout, []
    for i, r in enumerate(jumps):
        more = f"<td>{released[i] * 1e6:.2f}</td><td>{eff[i]:.3f}</td>" if extra else ""
        rows.append(f"<tr><td>{i + 1}</td><td>{r[lo.J_T0]:.4f}</td><td>{(r[lo.J_T1] - r[lo.J_T0]) * 1e3:.1f}</td>"
                    f"<td>{r[lo.J_E] * 1e6:.2f}</td><td>{r[lo.J_PEAK]:.0f}</td><td>{r[lo.J_WIND] * 1e6:.2f}</td>"
                    f"{more}<td>{'yes' if r[lo.J_EXT] else 'no'}</td></tr>")
    return f"<details><summary>jump table ({jumps.shape[0]} jumps)</summary><table>{head}{''.join(rows)}</table>" \
        "</details>"
