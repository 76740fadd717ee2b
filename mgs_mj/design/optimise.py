"""The search: the best design for a mix, by the testbench, with Optuna.

Trials: the nominal design and a scrambled-Sobol start, then TPE, alternating with the
maximiser of a quadratic response surface through the best trials (:mod:`.surface`)
whenever that is a new point.

Why Optuna: its SQLite storage makes a study resumable (a killed optimisation rerun with
the same output directory continues from its finished trials; a trial cut short is
marked failed, and the runs it had finished are reused from the run cache), its TPE
sampler is seeded (an uninterrupted study is reproducible), it handles one objective or
two (energy and weight mass: a Pareto front) with the same sampler, and it runs in the
library's process; pymoo would give the Pareto front too, but no resumable storage.

After the search: the best design and the nominal one are re-evaluated on held-out
subjects (other seeds; for real clips, the half the search did not use) with the gain's
standard error, the objective's sensitivity to
each variable at the optimum is measured by central differences, and both designs are
set against the generalized-harvester bound of the same weight on the same mix.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.design.mix import Mix
from mgs_mj.design.objective import DayEnergy, Evaluator
from mgs_mj.design.surface import from_unit, proposal
from mgs_mj.design.variables import DesignError, Variable, build, nominal_design
from mgs_mj.params import Params

STUDY_NAME = "mgs-design"
HOLDOUT_SEED_OFFSET = 1000
"""Held-out subjects are drawn with seed + this (never seen by the search)."""
SENSITIVITY_STEP = 0.05
"""Central-difference step as a fraction of each variable's range (its log range when log)."""
OBJECTIVES = ("energy", "mass")


@dataclasses.dataclass
class Outcome:
    """What :func:`optimise` found (see :func:`mgs_mj.design.report.to_json` for the document)."""

    variables: list[Variable]
    objectives: tuple[str, ...]
    nominal: DayEnergy
    best: DayEnergy
    pareto: list[dict[str, Any]]
    history: list[dict[str, Any]]
    held_out: dict[str, Any]
    sensitivities: dict[str, dict[str, float]]
    bound: dict[str, DayEnergy]
    mass_g: dict[str, float]
    n_runs: int
    wall_s: float


def open_study(out_dir: Path, objectives: Sequence[str], seed: int, n_vars: int, signature: dict[str, Any]):
    """The Optuna study kept in ``out_dir/study.db`` (created, or resumed when it is of the same
    problem ``signature``; a trial left running by a kill is marked failed)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    out_dir.mkdir(parents=True, exist_ok=True)
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=start_trials(n_vars), multivariate=True)
    directions = ["maximize", "minimize"][: len(objectives)]
    study = optuna.create_study(study_name=STUDY_NAME, storage=f"sqlite:///{out_dir / 'study.db'}",
                                load_if_exists=True, directions=directions, sampler=sampler)
    stored = study.user_attrs.get("problem")
    if stored is None:
        study.set_user_attr("problem", signature)
    elif stored != signature:
        changed = sorted(k for k in signature if stored.get(k) != signature[k])
        raise DesignError(f"{out_dir}: holds a study of another problem (differs in {', '.join(changed)}); "
                          f"choose another --out")
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(t.number, state=optuna.trial.TrialState.FAIL)  # cut short by a kill
    return study


def start_trials(n_vars: int) -> int:
    """Trials before TPE models the objective: the nominal design and a scrambled Sobol design."""
    return 1 + 2 * n_vars


def _space_filling(variables: Sequence[Variable], n: int, seed: int) -> list[dict[str, float]]:
    """``n`` scrambled-Sobol designs over the variables' bounds (log-uniform where ``log``)."""
    from scipy.stats import qmc

    u = qmc.Sobol(d=len(variables), scramble=True, seed=seed).random_base2(max(0, math.ceil(math.log2(n))))[:n]
    return [{v.name: from_unit(v, x) for v, x in zip(variables, row, strict=True)} for row in u]


def _complete(study) -> list:
    import optuna

    return study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))


def _values(e: DayEnergy, params: Params, objectives: Sequence[str]) -> list[float]:
    return [e.energy_J, params.m_kg * 1e3][: len(objectives)]


def search(study, ev: Evaluator, variables: Sequence[Variable], objectives: Sequence[str], trials: int,
           progress: Callable[[], None] | None = None, seed: int = 0) -> None:
    """Run trials until ``trials`` have completed: the nominal design and a space-filling
    start first (:func:`start_trials` in all), then TPE."""
    if not study.trials:
        nominal = nominal_design(ev.base, variables)
        start = _space_filling(variables, start_trials(len(variables)), seed)
        if all(v.low <= nominal[v.name] <= v.high for v in variables):
            start = [nominal] + start[:-1]
        for design in start:
            study.enqueue_trial(design)
    for _ in range(max(0, trials - len(_complete(study)))):
        done = _complete(study)
        if len(objectives) == 1 and len(done) >= start_trials(len(variables)):
            nxt = proposal([dict(t.params) for t in done], [t.values[0] for t in done], variables)
            if nxt is not None:
                study.enqueue_trial(nxt)
        trial = study.ask()
        design = {v.name: trial.suggest_float(v.name, v.low, v.high, log=v.log) for v in variables}
        e = ev.day(design)
        study.tell(trial, _values(e, build(ev.base, design)[0], objectives))
        if progress is not None:
            progress()


