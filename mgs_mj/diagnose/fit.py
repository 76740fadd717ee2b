"""Rank, fit and select candidate effects against a set of measured recordings.

Everything works on the vector of capped normalised residuals of
:func:`.compare.z_by_gain` (every recording's features against its simulation),
profiled over the voltage-gain nuisance. The features respond to the parameters
in small jumps (pulse counts, the weight's state at each release), so chi^2 is a
rough, narrow-valleyed function of the parameters; the search is therefore coarse
to fine and derivative-free, on a chi^2 whose floors are first widened
(``soft``: every sigma multiplied) so that its basin is wide and smooth.

* :class:`Evaluator` simulates models on every recording (cached, optionally on a
  process pool).
* :func:`screen` evaluates every catalogue effect on a coarse grid over its bounds
  and ranks the effects by the best
  widened-floor chi^2 their grid reaches: how well their signature can explain the
  mismatch at all. A probe at a typical size gives each effect's measured signature.
* :func:`fit_effect` refines the leading effects from their best grid point with
  derivative-free local searches (bounded Brent for one
  parameter, Nelder-Mead for two), the floors narrowed stage by stage to the true
  ones, then a regular design around their best point and the quadratic response
  surface through it (the valley's floor rather than the plateau the searches met);
  a two-parameter fit then walks its valley (:func:`.local.walk_valley`: profiles, line
  searches of the narrow parameter at several values of the broad one, in turn while each
  fits better);
  the standard errors come from the Gauss-Newton curvature, the surface and the
  spread of the points that fit about as well.
* :func:`cross_validate` scores each recording held out: the effect is refitted on
  the others (a Gauss-Newton step from the optimum using only their residuals,
  with a weak prior towards the baseline, so a recording that alone carries the
  effect cannot confirm itself) and the held-out recording is simulated at the
  refit and compared with the baseline: the held-out gain.
* :func:`select` names the effect (penalised likelihood: chi^2 + the plausibility prior
  of the paper's measured quantities + a BIC complexity term; held-out gain and a
  detection threshold tied to the noise floor) or says none.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence

import numpy as np

from mgs_mj.diagnose.compare import (
    GAIN_GRID,
    cap,
)
from mgs_mj.diagnose.effects import Effect
from mgs_mj.diagnose.evaluate import (
    Evaluation,
    Evaluator,
    effect_values,
    grid_spacing,
    model_request,
    screening_points,
    stage,
    u_base,
    u_bounds,
)
from mgs_mj.diagnose.local import LOCAL_BUDGET, fd_probes, local_search, response_surface, walk_valley
from mgs_mj.diagnose.priors import implausibility, prior_penalty
from mgs_mj.diagnose.prune import Score, evaluate_pruned
from mgs_mj.params import Params

N_FIT = 3
"""Effects refined after screening (the best by their grid)."""
DETECT_MIN_DCHI2 = 25.0
"""Least chi^2 drop an effect must bring (a 5-sigma improvement) to be detected."""
HOLDOUT_MIN_GAIN = 9.0
"""Least held-out chi^2 gain (summed over leave-one-recording-out folds) to be confirmed."""
AMBIGUOUS_DCHI2 = 2.0
"""A confirmed runner-up within this penalised chi^2 (-2 ln of the penalised likelihood) of the
winner is reported as a rival: odds of less than e : 1 between them."""
SOFT_SCREEN = 10.0
"""Floors widened this much to rank the screening grid (a wide, smooth basin)."""
SOFT_STAGES = (3.0, 1.0)
"""Floor widening of the refinement stages, the true floors last."""
STAGE_SIZE = (1.0, 0.25)
"""Search size of each stage, in grid spacings (the first reaches the neighbouring grid points)."""
DESIGN_SIZE = 0.5
"""Half-width of the design around the local searches' best, in grid spacings."""
DESIGN_POINTS = {1: 7, 2: 5}
"""Design points per axis by number of parameters (7 for one, a 5 x 5 grid for two)."""
PRIOR_WEIGHT = 1.0
"""Weak prior towards the baseline in the held-out refits [chi^2 per unit of fit coordinate^2]."""


# ------------------------------------------------------------------------ screening


