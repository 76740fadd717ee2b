"""The diagnosis report: one HTML page with embedded PNG plots.

It says in one sentence what was left out and where it shows, gives the fitted
parameters with uncertainties, the fit before and after (metrics, residuals,
pulse overlays, power per condition), the runners-up and why they lost, the
noise floor of every recording and any recording that was rejected.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mgs_mj.diagnose.compare import Z_CAP, cap, simulate_record
from mgs_mj.diagnose.limits import limit_sentence
from mgs_mj.io.atomic import atomic_write_text

if TYPE_CHECKING:
    from mgs_mj.diagnose import Diagnosis

OVERLAY_S = 0.12
"""Length of the pulse overlays after the onset [s]."""
VERDICT_WORDS = {"missing_physics": "Missing physics", "none": "No missing physics detected",
                 "unexplained": "Unexplained misfit"}
_CSS = ("body{font-family:sans-serif;max-width:1180px;margin:24px auto;padding:0 24px}"
        "img{max-width:100%;height:auto;display:block}table{border-collapse:collapse;margin:0.5em 0;display:block;"
        "overflow-x:auto;max-width:100%}td,th{border:1px solid #bbb;padding:2px 6px;font-size:0.9em}"
        "h1{font-size:1.4em}.verdict{font-size:1.2em;padding:0.6em;background:#f3f3f3;border-left:6px solid #555}")


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return f'<img alt="plot" src="data:image/png;base64,{base64.b64encode(buf.getvalue()).decode()}">'


def _z_matrix(d: Diagnosis, ev_tables: list[dict], gain_index: int) -> tuple[list[str], np.ndarray]:
    """Feature names (union) and the capped residual matrix (recordings x features)."""
    from mgs_mj.diagnose.compare import GAIN_GRID, compared_keys, z_by_gain

    keys = sorted({k for m, t in zip(d.measured, ev_tables, strict=True) for k in compared_keys(m.table, t)},
                  key=lambda k: (k.split("/")[0], k))
    Z = np.full((len(d.measured), len(keys)), np.nan)
    for i, (m, t) in enumerate(zip(d.measured, ev_tables, strict=True)):
        mine = compared_keys(m.table, t)
        z = z_by_gain(m.table, t, mine)[min(gain_index, GAIN_GRID.size - 1)]
        for k, v in zip(mine, z, strict=True):
            Z[i, keys.index(k)] = v
    return keys, cap(Z)


def residual_plot(d: Diagnosis) -> str:
    """Heat map of normalised residuals, baseline (and after the fit), recordings x features."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("baseline", d.base_eval)] + ([("with " + d.effect, d.best_eval)] if d.best_eval is not None else [])
    fig, axes = plt.subplots(len(panels), 1, figsize=(13, 1.2 + 0.45 * len(d.measured) * len(panels) + 1.5),
                             squeeze=False)
    for ax, (title, e) in zip(axes[:, 0], panels, strict=True):
        _, gi = e.total()
        keys, Z = _z_matrix(d, e.tables, gi)
        im = ax.imshow(Z, aspect="auto", cmap="RdBu_r", vmin=-Z_CAP / 2, vmax=Z_CAP / 2, interpolation="nearest")
        ax.set_yticks(range(len(d.measured)), [m.spec.name for m in d.measured], fontsize=8)
        ax.set_xticks(range(len(keys)), keys, rotation=90, fontsize=7)
        ax.set_title(f"{title}: normalised residual (recording - model) / sigma, chi2 = {e.total()[0]:.1f}")
        fig.colorbar(im, ax=ax, label="z [-]", fraction=0.02)
    fig.tight_layout()
    return _png(fig)


def _first_clean(onsets: np.ndarray, clean: np.ndarray) -> float | None:
    idx = np.flatnonzero(clean)
    return float(onsets[idx[0]]) if idx.size else None


