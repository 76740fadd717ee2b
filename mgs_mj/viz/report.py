"""``mgs-mj report``: one self-contained HTML page for a run or a sweep directory.

A run directory (meta.json + voltage.csv, with summary.json and trace.npz from
:func:`mgs_mj.io.runs.write_run`) gets its summary numbers, time-series plots (drive angle,
weight angle, spring wind, load voltage, power, cumulative energy), the per-jump energies,
the energy audit as a breakdown bar, a jump table and stills from :mod:`mgs_mj.viz.render`.
A sweep directory (``results.csv`` and/or PNG figures) gets every figure and the table,
sorted. Images are embedded as base64 PNG data URIs, so ``report.html`` is one file. Without
a headless GL the page still writes, with a note in place of the stills.
"""

from __future__ import annotations

import base64
import csv
import html
import io
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.physics import layout

PLOT_BINS = 2000
"""Time bins of the voltage and power plots (min/max envelope, mean power per bin)."""
STILL_SIZE = (640, 480)

_CSS = """body{font:14px/1.4 system-ui,sans-serif;margin:24px auto;max-width:1100px;color:#222}
h1{font-size:22px}h2{font-size:18px;margin-top:28px;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}img{max-width:100%;display:block}
figure{margin:12px 0}figcaption{color:#555;font-size:13px}.note{background:#fff3cd;padding:8px 12px;
border:1px solid #e0c36c}.stills{display:flex;flex-wrap:wrap;gap:12px}.stills figure{flex:1 1 480px}"""


def write_report(run_dir: str | Path) -> Path:
    """Write ``RUN_DIR/report.html`` for a run or sweep directory and return its path."""
    from mgs_mj.io.atomic import atomic_write_text

    path = Path(run_dir)
    if not path.is_dir():
        raise FileNotFoundError(f"{path} is not a directory")
    if (path / "meta.json").exists():
        body = _run_body(path)
    elif (path / "results.csv").exists() or any(path.glob("*.png")):
        body = _sweep_body(path)
    else:
        raise ValueError(f"{path}: neither a run directory (meta.json) nor a sweep directory (results.csv, *.png)")
    out = path / "report.html"
    atomic_write_text(out, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                           f"<title>mgs-mj report: {html.escape(path.name)}</title><style>{_CSS}</style></head>"
                           f"<body>\n{body}\n</body></html>\n")
    return out


# ---- run pages ----------------------------------------------------------------------------

def _run_body(path: Path) -> str:
    from mgs_mj.io.runs import load_run
    from mgs_mj.viz.render import RunTrace

    rec, summary = load_run(path)
    run = RunTrace.load(path) if (path / "trace.npz").exists() else None
    parts = [f"<h1>mgs-mj run: {html.escape(path.name)}</h1>", f"<p>{html.escape(rec.label)}</p>"]
    parts += ["<h2>Summary</h2>", _summary_table(summary) if summary else
              '<p class="note">No summary.json in this directory.</p>']
    parts += ["<h2>Time series</h2>", _figure(_time_series(rec, run), "Drive, weight, spring and load over the run; "
                                              "dotted lines mark the start of each spring jump.")]
    if run is not None:
        parts += ["<h2>Spring jumps</h2>", _figure(_jump_energies(run.jumps), "Energy each jump delivered to "
                                                   "the load."), _jump_table(run.jumps)]
    if summary and summary.get("energy_audit"):
        parts += ["<h2>Energy audit</h2>", _figure(_audit_bar(summary["energy_audit"]),
                                                   "Where the work done on the weight went.")]
    parts += ["<h2>Stills</h2>", _stills(run) if run is not None else
              '<p class="note">No trace.npz: stills need a simulated run.</p>']
    if summary and summary.get("params"):
        rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(str(v))}</td></tr>"
                       for k, v in summary["params"].items())
        parts += ["<h2>Parameters</h2>", f"<details><summary>model parameters</summary><table>{rows}</table>"
                                         "</details>"]
    return "\n".join(parts)


