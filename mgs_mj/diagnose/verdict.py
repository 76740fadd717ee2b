"""The outcome of a diagnosis and how it is said: the :class:`Diagnosis` (its JSON
document, ``mgs-diagnosis/1``), the fit metrics and the plain-language explanation.
Nothing here searches or simulates."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from mgs_mj.diagnose.compare import GAIN_GRID, Measured, residuals, step_words
from mgs_mj.diagnose.evaluate import Evaluation, Evaluator
from mgs_mj.diagnose.fit import (
    AMBIGUOUS_DCHI2,
    DETECT_MIN_DCHI2,
    HOLDOUT_MIN_GAIN,
    Fit,
    noise_floor,
    penalised,
    within_floor,
)
from mgs_mj.diagnose.grammar import FAMILY_CLAUSES, by_id, family_of
from mgs_mj.diagnose.inputs import Rejected
from mgs_mj.diagnose.nextexp import proposal_sentence
from mgs_mj.diagnose.priors import prior_z
from mgs_mj.io.jsonsafe import json_safe
from mgs_mj.io.recording import Recording
from mgs_mj.params import Params

AGAIN = "again at "
"""The prefix of a repeated search's stage names (:func:`repeated_stages`)."""


def repeated_stages(runs_by_stage: dict[str, int], rigid_s: float | None) -> dict[str, int]:
    """A search repeated at rigid step ``rigid_s`` [s]: its simulations by stage, each name
    prefixed ``"again at 0.0005 s/"`` (which :func:`top_stages` keeps)."""
    return {f"{AGAIN}{step_words(rigid_s)}/{k}": n for k, n in runs_by_stage.items()}


def top_stages(runs_by_stage: dict[str, int]) -> dict[str, int]:
    """Simulations by stage (:attr:`Diagnosis.runs_by_stage`) summed by top-level stage (a repeated
    search's stages keep their prefix, :func:`repeated_stages`: ``"again at 0.0005 s/screen"``),
    largest first."""
    top: dict[str, int] = {}
    for name, n in runs_by_stage.items():
        parts = name.split("/")
        key = "/".join(parts[:2]) if parts[0].startswith(AGAIN) else parts[0]
        top[key] = top.get(key, 0) + n
    return dict(sorted(top.items(), key=lambda kv: -kv[1]))