@dataclasses.dataclass
class Screen:
    """The screening of one effect.

    Attributes:
        effect: the effect.
        u: fit coordinates of its best grid point (the baseline's if none is better).
        values: the parameter values there.
        chi2_soft: chi^2 with the floors widened SOFT_SCREEN-fold at that point (ranking score).
        chi2: chi^2 at the true floors there.
        signature: mean |residual change| per feature kind that a probe of typical size of
            the first parameter makes ({kind: mean |dz|}): the effect's measured signature.
        rank: the ranking score when :func:`screen` was given one (None: ``chi2_soft`` ranks).
        pruned: grid points not simulated on every recording, since they could not lead
            (:mod:`.prune`; the best point is then the best of the others).
    """

    effect: Effect
    u: np.ndarray
    values: dict[str, float]
    chi2_soft: float
    chi2: float
    signature: dict[str, float]
    rank: float | None = None
    pruned: int = 0


def soft_score(x: Evaluation, rows: Sequence[int]) -> float:
    """The screen's default ranking score: chi^2 over ``rows`` with the floors widened SOFT_SCREEN-fold."""
    return x.total(rows, soft=SOFT_SCREEN)[0]


def screen(effects: Sequence[Effect], ev: Evaluator, score: Score | None = None,
           keep: int | None = None) -> list[Screen]:
    """Evaluate every effect on its coarse grid (and a typical-size probe); best first: by the
    chi^2 with floors widened SOFT_SCREEN-fold, or by ``score`` (of an evaluation over some
    recordings, :data:`.prune.Score`) when given (each effect's best point too). With ``keep``
    only the first ``keep`` are exact (:func:`.prune.evaluate_pruned`): the ones that will be fitted."""
    rank = score or soft_score
    base, rows = ev.base, ev.rows
    requests, owners = [], []
    for e in effects:
        for j, u in enumerate(screening_points(e, base)):
            requests.append(model_request(e, base, u))
            owners.append((e.id, j == 0))
    b0 = ev.base_eval
    evals = evaluate_pruned(ev, requests, [o for o, _ in owners], [p for _, p in owners], rank, keep,
                            rank(b0, rows))
    _, gi = b0.total()
    r0 = b0.vector(rows, gi)
    names = [k for i in rows for k in ev.keys[i]]
    out = []
    for e in effects:
        mine = [(x, is_probe) for x, (eid, is_probe) in zip(evals, owners, strict=True) if eid == e.id]
        pts = [b0.at(e.baseline_values(base), u_base(e, base))] + [x for x, _ in mine if x is not None]
        best = min(pts, key=lambda x: rank(x, rows))
        probe = next(x for x, p in mine if p)
        kinds: dict[str, list[float]] = {}
        for name, d in zip(names, probe.vector(rows, gi) - r0, strict=True):
            kinds.setdefault(name.split("/")[0], []).append(abs(d))
        out.append(Screen(e, np.array(best.u), dict(best.values), soft_score(best, rows), best.total()[0],
                          {k: float(np.mean(v)) for k, v in kinds.items()},
                          None if score is None else score(best, rows), sum(x is None for x, _ in mine)))
    return sorted(out, key=lambda s: s.chi2_soft if s.rank is None else s.rank)


# ------------------------------------------------------------------------ fitting


@dataclasses.dataclass
class Fit:
    """A fitted effect.

    Attributes:
        effect: the effect.
        best: the best evaluation.
        chi2: its chi^2 (minimised over the gain); gain: that gain.
        stderr: standard error of each parameter (nan where the Jacobian is degenerate).
        jacobian: d residuals / d u at the optimum (all recordings, at ``gain``).
        n_evaluations: models evaluated for this fit.
        held_out_gain: summed held-out chi^2 gain over the leave-one-out folds.
        folds: per held-out recording: its index, the refit values, its held-out gain.
        prior: its plausibility penalty, -2 ln prior relative to the baseline (see :mod:`.priors`).
        implausible: plain words for the measured quantities it moves by 2 sigma or more ("" if none).
        roughness: chi^2's roughness around the optimum (:func:`_stderr`'s R).
    """

    effect: Effect
    best: Evaluation
    chi2: float
    gain: float
    stderr: dict[str, float]
    jacobian: np.ndarray
    n_evaluations: int
    held_out_gain: float = math.nan
    folds: list[dict] = dataclasses.field(default_factory=list)
    prior: float = 0.0
    implausible: str = ""
    roughness: float = 0.0

    @property
    def k(self) -> int:
        """Number of fitted parameters."""
        return len(self.effect.params)


