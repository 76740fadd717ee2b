"""The optimiser's outputs: ``design.json`` (everything, plain types) and ``report.html``
(the best design against the nominal MGS and the harvester bound, energy per activity,
the search's history, sensitivities, the held-out check and the Pareto front)."""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.design.optimise import Outcome
from mgs_mj.io.atomic import atomic_write_text
from mgs_mj.io.jsonsafe import json_safe

_CSS = ("body{font:14px/1.4 system-ui,sans-serif;max-width:1100px;margin:24px auto;padding:0 24px;color:#222}"
        "img{max-width:100%;display:block}table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;"
        "padding:3px 8px;text-align:right}th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}"
        ".verdict{font-size:1.1em;padding:0.6em;background:#f3f3f3;border-left:6px solid #555}")


def _day(e) -> dict[str, Any]:
    return {"design": e.design, "energy_J": e.energy_J, "spread_J": e.spread_J,
            "per_subject_J": e.per_subject_J, "per_activity_J": e.per_activity_J}


def to_json(o: Outcome) -> dict[str, Any]:
    """The ``mgs-design/1`` document of an outcome."""
    eff = {k: getattr(o, k).energy_J / o.bound[k].energy_J if o.bound[k].energy_J > 0 else None
           for k in ("nominal", "best")}
    return json_safe({
        "format": "mgs-design/1", "objectives": list(o.objectives),
        "variables": [{"name": v.name, "unit": v.unit, "low": v.low, "high": v.high, "log": v.log, "doc": v.doc}
                      for v in o.variables],
        "nominal": _day(o.nominal), "best": _day(o.best),
        "bound": {k: _day(v) for k, v in o.bound.items()}, "efficiency": eff, "mass_g": o.mass_g,
        "gain_rel": o.best.energy_J / o.nominal.energy_J - 1 if o.nominal.energy_J > 0 else None,
        "held_out": o.held_out, "sensitivities": o.sensitivities, "pareto": o.pareto, "history": o.history,
        "n_runs": o.n_runs, "wall_s": o.wall_s,
    })


def verdict(doc: dict[str, Any]) -> str:
    """One sentence: what the best design gains, and whether the gain holds on held-out subjects."""
    h = doc["held_out"]
    held = (f"on {h['subjects']} held-out subjects it gains {1e3 * h['gain_J']:.1f} +- {1e3 * h['gain_se_J']:.1f} "
            f"mJ/day ({100 * h['gain_rel']:+.1f} %)" if h["gain_se_J"] is not None else "")
    hold = "; the gain holds out" if h["holds"] else "; the gain does NOT hold out (within 2 standard errors of 0)"
    return (f"Best design {_design_text(doc['best']['design'])}: {1e3 * doc['best']['energy_J']:.1f} mJ/day against "
            f"the nominal MGS's {1e3 * doc['nominal']['energy_J']:.1f} mJ/day on the search's subjects; {held}{hold}.")


def _design_text(d: dict[str, float]) -> str:
    return ", ".join(f"{k} = {v:.4g}" for k, v in d.items())