@dataclasses.dataclass
class Diagnosis:
    """The outcome of :func:`diagnose` (``to_json()`` is the ``--json`` document).

    Attributes:
        verdict: ``"missing_physics"`` (an effect explains the mismatch and validates on
            held-out recordings), ``"none"`` (the baseline fits within the noise floor) or
            ``"unexplained"`` (the baseline misfits and nothing tried explains it).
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
        rivals: confirmed effects the data hardly tell apart from the named one (their
            penalised chi^2 within AMBIGUOUS_DCHI2 of its): the ``ambiguous_with`` list.
        rival_parameters: {rival id: its parameter document (as ``parameters``)}.
        rival_of: {rival id: id of the named effect it could replace} of the rival forms at the
            named effects' places (:mod:`.forms`); any other rival could replace the winner.
        detection_limits: per candidate effect and direction, the smallest change these
            recordings would have revealed (:func:`.limits.limit_search`).
        second: the search for a second effect on top of the first (:mod:`.second`):
            {effect, parameters (the pair's joint stderr, :func:`.second.joint_errors`), held_out_gain, reason, tried},
            effect None when none was added; None when none was looked for.
        next_experiment: when rivals are ambiguous, the bench conditions that would best tell
            them apart, with the simulated separation (:mod:`.nextexp`).
        closest: for an "unexplained" verdict whose best explanation was detected and confirmed
            but does not fit within the noise floor once the paper's measurements count as data
            (chi^2 + prior penalty > :func:`.fit.noise_floor`): that explanation, one or two
            effects, each with parameters, chi^2, prior penalty and what implausible change it needs.
        stationarity: the time-split test (:mod:`.stationarity`) of the explanation, or of the
            baseline when nothing was named (only the baseline's changes the verdict: a baseline
            that fits as a whole but not half by half is "unexplained"; docs/diagnosis.md).
        model_steps: the (rigid step, rotor sub-step) pairs [s] the model was re-simulated at, in
            the order searched (rigid None: the simulator's default); the verdict is the last's.
        runs_by_stage: the ``n_runs`` simulations by the stage of the search that ran them
            ("screen", "fits/valley walk", ...; :func:`.evaluate.stage`), in the order they first ran.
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
    rival_parameters: dict[str, dict[str, dict[str, Any]]] = dataclasses.field(default_factory=dict)
    rival_of: dict[str, str] = dataclasses.field(default_factory=dict)
    detection_limits: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    second: dict[str, Any] | None = None
    next_experiment: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    closest: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    stationarity: dict[str, Any] | None = None
    model_steps: list[tuple[float | None, float]] = dataclasses.field(default_factory=list)
    runs_by_stage: dict[str, int] = dataclasses.field(default_factory=dict)

    def stages_text(self) -> str:
        """The simulations by top-level stage of the search, largest first, in words
        (``"fits 1012, screen 549, ..."``; "" when they were not counted)."""
        return ", ".join(f"{k} {n}" for k, n in top_stages(self.runs_by_stage).items())

    @property
    def ambiguous(self) -> bool:
        """Whether rivals explain the data about as well as the named effect."""
        return bool(self.rivals)

    def effects_doc(self) -> list[dict[str, Any]]:
        """The named effects (one; two once a second is selected), each with place, form, parameters."""
        if self.effect is None:
            return []
        out = [_rival_doc(self.effect, self.parameters)]
        if self.second and self.second["effect"]:
            out.append(_rival_doc(self.second["effect"], self.second["parameters"]))
        return out

    def to_json(self) -> dict[str, Any]:
        """The JSON document (plain types, non-finite numbers as null)."""
        doc = {
            "format": "mgs-diagnosis/1",
            "verdict": self.verdict, "effect": self.effect, "effects": self.effects_doc(),
            "explanation": self.explanation,
            "effect_info": None if self.effect is None else _effect_info(self.effect),
            "parameters": self.parameters, "located": self.located, "before": self.before,
            "after": self.after, "held_out_gain": self.held_out_gain, "runners_up": self.runners_up,
            "ambiguous_with": [{**_rival_doc(r, self.rival_parameters.get(r, {})),
                                "instead_of": self.rival_of.get(r, self.effect), "rival_form": r in self.rival_of}
                               for r in self.rivals],
            "screened": self.screened, "detection_limits": self.detection_limits,
            "second_effect_search": self.second, "next_experiment": self.next_experiment,
            "closest": self.closest, "stationarity": self.stationarity,
            "rejected": [{"recording": r.name, "reason": r.reason} for r in self.rejected],
            "recordings": [_noise_summary(m) for m in self.measured],
            "baseline": self.baseline,
            "thresholds": {"detect_min_dchi2": DETECT_MIN_DCHI2, "holdout_min_gain": HOLDOUT_MIN_GAIN,
                           "ambiguous_dchi2": AMBIGUOUS_DCHI2},
            "wall_s": self.wall_s, "n_runs": self.n_runs, "runs_by_stage": self.runs_by_stage,
            "model_steps_s": [{"rigid": r, "rotor_substep": sub} for r, sub in self.model_steps],
        }
        return json_safe(doc)


def _effect_info(effect_id: str) -> dict[str, str]:
    e = by_id(effect_id)
    return {"title": e.title, "name": e.plain, "place": e.place, "form": e.form, "mode": e.mode, "level": e.level,
            "signature": e.signature, "source": e.source}


def _rival_doc(effect_id: str, params: dict[str, dict[str, Any]]) -> dict[str, Any]:
    e = by_id(effect_id)
    return {"id": e.id, "name": e.plain, "place": e.place, "form": e.form, "mode": e.mode, "parameters": params}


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


def fit_metrics(e: Evaluation, ev: Evaluator) -> dict[str, Any]:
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


def fit_residuals(e: Evaluation, ev: Evaluator):
    _, gi = e.total()
    out = []
    for i, (m, t) in enumerate(zip(ev.measured, e.tables, strict=True)):
        out += residuals(m.spec.name, m.table, t, float(GAIN_GRID[gi]), ev.keys[i])
    return out


def param_doc(fit: Fit, base: Params) -> dict[str, dict[str, Any]]:
    """{name: {value, unit, stderr, baseline, prior_z}} of a fit; prior_z: standard deviations
    from the paper's measurement (None for a quantity the paper did not measure)."""
    z = prior_z(fit.best.model.params, base)
    return {p.name: {"value": fit.best.values.get(p.name, p.baseline(base)), "unit": p.unit,
                     "stderr": fit.stderr.get(p.name), "baseline": p.baseline(base), "prior_z": z.get(p.name)}
            for p in fit.effect.params}