def sensitivities(ev: Evaluator, variables: Sequence[Variable], at: dict[str, float]) -> dict[str, dict[str, float]]:
    """Per variable: dE/dx [J per unit] and the elasticity (x / E) dE/dx by central differences."""
    e0 = ev.day(at).energy_J
    out = {}
    for v in variables:
        def coord(x: float, v=v) -> float:
            return math.log(x) if v.log else x
        span = coord(v.high) - coord(v.low)
        lo = max(coord(v.low), coord(at[v.name]) - SENSITIVITY_STEP * span)
        hi = min(coord(v.high), coord(at[v.name]) + SENSITIVITY_STEP * span)
        xs = [math.exp(c) if v.log else c for c in (lo, hi)]
        e_lo, e_hi = (ev.day({**at, v.name: x}).energy_J for x in xs)
        slope = (e_hi - e_lo) / (xs[1] - xs[0])
        out[v.name] = {"dE_dx_J": slope, "elasticity": slope * at[v.name] / e0 if e0 > 0 else math.nan,
                       "energy_low_J": e_lo, "energy_high_J": e_hi, "x_low": xs[0], "x_high": xs[1]}
    return out


def held_out(ev: Evaluator, nominal: dict[str, float], best: dict[str, float]) -> dict[str, Any]:
    """The best design against the nominal one on held-out subjects: the paired gain and its SE."""
    a, b = ev.day(nominal), ev.day(best)
    diff = b.per_subject_J - a.per_subject_J
    se = float(np.std(diff, ddof=1) / math.sqrt(diff.size)) if diff.size > 1 else math.nan
    gain = float(diff.mean())
    return {"subjects": int(diff.size), "seed": ev.seed, "nominal_J": a.energy_J, "best_J": b.energy_J,
            "gain_J": gain, "gain_se_J": se, "gain_rel": gain / a.energy_J if a.energy_J > 0 else math.nan,
            "holds": bool(gain > 2 * se) if math.isfinite(se) else bool(gain > 0),
            "per_subject_nominal_J": a.per_subject_J.tolist(), "per_subject_best_J": b.per_subject_J.tolist()}


def optimise(mix: Mix, variables: Sequence[Variable], out_dir: str | Path, *, base: Params | None = None,
             trials: int = 40, seed: int = 0, subjects: int = 5, holdout: int = 5, workers: int = 1,
             objectives: Sequence[str] = ("energy",), progress: Callable[[], None] | None = None,
             cluster: str | None = None, mppt: bool = False) -> Outcome:
    """Search ``variables`` for the most energy per day over ``mix`` (see the module doc).

    Args:
        trials: completed trials wanted (a rerun continues up to this many).
        seed: the sampler's seed and the subjects' (held-out subjects use seed + 1000).
        subjects, holdout: subjects of the search and of the held-out check.
        objectives: ("energy",) or ("energy", "mass") for a Pareto front with the weight's mass.
        workers, cluster: local simulation processes, or a Dask scheduler address for the search's runs.
        mppt: the load is the MPPT controller (perturb and observe, from 550 ohm), not a fixed resistance.
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = base or Params.nominal()
    objectives = tuple(objectives)
    if objectives not in (("energy",), ("energy", "mass")):
        raise DesignError(f"objectives must be energy or energy,mass, got {','.join(objectives)}")
    if mppt and any(v.name == "load_ohm" for v in variables):
        raise DesignError("load_ohm cannot be a design variable when the MPPT controller sets the load")
    signature = {"mix": json.dumps([dataclasses.asdict(a) for a in mix.activities], default=str),
                 "variables": [[v.name, v.low, v.high] for v in variables], "subjects": subjects, "seed": seed,
                 "objectives": list(objectives), "base": base.as_dict(), "mppt": mppt}
    study = open_study(out_dir, objectives, seed, len(variables), signature)
    ev = Evaluator(mix, base, subjects, seed, out_dir, workers, cluster, mppt=mppt)
    try:
        search(study, ev, variables, objectives, trials, progress, seed)
        return _conclude(study, ev, mix, variables, objectives, base, out_dir, holdout, workers, t0)
    finally:
        ev.close()


def _conclude(study, ev: Evaluator, mix: Mix, variables: Sequence[Variable], objectives: tuple[str, ...],
              base: Params, out_dir: Path, holdout: int, workers: int, t0: float) -> Outcome:
    done = _complete(study)
    history = [{"trial": t.number, "design": dict(t.params), "values": list(t.values)} for t in done]
    front = sorted(study.best_trials, key=lambda t: -t.values[0])
    best_design = {v.name: float(front[0].params[v.name]) for v in variables}
    nominal = nominal_design(base, variables)
    pareto = [{"trial": t.number, "design": dict(t.params), "energy_J": t.values[0],
               "mass_g": t.values[1] if len(t.values) > 1 else build(base, dict(t.params))[0].m_kg * 1e3}
              for t in front]
    hold = Evaluator(mix, base, holdout, ev.seed + HOLDOUT_SEED_OFFSET, out_dir, workers, held_out=True,
                     mppt=ev.mppt)
    try:
        held = held_out(hold, nominal, best_design)
    finally:
        hold.close()
    sens = sensitivities(ev, variables, best_design)
    bound = {"nominal": ev.day(nominal, kind="bound"), "best": ev.day(best_design, kind="bound")}
    mass = {k: build(base, d)[0].m_kg * 1e3 for k, d in (("nominal", nominal), ("best", best_design))}
    return Outcome(list(variables), objectives, ev.day(nominal), ev.day(best_design), pareto, history, held, sens,
                   bound, mass, ev.n_runs + hold.n_runs, time.perf_counter() - t0)