def _summary_table(s: dict[str, Any]) -> str:
    a, ex = s.get("energy_audit") or {}, s.get("excitation") or {}
    drive = (f"bench {ex.get('freq_hz')} Hz, {ex.get('amp_deg')} deg, arm {ex.get('arm_length_m')} m"
             if ex.get("kind") == "benchtop" else f"IMU table, {ex.get('samples')} samples")
    mj = s.get("mean_jump_energy_J")
    rows = [("mean power", _num(s.get("mean_power_W"), 1e6, "uW")),
            ("spring jumps", f"{s.get('n_jumps')} ({s.get('n_extended_jumps', 0)} extended)"),
            ("mean jump energy to the load", _num(mj, 1e6, "uJ")),
            ("energy to the load", _num(a.get("load_J"), 1e6, "uJ")),
            ("work done on the weight", _num(a.get("work_in_J"), 1e6, "uJ")),
            ("energy audit closure", _num(a.get("closure_rel"), 100, "%")),
            ("excitation", drive), ("load", f"{s.get('load_ohm')} ohm"), ("damping", str(s.get("damping"))),
            ("simulated", f"{s.get('sim_s')} s"), ("timestep", f"{s.get('timestep_s')} s"),
            ("wall time", _num(s.get("wall_s"), 1, "s")), ("real-time factor", _num(s.get("realtime_factor"), 1, "x"))]
    return "<table>" + "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in rows) + \
        "</table>"


def _num(v: Any, scale: float, unit: str) -> str:
    return "n/a" if v is None else f"{float(v) * scale:.4g} {unit}"


def _time_series(rec: Any, run: Any) -> Any:
    """Stacked panels: drive, weight angle, spring wind (trace) and voltage, power, energy."""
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
        axes[2].plot(tt, np.degrees(run.col("beta_rad")), color="C2", label="spring end beta")
        axes[2].plot(tt, np.degrees(run.wind()), color="C4", label="wind beta - eta2 alpha")
        axes[2].set_ylabel("spring [deg]")
        axes[2].legend(loc="upper left", fontsize=8)
        for ax in axes:
            for t0 in run.jumps[:, layout.J_T0]:
                ax.axvline(t0, color="0.6", lw=0.7, ls=":")
    tc, lo, hi, p = _binned(t, v, rec.load_ohm)
    ax_v, ax_p, ax_e = axes[-3:]
    ax_v.fill_between(tc, lo, hi, color="C3", lw=0)
    ax_v.set_ylabel("load voltage [V]")
    ax_p.plot(tc, p * 1e3, color="C5")
    ax_p.set_ylabel(f"power [mW]\n(mean per {(tc[1] - tc[0]) * 1e3 if tc.size > 1 else 0:.3g} ms)")
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] ** 2 + v[:-1] ** 2) * np.diff(t))]) / rec.load_ohm
    ax_e.plot(t, energy * 1e6, color="C2")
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
    return tt.mean(axis=1), vv.min(axis=1), vv.max(axis=1), (vv * vv).mean(axis=1) / load_ohm