def _refine(effect: Effect, ev: Evaluator, start: Screen) -> tuple[Evaluation, list[Evaluation], int]:
    """The local searches from ``start``, then the design and its response surface (see
    :func:`fit_effect`): (the estimate, every point evaluated, how many were simulated)."""
    base = ev.base
    lo, hi = u_bounds(effect, base)
    zero = ev.base_eval.at(effect.baseline_values(base), u_base(effect, base))
    first = zero if np.allclose(start.u, zero.u) else ev.one(*model_request(effect, base, start.u))
    cur = min((zero, first), key=lambda x: x.total(soft=SOFT_STAGES[0])[0])
    n_eval = int(first is not zero)
    spacing = grid_spacing(effect, base)
    seen: list[Evaluation] = [cur]
    for soft, size in zip(SOFT_STAGES, STAGE_SIZE, strict=True):
        cur, pts = local_search(ev, effect, cur, soft, size * spacing, 0.1 * size * spacing, LOCAL_BUDGET)
        seen += pts
        n_eval += len(pts)
    # a regular design around the best point: chi^2 is plateau-like (a narrow minimum in a
    # broad valley, measured: 4 at the truth, 40-120 within +-5 %), so the local searches stop
    # on whichever plateau they meet; the quadratic through the design finds the valley's floor.
    radius = DESIGN_SIZE * spacing
    centre = np.array(cur.u)
    axis = np.linspace(-radius, radius, DESIGN_POINTS[len(effect.params)])
    design = [np.clip(centre + np.array(d), lo, hi) for d in itertools.product(axis, repeat=len(effect.params))]
    pts = ev.evaluate([model_request(effect, base, u) for u in design if not np.allclose(u, centre)])
    seen += pts
    n_eval += len(pts)
    cur = min([cur, *pts], key=lambda x: x.total()[0])
    surface = response_surface(seen, centre, radius)
    if surface is not None:
        _, vertex, rms = surface
        if np.all(np.abs(vertex - centre) <= radius) and np.all((vertex >= lo) & (vertex <= hi)):
            at_vertex = ev.one(*model_request(effect, base, vertex))
            n_eval += 1
            seen.append(at_vertex)
            if at_vertex.total()[0] <= cur.total()[0] + 1.0 + rms:
                cur = at_vertex
    return (cur if cur.total()[0] < zero.total()[0] else zero), seen, n_eval


def fit_effect(effect: Effect, ev: Evaluator, start: Screen) -> Fit:
    """Refine ``effect`` from its screening point (see the module doc).

    After the local searches, a regular design (:data:`DESIGN_POINTS` per axis over
    +-:data:`DESIGN_SIZE` grid spacings) is evaluated around their best point and a
    quadratic response surface is fitted by least squares to every point within the
    design (it averages over chi^2's roughness); its vertex, when it lies inside the
    design and fits about as well as the best point, is the estimate (the smoothed
    minimum rather than the luckiest rough one). A two-parameter fit then walks its
    valley (:func:`.local.walk_valley`: profiles in turn, each moving to its best point when that
    fits better by more than 1; the error bars then come from the points around it)."""
    with stage("local searches and design"):
        best, seen, n_eval = _refine(effect, ev, start)
    probes = fd_probes(ev, effect, best)
    if len(effect.params) == 2:
        with stage("valley walk"):
            best, pts, probes, n_walk = walk_valley(ev, effect, best, grid_spacing(effect, ev.base), probes)
        seen, n_eval = seen + pts, n_eval + n_walk
    return fit_at(effect, ev, best, seen, probes, n_eval)


def fit_at(effect: Effect, ev: Evaluator, best: Evaluation, seen: Sequence[Evaluation],
           probes: Sequence[Evaluation], n_eval: int) -> Fit:
    """The fit whose estimate is ``best``: its Jacobian from the forward differences ``probes``
    (:func:`.local.fd_probes`), its standard errors from them and the points ``seen`` around it
    (``n_eval`` models evaluated before the probes), its prior penalty."""
    base = ev.base
    chi2, gi = best.total()
    r0 = best.vector(ev.rows, gi)
    J = np.column_stack([(p.vector(ev.rows, gi) - r0) / (p.u[j] - best.u[j]) for j, p in enumerate(probes)])
    fit = Fit(effect, best, chi2, float(GAIN_GRID[gi]), {}, J, n_eval + len(probes),
              prior=prior_penalty(best.model.params, base), implausible=implausibility(best.model.params, base))
    fit.stderr, fit.roughness = _stderr(fit, base, sum(len(k) for k in ev.keys), [*seen, *probes],
                                        DESIGN_SIZE * grid_spacing(effect, base))
    return fit