def overlay_plot(d: Diagnosis, recordings: list, sims: dict[str, list[np.ndarray]]) -> str:
    """First clean pulse of every recording with the baseline's (and the fit's) aligned at onset."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mgs_mj.diagnose.features import detect_pulses

    n = len(d.measured)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3 * rows), squeeze=False)
    for k, (m, rec) in enumerate(zip(d.measured, recordings, strict=True)):
        ax = axes[k // cols, k % cols]
        rate = m.spec.rate_hz
        t_on = _first_clean(m.features.pulses.onset_s, m.features.pulses.clean)
        ax.set_title(m.spec.condition, fontsize=9)
        ax.set_xlabel("time since pulse onset [ms]")
        ax.set_ylabel("load voltage [V]")
        if t_on is None:
            ax.text(0.5, 0.5, "no pulse recorded", ha="center", transform=ax.transAxes)
            continue
        i0 = int(round((t_on - m.spec.t0_s) * rate))
        w = int(OVERLAY_S * rate)
        t_ms = np.arange(w) / rate * 1e3
        seg = rec.v_load_V[i0:i0 + w]
        ax.plot(t_ms[:seg.size], seg, lw=0.6, color="k", label="recording")
        for (label, vs), colour in zip(sims.items(), ("tab:blue", "tab:red"), strict=False):
            v = vs[k]
            on = detect_pulses(v, rate, m.spec.threshold_v)
            if on.size:
                s = v[on[0]:on[0] + w]
                ax.plot(t_ms[:s.size], s, lw=0.6, color=colour, alpha=0.8, label=label)
        ax.legend(fontsize=7, loc="upper right")
    for k in range(n, rows * cols):
        axes[k // cols, k % cols].axis("off")
    fig.tight_layout()
    return _png(fig)


def power_plot(d: Diagnosis) -> str:
    """Mean power and pulse count per recording: recorded, baseline, after the fit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [m.spec.condition for m in d.measured]
    series = [("recording", [p["mean_power_W"]["rec"] for p in d.before["per_recording"]], "k")]
    series.append(("baseline", [p["mean_power_W"]["sim"] for p in d.before["per_recording"]], "tab:blue"))
    if d.after is not None:
        series.append((f"with {d.effect}", [p["mean_power_W"]["sim"] for p in d.after["per_recording"]], "tab:red"))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 3.5))
    x = np.arange(len(names))
    wdt = 0.8 / len(series)
    for j, (label, vals, c) in enumerate(series):
        a1.bar(x + j * wdt, [1e6 * (v or 0.0) for v in vals], wdt, label=label, color=c)
    counts = [("recording", [p["pulses"]["rec"] for p in d.before["per_recording"]], "k"),
              ("baseline", [p["pulses"]["sim"] for p in d.before["per_recording"]], "tab:blue")]
    if d.after is not None:
        counts.append((f"with {d.effect}", [p["pulses"]["sim"] for p in d.after["per_recording"]], "tab:red"))
    for j, (label, vals, c) in enumerate(counts):
        a2.bar(x + j * wdt, [v or 0 for v in vals], wdt, label=label, color=c)
    for ax, lab in ((a1, "mean power [uW]"), (a2, "pulses [-]")):
        ax.set_xticks(x + 0.4 - wdt / 2, names, rotation=25, ha="right", fontsize=8)
        ax.set_ylabel(lab)
        ax.legend(fontsize=8)
    a1.set_title("mean power per condition")
    a2.set_title("pulse count per condition")
    fig.tight_layout()
    return _png(fig)