def _jump_energies(jumps: np.ndarray) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3), layout="constrained")
    ax = fig.subplots()
    if jumps.shape[0]:
        n = np.arange(1, jumps.shape[0] + 1)
        ext = jumps[:, layout.J_EXT] > 0
        e = jumps[:, layout.J_E] * 1e6
        ax.bar(n[~ext], e[~ext], color="C0", label="jump")
        if ext.any():
            ax.bar(n[ext], e[ext], color="C3", label="extended jump")
        ax.axhline(e.mean(), color="k", ls="--", lw=1, label=f"mean {e.mean():.1f} uJ")
        ax.set_xticks(n if n.size <= 40 else n[::max(1, n.size // 20)])
        ax.legend(loc="lower right", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no spring jumps in this run", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("jump number")
    ax.set_ylabel("energy to load [uJ]")
    ax.grid(alpha=0.3, axis="y")
    return fig


def _audit_bar(a: dict[str, float]) -> Any:
    """Work in (top bar) against what it went to (bottom bar, stacked), in uJ."""
    from matplotlib.figure import Figure

    parts = [("load", a.get("load_J")), ("coil", a.get("coil_J")),
             ("weight viscous", a.get("weight_viscous_J")), ("weight Coulomb", a.get("weight_coulomb_J")),
             ("rotor viscous", a.get("rotor_viscous_J")), ("stored at end", a.get("stored_change_J"))]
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


def _jump_table(jumps: np.ndarray) -> str:
    if not jumps.shape[0]:
        return ""
    head = "<tr><th>#</th><th>start [s]</th><th>duration [ms]</th><th>energy [uJ]</th>" \
           "<th>peak rotor [rad/s]</th><th>spring work [uJ]</th><th>extended</th></tr>"
    lo = layout
    rows = "".join(f"<tr><td>{i + 1}</td><td>{r[lo.J_T0]:.4f}</td><td>{(r[lo.J_T1] - r[lo.J_T0]) * 1e3:.1f}</td>"
                   f"<td>{r[lo.J_E] * 1e6:.2f}</td><td>{r[lo.J_PEAK]:.0f}</td><td>{r[lo.J_WIND] * 1e6:.2f}</td>"
                   f"<td>{'yes' if r[lo.J_EXT] else 'no'}</td></tr>" for i, r in enumerate(jumps))
    return f"<details><summary>jump table ({jumps.shape[0]} jumps)</summary><table>{head}{rows}</table></details>"


def still_times(run: Any) -> list[tuple[float, str]]:
    """(time [s], caption) of the report's stills: the widest early swing, one mid-jump, the end."""
    tt, drive = run.col("t_s"), run.col("drive_rad")
    early = tt <= max(tt[0] + 0.25 * (tt[-1] - tt[0]), min(tt[-1], 1.0))
    out = [(float(tt[early][np.argmax(np.abs(drive[early]))]), "widest swing early in the run")]
    if run.jumps.shape[0]:
        j = run.jumps[0]
        out.append((float(j[layout.J_T0] + 0.25 * (j[layout.J_T1] - j[layout.J_T0])), "during the first spring jump"))
    out.append((float(tt[-1]), "end of the run"))
    return out


def _stills(run: Any) -> str:
    from mgs_mj.viz.render import RenderUnavailable, RunRenderer

    try:
        with RunRenderer(run, *STILL_SIZE, camera="both") as r:
            shots = [(t, cap, r.frame(t, 1e-3)) for t, cap in still_times(run)]
    except RenderUnavailable as exc:
        return f'<p class="note">Stills not rendered: {html.escape(str(exc))}.</p>'
    figs = "".join(f'<figure><img src="{_png_uri(img)}" alt="frame at {t:.3f} s">'
                   f"<figcaption>t = {t:.3f} s: {html.escape(cap)} (overview and close-up; overlay power "
                   "over the last 1 ms)</figcaption></figure>" for t, cap, img in shots)
    return f'<div class="stills">{figs}</div>'


# ---- sweep pages --------------------------------------------------------------------------

def _sweep_body(path: Path) -> str:
    parts = [f"<h1>mgs-mj sweep: {html.escape(path.name)}</h1>"]
    table = path / "results.csv"
    if table.exists():
        parts += ["<h2>Results</h2>", _csv_table(table)]
    pngs = sorted(path.glob("*.png"))
    if pngs:
        parts.append("<h2>Figures</h2>")
        parts += [f'<figure><img src="data:image/png;base64,{base64.b64encode(p.read_bytes()).decode()}" '
                  f'alt="{html.escape(p.name)}"><figcaption>{html.escape(p.name)}</figcaption></figure>'
                  for p in pngs]
    return "\n".join(parts)


def _csv_table(path: Path) -> str:
    """The CSV as an HTML table, rows sorted by the columns in order (numbers numerically)."""
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return '<p class="note">results.csv is empty.</p>'
    head, body = rows[0], sorted(rows[1:], key=lambda r: [_sort_key(c) for c in r])
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    trs = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in body)
    return f"<table><tr>{th}</tr>{trs}</table>"


def _sort_key(cell: str) -> tuple[int, float, str]:
    try:
        return (0, float(cell), "")
    except ValueError:
        return (1, 0.0, cell)


# ---- images -------------------------------------------------------------------------------

def _figure(fig: Any, caption: str) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    uri = "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()
    return f'<figure><img src="{uri}" alt="{html.escape(caption)}"><figcaption>{html.escape(caption)}</figcaption>' \
           "</figure>"


def _png_uri(img: np.ndarray) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def add_cli(subparsers: Any) -> None:
    """``mgs-mj report RUN_DIR``: the HTML report of a run or sweep directory."""
    p = subparsers.add_parser("report", help="self-contained HTML report of a run or sweep directory")
    p.add_argument("run_dir", type=Path, help="run directory (mgs-mj bench/imu) or sweep directory")
    p.set_defaults(func=_cmd_report)


def _cmd_report(args: Any) -> int:
    print(write_report(args.run_dir))
    return 0