def fmt_params(doc: dict[str, dict[str, Any]]) -> str:
    parts = []
    for name, d in doc.items():
        se = d["stderr"]
        se_txt = f" +- {se:.2g}" if se is not None and math.isfinite(se) else ""
        parts.append(f"{name} = {d['value']:.3g}{se_txt} {d['unit']}")
    return ", ".join(parts)


def _screened_doc(found) -> list[dict[str, Any]]:
    return [{"effect": s.effect.id, "grid_chi2": s.chi2, "grid_chi2_soft": s.chi2_soft,
             "grid_best": s.values, "signature": s.signature, "pruned_points": s.pruned,
             "fitted": any(f.effect is s.effect for f in found.fits)} for s in found.screens]


def _runners_doc(found, base: Params) -> list[dict[str, Any]]:
    """The fitted effects that lost (with why) and the screened ones never refined."""
    sel, runners = found.selection, []
    for f in sel.ranked:
        if sel.winner is not None and f is sel.winner:
            continue
        runners.append({"effect": f.effect.id, "title": f.effect.title, "parameters": param_doc(f, base),
                        "chi2": f.chi2, "prior_penalty": f.prior, "implausible": f.implausible or None,
                        "penalised_chi2": penalised(f, found.n), "held_out_gain": f.held_out_gain,
                        "why_lost": sel.reasons.get(f.effect.id, "")})
    for s in found.screens[len(found.fits):]:
        runners.append({"effect": s.effect.id, "title": s.effect.title, "parameters": None,
                        "chi2": None, "grid_chi2": s.chi2, "prior_penalty": None, "implausible": None,
                        "penalised_chi2": None, "held_out_gain": None,
                        "why_lost": (f"its signature explains less of the mismatch: best screening-grid chi2 "
                                     f"{s.chi2:.1f} (not refined" + (f"; {s.pruned} grid points, which could not "
                                     "lead, not simulated on every recording)" if s.pruned else ")"))})
    return runners


def within_noise(found) -> bool:
    """Whether the baseline fits within the noise floor: chi^2 within 3 sigma of its n features."""
    return found.chi2_0 <= noise_floor(found.n)


def explanation_misfit(found) -> tuple[float, float]:
    """(chi^2, prior penalty) of the full explanation: the named effect, with the second on top
    when one was added. The paper's measurements count as data: an explanation fits within
    the noise floor only when chi^2 + prior penalty <= :func:`noise_floor` (docs/diagnosis.md)."""
    w, s = found.selection.winner, found.second
    return (w.chi2, w.prior) if s is None else s.misfit(w)


def unexplained(found) -> bool:
    """Whether the search leaves the baseline's misfit unexplained: the baseline misfits beyond
    the noise floor and no effect was named, or the explanation named does not fit within the
    floor (the verdict "unexplained" before the time-split test, :func:`make_diagnosis`)."""
    w = found.selection.winner
    return not within_noise(found) and (w is None or not within_floor(*explanation_misfit(found), found.n))


def _steps_sentence(found) -> str:
    """The sentence that says the search was repeated at a finer step, naming the rigid steps
    searched (:func:`mgs_mj.diagnose.diagnose`), when there was more than one (else "")."""
    if len(found.model_steps) < 2:
        return ""
    words = [step_words(rigid) for rigid, _ in found.model_steps]
    return (f" The model was re-simulated at {words[0]}, where nothing explained the misfit, and the search "
            f"was repeated at {' and '.join(words[1:])}, which this verdict comes from.")


