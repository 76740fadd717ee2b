"""Local searches of one effect's rough chi^2 in its fit coordinates (see :mod:`.fit`): the
derivative-free local stages, the forward-difference probes, the profile that walks a
two-parameter valley, and the quadratic response surface through evaluated points."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from mgs_mj.diagnose.effects import Effect
from mgs_mj.diagnose.evaluate import Evaluation, Evaluator, model_request, u_bounds

LOCAL_BUDGET = 14
"""Models evaluated at most by each refinement stage."""
JAC_STEP_U = 0.05
"""Forward-difference step of the Jacobian at the optimum, in the fit coordinate (5 % of a
value above its scale): large enough to step over the features' quantisation."""
PROFILE_POINTS = 5
"""Values of the broad parameter a two-parameter fit's profile stage holds (over +-1 grid spacing)."""
PROFILE_BUDGET = 10
"""Models evaluated at most by each of the profile stage's line searches."""
PROFILE_WALKS = 4
"""Profiles walked in turn at most (:func:`walk_valley`)."""


def local_search(ev: Evaluator, effect: Effect, cur: Evaluation, soft: float, size: float, xtol: float,
                 budget: int) -> tuple[Evaluation, list[Evaluation]]:
    """Derivative-free local search at softness ``soft`` from ``cur``: bounded Brent in
    [u - size, u + size] for one parameter, Nelder-Mead with an initial simplex of ``size``
    for two. Returns the best point seen and the points evaluated."""
    lo, hi = u_bounds(effect, ev.base)
    seen = [cur]

    def f(u) -> float:
        x = ev.one(*model_request(effect, ev.base, np.clip(np.atleast_1d(u), lo, hi)))
        seen.append(x)
        return x.total(soft=soft)[0]

    u0 = np.array(cur.u)
    if u0.size == 1:
        a, b = max(lo[0], u0[0] - size), min(hi[0], u0[0] + size)
        if b - a > xtol:
            minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": xtol, "maxiter": budget})
    else:
        simplex = np.array([u0, u0 + [size, 0.0], u0 + [0.0, size]])
        for j in range(1, 3):  # step inwards at an upper bound
            over = simplex[j] > hi
            simplex[j][over] = u0[over] - size
        minimize(f, u0, method="Nelder-Mead", bounds=list(zip(lo, hi, strict=True)),
                 options={"initial_simplex": simplex, "xatol": xtol, "fatol": 0.05 * soft, "maxfev": budget})
    return min(seen, key=lambda x: x.total(soft=soft)[0]), seen[1:]


def fd_probes(ev: Evaluator, effect: Effect, at: Evaluation) -> list[Evaluation]:
    """Forward-difference probes around ``at`` (stepping down at an upper bound)."""
    _, hi = u_bounds(effect, ev.base)
    reqs = []
    for j in range(len(effect.params)):
        u = np.array(at.u)
        u[j] += JAC_STEP_U if u[j] + JAC_STEP_U <= hi[j] else -JAC_STEP_U
        reqs.append(model_request(effect, ev.base, u))
    return ev.evaluate(reqs)


def profile(ev: Evaluator, effect: Effect, cur: Evaluation, spacing: float, probes: Sequence[Evaluation],
            searched: Sequence[tuple[int, float]] = (), narrow: int | None = None
            ) -> tuple[Evaluation, list[Evaluation], list[tuple[int, float]]]:
    """The profile stage of a two-parameter fit: chi^2 minimised over the narrow parameter (index
    ``narrow``, or by default the one whose grid spacing moves the residuals more, by the forward
    differences ``probes`` at ``cur``, :func:`fd_probes`) by a
    bounded line search over +-1/2 grid spacing, at PROFILE_POINTS values of the broad one over
    +-1 grid spacing. A line an earlier profile of the walk searched, ``searched`` (its narrow
    parameter's index and the broad one's value), is not searched again: the walk moves by whole
    held steps, so a profile after a move repeats three or four of the last one's five lines, and
    a repeat, bracketed around another narrow value, never gave a profile its best point on the
    development seeds' paper's stories (a one-off count on 4711 full size and leave-one-out, 9494
    and 7979 short: of 15 repeated lines 10 ended worse than the line's first search, by 3.6-53,
    and 5 better, by 1.2-46, none below the profile's best). Returns the best point seen,
    the points evaluated and the lines searched (``searched`` with this profile's added).

    Two correlated parameters (dry friction T_c against viscous b_m on the weight) make a long
    narrow valley: the local searches stop where they meet it, on a rough floor far along it
    from the minimum (the paper's story of seed 1: chi^2 67.6 at T_c 4 % and b_m 70 % off, where
    the truth's is 1.0); a profile walks the valley's length."""
    u0 = np.array(cur.u)
    narrow = narrow_param(ev, cur, probes) if narrow is None else narrow
    lo, hi = u_bounds(effect, ev.base)
    held = np.unique(np.clip(u0[1 - narrow] + np.linspace(-spacing, spacing, PROFILE_POINTS), lo[1 - narrow],
                             hi[1 - narrow]))
    fresh = [float(v) for v in held
             if not any(j == narrow and abs(v - w) <= 1e-6 * spacing for j, w in searched)]
    seen = profile_lines(ev, effect, u0, narrow, spacing / 2, fresh) if fresh else []
    return min([cur, *seen], key=lambda x: x.total()[0]), seen, [*searched, *((narrow, v) for v in fresh)]