def _figures(o: Outcome, doc: dict[str, Any]) -> list[tuple[Any, str]]:
    from matplotlib.figure import Figure

    figs = []
    fig = Figure(figsize=(11, 3.2), layout="constrained")
    ax = fig.subplots()
    e = np.array([h["values"][0] for h in o.history]) * 1e3
    ax.plot([h["trial"] for h in o.history], e, "o", ms=3, color="C0", label="trial")
    ax.plot([h["trial"] for h in o.history], np.maximum.accumulate(e), color="C3", label="best so far")
    ax.axhline(o.nominal.energy_J * 1e3, color="k", ls="--", lw=1, label="nominal MGS")
    ax.set_xlabel("trial")
    ax.set_ylabel("energy per day [mJ]")
    ax.legend(fontsize=8)
    figs.append((fig, "The search: each trial's energy per day (mean over the subjects) and the best so far."))
    fig = Figure(figsize=(11, 3.2), layout="constrained")
    ax = fig.subplots()
    names = list(o.best.per_activity_J)
    x = np.arange(len(names))
    for j, (label, day) in enumerate((("nominal", o.nominal), ("best", o.best), ("bound (best weight)",
                                                                                 o.bound["best"]))):
        ax.bar(x + 0.27 * j, [day.per_activity_J[n] * 1e3 for n in names], 0.27, label=label)
    ax.set_xticks(x + 0.27, names)
    ax.set_ylabel("energy per day [mJ]")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.legend(fontsize=8)
    figs.append((fig, "Energy per activity: nominal MGS, the best design and the generalized-harvester bound of "
                      "the best design's weight."))
    fig = Figure(figsize=(11, 2.8), layout="constrained")
    ax = fig.subplots()
    sens = doc["sensitivities"]
    ax.barh(list(sens), [s["elasticity"] or 0.0 for s in sens.values()], color="C2")
    ax.set_xlabel("elasticity at the optimum: (x / E) dE/dx")
    figs.append((fig, "Sensitivity of the day's energy to each variable at the best design (central differences "
                      "over 5 % of its range; near 0 at an interior optimum, large at a bound)."))
    if len(o.objectives) > 1:
        fig = Figure(figsize=(7, 4), layout="constrained")
        ax = fig.subplots()
        ax.plot([h["values"][1] for h in o.history], [h["values"][0] * 1e3 for h in o.history], "o", ms=3,
                color="0.6", label="trials")
        ax.plot([p["mass_g"] for p in o.pareto], [p["energy_J"] * 1e3 for p in o.pareto], "o-", color="C3",
                label="Pareto front")
        ax.set_xlabel("weight mass [g]")
        ax.set_ylabel("energy per day [mJ]")
        ax.legend(fontsize=8)
        figs.append((fig, "Energy against the weight's mass: the Pareto front."))
    return figs


def _summary_rows(doc: dict[str, Any]) -> list[tuple[str, str, str]]:
    b, n, bd = doc["best"], doc["nominal"], doc["bound"]
    eff = doc["efficiency"]
    rows = [("energy per day [mJ]", f"{1e3 * n['energy_J']:.2f}", f"{1e3 * b['energy_J']:.2f}"),
            ("spread over subjects (SD) [mJ]", f"{1e3 * n['spread_J']:.2f}", f"{1e3 * b['spread_J']:.2f}"),
            ("harvester bound, same weight [mJ]", f"{1e3 * bd['nominal']['energy_J']:.2f}",
             f"{1e3 * bd['best']['energy_J']:.2f}"),
            ("efficiency (MGS / bound)", *(f"{100 * eff[k]:.1f} %" if eff[k] is not None else "-"
                                          for k in ("nominal", "best"))),
            ("weight mass [g]", f"{doc['mass_g']['nominal']:.2f}", f"{doc['mass_g']['best']:.2f}")]
    rows += [(f"{k}", f"{n['design'][k]:.4g}", f"{v:.4g}") for k, v in b["design"].items()]
    return rows


def write_report(o: Outcome, out_dir: str | Path) -> Path:
    """Write ``design.json`` and ``report.html`` into ``out_dir``; return the page's path."""
    from mgs_mj.viz.report import figure_html

    out = Path(out_dir)
    doc = to_json(o)
    atomic_write_text(out / "design.json", json.dumps(doc, indent=1) + "\n")
    rows = "".join(f"<tr><td>{html.escape(a)}</td><td>{b}</td><td>{c}</td></tr>" for a, b, c in _summary_rows(doc))
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>mgs-mj design</title>",
             f"<style>{_CSS}</style></head><body><h1>mgs-mj optimise</h1>",
             f"<p class='verdict'>{html.escape(verdict(doc))}</p>",
             f"<table><tr><th></th><th>nominal MGS</th><th>best design</th></tr>{rows}</table>",
             f"<p>{o.n_runs} testbench runs in {o.wall_s:.0f} s.</p>"]
    parts += [figure_html(fig, caption) for fig, caption in _figures(o, doc)]
    parts.append("</body></html>")
    page = out / "report.html"
    atomic_write_text(page, "\n".join(parts) + "\n")
    return page
