"""Rival forms at one place: whether the recordings tell which form a named effect takes.

A named effect whose form is in a family of :data:`.grammar.FAMILIES` has rivals at its own
place that act through the same part of the motion (dry friction, viscous damping and a
speed-squared drag take energy from the same motion and differ only in how the loss grows with
speed; the detent's depth and asymmetry both move the rotor's release threshold). The screening and the
leaders' fits are a search, not a comparison of those forms: the held-out proof named a
speed-squared drag on the weight where viscous damping was hidden (seed 6161) and viscous
damping on the rotor where a speed-squared drag was (seed 7272), each as the second effect
of a pair, without a word of doubt, while the hidden form was never fitted in its place.

So every member of each named effect's family at its place is fitted in the same context
as the named effect: against the baseline for a single effect (:func:`form_rivals`); for
each effect of a pair with the pair's other effect held at its optimum, and then that other
effect refitted on top of it, as the named pair's first effect was
(:func:`.second.refit_first`: the other's optimum was found beside the named form, and
measured on seed 7272 the refit lowered the named pair's chi^2 by 34), so that whole pairs
are compared (:func:`pair_rivals`). Those that validate on held-out recordings and whose
penalised chi^2 is within AMBIGUOUS_DCHI2 of the named explanation's (the margin between
rivals at different places: odds below e : 1) are its rivals, reported in ``ambiguous_with``
with the effect they could replace.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

from mgs_mj.diagnose.effects import Effect
from mgs_mj.diagnose.evaluate import Evaluator
from mgs_mj.diagnose.fit import AMBIGUOUS_DCHI2, HOLDOUT_MIN_GAIN, Fit, fitted, penalised, screen
from mgs_mj.diagnose.grammar import same_family
from mgs_mj.diagnose.priors import prior_penalty
from mgs_mj.diagnose.second import Second, refit_first


@dataclasses.dataclass
class FormRival:
    """A rival form of a named effect.

    Attributes:
        instead_of: id of the named effect it could replace.
        fit: its fit, in the named effect's context (on top of the pair's other effect).
        score: its explanation's penalised chi^2 (alone, or the pair's after the other's refit).
        named_score: the named explanation's penalised chi^2 it was compared with (the named
            effect's alone, or the named pair's).
        held: id of the pair's other effect (held, then refitted on top of it), or None (the
            baseline's context).
        refit: the pair's other effect refitted on top of it, when that lowered chi^2 by at least 1.
    """

    instead_of: str
    fit: Fit
    score: float
    named_score: float
    held: str | None = None
    refit: Fit | None = None


def _family_fits(view: Evaluator, named: Effect, cands: Sequence[Effect], known: Sequence[Fit],
                 with_named: bool = True) -> dict[str, Fit]:
    """{id: fit on ``view``} of the rival forms of ``named`` among ``cands`` (none: {}), and of
    ``named`` when ``with_named`` (a cache hit when its fit was made on the same view);
    ``known``: fits already made on ``view``, reused."""
    family = [e for e in cands if same_family(named, e)]
    if not family:
        return {}
    wanted = [named, *family] if with_named else family
    fits = {f.effect.id: f for f in known if f.effect.id in {e.id for e in wanted}}
    todo = [e.for_baseline(view.base) for e in wanted if e.id not in fits]
    for f in view.concurrently(lambda s: fitted(s, view), screen(todo, view)):
        fits[f.effect.id] = f
    return fits


def _say_rival(say: Callable[[str], None], rival: str, named: str, held: str | None, score: float, ref: float,
               gain: float) -> None:
    ctx = f" with {held}" if held else ""
    say(f"rival form {rival} of {named}{ctx}: penalised chi2 {score:.1f} vs {ref:.1f}, held-out gain {gain:.1f}")


def form_rivals(view: Evaluator, named: Effect, cands: Sequence[Effect], n: int, known: Sequence[Fit] = (),
                say: Callable[[str], None] = lambda msg: None) -> list[FormRival]:
    """The rival forms of a single named effect ``named`` among ``cands``, fitted on ``view``
    (the context ``named`` was fitted in; ``known``: fits already made there), best first."""
    fits = _family_fits(view, named, cands, known)
    if not fits:
        return []
    ref = penalised(fits[named.id], n)
    out = []
    for eid, f in fits.items():
        if eid != named.id:
            score = penalised(f, n)
            _say_rival(say, eid, named.id, None, score, ref, f.held_out_gain)
            if f.held_out_gain >= HOLDOUT_MIN_GAIN and score - ref < AMBIGUOUS_DCHI2:
                out.append(FormRival(named.id, f, score, ref))
    return sorted(out, key=lambda r: r.score)


def _whole(ev: Evaluator, fit: Fit, k: int, n: int) -> float:
    """Penalised chi^2 of a whole explanation whose model is ``fit``'s, with k parameters in all:
    chi^2 + the prior penalty of that model against the baseline + k ln n."""
    return fit.chi2 + prior_penalty(fit.best.model.params, ev.base) + k * math.log(max(n, 2))


def pair_rivals(ev: Evaluator, first: Fit, second: Second, cands: Sequence[Effect], n: int,
                say: Callable[[str], None] = lambda msg: None) -> list[FormRival]:
    """The rival forms of each effect of the named pair (``first`` with ``second.fit`` on top),
    compared as whole pairs (see the module doc), best first."""
    f2 = second.fit
    ref = _whole(ev, second.final, first.k + f2.k, n)
    alone = ev.one(f2.effect.model(ev.base, f2.best.values), f2.best.values, f2.best.u)
    roles = [(first, f2.effect, ev.rebased(first.best)), (f2, first.effect, ev.rebased(alone))]
    families = ev.concurrently(lambda r: _family_fits(r[2], r[1], cands, (), with_named=False), roles)
    tasks = [(other, named, f) for (other, named, _), fits in zip(roles, families, strict=True)
             for f in fits.values() if f.held_out_gain >= HOLDOUT_MIN_GAIN]
    refits = ev.concurrently(lambda t: refit_first(ev, t[0], t[2]), tasks)
    out = []
    for (other, named, f), refit in zip(tasks, refits, strict=True):
        score = _whole(ev, refit or f, other.k + f.k, n)
        _say_rival(say, f.effect.id, named.id, other.effect.id, score, ref, f.held_out_gain)
        if score - ref < AMBIGUOUS_DCHI2:
            out.append(FormRival(named.id, f, score, ref, other.effect.id, refit))
    return sorted(out, key=lambda r: r.score)


def explanation_rivals(ev: Evaluator, first: Fit, second: Second, cands: Sequence[Effect], n: int,
                       known: Sequence[Fit] = (), say: Callable[[str], None] = lambda msg: None) -> list[FormRival]:
    """The rival forms of the named effects: of ``first`` against the baseline (``known``: the
    fits made there) when no second was added, else of each effect of the pair."""
    if second.fit is None:
        return form_rivals(ev, first.effect, cands, n, known, say=say)
    return pair_rivals(ev, first, second, cands, n, say=say)


def _demoted(old: Fit, old_score: float, new: FormRival, same: Sequence[FormRival],
             rest: Sequence[FormRival]) -> list[FormRival]:
    """The rival forms once ``new`` replaced ``old`` (its score ``old_score``), each compared with
    ``new`` now: ``old`` and the others of its role (``same``) and of the pair's other role
    (``rest``), those within the margin of ``new``."""
    out = [FormRival(new.fit.effect.id, old, old_score, new.score, new.held)]
    out += [dataclasses.replace(r, named_score=new.score) for r in same if r is not new]
    out += [dataclasses.replace(r, named_score=new.score) for r in rest]
    return sorted([r for r in out if r.score - new.score < AMBIGUOUS_DCHI2], key=lambda r: r.score)


def adopt_better(ev: Evaluator, sel, second: Second, rivals: Sequence[FormRival], n: int):
    """The story told once the rival forms are known: a rival form of the single named effect,
    or of a pair's second, that scores lower than the named explanation takes its place (the
    named effect becomes its rival when within the margin); a rival form of a pair's first that
    scores lower is listed, not adopted (the pair's first was chosen among every place's
    candidates, the rival only beside the second). Returns (selection, second, rival forms)."""
    own = second.fit.effect.id if second.fit is not None else sel.winner.effect.id
    same = [r for r in rivals if r.instead_of == own]
    better = [r for r in same if r.score < r.named_score]
    if not better:
        return sel, second, list(rivals)
    new = min(better, key=lambda r: r.score)
    rest = [r for r in rivals if r.instead_of != own]
    why = (f"{new.fit.effect.id}, a rival form at its place, explains the data better: penalised chi2 "
           f"{new.score:.1f} vs {new.named_score:.1f}")
    if second.fit is None:
        old = sel.winner
        kept = [x for x in sel.rivals if penalised(x, n) - new.score < AMBIGUOUS_DCHI2]
        reasons = {k: v for k, v in sel.reasons.items() if k != new.fit.effect.id}
        sel = dataclasses.replace(sel, winner=new.fit, rivals=kept, reasons={**reasons, old.effect.id: why})
        return sel, second, _demoted(old, new.named_score, new, same, rest)
    f, first = new.fit, sel.winner
    reason = (f"on top of {first.effect.id} it lowers chi2 from {first.chi2:.1f} to {f.chi2:.1f} and validates on "
              f"held-out recordings (gain {f.held_out_gain:.1f}); it replaced {own}, the second found first: {why}")
    final = new.refit or f
    moved = Second(f, reason, second.tried, new.refit, prior_penalty(final.best.model.params, ev.base))
    return sel, moved, _demoted(second.fit, new.named_score, new, same, rest)
