"""Detection limits: for each candidate effect, the smallest size these recordings would
have revealed ("this data rules out a coil inductance above 0.03 H").

An effect of size s (its first parameter moved by s from the baseline, the others kept)
changes the capped residuals by dr(s) = r(s) - r(baseline) at the baseline's gain; on
data the baseline fits, that would raise chi^2 by D(s) = |dr(s)|^2, the signal the
verdict's detection threshold is applied to (DETECT_MIN_DCHI2 + ln n for one parameter).
The limit is the s where D(s) reaches the threshold, found by a secant on a power law
D ~ s^a in log-log from the points of the effect's axis the screening simulated already
(its probe and grid, cached; from the probe's size when nothing was screened), a few
evaluations per direction, every direction of every effect batched per round (so a
process pool runs them in parallel). Parameters with a nonzero baseline are searched both
ways (above and below); a term the baseline lacks only above.

D is a sum over the recordings, so its value on some of them is a lower bound: a size is
simulated one recording at a time (those where the effect showed most first) and stops as soon
as that bound passes the threshold: such a size is above the limit. The screening's points that
the pruned screen (:mod:`.prune`) left partial seed the search the same way. At the end, the one
point each limit is interpolated through from above, when it is such a bound, is simulated on
every recording (:func:`_complete_brackets`), so the limit comes from exact signals. On seed
3297's leave-one-out case 3 (5 recordings; one-off counts by calling stage) the limits took
187 of the diagnosis's 914 runs, against 364 of 1091 when every size was simulated on every
recording and only complete points seeded them (111 of 838 without the completion).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mgs_mj.diagnose.effects import Effect
from mgs_mj.diagnose.evaluate import Evaluation, Evaluator, model_request, screening_points, u_base

LIMIT_ROUNDS = 3
"""Evaluations per direction at most after the probe."""
LIMIT_RTOL = 0.3
"""A size whose signal D is within this relative distance of the threshold is the limit."""
EXPONENT_RANGE = (0.5, 4.0)
"""Power-law exponent of D(s) assumed between two points is clipped to this range (2 at first)."""


@dataclasses.dataclass
class _Direction:
    effect: Effect
    sign: int
    s_max: float
    points: list[tuple[float, float]] = dataclasses.field(default_factory=list)
    done: bool = False
    bounded: set[float] = dataclasses.field(default_factory=set)
    """Sizes of ``points`` whose signal is a lower bound: simulated on some recordings only, above
    the threshold there already (so above it on all; a limit drawn through it errs on the large side)."""
    order: list[int] = dataclasses.field(default_factory=list)
    """The recordings in the order a new size is simulated on them (:func:`_order`)."""

    @property
    def param(self):
        return self.effect.params[0]

    def next_size(self, threshold: float) -> float | None:
        """The next size to evaluate, or None when the limit is found (or out of bounds)."""
        s, d = self.points[-1]
        if abs(d / threshold - 1.0) <= LIMIT_RTOL or (d < threshold and s >= self.s_max):
            return None
        below = [p for p in self.points if p[1] < threshold and p[1] > 0]
        above = [p for p in self.points if p[1] >= threshold]
        a = 2.0
        if below and above:  # bracketed: the power law through the two closest
            (s1, d1), (s2, d2) = max(below), min(above)
            a = math.log(d2 / d1) / math.log(s2 / s1) if s2 != s1 and d2 != d1 else 2.0
            s, d = s2, d2
        a = min(max(a, EXPONENT_RANGE[0]), EXPONENT_RANGE[1])
        step = 4.0 if d <= 0 else (threshold / d) ** (1.0 / a)
        return min(self.s_max, s * step)

    def limit(self, threshold: float) -> float | None:
        """The size at which D reaches the threshold (log-log interpolation when bracketed)."""
        above = [p for p in self.points if p[1] >= threshold]
        if not above:  # a size just short of the threshold, within LIMIT_RTOL, is the limit too
            near = [p for p in self.points if abs(p[1] / threshold - 1.0) <= LIMIT_RTOL]
            return max(near, key=lambda p: p[1])[0] if near else None
        s2, d2 = min(above)
        below = [p for p in self.points if 0 < p[1] < threshold and p[0] < s2]
        if not below:
            return s2 * (threshold / d2) ** 0.5 if d2 > threshold * (1 + LIMIT_RTOL) else s2
        s1, d1 = max(below)
        a = math.log(d2 / d1) / math.log(s2 / s1)
        return s1 * (threshold / d1) ** (1.0 / a) if a > 0 else s2


def _directions(effects: Sequence[Effect], ev: Evaluator) -> list[_Direction]:
    out = []
    for e in effects:
        p = e.params[0]
        b = p.baseline(ev.base)
        lo, hi = p.bounds(ev.base)
        for sign, room in ((1, hi - b), (-1, b - lo)):
            if room > 0 and (sign > 0 or b != 0):
                out.append(_Direction(e, sign, room))
    return out


def _request(d: _Direction, ev: Evaluator, size: float):
    """The model of ``d``'s effect at ``size``, through the fit coordinate (as the screen does,
    so the screening probe is a cache hit)."""
    p, base = d.param, ev.base
    u = u_base(d.effect, base)
    u[0] = p.to_u(p.baseline(base) + d.sign * size, base)
    return model_request(d.effect, base, u)


def _signals(x: Evaluation, base: Sequence[np.ndarray], gi: int) -> tuple[float, dict[int, float]]:
    """The signal D of ``x`` over the recordings it was simulated on, and each one's share of it
    ({recording index: |dr|^2}; ``base``: the baseline's capped residuals at gain index ``gi`` per
    recording)."""
    shares = {i: float(np.sum((x.capped(i)[gi] - base[i]) ** 2)) for i, z in enumerate(x.z) if z is not None}
    return sum(shares.values()), shares


def _order(shares: dict[int, float]) -> list[int]:
    """The recordings by their share of a complete point's signal, largest first: the order a new
    size is simulated in, so that its lower bound passes the threshold soonest."""
    return sorted(shares, key=lambda i: -shares[i])


def _cached_points(d: _Direction, ev: Evaluator, base: Sequence[np.ndarray], gi: int, threshold: float) -> None:
    """Put on ``d`` the points of its axis (its other parameters at the baseline) that are
    simulated already, the screening probe and grid points: those simulated on every recording,
    and those simulated on some whose signal there is above ``threshold`` already (a lower bound of
    their signal, :attr:`_Direction.bounded`); set ``d.order`` from the complete one of largest signal."""
    e, base_p = d.effect, ev.base
    u0 = u_base(e, base_p)
    p, b = d.param, d.param.baseline(base_p)
    best = -1.0
    for u in screening_points(e, base_p):
        size = d.sign * (p.from_u(u[0], base_p) - b)
        x = ev.cached(model_request(e, base_p, u)) if size > 0 and np.allclose(u[1:], u0[1:]) else None
        if x is None:
            continue
        signal, shares = _signals(x, base, gi)
        whole = len(shares) == len(ev.rows)
        if whole or signal >= threshold:
            d.points.append((size, signal))
        if not whole and signal >= threshold:
            d.bounded.add(size)
        if whole and signal > best:
            best, d.order = signal, _order(shares)


def _seed(d: _Direction, threshold: float) -> float | None:
    """Order ``d``'s cached points so that the one whose signal is nearest the threshold (in log)
    is last (:meth:`_Direction.next_size` judges by the last); the next size to evaluate, or None."""
    d.points.sort(key=lambda q: -abs(math.log(max(q[1], 1e-300) / threshold)))
    return d.next_size(threshold)


def limit_search(effects: Sequence[Effect], ev: Evaluator, threshold: float) -> Callable[[], list[dict[str, Any]]]:
    """The detection-limit search started: for each effect and direction, the smallest change of
    its first parameter whose chi^2 signal reaches ``threshold`` (see the module doc). Each
    direction whose axis is simulated already (the screening probe and grid) is seeded from
    those points now; the returned function runs the remaining rounds (it may run beside other
    searches on ``ev``) and returns the limits as JSON-ready dicts.

    A new size is simulated one recording at a time, in the order of :attr:`_Direction.order`,
    until its signal there passes the threshold (a lower bound: the size is above the limit) or
    every recording is simulated; all directions' runs of a round go to the pool together."""
    dirs = _directions(effects, ev)
    _, gi = ev.base_eval.total()
    base = [ev.base_eval.capped(i)[gi] for i in ev.rows]
    sizes, left, depth = {}, {}, {}
    for d in dirs:
        d.order = list(ev.rows)
        _cached_points(d, ev, base, gi, threshold)
        probe = min(d.s_max, abs(d.param.probe(ev.base) - d.param.baseline(ev.base)))
        nxt = _seed(d, threshold) if d.points else probe
        d.done, sizes[id(d)], left[id(d)], depth[id(d)] = nxt is None, nxt, LIMIT_ROUNDS + (0 if d.points else 1), 1

    def rounds() -> list[dict[str, Any]]:
        while todo := [d for d in dirs if not d.done and left[id(d)] > 0]:
            evals = ev.evaluate_each([_request(d, ev, sizes[id(d)]) for d in todo],
                                     [d.order[:depth[id(d)]] for d in todo])
            for d, x in zip(todo, evals, strict=True):
                signal, shares = _signals(x, base, gi)
                whole = len(shares) == len(ev.rows)
                if not (whole or signal >= threshold):
                    depth[id(d)] += 1  # below the threshold so far: one recording more
                    continue
                d.points.append((sizes[id(d)], signal))
                if whole:
                    d.order = _order(shares)
                else:
                    d.bounded.add(sizes[id(d)])
                left[id(d)], depth[id(d)] = left[id(d)] - 1, 1
                nxt = d.next_size(threshold)
                d.done = nxt is None or any(math.isclose(nxt, s) for s, _ in d.points)
                sizes[id(d)] = nxt if nxt is not None else sizes[id(d)]
        _complete_brackets(dirs, ev, base, gi, threshold)
        return [_doc(d, ev.base, threshold) for d in dirs]
    return rounds


