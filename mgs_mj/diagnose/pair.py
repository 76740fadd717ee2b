"""The joint fit of two one-parameter effects, for the test of adding a second on top of a first.

The search for a second effect (:mod:`.second`) fits each candidate with the first held at
its optimum alone. A first fitted alone has absorbed part of the second's signature, and when
its chi^2 valley is narrow the pair's valley is a narrow diagonal that the held fit, and a
coordinate-descent refit of the first after it, cannot follow: with a detent torque x1.14 and
a viscous loss b_m x4.3 on the weight hidden (seed 2468's two-effect case 2, short), the torque
fitted alone overshoots (1.270e-5 against 1.256e-5 N m; x1.067 of the truth costs 269 in
chi^2), the loss on top of it leaves 26.2 and lowers chi^2 by 27.2 against the threshold 29.4,
and the refits move nothing; the true pair leaves 2.1.

:func:`joint_fit` fits the two as one two-parameter effect (:func:`composite`): a profile over
the second's whole screening grid, the first line-searched at each value within +-1/2 of its
own grid spacing (:func:`.local.profile_lines`); the estimate is the profile's best point
(:func:`.fit.fit_at`: its Jacobian and error bars), cross-validated. The likelihood-ratio
test of adding a term compares the models each at its optimum: this is the pair's.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mgs_mj.diagnose.effects import Effect
from mgs_mj.diagnose.evaluate import Evaluator, grid_spacing, model_request, u_bounds
from mgs_mj.diagnose.fit import Fit, cross_validate, fit_at
from mgs_mj.diagnose.local import PROFILE_POINTS, fd_probes, profile_lines


def composite(first: Effect, second: Effect) -> Effect:
    """The two one-parameter effects as one two-parameter effect (the first's parameter first)."""
    return dataclasses.replace(first, id=f"{first.id}+{second.id}", title=f"{first.title} and {second.title}",
                               params=first.params + second.params, grid=0)


def joint_fit(ev: Evaluator, first: Fit, second: Fit) -> tuple[Fit, Fit, float]:
    """``first`` (fitted alone against ``ev``'s baseline) and ``second`` (fitted on top of it) fitted
    jointly (see the module doc). Returns (the first's part, the second's part, the second's
    held-out gain). Each part is the joint fit seen through one effect: its evaluation is the
    pair's model labelled with that effect's value, its standard error the joint fit's (already
    the pair's joint one). The second's part is cross-validated on top of the first held at its
    joint value (:func:`.fit.cross_validate`, with the second's own Jacobian there: the pair's,
    across the first's narrow valley, would move every fold's refit off it), the test a second
    fitted with the first held passes; it carries the pair's prior penalty beyond the first's
    and the first's part none, so that the steps' penalties add up to the pair's."""
    base = ev.base
    a, b = first.effect.for_baseline(base), second.effect.for_baseline(base)
    comp = composite(a, b)
    u1 = a.params[0].to_u(first.best.values[a.params[0].name], base)
    u2 = b.params[0].to_u(second.best.values[b.params[0].name], base)
    lo, hi = u_bounds(b, base)
    values2 = np.unique(np.append(np.linspace(lo[0], hi[0], b.grid_points), u2))
    seen = profile_lines(ev, comp, np.array([u1, u2]), 0, grid_spacing(a, base) / 2, values2)
    best = min([ev.one(*model_request(comp, base, [u1, u2])), *seen], key=lambda x: x.total()[0])
    near = np.clip(best.u[1] + np.linspace(-0.5, 0.5, PROFILE_POINTS) * grid_spacing(b, base), lo[0], hi[0])
    seen += profile_lines(ev, comp, np.array(best.u), 0, grid_spacing(a, base) / 4, np.unique(near))
    best = min([best, *seen], key=lambda x: x.total()[0])
    pair = fit_at(comp, ev, best, seen, fd_probes(ev, comp, best), len(seen))
    view = ev.rebased(ev.one(*model_request(a, base, pair.best.u[:1])))  # the first alone at its joint value
    two = b.for_baseline(view.base)
    at = view.one(*model_request(two, view.base, pair.best.u[1:]))
    conditional = fit_at(two, view, at, [], fd_probes(view, two, at), 0)
    cross_validate(conditional, view)
    name1, name2 = a.params[0].name, b.params[0].name
    one = dataclasses.replace(pair, effect=a, best=pair.best.at({name1: pair.best.values[name1]}, pair.best.u[:1]),
                              stderr={name1: pair.stderr.get(name1, math.nan)}, jacobian=pair.jacobian[:, :1],
                              prior=0.0, held_out_gain=math.nan, folds=[])
    second_part = dataclasses.replace(conditional, best=pair.best.at({name2: pair.best.values[name2]}, pair.best.u[1:]),
                                      stderr={name2: pair.stderr.get(name2, math.nan)},
                                      prior=pair.prior - first.prior)
    return one, second_part, conditional.held_out_gain