def fitted(start: Screen, ev: Evaluator) -> Fit:
    """``start``'s effect fitted (:func:`fit_effect`) and cross-validated (:func:`cross_validate`)."""
    fit = fit_effect(start.effect, ev, start)
    with stage("cross-validation"):
        cross_validate(fit, ev)
    return fit


def _stderr(fit: Fit, base: Params, n: int, seen: Sequence[Evaluation],
            radius: float) -> tuple[dict[str, float], float]:
    """(standard errors, chi^2's roughness R around the optimum): the errors the largest of
    three estimates, inflated by sqrt(chi^2 / (n - k)) when that exceeds 1:

    * the Gauss-Newton curvature J^T J at the optimum (delta chi^2 = 1);
    * the response surface A through the evaluated points (see :func:`response_surface`):
      the 1-sigma region is where it rises by 1 + its rms roughness, cov = (1 + rms) A^-1;
    * the acceptance region: half the spread of the evaluated points within ``radius``
      whose chi^2 is within 1 + R of the best, R the roughness (the response surface's rms,
      or the median chi^2 step between the points when it cannot be fitted).

    Chi^2 is a rough function of the parameters (see the module doc), so the local
    curvature alone would understate the uncertainty.
    """
    k = fit.k
    u0 = np.array(fit.best.u)
    inflate = max(1.0, fit.chi2 / max(n - k, 1))
    var = np.zeros(k)
    A = fit.jacobian.T @ fit.jacobian
    if A.shape == (k, k) and np.all(np.isfinite(A)) and np.linalg.matrix_rank(A) == k:
        var = np.maximum(var, np.diag(np.linalg.inv(A)))
    surface = response_surface(seen, u0, radius)
    near = [x for x in seen if len(x.u) == k and np.max(np.abs(np.array(x.u) - u0)) <= radius]
    if surface is not None:
        var = np.maximum(var, np.diag(np.linalg.inv(surface[0])) * (1.0 + surface[2]))
        rough = surface[2]
    else:
        chi = np.sort([x.total()[0] for x in near])
        rough = float(np.median(np.diff(chi))) if chi.size > 2 else 0.0
    ok = np.array([x.u for x in near if x.total()[0] <= fit.chi2 + 1.0 + rough] + [list(u0)])
    var = np.maximum(var, ((ok.max(axis=0) - ok.min(axis=0)) / 2.0) ** 2)
    return {p.name: float(math.sqrt(var[j] * inflate) * p.dvalue_du(fit.best.u[j], base))
            for j, p in enumerate(fit.effect.params)}, float(rough)


def cross_validate(fit: Fit, ev: Evaluator) -> None:
    """Leave-one-recording-out held-out gain (see the module doc); sets fit.held_out_gain, fit.folds."""
    rows, base, b0 = ev.rows, ev.base, ev.base_eval
    n = len(rows)
    fit.folds = []
    if n < 2:
        fit.held_out_gain = math.nan
        return
    lo, hi = u_bounds(fit.effect, base)
    u_star, u_0 = np.array(fit.best.u), u_base(fit.effect, base)
    offsets = np.cumsum([0] + [len(ev.keys[i]) for i in rows])
    folds = []
    for h in rows:
        train = [i for i in rows if i != h]
        _, gi = fit.best.total(train)
        r_t = fit.best.vector(train, gi)
        mask = np.ones(offsets[-1], bool)
        mask[offsets[h]:offsets[h + 1]] = False
        J_t = fit.jacobian[mask]
        A = J_t.T @ J_t + PRIOR_WEIGHT * np.eye(fit.k)
        delta = -np.linalg.solve(A, J_t.T @ r_t + PRIOR_WEIGHT * (u_star - u_0))
        values = effect_values(fit.effect, base, np.clip(u_star + delta, lo, hi))
        folds.append((h, train, gi, values))
    held = ev.held_out([(fit.effect.model(base, values), h) for h, _, _, values in folds])
    total = 0.0
    for (h, train, gi, values), z in zip(folds, held, strict=True):
        z_h = cap(z[gi])
        _, gb = b0.total(train)
        gain_h = float(np.sum(b0.capped(h)[gb] ** 2) - np.sum(z_h**2))
        total += gain_h
        fit.folds.append({"held_out": ev.measured[h].spec.name, "values": values, "gain": gain_h})
    fit.held_out_gain = total