def _complete_brackets(dirs: Sequence[_Direction], ev: Evaluator, base: Sequence[np.ndarray], gi: int,
                       threshold: float) -> None:
    """Simulate on every recording the point each direction's limit is drawn through, its smallest
    size above the threshold, where that is a lower bound (all directions in one batch): the limit
    is then interpolated from exact signals, as when every size was simulated whole. Drawn through
    the bound it came out up to 2.2 times too large on the two-recording case of
    ``tests/diagnose/test_diagnose_limits.py`` (a one-off over the grammar's bench candidates)."""
    firsts = [(d, min(s for s, v in d.points if v >= threshold)) for d in dirs
              if any(v >= threshold for _, v in d.points)]
    todo = [(d, size) for d, size in firsts if size in d.bounded]
    for (d, size), x in zip(todo, ev.evaluate([_request(d, ev, size) for d, size in todo]), strict=True):
        signal, _ = _signals(x, base, gi)
        d.points = [(q, signal if q == size else v) for q, v in d.points]
        d.bounded.discard(size)


def _doc(d: _Direction, base, threshold: float) -> dict[str, Any]:
    p = d.param
    b = p.baseline(base)
    s = d.limit(threshold)
    value = None if s is None else b + d.sign * s
    edge = b + d.sign * d.s_max
    return {"effect": d.effect.id, "name": d.effect.plain, "parameter": p.name, "unit": p.unit, "baseline": b,
            "direction": "above" if d.sign > 0 else "below", "limit": value, "bound": edge,
            "threshold_dchi2": threshold, "evaluations": len(d.points),
            "signal_dchi2": [[b + d.sign * si, di] for si, di in sorted(d.points)],
            "signal_lower_bound": [si in d.bounded for si, _ in sorted(d.points)]}


def limit_sentence(lim: dict[str, Any]) -> str:
    """"rules out a coil inductance above 0.031 H" or "cannot reveal it even at the bound 1 H"."""
    name, par, unit = lim["name"], lim["parameter"], lim["unit"]
    if lim["limit"] is None:
        return f"{name}: not revealed even at {par} = {lim['bound']:.3g} {unit} (its bound)"
    return f"{name}: rules out {par} {lim['direction']} {lim['limit']:.3g} {unit} (baseline {lim['baseline']:.3g})"
