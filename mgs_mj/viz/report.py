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

from mgs_mj.params import Params, unit_of
from mgs_mj.physics import layout
from mgs_mj.viz.figures import audit_bar, jump_energies, jump_release, jump_table, pulse_zoom, time_series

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
    from mgs_mj.viz.trace import RunTrace

    rec, summary = load_run(path)
    run = RunTrace.load(path) if (path / "trace.npz").exists() else None
    params = _params_of(summary)
    bound = _bound(rec, params, summary) if params is not None else None
    parts = [f"<h1>mgs-mj run: {html.escape(path.name)}</h1>", f"<p>{html.escape(rec.label)}</p>"]
    parts += ["<h2>Summary</h2>", _summary_table(summary, bound) if summary else
              '<p class="note">No summary.json in this directory.</p>']
    parts += ["<h2>Time series</h2>", figure_html(time_series(rec, run, params), "Drive, weight, the spring's "
                                              "stored energy and the load over the run; dotted lines mark the "
                                              "start of each spring jump.")]
    if run is not None:
        parts += _jump_section(run, params)
    if summary and summary.get("energy_audit"):
        parts += ["<h2>Energy audit</h2>", figure_html(audit_bar(summary["energy_audit"]),
                                                   "Where the work done on the weight went.")]
    parts += ["<h2>Stills</h2>", _stills(run) if run is not None else
              '<p class="note">No trace.npz: stills need a simulated run.</p>']
    if summary and summary.get("params"):
        parts += ["<h2>Parameters</h2>", _params_table(summary["params"])]
    return "\n".join(parts)


def _params_of(summary: dict[str, Any] | None) -> Params | None:
    """The run's parameters from its summary (None when absent or not this version's)."""
    try:
        return Params(**summary["params"]) if summary and summary.get("params") else None
    except (TypeError, ValueError):
        return None


def _bound(rec: Any, params: Params, summary: dict[str, Any]) -> Any:
    """The generalized-harvester bound (eqs. (3)-(4)) of the run's excitation and weight."""
    from mgs_mj.physics.bound import harvester_bound

    duration = float(summary.get("sim_s") or rec.duration_s)
    return harvester_bound(rec.to_excitation(), rec.rig(params), duration)


def _jump_section(run: Any, params: Params | None) -> list[str]:
    parts = ["<h2>Spring jumps</h2>", figure_html(jump_energies(run.jumps), "Energy each jump delivered to the load, "
                                              "against its start time, and their histogram.")]
    released = eff = None
    if params is not None and run.jumps.shape[0]:
        released, eff = jump_release(run, params)
        ok = np.isfinite(eff)
        parts.append(f"<p>Jump efficiency (energy to the load / spring energy released): mean "
                     f"{np.mean(eff[ok]):.3f}, range {np.min(eff[ok]):.3f}-{np.max(eff[ok]):.3f} over "
                     f"{int(ok.sum())} jumps. <i>Spring energy released</i> = the spring's stored energy "
                     f"k (beta - eta2 alpha)^2 / 2 at the jump's start, less that at its end, plus the "
                     f"<i>spring work</i>: the work the rectifier did on the spring during the jump (the "
                     f"weight winding it while it unwinds). The rest went to the coil, the rotor's losses "
                     f"and the detent.</p>" if ok.any() else "")
    if run.jumps.shape[0]:
        parts.append(figure_html(pulse_zoom(run), "One pulse (the jump of median energy) on a millisecond axis: "
                                              "load voltage and rotor speed."))
    parts.append(jump_table(run.jumps, released, eff))
    return parts


def _params_table(values: dict[str, Any]) -> str:
    rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(str(v))}</td><td>{html.escape(unit_of(k))}"
                   "</td></tr>" for k, v in values.items())
    return (f"<details><summary>model parameters</summary><table><tr><th>parameter</th><th>value</th>"
            f"<th>unit</th></tr>{rows}</table></details>")


def _summary_table(s: dict[str, Any], bound: Any = None) -> str:
    a, ex = s.get("energy_audit") or {}, s.get("excitation") or {}
    drive = (f"bench {ex.get('freq_hz')} Hz, {ex.get('amp_deg')} deg, arm {ex.get('arm_length_m')} m"
             if ex.get("kind") == "benchtop" else f"IMU table, {ex.get('samples')} samples")
    mj = s.get("mean_jump_energy_J")
    rows = [("mean power", _num(s.get("mean_power_W"), 1e6, "uW"))]
    if bound is not None:
        eff = s["mean_power_W"] / bound.power_W if bound.power_W > 0 else None
        rows += [("generalized-harvester bound (eqs. (3)-(4), same weight)", _num(bound.power_W, 1e6, "uW")),
                 ("efficiency (MGS / bound)", _num(eff, 100, "%"))]
    rows += [("spring jumps", f"{s.get('n_jumps')} ({s.get('n_extended_jumps', 0)} extended)"),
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

def figure_html(fig: Any, caption: str) -> str:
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