def _no_effect_sentence(found, desc: str, n_recordings: int) -> str:
    """The explanation of a "none" verdict (the baseline fits) or an "unexplained" one (it
    misfits and nothing tried explains it: where, how much, and what came closest)."""
    chi2_0, n, sel = found.chi2_0, found.n, found.selection
    if within_noise(found):
        return (f"No missing physics detected: the baseline ({desc}) fits all {n_recordings} recordings "
                f"within their noise floor (chi2 {chi2_0:.1f} over {n} features).")
    tried = len(found.screens)
    closest = "; ".join(f"{f.effect.id} ({sel.reasons.get(f.effect.id, 'not enough')})" for f in sel.ranked[:3])
    if not closest and found.screens:
        closest = "; ".join(f"{s.effect.id} (screening-grid chi2 {s.chi2:.1f}, not refined)" for s in found.screens[:3])
    return (f"Unexplained misfit: the baseline ({desc}) misfits the {n_recordings} recordings (chi2 {chi2_0:.1f} "
            f"over {n} features, mostly in {found.located['summary']}), and none of the {tried} candidate effects "
            f"tried explains it within the noise floor" + (f"; closest: {closest}" if closest else "") +
            ". The physics left out is not in the catalogue, or the recordings are not what their meta.json says.")


def _closest_doc(found, base: Params) -> list[dict[str, Any]]:
    """The explanation that came closest but does not fit within the noise floor: the
    detected first effect, and the second on top when one was added, each with its
    parameters, the chi^2 of the explanation up to it (the second's: the whole explanation's,
    after any refit of the first) and its prior penalty."""
    w, s = found.selection.winner, found.second
    first = w if s is None or s.first_refit is None else s.first_refit
    out = [{**_rival_doc(w.effect.id, param_doc(first, base)), "chi2": w.chi2, "prior_penalty": w.prior,
            "implausible": w.implausible or None}]
    if s is not None and s.fit is not None:
        f = s.fit
        out.append({**_rival_doc(f.effect.id, param_doc(f, w.best.model.params)), "chi2": s.final.chi2,
                    "prior_penalty": f.prior, "implausible": f.implausible or None})
    return out


def _closest_names(closest: list[dict[str, Any]]) -> str:
    """The closest explanation's effects in words, each with its id and parameters, joined by "plus"."""
    return " plus ".join(f"{c['name']} ({c['id']}: {fmt_params(c['parameters'])})" for c in closest)


def _short_sentence(found, desc: str, n_recordings: int, closest: list[dict[str, Any]]) -> str:
    """The explanation of an "unexplained" verdict whose closest explanation was detected and
    confirmed but, with the paper's measurements counted as data, still misfits."""
    chi2, prior = explanation_misfit(found)
    names = _closest_names(closest)
    needs = "; ".join(c["implausible"] for c in closest if c["implausible"])
    return (f"Unexplained misfit: the baseline ({desc}) misfits the {n_recordings} recordings (chi2 "
            f"{found.chi2_0:.1f} over {found.n} features, mostly in {found.located['summary']}). The closest "
            f"explanation, {names}, leaves chi2 {chi2:.1f}" + (f" and needs what the paper measured otherwise "
            f"({needs}; prior penalty {prior:.1f})" if needs else "") + f": {chi2 + prior:.1f} in all, beyond the "
            f"noise floor {noise_floor(found.n):.1f}, so it is not enough. The physics left out is likely not in "
            f"the grammar (mgs-mj effects lists it), or the recordings are not what their meta.json says.")


def _halves_clause(found) -> str:
    """What the time-split test found, as the end of a sentence (:mod:`.stationarity`)."""
    st = found.stationarity
    return (f"but not their first and second halves alike: the halves differ from it by D = {st.statistic:.1f} "
            f"over {st.n} pulse-size and shape features, beyond the noise floor {st.floor:.1f} (most in "
            f"{st.worst()}). Either something changed during the recordings (a drifting channel gain, a coil "
            f"warming up, wear), which no static parameter explains, or the model misses how the mechanism starts "
            f"from rest.")


def _beware(first: Fit, refit: Fit | None, second) -> str:
    """The implausible changes of measured quantities the named explanation needs (its
    "Beware" sentences: the first effect's, as refitted in the pair, and the second's), or ""."""
    f2 = second.fit if second is not None else None
    return "; ".join(f.implausible for f in (refit or first, f2) if f is not None and f.implausible)