def narrow_param(ev: Evaluator, cur: Evaluation, probes: Sequence[Evaluation]) -> int:
    """The index of the parameter whose unit step (fit coordinates) moves the residuals at ``cur``
    more, by the forward differences ``probes`` (:func:`fd_probes`)."""
    _, gi = cur.total()
    r0 = cur.vector(ev.rows, gi)
    moves = [np.linalg.norm(p.vector(ev.rows, gi) - r0) / abs(p.u[j] - cur.u[j]) for j, p in enumerate(probes)]
    return int(np.argmax(moves))


def profile_lines(ev: Evaluator, effect: Effect, u0: np.ndarray, narrow: int, half: float,
                  held: Sequence[float]) -> list[Evaluation]:
    """A two-parameter effect's chi^2 minimised over parameter ``narrow`` by a bounded line search
    over ``u0[narrow]`` +- ``half`` (fit coordinates; to 4 % of ``half``, PROFILE_BUDGET models)
    at each value in ``held`` of the other parameter, the lines side by side: every point evaluated."""
    lo, hi = u_bounds(effect, ev.base)
    broad = 1 - narrow
    a, b = max(lo[narrow], u0[narrow] - half), min(hi[narrow], u0[narrow] + half)

    def line(v: float) -> list[Evaluation]:
        pts: list[Evaluation] = []

        def f(x: float) -> float:
            u = np.empty(2)
            u[broad], u[narrow] = v, x
            pts.append(ev.one(*model_request(effect, ev.base, np.clip(u, lo, hi))))
            return pts[-1].total()[0]

        minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": 0.04 * half, "maxiter": PROFILE_BUDGET})
        return pts

    return [x for pts in ev.concurrently(line, list(held)) for x in pts]


def walk_valley(ev: Evaluator, effect: Effect, cur: Evaluation, spacing: float,
                probes: Sequence[Evaluation]) -> tuple[Evaluation, list[Evaluation], list[Evaluation], int]:
    """Profiles (:func:`profile`) walked in turn along a two-parameter valley: each starts at the
    last one's best point, as long as that fits better by more than 1 (at most PROFILE_WALKS).
    One profile reaches +-1 grid spacing of the broad parameter; on seed 9494's paper's story
    the fit stopped at chi^2 141.2 with T_c 49 % and b_m 217 % off, where the truth's is 1.3.

    When a profile gains nothing, the other parameter is tried as the narrow one (once per walk):
    off the valley's floor the forward differences can pick the wrong one, where the capped
    residuals are flat in the narrow parameter (the paper's story of seed 1 at a 1e-3 s model
    step, a one-off of the code before: b_m narrow, chi^2 117.8 with T_c 39 % off; with T_c
    narrow the walk goes on to 3.6 with T_c 0.0 % off, ``python experiments/valley_check.py``).

    Returns (the best point, the points of the profiles it moved through, the forward
    differences at the best point, how many points were evaluated)."""
    seen: list[Evaluation] = []
    searched: list[tuple[int, float]] = []
    n, moves, narrow, other = 0, 0, None, False
    while moves < PROFILE_WALKS:
        narrow = narrow_param(ev, cur, probes) if narrow is None else narrow
        alt, pts, searched = profile(ev, effect, cur, spacing, probes, searched, narrow)
        n += len(pts)
        if alt.total()[0] < cur.total()[0] - 1.0:
            cur, probes, narrow, moves = alt, fd_probes(ev, effect, alt), None, moves + 1
            seen += pts
            n += len(probes)
        elif not other:  # the forward differences' narrow parameter may be the wrong one
            narrow, other = 1 - narrow, True
        else:
            break
    return cur, seen, list(probes), n


def response_surface(points: Sequence[Evaluation], centre: np.ndarray,
                     radius: float) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Least-squares quadratic chi^2 ~ c + g du + du^T A du through the points within ``radius``
    (fit coordinates, max norm) of ``centre``: (A, vertex, rms residual), or None when there are
    too few points or A is not positive definite."""
    k = centre.size
    U, F = [], []
    for x in points:
        u = np.array(x.u)
        if u.size == k and np.max(np.abs(u - centre)) <= radius and not any(np.allclose(u, v) for v in U):
            U.append(u)
            F.append(x.total()[0])
    n_coef = 1 + k + k * (k + 1) // 2
    if len(U) < n_coef + 2:
        return None
    d = np.array(U) - centre
    cols = [np.ones(len(d))] + [d[:, j] for j in range(k)]
    pairs = [(i, j) for i in range(k) for j in range(i, k)]
    cols += [d[:, i] * d[:, j] for i, j in pairs]
    X = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(X, np.array(F), rcond=None)
    A = np.zeros((k, k))
    for (i, j), c in zip(pairs, coef[1 + k:], strict=True):
        A[i, j] += c if i == j else c / 2
        A[j, i] += 0 if i == j else c / 2
    if np.any(np.linalg.eigvalsh(A) <= 0):
        return None
    g = coef[1:1 + k]
    vertex = centre - 0.5 * np.linalg.solve(A, g)
    rms = float(np.sqrt(np.mean((X @ coef - np.array(F)) ** 2)))
    return A, vertex, rms
