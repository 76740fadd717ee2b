"""Find the missing physics: where simulation and recordings disagree, and why.

``diagnose(recordings, baseline="hybrid")`` re-simulates every recording's
excitation and load with the baseline model, compares them on physics-carrying
features with tolerances from the data's own noise floor plus a model-error floor
(:mod:`.features`, :mod:`.compare`), locates the mismatch, ranks the catalogue of
left-out effects (:mod:`.effects`) by how well their signature explains it, fits
the leading ones, validates them on held-out recordings and names one, or says
"no missing physics detected" (:mod:`.fit`). :mod:`.report` writes the HTML
report; :mod:`.cli` the ``mgs-mj diagnose`` and ``mgs-mj effects`` commands.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from mgs_mj.diagnose.compare import ACCURATE, GAIN_GRID, Measured, describe_location, locate, measure, residuals
from mgs_mj.diagnose.effects import CATALOGUE, by_id
from mgs_mj.diagnose.fit import (
    DETECT_MIN_DCHI2,
    HOLDOUT_MIN_GAIN,
    N_FIT,
    Evaluation,
    Evaluator,
    Fit,
    cross_validate,
    fit_effect,
    penalised,
    screen,
    select,
)
from mgs_mj.diagnose.inputs import Rejected, load_recordings
from mgs_mj.io.recording import Recording
from mgs_mj.params import Params

__all__ = ["Diagnosis", "diagnose", "baseline_params"]


def baseline_params(baseline: str | Path | Params) -> Params:
    """``hybrid`` / ``viscous`` (nominal damping sets), a parameter JSON file, or Params."""
    if isinstance(baseline, Params):
        return baseline
    if str(baseline) in ("hybrid", "viscous"):
        return Params.nominal(str(baseline))
    return Params.from_file(baseline)


@dataclasses.dataclass
class Diagnosis:
    """The outcome of :func:`diagnose` (``to_json()`` is the ``--json`` document).

    Attributes:
        verdict: ``"missing_physics"`` or ``"none"``.
        effect: catalogue id of the named effect (None for "none").
        explanation: one plain sentence.
        parameters: {name: {value, unit, stderr, baseline}} of the named effect.
        located: where the baseline's mismatch lives (see :func:`.compare.locate`), plus ``summary``.
        before, after: fit metrics of the baseline and of the named effect (after is None for "none").
        held_out_gain: the named effect's held-out chi^2 gain (None for "none").
        runners_up: the other fitted effects, with why they lost.
        screened: every catalogue effect's predicted chi^2 from its signature.
        rejected: recordings left out, with the reason.
        measured, recordings, base_eval, best_eval: data behind the report.
        baseline: description of the baseline model; wall_s: wall time [s]; n_runs: simulations run.
        rivals: confirmed effects the data hardly tell apart from the named one.
    """

    verdict: str
    effect: str | None
    explanation: str
    parameters: dict[str, dict[str, Any]]
    located: dict[str, Any]
    before: dict[str, Any]
    after: dict[str, Any] | None
    held_out_gain: float | None
    runners_up: list[dict[str, Any]]
    screened: list[dict[str, Any]]
    rejected: list[Rejected]
    measured: list[Measured]
    recordings: list[Recording]
    base_eval: Evaluation
    best_eval: Evaluation | None
    baseline: str
    base_params: Params
    wall_s: float
    n_runs: int
    rivals: list[str] = dataclasses.field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """The JSON document (plain types, non-finite numbers as null)."""
        doc = {
            "format": "mgs-diagnosis/1",
            "verdict": self.verdict, "effect": self.effect, "explanation": self.explanation,
            "effect_info": None if self.effect is None else _effect_info(self.effect),
            "parameters": self.parameters, "located": self.located, "before": self.before,
            "after": self.after, "held_out_gain": self.held_out_gain, "runners_up": self.runners_up,
            "ambiguous_with": self.rivals,
            "screened": self.screened,
            "rejected": [{"recording": r.name, "reason": r.reason} for r in self.rejected],
            "recordings": [_noise_summary(m) for m in self.measured],
            "baseline": self.baseline,
            "thresholds": {"detect_min_dchi2": DETECT_MIN_DCHI2, "holdout_min_gain": HOLDOUT_MIN_GAIN},
            "wall_s": self.wall_s, "n_runs": self.n_runs,
        }
        return _clean(doc)


def _effect_info(effect_id: str) -> dict[str, str]:
    e = by_id(effect_id)
    return {"title": e.title, "level": e.level, "signature": e.signature, "source": e.source}


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if hasattr(obj, "item"):
        return _clean(obj.item())
    return obj


def _noise_summary(m: Measured) -> dict[str, Any]:
    vf = m.features
    e = m.table.get("energy")
    return {"name": m.spec.name, "condition": m.spec.condition, "excitation": m.spec.kind,
            "load_ohm": m.spec.load_ohm, "duration_s": m.spec.duration_s, "weak": m.spec.weak,
            "voltage_noise_V": vf.sigma_v, "onset_threshold_V": vf.threshold_v, "pulses": vf.n_pulses,
            "pulse_energy_scatter": m.table["energy_scatter"].value if "energy_scatter" in m.table else None,
            "pulse_energy_J": e.value if e else None, "pulse_energy_se_J": e.se if e else None,
            "mean_power_W": vf.mean_power_W}


def _value(table: dict | None, key: str, scale: float = 1.0) -> float | None:
    f = None if table is None else table.get(key)
    return None if f is None else f.value * scale


def _metrics(e: Evaluation, ev: Evaluator) -> dict[str, Any]:
    """Fit metrics of one evaluation: chi^2, gain, and per recording the compared physics."""
    chi2, gi = e.total()
    g = float(GAIN_GRID[gi])
    per = []
    for i, (m, t) in enumerate(zip(ev.measured, e.tables, strict=True)):
        per.append({"name": m.spec.name, "condition": m.spec.condition, "chi2": float(e.chi2()[i, gi]),
                    "n": len(ev.keys[i]),
                    "pulses": {"rec": m.features.n_pulses, "sim": _value(t, "count")},
                    "pulse_energy_J": {"rec": _value(m.table, "energy"), "sim": _value(t, "energy", g * g)},
                    "interval_s": {"rec": _value(m.table, "interval"), "sim": _value(t, "interval")},
                    "mean_power_W": {"rec": m.features.mean_power_W, "sim": _value(t, "mean_power", g * g)}})
    n = sum(len(k) for k in ev.keys)
    return {"chi2": chi2, "n_features": n, "chi2_per_feature": chi2 / max(n, 1), "gain": g, "per_recording": per}


def _residuals(e: Evaluation, ev: Evaluator):
    _, gi = e.total()
    out = []
    for i, (m, t) in enumerate(zip(ev.measured, e.tables, strict=True)):
        out += residuals(m.spec.name, m.table, t, float(GAIN_GRID[gi]), ev.keys[i])
    return out


def _param_doc(fit: Fit, base: Params) -> dict[str, dict[str, Any]]:
    return {p.name: {"value": fit.best.values.get(p.name, p.baseline(base)), "unit": p.unit,
                     "stderr": fit.stderr.get(p.name), "baseline": p.baseline(base)}
            for p in fit.effect.params}


def _fmt_params(doc: dict[str, dict[str, Any]]) -> str:
    parts = []
    for name, d in doc.items():
        se = d["stderr"]
        se_txt = f" +- {se:.2g}" if se is not None and math.isfinite(se) else ""
        parts.append(f"{name} = {d['value']:.3g}{se_txt} {d['unit']}")
    return ", ".join(parts)


def diagnose(recordings: Sequence[str | Path | Recording], baseline: str | Path | Params = "hybrid", *,
             effects: Sequence[str] | None = None, workers: int = 1, timestep: float | None = None,
             progress: Callable[[str], None] | None = None) -> Diagnosis:
    """Diagnose what the baseline model leaves out, from mgs-recording/1 recordings.

    Args:
        recordings: recording directories or :class:`Recording` objects (bench-top and IMU, any mix).
        baseline: ``"hybrid"``, ``"viscous"``, a parameter JSON file, or :class:`Params`.
        effects: catalogue ids to consider (default: the whole catalogue).
        workers: processes simulating in parallel.
        timestep: rigid-body step of the re-simulations [s] (default: the simulator's).
        progress: called with a short message at each stage.
    """
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    base = baseline_params(baseline)
    accepted, rejected = load_recordings(recordings)
    for r in rejected:
        say(f"rejected {r.name}: {r.reason}")
    measured = [measure(rec, name, i) for i, (name, rec) in enumerate(accepted)]
    chosen = CATALOGUE if effects is None else [by_id(e) for e in effects]
    cands = [e.for_baseline(base) for e in chosen]
    if not any(m.spec.kind == "imu" for m in measured):
        cands = [e for e in cands if not e.imu_only]
    desc = base.damping if str(baseline) in ("hybrid", "viscous") else str(baseline)
    say(f"baseline ({desc}) on {len(measured)} recordings")
    steps = ACCURATE if timestep is None else (timestep, min(timestep, ACCURATE[1]))
    with Evaluator(measured, base, workers=workers, steps=steps) as ev:
        base_eval = ev.base_eval
        chi2_0, _ = base_eval.total()
        res0 = _residuals(base_eval, ev)
        n = len(res0)
        loc = locate(res0, [m.spec for m in measured])
        loc["summary"] = describe_location(loc)
        fits, screens = [], []
        if chi2_0 >= DETECT_MIN_DCHI2 + math.log(max(n, 2)):  # else no effect could pass the threshold
            say(f"baseline chi2 {chi2_0:.1f} over {n} features; screening {len(cands)} effects")
            screens = screen(cands, ev)
            for s in screens[:N_FIT]:
                f = fit_effect(s.effect, ev, s)
                cross_validate(f, ev)
                say(f"fitted {s.effect.id}: chi2 {f.chi2:.1f}, held-out gain {f.held_out_gain:.1f}, "
                    f"{_fmt_params(_param_doc(f, base))}")
                fits.append(f)
        else:
            say(f"baseline chi2 {chi2_0:.1f} over {n} features: within the noise floor, no effect can be detected")
        sel = select(fits, chi2_0, n)
        n_runs = ev.n_runs
        before = _metrics(base_eval, ev)
        after = _metrics(sel.winner.best, ev) if sel.winner is not None else None
        if sel.winner is not None:
            after["located"] = locate(_residuals(sel.winner.best, ev), [m.spec for m in measured])
    screened = [{"effect": s.effect.id, "grid_chi2": s.chi2, "grid_chi2_soft": s.chi2_soft,
                 "grid_best": s.values, "signature": s.signature,
                 "fitted": any(f.effect is s.effect for f in fits)} for s in screens]
    runners = []
    for f in sel.ranked:
        if sel.winner is not None and f is sel.winner:
            continue
        runners.append({"effect": f.effect.id, "title": f.effect.title, "parameters": _param_doc(f, base),
                        "chi2": f.chi2, "penalised_chi2": penalised(f, n), "held_out_gain": f.held_out_gain,
                        "why_lost": sel.reasons.get(f.effect.id, "")})
    for s in screens[len(fits):]:
        runners.append({"effect": s.effect.id, "title": s.effect.title, "parameters": None,
                        "chi2": None, "grid_chi2": s.chi2, "penalised_chi2": None, "held_out_gain": None,
                        "why_lost": (f"its signature explains less of the mismatch: best screening-grid chi2 "
                                     f"{s.chi2:.1f} (not refined)")})
    w = sel.winner
    consistent = chi2_0 <= n + 3.0 * math.sqrt(2.0 * n)
    if w is None:
        if consistent:
            expl = (f"No missing physics detected: the baseline ({desc}) fits all {len(measured)} recordings "
                    f"within their noise floor (chi2 {chi2_0:.1f} over {n} features).")
        else:
            best = sel.ranked[0] if sel.ranked else None
            why = f" (best candidate {best.effect.id}: {sel.reasons.get(best.effect.id, '')})" if best else ""
            expl = (f"No missing physics detected: the baseline ({desc}) misfits (chi2 {chi2_0:.1f} over {n} "
                    f"features, mostly in {loc['summary']}), but no catalogue effect explains it beyond the noise "
                    f"floor{why}.")
        return Diagnosis("none", None, expl, {}, loc, before, None, None, runners, screened, rejected, measured,
                         [r for _, r in accepted], base_eval, None, desc, base, time.perf_counter() - t0, n_runs)
    params = _param_doc(w, base)
    rivals = "".join(f"; {r.effect.title} ({r.effect.id}) explains it nearly as well (penalised chi2 "
                     f"{penalised(r, n):.1f} vs {penalised(w, n):.1f})" for r in sel.rivals)
    expl = (f"The baseline ({desc}) misses {w.effect.title} ({_fmt_params(params)}), which shows mostly in "
            f"{loc['summary']}; with it chi2 falls from {chi2_0:.1f} to {w.chi2:.1f} over {n} features{rivals}.")
    return Diagnosis("missing_physics", w.effect.id, expl, params, loc, before, after, w.held_out_gain,
                     runners, screened, rejected, measured, [r for _, r in accepted], base_eval, w.best, desc, base,
                     time.perf_counter() - t0, n_runs, [r.effect.id for r in sel.rivals])