def _drifting_sentence(found, desc: str, n_recordings: int, closest: list[dict[str, Any]], needs: str) -> str:
    """The explanation of an "unexplained" verdict whose closest explanation fits the recordings
    as a whole, but only with an implausible change of a measured quantity, and fails the
    time-split test: a drift (a channel gain, a coil warming up) mimicked by a static parameter."""
    chi2, prior = explanation_misfit(found)
    return (f"Unexplained: the baseline ({desc}) misfits the {n_recordings} recordings (chi2 {found.chi2_0:.1f} "
            f"over {found.n} features, mostly in {found.located['summary']}). The closest explanation, "
            f"{_closest_names(closest)}, fits them as a whole (chi2 {chi2:.1f}, prior penalty {prior:.1f}) only "
            f"with what the paper measured changed ({needs}), " + _halves_clause(found))


def _baseline_drift_sentence(found, desc: str, n_recordings: int) -> str:
    """The explanation of an "unexplained" verdict whose baseline fits the recordings as a whole
    but fails the time-split test."""
    return (f"Unexplained: the baseline ({desc}) fits the {n_recordings} recordings as a whole (chi2 "
            f"{found.chi2_0:.1f} over {found.n} features, within the noise floor {noise_floor(found.n):.1f}) "
            + _halves_clause(found))


def _second_doc(second, first: Fit) -> dict[str, Any] | None:
    """The JSON of the second-effect search (None when none was looked for)."""
    if second is None or not (second.reason or second.tried):
        return None
    f = second.fit
    return {"effect": f.effect.id if f else None,
            "parameters": param_doc(f, first.best.model.params) if f else None,
            "held_out_gain": f.held_out_gain if f else None,
            "chi2": second.final.chi2 if f else None,  # the whole explanation's (after any refit)
            "chi2_before_refit": f.chi2 if f else None,
            "implausible": (f.implausible or None) if f else None, "reason": second.reason, "tried": second.tried}


def make_diagnosis(found, desc: str, base: Params, measured: list[Measured], recordings: list[Recording],
                   rejected: list[Rejected], wall_s: float) -> Diagnosis:
    """The :class:`Diagnosis` of a finished search, with its explanation (which says so when the
    search was repeated at a finer step, :func:`_steps_sentence`)."""
    d = _diagnosis(found, desc, base, measured, recordings, rejected, wall_s)
    d.explanation += _steps_sentence(found)
    return d