# ------------------------------------------------------------------------ selection


@dataclasses.dataclass
class Selection:
    """The verdict.

    Attributes:
        winner: the selected fit, or None ("no missing physics detected").
        ranked: every fitted effect, best (lowest penalised chi^2) first.
        reasons: why each fitted effect was not selected ({effect id: reason}).
        rivals: confirmed effects whose penalised chi^2 is within AMBIGUOUS_DCHI2 of the
            winner's: the data hardly tell them apart.
        confirmed: ids of every fitted effect that was detected and confirmed, best first.
    """

    winner: Fit | None
    ranked: list[Fit]
    reasons: dict[str, str]
    rivals: list[Fit] = dataclasses.field(default_factory=list)
    confirmed: list[str] = dataclasses.field(default_factory=list)


def noise_floor(n: int) -> float:
    """The largest chi^2 of n features that is within the noise floor: n + 3 sqrt(2n) (3 sigma)."""
    return n + 3.0 * math.sqrt(2.0 * n)


def within_floor(chi2: float, prior: float, n: int) -> bool:
    """Whether an explanation leaving ``chi2`` with prior penalty ``prior`` over n features fits
    within the noise floor, the paper's measurements counted as data (docs/diagnosis.md)."""
    return chi2 + prior <= noise_floor(n)


def penalised(fit: Fit, n: int) -> float:
    """The penalised -2 ln likelihood: chi^2 + the plausibility prior's penalty (:mod:`.priors`)
    + the complexity term k ln n (BIC); docs/diagnosis.md."""
    return fit.chi2 + fit.prior + fit.k * math.log(max(n, 2))


def _lost_to(x: Fit, winner: Fit, n: int) -> str:
    """Why ``x`` lost to ``winner`` on the penalised score, naming an implausible change it needs."""
    why = f"fits worse than {winner.effect.id}: penalised chi2 {penalised(x, n):.1f} vs {penalised(winner, n):.1f}"
    if x.implausible and x.prior > winner.prior:
        why += (f"; its chi2 {x.chi2:.1f} (vs {winner.chi2:.1f}) needs an implausible change: {x.implausible} "
                f"(prior penalty {x.prior:.1f})")
    return why


def select(fits: Sequence[Fit], chi2_base: float, n: int) -> Selection:
    """The effect that explains the mismatch beyond the noise floor, or none.

    An effect is detected when its chi^2 drop exceeds DETECT_MIN_DCHI2 plus its
    complexity term k ln n (the data's evidence alone: a prior does not make data fit),
    and confirmed when its held-out gain reaches HOLDOUT_MIN_GAIN; among those, the
    lowest penalised chi^2 (with the plausibility prior) wins; confirmed ones within
    AMBIGUOUS_DCHI2 of it are its rivals.
    """
    ranked = sorted(fits, key=lambda x: penalised(x, n))
    reasons, winner, rivals, confirmed = {}, None, [], []
    for x in ranked:
        drop = chi2_base - x.chi2
        need = DETECT_MIN_DCHI2 + x.k * math.log(max(n, 2))
        if drop < need:
            reasons[x.effect.id] = f"explains too little: chi2 drop {drop:.1f} below the detection threshold {need:.1f}"
        elif not (x.held_out_gain >= HOLDOUT_MIN_GAIN):
            reasons[x.effect.id] = (f"not confirmed on held-out recordings: held-out gain "
                                    f"{x.held_out_gain:.1f} < {HOLDOUT_MIN_GAIN:g}")
        elif winner is None:
            winner = x
            confirmed.append(x.effect.id)
        else:
            confirmed.append(x.effect.id)
            reasons[x.effect.id] = _lost_to(x, winner, n)
            if penalised(x, n) - penalised(winner, n) < AMBIGUOUS_DCHI2:
                rivals.append(x)
                reasons[x.effect.id] += " (nearly as good: the data hardly tell them apart)"
    return Selection(winner, ranked, reasons, rivals, confirmed)