def location_plot(d: Diagnosis) -> str:
    """The baseline's chi^2 by group against the group's share of the features: where the mismatch lives."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes_names = ("excitation", "strength", "load", "pulse_part", "quantity")
    fig, axes = plt.subplots(1, len(axes_names), figsize=(15, 3))
    for ax, name in zip(axes, axes_names, strict=True):
        groups = d.located.get(name, {})
        labels = list(groups)
        ax.bar(np.arange(len(labels)) - 0.2, [100 * groups[g]["share"] for g in labels], 0.4, color="tab:purple",
               label="share of chi2")
        ax.bar(np.arange(len(labels)) + 0.2, [100 * groups[g]["n_share"] for g in labels], 0.4, color="0.7",
               label="share of features")
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=8)
        ax.set_title(name.replace("_", " "), fontsize=9)
        ax.set_ylabel("share [%]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return _png(fig)


def _table(rows: list[list[Any]], head: list[str]) -> str:
    def cell(v):
        if isinstance(v, float):
            return "-" if not math.isfinite(v) else f"{v:.4g}"
        return html.escape("-" if v is None else str(v))

    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in rows]
    return "\n".join(out) + "</table>"


UNCONSTRAINED_RATIO = 10.0
"""A standard error above this many times the larger of |value| and |baseline| says the data do not
constrain the parameter; the report then says "unconstrained" rather than a meaningless number."""


def uncertainty_text(value: float, stderr: float | None, baseline: float | None = None) -> str:
    """"+- 2.1e-06" for a usable standard error, "unconstrained" when there is none or it dwarfs the value."""
    scale = max(abs(value), abs(baseline or 0.0))
    if stderr is None or not math.isfinite(stderr) or stderr > UNCONSTRAINED_RATIO * scale:
        return "unconstrained"
    return f"+- {stderr:.2g}"


def _params_txt(p: dict | None) -> str:
    if not p:
        return "-"
    parts = []
    for k, v in p.items():
        unc = uncertainty_text(v["value"], v.get("stderr"), v.get("baseline"))
        parts.append(f"{k} = {v['value']:.3g} {v['unit']} ({unc})")
    return ", ".join(parts)


def headline(d: Diagnosis) -> tuple[str, str]:
    """(verdict words, the explanation without them): the page says the verdict once."""
    words = "Ambiguous" if d.ambiguous else VERDICT_WORDS[d.verdict]
    text = d.explanation
    if text.lower().startswith(words.lower()):
        text = text[len(words):].lstrip(" :.")
        text = text[:1].upper() + text[1:]
    return words, text


def _rivals_html(doc: dict[str, Any]) -> list[str]:
    """The rivals the data cannot tell from the named effect, as a heading and a table (none: [])."""
    if not doc["ambiguous_with"]:
        return []
    rows = [[r["id"], r["name"], r["instead_of"], _params_txt(r["parameters"])] for r in doc["ambiguous_with"]]
    margin = doc["thresholds"]["ambiguous_dchi2"]
    nxt = [[c["freq_hz"], c["amp_deg"], c["load_ohm"], c["duration_s"],
            ", ".join(f"{k}: {v:.1f}" for k, v in c["separation_sigma"].items())] for c in doc["next_experiment"]]
    return [f"<h2>Equally good explanations</h2><p>These recordings cannot tell the named effects from these "
            f"rivals (penalised chi2 within {margin:g}; a rival form at a named effect's place is fitted with "
            f"the pair's other effect held); see the runners-up for their fit.</p>",
            _table(rows, ["effect", "place and form", "in place of", "fitted parameters"]),
            *(["<h3>The next experiment</h3><p>Bench runs that would tell them apart (simulated: the named "
               "effect's fit as the truth, each rival's misfit in noise units):</p>",
               _table(nxt, ["swing [Hz]", "amplitude [deg]", "load [ohm]", "length [s]", "separation [sigma]"])]
              if nxt else [])]


def _limits_html(doc: dict[str, Any]) -> list[str]:
    """The detection limits as a heading, a sentence and a table."""
    lims = doc["detection_limits"]
    if not lims:
        return []
    rows = [[x["effect"], x["parameter"], x["direction"], x["limit"], x["unit"], x["baseline"], limit_sentence(x)]
            for x in lims]
    thr = lims[0]["threshold_dchi2"]
    return ["<h2>What these recordings rule out</h2>",
            f"<p>The smallest change of each effect these recordings would have revealed: the size at which it "
            f"would raise chi2 by the detection threshold {thr:.1f} on data the baseline fits.</p>",
            _table(rows, ["effect", "parameter", "direction", "detection limit", "unit", "baseline", "in words"])]


def write_report(d: Diagnosis, out_dir: str | Path) -> Path:
    """Write ``report.html`` and ``diagnosis.json`` into ``out_dir``; return the page's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = d.to_json()
    sims = {"baseline": [simulate_record(m.spec, d.base_eval.model) for m in d.measured]}
    if d.best_eval is not None:
        sims[f"with {d.effect}"] = [simulate_record(m.spec, d.best_eval.model) for m in d.measured]
    b, a = d.before, d.after
    per = [[p["name"], p["condition"], p["chi2"], (a["per_recording"][i]["chi2"] if a else None), p["n"],
            p["pulses"]["rec"], p["pulses"]["sim"], (a["per_recording"][i]["pulses"]["sim"] if a else None),
            1e6 * (p["mean_power_W"]["rec"] or 0.0), 1e6 * (p["mean_power_W"]["sim"] or 0.0),
            (1e6 * (a["per_recording"][i]["mean_power_W"]["sim"] or 0.0) if a else None)]
           for i, p in enumerate(b["per_recording"])]
    noise = [[r["name"], r["condition"], 1e3 * r["voltage_noise_V"], r["onset_threshold_V"], r["pulses"],
              r["pulse_energy_scatter"], r["weak"]] for r in doc["recordings"]]
    runners = [[r["effect"], _params_txt(r["parameters"]), r["chi2"], r["penalised_chi2"], r["held_out_gain"],
                r["why_lost"]] for r in doc["runners_up"]]
    params = [[k, v["value"], uncertainty_text(v["value"], v["stderr"], v["baseline"]), v["unit"], v["baseline"],
               v.get("prior_z")] for k, v in doc["parameters"].items()]
    worst = [[w["recording"], w["feature"], w["rec"], w["sim"], w["z"]] for w in d.located.get("worst_features", [])]
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>mgs-mj diagnosis</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>mgs-mj diagnose</h1>",
        "<p class='verdict'><b>{}</b>: {}</p>".format(*(html.escape(x) for x in headline(d))),
        f"<p>Baseline: {html.escape(d.baseline)}; {len(d.measured)} recordings; held-out gain "
        f"{doc['held_out_gain'] if doc['held_out_gain'] is None else round(doc['held_out_gain'], 1)}; "
        f"{d.n_runs} simulations in {d.wall_s:.0f} s"
        + (f" ({html.escape(d.stages_text())})" if d.runs_by_stage else "") + ".</p>",
    ]
    if params:
        info = doc["effect_info"]
        parts += ["<h2>Fitted parameters</h2>", _table(params, ["parameter", "value", "stderr", "unit", "baseline",
                                                             "sigma from the paper's value"]),
                  *_rivals_html(doc),
                  f"<p>{html.escape(info['title'])}: expected signature: {html.escape(info['signature'])}. "
                  f"Where the paper leaves it out: {html.escape(info['source'])}.</p>"]
    parts += ["<h2>Where the mismatch lives</h2>", f"<p>{html.escape(d.located.get('summary', ''))}</p>",
              location_plot(d), _table(worst, ["recording", "feature", "recorded", "baseline", "z"]),
              "<h2>Residuals before and after</h2>", residual_plot(d),
              "<h2>Fit before and after</h2>",
              _table([["chi2", b["chi2"], a["chi2"] if a else None], ["features", b["n_features"],
                      a["n_features"] if a else None], ["chi2 per feature", b["chi2_per_feature"],
                      a["chi2_per_feature"] if a else None], ["voltage gain (nuisance)", b["gain"],
                      a["gain"] if a else None]], ["metric", "baseline", "with effect"]),
              _table(per, ["recording", "condition", "chi2 before", "chi2 after", "features", "pulses rec",
                           "pulses before", "pulses after", "power rec [uW]", "power before [uW]",
                           "power after [uW]"]),
              power_plot(d), "<h2>Pulse overlays</h2>", overlay_plot(d, d.recordings, sims),
              "<h2>Runners-up</h2>",
              _table(runners, ["effect", "fitted parameters", "chi2", "penalised chi2", "held-out gain",
                               "why it lost"]),
              *_limits_html(doc),
              "<h2>Noise floor of the recordings</h2>",
              _table(noise, ["recording", "condition", "voltage noise [mV]", "onset threshold [V]", "pulses",
                             "pulse energy scatter", "weak"])]
    if doc["rejected"]:
        parts += ["<h2>Rejected recordings</h2>",
                  _table([[r["recording"], r["reason"]] for r in doc["rejected"]], ["recording", "reason"])]
    parts.append("</body></html>")
    page = out / "report.html"
    atomic_write_text(page, "\n".join(parts))
    atomic_write_text(out / "diagnosis.json", json.dumps(doc, indent=1) + "\n")
    return page