def _diagnosis(found, desc: str, base: Params, measured: list[Measured], recordings: list[Recording],
               rejected: list[Rejected], wall_s: float) -> Diagnosis:
    runners, screened = _runners_doc(found, base), _screened_doc(found)
    common = dict(located=found.located, before=found.before, runners_up=runners, screened=screened,
                  rejected=rejected, measured=measured, recordings=recordings, base_eval=found.base_eval,
                  baseline=desc, base_params=base, wall_s=wall_s, n_runs=found.n_runs,
                  detection_limits=found.limits, next_experiment=found.next_experiment,
                  stationarity=found.stationarity.to_json() if found.stationarity else None,
                  model_steps=list(found.model_steps), runs_by_stage=dict(found.runs_by_stage))
    w, n = found.selection.winner, found.n
    drifts = found.stationarity is not None and not found.stationarity.passed
    if w is None and within_noise(found) and drifts:
        return Diagnosis("unexplained", None, _baseline_drift_sentence(found, desc, len(measured)), {}, after=None,
                         held_out_gain=None, best_eval=None, **common)
    if w is None:
        verdict = "none" if within_noise(found) else "unexplained"
        return Diagnosis(verdict, None, _no_effect_sentence(found, desc, len(measured)), {}, after=None,
                         held_out_gain=None, best_eval=None, **common)
    if not within_floor(*explanation_misfit(found), n):
        closest = _closest_doc(found, base)
        return Diagnosis("unexplained", None, _short_sentence(found, desc, len(measured), closest), {},
                         after=None, held_out_gain=None, best_eval=None, closest=closest,
                         second=_second_doc(found.second, w), **common)
    refit = found.second.first_refit if found.second is not None else None
    needs = _beware(w, refit, found.second)
    if drifts and needs:
        closest = _closest_doc(found, base)
        return Diagnosis("unexplained", None, _drifting_sentence(found, desc, len(measured), closest, needs), {},
                         after=None, held_out_gain=None, best_eval=None, closest=closest,
                         second=_second_doc(found.second, w), **common)
    params = param_doc(refit or w, base)  # the first's values in the whole explanation
    rivals = found.selection.rivals
    fit_txt = (f"shows mostly in {found.located['summary']}; with it chi2 falls from {found.chi2_0:.1f} to "
               f"{w.chi2:.1f} over {n} features")
    if rivals:
        names = "; ".join(f"{r.effect.plain} ({r.effect.id}: {fmt_params(param_doc(r, base))}, penalised chi2 "
                          f"{penalised(r, n):.1f})" for r in rivals)
        expl = (f"Ambiguous: the baseline ({desc}) misses physics that these recordings cannot pin to one "
                f"mechanism. {w.effect.plain} ({w.effect.id}: {fmt_params(params)}, penalised chi2 "
                f"{penalised(w, n):.1f}) and {names} explain it about equally well (within "
                f"{AMBIGUOUS_DCHI2:g} in penalised chi2); the mismatch {fit_txt}.")
        if found.next_experiment:
            expl += f" To tell them apart: {proposal_sentence(w.effect.id, found.next_experiment[0])}."
    else:
        expl = f"The baseline ({desc}) misses {w.effect.title} ({fmt_params(params)}), which {fit_txt}."
    if w.implausible:
        expl += (f" Beware: it {w.implausible}; nothing more plausible that was tried fits as well, so the "
                 f"physics left out may be outside the catalogue.")
    second, best = _second_doc(found.second, w), w.best
    if second and second["effect"]:
        f2 = found.second.fit
        best = found.second.final.best
        expl += (f" A second effect is missing too: {f2.effect.plain} ({f2.effect.id}: "
                 f"{fmt_params(second['parameters'])}); {found.second.reason}.")
        if f2.implausible:  # out of the grammar a pair can mimic what neither is (e.g. a diode drop)
            expl += (f" Beware: the second {f2.implausible}; the pair may stand in for physics outside "
                     f"the catalogue.")
    at_other_places = {x.effect.id for x in rivals}
    forms = [r for r in found.form_rivals if r.fit.effect.id not in at_other_places]
    if forms:
        if not rivals:
            expl = f"Ambiguous: {expl[:1].lower()}{expl[1:]}"
            if found.next_experiment:
                expl += f" To tell them apart: {proposal_sentence(forms[0].instead_of, found.next_experiment[0])}."
        expl += _forms_sentence(forms, n, base)
    everyone = [*rivals, *(r.fit for r in forms)]
    return Diagnosis("missing_physics", w.effect.id, expl, params, after=found.after, held_out_gain=w.held_out_gain,
                     best_eval=best, rivals=[r.effect.id for r in everyone], second=second,
                     rival_parameters={r.effect.id: param_doc(r, base) for r in everyone},
                     rival_of={r.fit.effect.id: r.instead_of for r in forms}, **common)


def _forms_sentence(forms, n: int, base: Params) -> str:
    """The named effects' rival forms at their places (:mod:`.forms`), a sentence per named effect."""
    out = ""
    for named in dict.fromkeys(r.instead_of for r in forms):
        mine = [r for r in forms if r.instead_of == named]
        held = f" beside {mine[0].held} (each pair refitted in turn)" if mine[0].held else ""
        names = "; ".join(f"{r.fit.effect.plain} ({r.fit.effect.id}: {fmt_params(param_doc(r.fit, base))}, "
                          f"penalised chi2 {r.score:.1f})" for r in mine)
        out += (f" These recordings do not pin down the form of {by_id(named).plain} ({named}{held}: penalised "
                f"chi2 {mine[0].named_score:.1f}): {names} fits about as well (within {AMBIGUOUS_DCHI2:g}, or "
                f"better); {FAMILY_CLAUSES[family_of(by_id(named))]}.")
    return out
