"""Find the missing physics: where simulation and recordings disagree, and why.

``diagnose(recordings, baseline="hybrid")`` re-simulates every recording's
excitation and load with the baseline model, compares them on physics-carrying
features with tolerances from the data's own noise floor plus a model-error floor
(:mod:`.features`, :mod:`.compare`), locates the mismatch, ranks the candidate
left-out effects of the effect grammar (:mod:`.grammar`: places x forms, the
catalogue of :mod:`.effects` its named members) by how well their signature explains
it, fits the leading ones, validates them on held-out recordings and names one by a
penalised likelihood with plausibility priors on the paper's measured quantities
(:mod:`.priors`; verdict "missing_physics", with the rivals that fit about as well in
``ambiguous_with``, and a second effect on top when it validates, :mod:`.second`), or
says "no missing physics detected" when the baseline fits within the noise floor
("none"), or "unexplained" when it misfits and nothing tried explains it (:mod:`.fit`,
:mod:`.verdict`); with every verdict, the detection limits of the candidates
(:mod:`.limits`). :mod:`.report` writes the HTML report; :mod:`.cli` the
``mgs-mj diagnose`` and ``mgs-mj effects`` commands.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.diagnose.compare import (
    FINE_STEPS,
    MODEL_STEPS,
    Measured,
    describe_location,
    locate,
    measure,
    step_words,
)
from mgs_mj.diagnose.effects import Effect
from mgs_mj.diagnose.evaluate import Evaluation, Evaluator, stage
from mgs_mj.diagnose.fit import DETECT_MIN_DCHI2, N_FIT, Fit, fitted, screen, select, within_floor
from mgs_mj.diagnose.forms import FormRival, adopt_better, explanation_rivals
from mgs_mj.diagnose.grammar import by_id, candidates
from mgs_mj.diagnose.inputs import load_recordings
from mgs_mj.diagnose.limits import limit_search
from mgs_mj.diagnose.nextexp import next_experiment
from mgs_mj.diagnose.second import Second, best_pair, joint_errors
from mgs_mj.diagnose.stationarity import Stationarity, time_split
from mgs_mj.diagnose.verdict import (
    Diagnosis,
    fit_metrics,
    fit_residuals,
    fmt_params,
    make_diagnosis,
    param_doc,
    repeated_stages,
    unexplained,
)
from mgs_mj.io.recording import Recording
from mgs_mj.params import Params

__all__ = ["Diagnosis", "Search", "diagnose", "baseline_params", "search_at", "search_candidates"]


def search_candidates(measured: Sequence[Measured], base: Params,
                      effects: Sequence[str] | None = None) -> list[Effect]:
    """The candidate effects a diagnosis of ``measured`` tries, for the baseline ``base``: ``effects``
    (ids; default every candidate of the grammar, :func:`.grammar.candidates`), without the IMU-only
    ones when no recording is an IMU run."""
    chosen = candidates() if effects is None else [by_id(e) for e in effects]
    cands = [e.for_baseline(base) for e in chosen]
    if not any(m.spec.kind == "imu" for m in measured):
        cands = [e for e in cands if not e.imu_only]
    return cands


def baseline_params(baseline: str | Path | Params) -> Params:
    """``hybrid`` / ``viscous`` (nominal damping sets), a parameter JSON file, or Params."""
    if isinstance(baseline, Params):
        return baseline
    if str(baseline) in ("hybrid", "viscous"):
        return Params.nominal(str(baseline))
    return Params.from_file(baseline)


def diagnose(recordings: Sequence[str | Path | Recording], baseline: str | Path | Params = "hybrid", *,
             effects: Sequence[str] | None = None, workers: int = 1, timestep: float | None = None,
             progress: Callable[[str], None] | None = None) -> Diagnosis:
    """Diagnose what the baseline model leaves out, from mgs-recording/1 recordings.

    Args:
        recordings: recording directories or :class:`Recording` objects (bench-top and IMU, any mix).
        baseline: ``"hybrid"``, ``"viscous"``, a parameter JSON file, or :class:`Params`.
        effects: candidate ids to consider (default: every candidate of the effect grammar,
            :func:`.grammar.candidates`: the catalogue and the cells it generates).
        workers: processes simulating in parallel.
        timestep: rigid-body step of the re-simulations [s] (default: that of
            :data:`.compare.MODEL_STEPS`: the simulator's default, 1e-3 s, with a 5e-5 s rotor sub-step;
            when nothing explains the misfit at it, the search is repeated at
            :data:`.compare.FINE_STEPS`, 5e-4 s, before the verdict "unexplained", and a first
            effect that leaves more misfit than a true single effect is refitted there before a
            second effect is looked for, :func:`.second.step_error`; a step given here is the only
            one simulated at).
        progress: called with a short message at each stage.
    """
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    base = baseline_params(baseline)
    accepted, rejected = load_recordings(recordings)
    for r in rejected:
        say(f"rejected {r.name}: {r.reason}")
    for name, rec in accepted:
        for note in rec.notes:
            say(f"{name}: {note}")
    measured = [measure(rec, name, i) for i, (name, rec) in enumerate(accepted)]
    cands = search_candidates(measured, base, effects)
    desc = base.damping if str(baseline) in ("hybrid", "viscous") else str(baseline)
    say(f"baseline ({desc}) on {len(measured)} recordings")
    steps = MODEL_STEPS if timestep is None else (timestep, min(timestep, MODEL_STEPS[1]))
    found = search_at(measured, base, cands, workers, steps, say, finer=FINE_STEPS if timestep is None else None)
    if timestep is None and unexplained(found):  # the model's step error must not be what is left
        say(f"nothing explains the misfit at {step_words(steps[0])}: searching again at {step_words(FINE_STEPS[0])}")
        coarse = found
        steps = FINE_STEPS
        found = search_at(measured, base, cands, workers, steps, say)
        found.n_runs += coarse.n_runs
        found.model_steps = [*coarse.model_steps, *found.model_steps]
        found.runs_by_stage = {**coarse.runs_by_stage, **repeated_stages(found.runs_by_stage, FINE_STEPS[0])}
    say("time-split test (first halves against second halves)")
    found.stationarity = time_split(measured, [r for _, r in accepted], (found.explained or found.base_eval).model,
                                    steps)
    return make_diagnosis(found, desc, base, measured, [r for _, r in accepted], rejected, time.perf_counter() - t0)


def search_at(measured: Sequence[Measured], base: Params, cands: Sequence[Effect], workers: int,
              steps: tuple[float | None, float], say: Callable[[str], None],
              finer: tuple[float, float] | None = None) -> Search:
    """:func:`search` with the model re-simulated at ``steps`` ((rigid step or None for the
    simulator's default, rotor sub-step) [s]) on ``workers`` processes; a first effect's misfit
    is checked at ``finer`` before a second effect is looked for (:func:`.second.step_error`)."""
    with stage("baseline"):
        ev = Evaluator(measured, base, workers=workers, steps=steps, finer=finer)
    with ev:
        return search(ev, cands, base, say)


@dataclasses.dataclass
class Search:
    """What the search found: the baseline's fit and where it misfits, the screened and
    fitted candidates and the selection among them, with their fit metrics, and each
    candidate's detection limit (:func:`.limits.limit_search`) and the search for a
    second effect on top of the first (:mod:`.second`), and the named effects' rival forms at
    their places (:mod:`.forms`); ``explained`` is the whole
    explanation's evaluation (None without a winner) and ``stationarity`` the time-split
    test (:mod:`.stationarity`, run by :func:`diagnose`) of it, or of the baseline without one;
    ``model_steps`` the (rigid step, rotor sub-step) pairs [s] searched at, in order (the last
    gave this search: :data:`.compare.FINE_STEPS` after a first search that explained nothing),
    ``n_runs`` the simulations of all of them and ``runs_by_stage`` those by the stage of the
    search that ran them (:func:`.evaluate.stage`; a repeated search's prefixed "again at ...")."""

    base_eval: Evaluation
    chi2_0: float
    n: int
    located: dict[str, Any]
    screens: list
    fits: list[Fit]
    selection: Any
    before: dict[str, Any]
    after: dict[str, Any] | None
    n_runs: int
    limits: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    second: Second | None = None
    next_experiment: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    explained: Evaluation | None = None
    stationarity: Stationarity | None = None
    form_rivals: list[FormRival] = dataclasses.field(default_factory=list)
    model_steps: list[tuple[float | None, float]] = dataclasses.field(default_factory=list)
    runs_by_stage: dict[str, int] = dataclasses.field(default_factory=dict)


def search(ev: Evaluator, cands: Sequence, base: Params, say: Callable[[str], None]) -> Search:
    """Screen the candidates against the baseline's mismatch, fit the leaders, select one."""
    base_eval = ev.base_eval
    chi2_0, _ = base_eval.total()
    res0 = fit_residuals(base_eval, ev)
    n = len(res0)
    specs = [m.spec for m in ev.measured]
    loc = locate(res0, specs)
    loc["summary"] = describe_location(loc)
    fits, screens = [], []
    threshold = DETECT_MIN_DCHI2 + math.log(max(n, 2))
    if chi2_0 >= threshold:  # else no effect could pass the threshold
        say(f"baseline chi2 {chi2_0:.1f} over {n} features; screening {len(cands)} effects")
        with stage("screen"):
            screens = screen(cands, ev, keep=N_FIT)  # the leaders exact, the rest pruned (.prune)
    else:
        say(f"baseline chi2 {chi2_0:.1f} over {n} features: within the noise floor, no effect can be detected")
    # the leaders' fits and the detection limits (which do not depend on them) run side by side
    tasks = [("fits", functools.partial(fitted, s, ev)) for s in screens[:N_FIT]]
    tasks.append(("detection limits", limit_search(cands, ev, threshold)))
    *fits, limits = ev.concurrently(_staged, tasks)
    for f in fits:
        say(f"fitted {f.effect.id}: chi2 {f.chi2:.1f} (roughness {f.roughness:.1f}), held-out gain "
            f"{f.held_out_gain:.1f}, {fmt_params(param_doc(f, base))}")
    say(f"detection limits of {len(cands)} effects")
    sel = select(fits, chi2_0, n)
    after, second, last, forms = None, None, None, []
    if sel.winner is not None:
        with stage("second effect"):
            first, second, why = best_pair(ev, sel, screens, n, say)
        if first is not sel.winner:  # a runner-up's pair explains more: it is the story told
            reasons = {k: v for k, v in sel.reasons.items() if k != first.effect.id}
            sel = dataclasses.replace(sel, winner=first, rivals=[], reasons={**reasons, sel.winner.effect.id: why})
        if within_floor(*second.misfit(sel.winner), n):  # else the verdict is "unexplained"
            say("fitting the named effects' rival forms at their places")
            with stage("rival forms"):
                forms = explanation_rivals(ev, sel.winner, second, cands, n, known=sel.ranked, say=say)
                sel, second, forms = adopt_better(ev, sel, second, forms, n)
        if second.fit is not None:  # the story told: its error bars are the pair's joint ones
            second = joint_errors(sel.winner, second)
        last = sel.winner.best if second.fit is None else second.final.best
        after = fit_metrics(last, ev)
        after["located"] = locate(fit_residuals(last, ev), specs)
    with stage("next experiment"):
        proposals = _proposals(ev, sel, forms, last, say)
    return Search(base_eval, chi2_0, n, loc, screens, fits, sel, fit_metrics(base_eval, ev), after, ev.n_runs, limits,
                  second, proposals, last, form_rivals=forms, model_steps=[ev.steps], runs_by_stage=ev.runs_by_stage)


def _staged(task: tuple[str, Callable[[], Any]]) -> Any:
    """Run a (stage name, task) pair's task within that :func:`.evaluate.stage`."""
    name, fn = task
    with stage(name):
        return fn()


def _proposals(ev: Evaluator, sel, forms: Sequence[FormRival], explained: Evaluation | None,
               say: Callable[[str], None]) -> list[dict[str, Any]]:
    """The next experiment (:mod:`.nextexp`) that would tell the winner from its rivals at other
    places, or else the whole explanation from the first named effect's rival forms."""
    if sel.rivals and not sel.winner.effect.imu_only:
        named = (sel.winner.effect.id, sel.winner.best.model)
        pairs = [(r.effect.id, r.best.model) for r in sel.rivals if not r.effect.imu_only]
    elif forms:
        named = (forms[0].instead_of, explained.model)
        pairs = [(r.fit.effect.id, (r.refit or r.fit).best.model) for r in forms if r.instead_of == forms[0].instead_of]
    else:
        return []
    say(f"simulating the next experiment that would tell {named[0]} from its rivals")
    return next_experiment(named, pairs, float(np.median([m.spec.sigma_v for m in ev.measured])))
