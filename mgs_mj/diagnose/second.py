"""Forward selection of a second effect, on top of the first named one.

Only when the first effect leaves more misfit than a true single effect does once fitted
(chi^2 plus its prior penalty above SECOND_LOOK n, :func:`look_for_second`), and still does
refitted at the evaluator's finer step when it has one (:func:`step_error`: else the misfit is
the model's own step error), is a second one looked for: a single effect that explains the data
is the explanation (looking for a second whenever one could pass the detection test added a
spurious detent imbalance to the paper's story, on top of a first fit that had settled far along
its valley). Every
candidate that acts at another place than the first effect (and is not its rival) is
screened again against the first effect's model (:meth:`.evaluate.Evaluator.rebased`: the
same cache), ranked by chi^2 with the first's linear response projected out (:func:`projected`),
and the best SECOND_FIT are fitted
with the first held at its optimum, the better kept, and it is added only when it
passes the same tests as a first effect, now against the first effect's model: a chi^2
drop beyond DETECT_MIN_DCHI2 + k ln n, net of its own plausibility prior penalty (two
effects are the less likely story: a second that needs an implausible change of a
measured quantity must buy it with fit) and beyond chi^2's roughness at the first's optimum
(:func:`second_threshold`), and a held-out gain of HOLDOUT_MIN_GAIN. Its
standard errors are widened to the pair's joint ones (:func:`joint_errors`, applied by the
search to the pair it tells, after the rival forms). Once a second
is added, the first is refitted on top of it (one coordinate-descent pass). :func:`best_pair`
also starts from each confirmed runner-up at another place, and keeps the best pair; when that
pair still misfits beyond the noise floor, the search runs once more from its second
(:func:`from_second`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from mgs_mj.diagnose.compare import GAIN_GRID, step_words
from mgs_mj.diagnose.evaluate import Evaluation, Evaluator, u_base
from mgs_mj.diagnose.fit import (
    DETECT_MIN_DCHI2,
    HOLDOUT_MIN_GAIN,
    Fit,
    Screen,
    cross_validate,
    fit_effect,
    fitted,
    penalised,
    screen,
    select,
)
from mgs_mj.diagnose.pair import joint_fit
from mgs_mj.diagnose.priors import prior_penalty, prior_sum
from mgs_mj.diagnose.prune import Score

SECOND_LOOK = 0.5
"""A second effect is looked for when the first leaves chi^2 + prior penalty above this
fraction of its n features (:func:`look_for_second`)."""
STEP_ERROR = "the model's own step error"
"""How a second-effect reason names a first effect's misfit that :func:`step_error` settled
(the proof's summary counts such cases by it)."""
SECOND_FIT = 3
"""Of those, the best by the new screening (:func:`projected`) refined (the lower penalised
chi^2 is kept): the screening grid alone can rank a stand-in first on top of the first
effect's model (two were refined before; on seed 7979's two-effect case 3 the hidden viscous
loss on the weight ranked third)."""


@dataclasses.dataclass
class Second:
    """The search for a second effect.

    Attributes:
        fit: the accepted second effect (fitted on top of the first), or None.
        reason: why it was added, or why none was ("" when none was looked for).
        tried: ids of the candidates screened again.
        first_refit: the first effect refitted on top of the second (None when that did not help).
        whole_prior: the whole explanation's prior penalty, when the steps' do not add up to it.
        joint: the pair was fitted jointly (:func:`jointly`): its error bars are already the joint ones.
    """

    fit: Fit | None
    reason: str
    tried: list[str]
    first_refit: Fit | None = None
    whole_prior: float | None = None
    joint: bool = False

    @property
    def final(self) -> Fit | None:
        """The fit whose model is the whole explanation: the first refitted on top of the
        second when that helped, else the second (None when none was added)."""
        return self.first_refit or self.fit

    def prior(self, first: Fit) -> float:
        """Prior penalty of the whole explanation relative to the baseline: ``whole_prior`` when
        it was computed from the final model (a swapped pair), else the steps' penalties added
        up (each is relative to the model it started from)."""
        if self.whole_prior is not None:
            return self.whole_prior
        return first.prior + sum(f.prior for f in (self.fit, self.first_refit) if f is not None)

    def misfit(self, first: Fit) -> tuple[float, float]:
        """(chi^2, prior penalty) of the whole explanation: ``first`` with this second on top,
        or ``first`` alone when none was added."""
        return (first.chi2, first.prior) if self.final is None else (self.final.chi2, self.prior(first))


def _refit(ev: Evaluator, fit: Fit, on: Evaluation, chi2: float) -> Fit:
    """``fit``'s effect refitted on top of ``on`` (chi^2 ``chi2``), a model that holds it at its
    current values besides another effect (one coordinate-descent pass); the fit starts at ``on``."""
    view = ev.rebased(on)
    effect = fit.effect.for_baseline(view.base)
    return fit_effect(effect, view, Screen(effect, u_base(effect, view.base), {}, chi2, chi2, {}))


def refit_first(ev: Evaluator, first: Fit, second: Fit) -> Fit | None:
    """The first effect refitted with the second held at its optimum (a first fitted alone
    absorbs part of the second's signature), or None when that does not lower chi^2 by at least 1."""
    refit = _refit(ev, first, second.best, second.chi2)
    return refit if refit.chi2 < second.chi2 - 1.0 else None


def beyond_true(chi2: float, prior: float, n: int) -> bool:
    """Whether an explanation leaving ``chi2`` with prior penalty ``prior`` over n features misfits
    more than the whole truth does once fitted: chi^2 + prior above SECOND_LOOK n (the
    calibration of :func:`look_for_second`)."""
    return chi2 + prior > SECOND_LOOK * n


def look_for_second(first: Fit, n: int) -> bool:
    """Whether ``first`` leaves more misfit than a single effect that is the whole truth does
    once fitted (:func:`beyond_true`: chi^2 + prior penalty above SECOND_LOOK n). Calibrated on the development
    seeds' proof cases (docs/diagnosis.md, "Two effects at once"): a true single effect left
    at most 0.43 n (spring stiffness, seed 97), the paper's story 0.05-0.31 n once two-parameter
    fits walk their valley (:func:`.local.profile`), while the single effect named in each
    two-effect case that stopped there left 1.11-1.46 n. The noise floor n + 3 sqrt(2n), the
    gate before, is far looser: a stand-in single effect fits under it."""
    return beyond_true(first.chi2, first.prior, n)


def step_error(ev: Evaluator, first: Fit, n: int) -> Fit | None:
    """``first`` refitted at the evaluator's finer step (``ev.finer``, :meth:`.evaluate.Evaluator.at_steps`)
    from its optimum, when its misfit at the evaluator's own step is beyond a true single effect's
    (:func:`look_for_second`) and the refit's is not: that misfit is the model's own step error, not
    a second effect, and none is looked for. None otherwise (no second look needed, a misfit the
    finer step keeps, or no finer step to check at). Refitted, not only re-simulated: at the coarse
    step the fit's optimum absorbs part of the step error. On seed 6571's leave-one-out case 2 (a
    detent imbalance of 0.258) the imbalance fitted to 0.247 left chi^2 134 over 98 features at
    1e-3 s (the truth there: 77; at 5e-4 s: 6.8, ``experiments/model_step_check.py``), and a second
    effect was searched for in about 4400 simulations, none added."""
    if ev.finer is None or not look_for_second(first, n):
        return None
    refit = fit_effect(first.effect, ev.at_steps(ev.finer), _start_at(first.effect, first))
    return None if look_for_second(refit, n) else refit


def _start_at(effect, fit: Fit) -> Screen:
    """A fit's start (a screening point) at ``fit``'s optimum, for ``effect`` fitted again
    elsewhere (alone against the baseline, or at another step)."""
    return Screen(effect, np.array(fit.best.u), dict(fit.best.values), math.nan, math.nan, {})


def _second_pool(first: Fit, screens: Sequence[Screen], excluded: Sequence[str], n: int) -> tuple[list, str]:
    """(the candidates to screen for a second effect on top of ``first``: every one at another
    place, whatever its rank in the first screening; why none are: "" when the first alone
    explains the data)."""
    if not look_for_second(first, n):  # the first alone explains the data: Occam
        return [], ""
    if first.effect.imu_only:  # an excitation transform: not composable with another model here
        return [], "not looked for: the first effect is an excitation transform"
    pool = [s.effect for s in screens
            if s.effect.place != first.effect.place and s.effect.id not in excluded]
    return pool, "" if pool else "no candidate at another place to try"


def projected(first: Fit, sizes: Sequence[int]) -> Score | None:
    """The re-screen's ranking score on top of ``first``: an evaluation's chi^2 (the recordings
    ``rows``, at the true floors, minimised over the gain grid) with the first effect's linear
    response (its Jacobian at its optimum, whose rows are the recordings' ``sizes`` compared
    features in turn) projected out, i.e. with the first free to move as its refit on top of the
    second will (:func:`refit_first`). Over some of the recordings it is the least-squares residual
    of their rows of the Jacobian: never more than over all (a lower bound, :mod:`.prune`). None
    when the Jacobian is degenerate (the widened-floor chi^2 ranks then). Held at its optimum
    alone, a first absorbs part of the second's signature; and with floors widened ten-fold, a
    first that fits leaves little to rank (on seed 7979's two-effect case 3 the six leaders'
    scores were 0.5-1.0)."""
    J = first.jacobian
    if J.ndim != 2 or not np.all(np.isfinite(J)) or np.linalg.matrix_rank(J) < J.shape[1]:
        return None
    starts = np.concatenate([[0], np.cumsum(sizes)])
    bases: dict[tuple[int, ...], np.ndarray] = {tuple(range(len(sizes))): np.linalg.qr(J)[0]}

    def basis(rows: tuple[int, ...]) -> np.ndarray:
        """An orthonormal basis of the range of the Jacobian's rows of ``rows``."""
        if rows not in bases:
            Js = np.concatenate([J[starts[i]:starts[i + 1]] for i in rows])
            u, sv, _ = np.linalg.svd(Js, full_matrices=False)
            bases[rows] = u[:, sv > sv.max(initial=0.0) * 1e-12]
        return bases[rows]

    def score(x: Evaluation, rows: Sequence[int]) -> float:
        q = basis(tuple(rows))
        rs = [x.vector(rows, gi) for gi in range(len(GAIN_GRID))]
        return float(min(np.sum((r - q @ (q.T @ r)) ** 2) for r in rs))

    return score


def second_threshold(first: Fit, k: int, n: int) -> float:
    """The chi^2 drop a second effect of k parameters must make on top of ``first``, net of its
    prior penalty: the detection threshold DETECT_MIN_DCHI2 + k ln n plus chi^2's roughness at
    the first's optimum (``first.roughness``, the rms of chi^2 about the smooth surface through
    the first's fit): a drop that large comes from moving the first within its own error bar,
    and a second fitted on top finds it as a lucky spot of the rough pair surface. Seed 2718's
    leave-one-out case 3 (a 0.257 H coil inductance, named by its grammar cell): the cell alone
    left 52.4 (roughness 68.5, at L 1.4 % below the truth, whose chi^2 is 26.0), and a
    speed-squared drag on the weight fitted jointly on top lowered it by 35.2 against 29.4, held-out
    gain 25.7: a confidently wrong second. True seconds on the development seeds dropped 48.9
    (2468 case 2, roughness 17.7), 73.9 and 57.5 (4242 case 1, 20.1 and 13.5)."""
    return DETECT_MIN_DCHI2 + k * math.log(max(n, 2)) + first.roughness


def second_effect(ev: Evaluator, first: Fit, screens: Sequence[Screen], excluded: Sequence[str], n: int,
                  say: Callable[[str], None]) -> Second:
    """Look for a second effect on top of ``first`` (see the module doc)."""
    pool, why_not = _second_pool(first, screens, excluded, n)
    if not pool:
        return Second(None, why_not, [])
    most = first.chi2 + prior_sum(first.best.model.params)  # chi^2 >= 0; the prior can at most vanish
    least = second_threshold(first, 1, n)
    if most < least:
        return Second(None, f"none could be detected: on top of {first.effect.id} (chi2 {first.chi2:.1f}) a second "
                            f"can lower chi2, net of its prior penalty, by at most {most:.1f}, less than the threshold "
                            f"{least:.1f} (with chi2's roughness {first.roughness:.1f} at the first's optimum)", [])
    view = ev.rebased(first.best)
    ranked = screen([e.for_baseline(view.base) for e in pool], view,
                    projected(first, [len(k) for k in view.keys]), keep=SECOND_FIT)
    say(f"screened on top of {first.effect.id}: " + ", ".join(
        f"{s.effect.id} {s.chi2_soft if s.rank is None else s.rank:.1f}" for s in ranked[:6]))
    fits = view.concurrently(lambda s: fitted(s, view), ranked[:SECOND_FIT])
    for f in fits:
        say(f"second effect {f.effect.id} on {first.effect.id}: chi2 {first.chi2:.1f} (roughness "
            f"{first.roughness:.1f}) -> {f.chi2:.1f}, prior penalty {f.prior:.1f}, held-out gain {f.held_out_gain:.1f}")
    fit = min(fits, key=lambda f: penalised(f, n))
    drop, need = first.chi2 - fit.chi2 - fit.prior, second_threshold(first, fit.k, n)
    tried = [e.id for e in pool]
    if drop < need or not fit.held_out_gain >= HOLDOUT_MIN_GAIN:
        joint = jointly(ev, first, [f for f in fits if first.k == f.k == 1 and first.chi2 - f.chi2 - f.prior > 0],
                        need, n, tried, say)
        if joint is not None:
            return joint
    if drop < need:
        cost = f" once its prior penalty {fit.prior:.1f} is paid" if fit.prior > 0 else ""
        return Second(None, f"the best second candidate, {fit.effect.id}, lowers chi2 by only {drop:.1f}{cost} "
                            f"(threshold {need:.1f}, with chi2's roughness {first.roughness:.1f} at the first's "
                            f"optimum)", tried)
    if not fit.held_out_gain >= HOLDOUT_MIN_GAIN:
        return Second(None, f"the best second candidate, {fit.effect.id}, is not confirmed on held-out "
                            f"recordings (gain {fit.held_out_gain:.1f} < {HOLDOUT_MIN_GAIN:g})", tried)
    refit = refit_first(ev, first, fit)
    again = f"; with {first.effect.id} refitted on top of it chi2 is {refit.chi2:.1f}" if refit else ""
    return Second(fit, f"on top of {first.effect.id} it lowers chi2 from {first.chi2:.1f} to {fit.chi2:.1f} and "
                       f"validates on held-out recordings (gain {fit.held_out_gain:.1f}){again}", tried, refit)


def jointly(ev: Evaluator, first: Fit, fits: Sequence[Fit], need: float, n: int, tried: list[str],
            say: Callable[[str], None]) -> Second | None:
    """When the best second falls short of the detection threshold ``need`` or of the held-out
    gain with the first held at its optimum alone: each of ``fits`` (seconds that lowered chi^2
    net of their prior penalty so) fitted jointly with the first (:func:`.pair.joint_fit`, side
    by side); of the pairs whose chi^2 drop from the first alone, net of the second's share of
    the prior penalty, reaches ``need`` and whose second's held-out gain over the first alone
    reaches HOLDOUT_MIN_GAIN, the one with the lowest penalised score (:func:`_total`), or None.
    Held, the two rival forms of a loss on the weight fitted about equally (seed 2468's
    two-effect case 2: 26.2 and 26.5); jointly the true one leaves 5.3, the other 26.5."""
    passed = []
    for f, (one, two, gain) in zip(fits, ev.concurrently(lambda f: joint_fit(ev, first, f), list(fits)), strict=True):
        drop = first.chi2 - one.chi2 - two.prior
        say(f"jointly: {first.effect.id} + {f.effect.id} fitted together: chi2 {first.chi2:.1f} -> {one.chi2:.1f} "
            f"(held: {f.chi2:.1f}), drop {drop:.1f} (threshold {need:.1f}), held-out gain {gain:.1f}")
        if drop >= need and gain >= HOLDOUT_MIN_GAIN:
            passed.append(Second(two, f"fitted together with {first.effect.id} (which alone had absorbed part of "
                                      f"it), it lowers chi2 from {first.chi2:.1f} to {one.chi2:.1f} and validates on "
                                      f"held-out recordings (gain {gain:.1f}); with {first.effect.id} held it had "
                                      f"left {f.chi2:.1f}", tried, one, first.prior + two.prior, joint=True))
    return min(passed, key=lambda p: _total(first, p, n), default=None)


def _total(first: Fit, second: Second, n: int) -> float:
    """Penalised score of a first effect with its second on top (when one was added)."""
    if second.fit is None:
        return penalised(first, n)
    return sum(second.misfit(first)) + (first.k + second.fit.k) * math.log(max(n, 2))


SWAP_TRY = 2
"""Confirmed runners-up tried in place of the first effect once a pair is found (the swap step)."""


def _swapped(ev: Evaluator, alt: Fit, second: Second) -> Second:
    """The pair ``alt`` + ``second``'s effect, by coordinate descent from ``alt``'s own fit with
    the second's values put on top: ``alt`` refitted with the second held, the second refitted
    with ``alt`` held, ``alt`` once more (``first_refit``: the whole explanation)."""
    f2 = second.fit
    start = ev.one(f2.effect.model(alt.best.model.params, f2.best.values), f2.best.values, f2.best.u)
    a1 = _refit(ev, alt, start, start.total()[0])
    f2b = _refit(ev, f2, a1.best, a1.chi2)
    a2 = _refit(ev, alt, f2b.best, f2b.chi2)
    return Second(f2b, f"with {alt.effect.id} in the first's place, {f2.effect.id} and it refitted in turn leave "
                       f"chi2 {a2.chi2:.1f}", second.tried, a2, prior_penalty(a2.best.model.params, ev.base))


def _swap(ev: Evaluator, sel, first: Fit, second: Second, n: int, say: Callable[[str], None],
          done: frozenset[tuple[str, str]] = frozenset()) -> tuple[Fit, Second, str]:
    """Stepwise selection's swap step: with the second effect held, each of the best
    :data:`SWAP_TRY` other confirmed candidates (not at the second's place) takes the first's
    role, refitted on top of it; the pair with the lower penalised score (:func:`_total`) is
    kept. Forward selection fixes its first step: with weight dry friction and a stronger
    detent hidden, the detent *imbalance* fits best alone, and weight dry friction on top of
    it leaves a pair that the true one beats by 50 in chi^2. A candidate whose own search
    already put this second on top of it (``done``: (first id, second id) pairs of
    :func:`best_pair`'s tries, whose scores were compared) is not swapped in again.

    Returns (first, second, why the swap was made or "")."""
    alts = [f for f in sel.ranked if f.effect.id in sel.confirmed and f is not first
            and f.effect.id != second.fit.effect.id and f.effect.place != second.fit.effect.place][:SWAP_TRY]
    alts = [f for f in alts if (f.effect.id, second.fit.effect.id) not in done]
    best, why = (first, second), ""
    swaps = ev.concurrently(lambda alt: _swapped(ev, alt, second), alts)
    for alt, cand in zip(alts, swaps, strict=True):
        say(f"swap: {alt.effect.id} + {second.fit.effect.id}: chi2 {cand.final.chi2:.1f}, penalised "
            f"{_total(alt, cand, n):.1f} vs {_total(*best, n):.1f}")
        if _total(alt, cand, n) < _total(*best, n):
            why = (f"with {second.fit.effect.id} held, {alt.effect.id} in place of {first.effect.id} explains the "
                   f"data better: penalised chi2 {_total(alt, cand, n):.1f} vs {_total(first, second, n):.1f}")
            best = (alt, cand)
    return (*best, why)


def best_pair(ev: Evaluator, sel, screens: Sequence[Screen], n: int,
              say: Callable[[str], None]) -> tuple[Fit, Second, str]:
    """The first effect and the second on top of it: the winner's, or, when a runner-up that
    was detected and confirmed at another place makes a better pair (a lower penalised score,
    :func:`_total`), the runner-up's (every such runner-up is tried); then the swap step
    (:func:`_swap`) and, when the pair still misfits more than a true explanation does
    (:func:`beyond_true`), :func:`from_second`.
    Forward selection from the winner alone can start from a stand-in: with viscous loss on
    the weight and a softer spring hidden, weight dry friction fits best alone, and nothing at
    another place completes it. A stand-in at the place of one hidden
    effect also keeps that effect out of its own pool: with weight dry friction and a wider
    deadband hidden (seed 2027, two-effect case 5), ratchet friction wins alone, and only a
    search from weight dry friction (a confirmed runner-up) can add the deadband.

    When the winner's misfit is the model's step error (:func:`step_error`), no second is looked for.

    Returns (first, its second-effect search, why the pair replaced the winner or "")."""
    w = sel.winner
    fine = step_error(ev, w, n)
    if fine is not None:
        values = ", ".join(f"{k} = {v:.3g}" for k, v in fine.best.values.items())
        why = (f"none looked for: refitted at {step_words(ev.finer[0])}, {w.effect.id} alone leaves chi2 "
               f"{fine.chi2:.1f} over {n} features ({values}), within what a true single effect leaves "
               f"({SECOND_LOOK:g} n with its prior penalty {fine.prior:.1f}): its chi2 {w.chi2:.1f} at "
               f"{step_words(ev.steps[0])} is {STEP_ERROR}")
        say(why)
        return w, Second(None, why, []), ""
    firsts = [(w, [w.effect.id, *(r.effect.id for r in sel.rivals)])]
    if _second_pool(w, screens, firsts[0][1], n)[0]:  # the winner leaves enough misfit to look for a second:
        firsts += [(f, [f.effect.id]) for f in sel.ranked  # start from the other firsts too (side by side)
                   if f is not w and f.effect.place != w.effect.place and f.effect.id in sel.confirmed]
    seconds = ev.concurrently(lambda fe: second_effect(ev, fe[0], screens, fe[1], n, say), firsts)
    tries = [(f, s) for (f, _), s in zip(firsts, seconds, strict=True)]
    first, second = _occam(tries, n, say)
    why = ""
    if first is not w:
        pair = f"{first.effect.id} + {second.fit.effect.id}" if second.fit else first.effect.id
        why = (f"with a second effect on top, {pair} explains the data better than {w.effect.id}'s best pair: "
               f"penalised chi2 {_total(first, second, n):.1f} vs {_total(*tries[0], n):.1f}")
    if second.fit is not None:
        done = frozenset((f.effect.id, s.fit.effect.id) for f, s in tries if s.fit is not None)
        first, second, swap_why = _swap(ev, sel, first, second, n, say, done)
        why = swap_why or why
        first, second, rescue_why = from_second(ev, first, second, screens, n, say)
        why = rescue_why or why
    return first, second, why


def _occam(tries: Sequence[tuple[Fit, Second]], n: int, say: Callable[[str], None]) -> tuple[Fit, Second]:
    """Of :func:`best_pair`'s tries (the winner's first), the one with the lowest penalised score
    (:func:`_total`), except that a pair from a runner-up replaces the winner *alone* only when it
    lowers chi^2 plus prior penalty by the threshold a second effect on top of the winner must
    pass (:func:`second_threshold`, the winner's roughness included): two effects are kept only
    when the data demand them over the best single one, whichever way the pair was reached.
    The test's coil inductance of 0.15 H (2 bench recordings, tests/diagnose): alone it fits to
    chi^2 39.6 over 40 features (roughness 64.5); from the runner-up deadband, the inductance on
    top and the deadband refitted reached ~25, a pair that a 4-uV change of the simulated voltage
    (the rotor's ring-down steps) had made the answer, though the drop is a fifth of the threshold."""
    (w, w_second), (first, second) = tries[0], min(tries, key=lambda t: _total(*t, n))
    if first is w or second.fit is None or w_second.fit is not None:
        return first, second
    gain = sum(w_second.misfit(w)) - sum(second.misfit(first))
    need = second_threshold(w, max(1, first.k + second.fit.k - w.k), n)
    if gain >= need:
        return first, second
    pair = f"{first.effect.id} + {second.fit.effect.id}"
    say(f"the pair {pair} lowers chi2 + prior penalty from {w.effect.id} alone by only {gain:.1f} "
        f"(threshold {need:.1f})")
    note = (f"; the best pair from a runner-up, {pair}, lowers chi2 + prior penalty from {w.effect.id} alone by only "
            f"{gain:.1f} (threshold {need:.1f}, with chi2's roughness {w.roughness:.1f} at {w.effect.id}'s optimum)")
    return w, dataclasses.replace(w_second, reason=(w_second.reason or "none needed") + note)


def _alone(ev: Evaluator, found: Fit) -> Fit:
    """``found``'s effect (fitted on top of another) fitted alone against the baseline, from its
    values in the pair, and cross-validated."""
    effect = found.effect.for_baseline(ev.base)
    fit = fit_effect(effect, ev, _start_at(effect, found))
    cross_validate(fit, ev)
    return fit


def from_second(ev: Evaluator, first: Fit, second: Second, screens: Sequence[Screen], n: int,
                say: Callable[[str], None]) -> tuple[Fit, Second, str]:
    """When the best pair leaves more misfit than a true explanation does once fitted
    (:func:`beyond_true`), the search once more with its second in the first's role: the
    second fitted alone (from its values in the pair), and when it is detected and confirmed
    against the baseline, every candidate at another place screened again on top of it
    (:func:`second_effect`); the new pair is kept when its penalised score (:func:`_total`) is
    lower. The first screening ranks candidates by how much of the *whole* mismatch each
    explains alone: with a 0.29 H coil inductance and a speed-squared rotor drag
    hidden (seed 5757, two-effect case 0) the inductance was never among the firsts fitted and
    was found only as the second of a detent imbalance, a pair leaving chi^2 553.9 over 79
    features; from the inductance alone the rotor drag on top fits to 64.7 (at b76a58b; with
    the projected re-screen, ratchet friction takes the inductance's place beside the imbalance
    and that case is unexplained again, docs/diagnosis.md). On seed 7979's case 4, the same two
    effects, the pair's second, rotor dry friction, is not confirmed alone: no help there.

    Returns (first, second, why the pair was replaced or "")."""
    if second.fit is None or not beyond_true(*second.misfit(first), n):
        return first, second, ""
    alone = _alone(ev, second.fit)
    if select([alone], ev.base_eval.total()[0], n).winner is None:
        say(f"from the second: {alone.effect.id} alone is not confirmed (chi2 {alone.chi2:.1f}, held-out gain "
            f"{alone.held_out_gain:.1f})")
        return first, second, ""
    again = second_effect(ev, alone, screens, [alone.effect.id], n, say)
    new, old = _total(alone, again, n), _total(first, second, n)
    say(f"from the second: {alone.effect.id} alone, chi2 {alone.chi2:.1f}; with "
        f"{again.fit.effect.id if again.fit else 'nothing'} on top, penalised {new:.1f} vs {old:.1f}")
    if again.fit is None or new >= old:
        return first, second, ""
    return alone, again, (f"the pair {first.effect.id} + {second.fit.effect.id} left chi2 "
                          f"{second.misfit(first)[0]:.1f}, beyond the noise floor; from {alone.effect.id} (its "
                          f"second) alone, {again.fit.effect.id} on top explains the data better: penalised chi2 "
                          f"{new:.1f} vs {old:.1f}")


def inflation(j1: np.ndarray, j2: np.ndarray) -> np.ndarray:
    """Per parameter of two effects with Jacobians ``j1`` (n x k1) and ``j2`` (n x k2) at one
    optimum: sqrt(marginal variance in the joint Gauss-Newton problem [j1 j2] / variance with
    the other effect held), >= 1 (inf when the pair cannot be told apart; 1 where the inputs are
    not finite). Each fit's curvature is its own block of J^T J, so each error bar was
    conditional on the other effect's values."""
    k1, k2 = j1.shape[1], j2.shape[1]
    J = np.column_stack([j1, j2])
    if not np.all(np.isfinite(J)) or J.shape[0] < k1 + k2:
        return np.ones(k1 + k2)
    blocks = [b.T @ b for b in (j1, j2)]
    if any(np.linalg.matrix_rank(b) < b.shape[0] for b in blocks):
        return np.ones(k1 + k2)
    A = J.T @ J
    if np.linalg.matrix_rank(A) < k1 + k2:
        return np.full(k1 + k2, np.inf)
    held = np.concatenate([np.diag(np.linalg.inv(b)) for b in blocks])
    return np.sqrt(np.maximum(np.diag(np.linalg.inv(A)) / held, 1.0))


def joint_errors(first: Fit, second: Second) -> Second:
    """``second`` with the pair's joint standard errors (:func:`inflation` applied to each
    fit's own estimate): the second's, and the first's when it was refitted on top of the second
    (``first_refit``, whose values the explanation reports); a first that was not refitted keeps
    its values and error bars from its fit alone."""
    if second.joint:
        return second
    one = second.first_refit or first
    r = inflation(one.jacobian, second.fit.jacobian)
    if np.all(r == 1.0):
        return second
    refit = _widened(second.first_refit, r[:one.k]) if second.first_refit is not None else None
    return dataclasses.replace(second, fit=_widened(second.fit, r[one.k:]), first_refit=refit)


def _widened(fit: Fit, factors: np.ndarray) -> Fit:
    """A copy of ``fit`` with each parameter's standard error multiplied by its factor."""
    return dataclasses.replace(fit, stderr={p.name: fit.stderr.get(p.name, math.nan) * float(x)
                                            for p, x in zip(fit.effect.params, factors, strict=True)})
