"""Simulating candidate models on the measured recordings: an :class:`Evaluation`
(one model's feature tables and chi^2 per gain) and the caching, optionally parallel
:class:`Evaluator`, plus an effect's coordinates (u, in grid spacings) and its grid."""

from __future__ import annotations

import collections
import concurrent.futures
import contextlib
import contextvars
import copy
import dataclasses
import itertools
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import TypeVar

import numpy as np

from mgs_mj.diagnose.compare import (
    GAIN_GRID,
    MODEL_STEPS,
    Z_CAP,
    Measured,
    RecordSpec,
    cap,
    compared_keys,
    sim_features,
    simulate_record,
    z_by_gain,
)
from mgs_mj.diagnose.effects import Effect, Model
from mgs_mj.diagnose.features import Feature
from mgs_mj.params import Params
from mgs_mj.studies.executor import open_executor


def _sim_table(spec: RecordSpec, model: Model, steps: tuple[float | None, float]) -> dict[str, Feature] | None:
    from mgs_mj.sim.simulate import SimulationError

    try:
        return sim_features(spec, simulate_record(spec, model, steps)).table()
    except (FloatingPointError, SimulationError):  # parameters the simulator refuses: the worst fit
        return None


def _model_key(model: Model, spec: RecordSpec, steps: tuple[float | None, float]) -> tuple:
    p = tuple(sorted(model.params.as_dict().items()))
    return (p, model.imu_offset_m if spec.kind == "imu" else None, steps)


T = TypeVar("T")
R = TypeVar("R")

_STAGE: contextvars.ContextVar[str] = contextvars.ContextVar("diagnosis_stage", default="")


@contextlib.contextmanager
def stage(name: str) -> Iterator[None]:
    """Count the simulations an :class:`Evaluator` runs inside this block (on this thread and on
    the threads its :meth:`Evaluator.concurrently` starts) under ``name``, below the enclosing
    stage's name (``"fits/valley walk"``): :attr:`Evaluator.runs_by_stage`. A run two stages ask
    for at once counts in the one that submitted it first."""
    outer = _STAGE.get()
    token = _STAGE.set(f"{outer}/{name}" if outer else name)
    try:
        yield
    finally:
        _STAGE.reset(token)


@dataclasses.dataclass
class _Shared:
    """What an :class:`Evaluator` shares with its rebased views and threads: the runs
    simulated (in all and by stage, :func:`stage`), the runs submitted and not yet cached, and
    the lock over them (and the cache)."""

    runs: int = 0
    by_stage: collections.Counter = dataclasses.field(default_factory=collections.Counter)
    inflight: dict[tuple, concurrent.futures.Future] = dataclasses.field(default_factory=dict)
    lock: threading.Lock = dataclasses.field(default_factory=threading.Lock)


@dataclasses.dataclass
class Evaluation:
    """A model simulated on every recording.

    Attributes:
        values: the effect parameters that made it ({} for the baseline).
        u: their fit coordinates.
        model: the model.
        tables: simulated feature tables, one per recording (None where the simulation failed
            or was not run).
        z: per recording, residuals (len(GAIN_GRID), n_keys) at every gain, not capped (None for
            a recording not simulated: a partial evaluation, :meth:`Evaluator.evaluate` ``rows``).
    """

    values: dict[str, float]
    u: tuple[float, ...]
    model: Model
    tables: list[dict[str, Feature] | None]
    z: list[np.ndarray]

    def capped(self, i: int, soft: float = 1.0) -> np.ndarray:
        """Recording i's capped residuals at every gain, with the floors widened by ``soft``."""
        return cap(self.z[i] / soft)

    def chi2(self, soft: float = 1.0, rows: Sequence[int] | None = None) -> np.ndarray:
        """(len(rows), len(GAIN_GRID)) chi^2 of each recording of ``rows`` (all by default) at each gain."""
        rows = range(len(self.z)) if rows is None else rows
        return np.array([np.sum(self.capped(i, soft) ** 2, axis=1) for i in rows])

    def total(self, rows: Sequence[int] | None = None, soft: float = 1.0) -> tuple[float, int]:
        """(chi^2 minimised over the gain, the gain's index) summed over ``rows`` (all by default)."""
        tot = self.chi2(soft, rows).sum(axis=0)
        i = int(np.argmin(tot))
        return float(tot[i]), i

    def vector(self, rows: Sequence[int], gi: int, soft: float = 1.0) -> np.ndarray:
        """Capped residuals of ``rows`` at gain index ``gi``, concatenated."""
        return np.concatenate([self.capped(i, soft)[gi] for i in rows]) if len(rows) else np.zeros(0)

    def at(self, values: dict[str, float], u: Sequence[float]) -> Evaluation:
        """The same simulation labelled with other effect coordinates (the baseline as a fit point)."""
        return dataclasses.replace(self, values=dict(values), u=tuple(u))


class Evaluator:
    """Simulates models on the measured recordings, with a cache and an optional pool.

    The baseline is simulated first; it fixes the features each recording is
    compared on (:func:`.compare.compared_keys`). ``steps`` is the (rigid step or None for the
    simulator's default, rotor sub-step) [s] of every run; ``finer``, when given, a finer one at
    which a first effect's misfit that the model's own step error could make is checked
    (:meth:`at_steps`, :func:`.second.step_error`).
    """

    def __init__(self, measured: Sequence[Measured], base: Params, workers: int = 1,
                 steps: tuple[float | None, float] = MODEL_STEPS, finer: tuple[float, float] | None = None):
        self.measured = list(measured)
        self.base = base
        self.steps, self.finer = steps, finer
        self.workers = max(1, int(workers))
        self._cache: dict[tuple, dict[str, Feature] | None] = {}
        self._shared = _Shared()
        self._pool, self._close = open_executor(self.workers) if self.workers > 1 else (None, None)
        tables = self._run([(Model(base), i) for i in self.rows], steps)
        if any(t is None for t in tables):
            raise ValueError("the baseline model cannot be simulated on these recordings (non-finite state)")
        self.keys = [compared_keys(m.table, t) for m, t in zip(self.measured, tables, strict=True)]
        self.base_eval = self.one(Model(base), {}, ())

    def close(self) -> None:
        """Shut the worker pool down."""
        if self._close is not None:
            self._close()
            self._pool = self._close = None

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def rows(self) -> list[int]:
        """Indices of all recordings."""
        return list(range(len(self.measured)))

    @property
    def n_runs(self) -> int:
        """Simulations run so far (each (recording, model) once; shared with the rebased views)."""
        return self._shared.runs

    @property
    def runs_by_stage(self) -> dict[str, int]:
        """The simulations run so far by the stage that asked for them first (:func:`stage`;
        ``"other"`` outside every stage), in the order the stages first ran; they sum to :attr:`n_runs`."""
        with self._shared.lock:
            return {name or "other": n for name, n in self._shared.by_stage.items() if n}

    def _run(self, runs: Sequence[tuple[Model, int]], steps: tuple[float | None, float]) -> list:
        """The feature table of each (model, recording index) run; the runs not cached are
        simulated (on the pool when there is one). Safe to call from several threads: a run
        another thread has submitted is waited for, not simulated again."""
        keys = [(i, _model_key(m, self.measured[i].spec, steps)) for m, i in runs]
        jobs = {}
        with self._shared.lock:
            for (model, i), key in zip(runs, keys, strict=True):
                if key not in self._cache and key not in self._shared.inflight and key not in jobs:
                    jobs[key] = (self.measured[i].spec, model)
            self._shared.runs += len(jobs)
            self._shared.by_stage[_STAGE.get()] += len(jobs)
            if self._pool is not None:
                self._shared.inflight.update({k: self._pool.submit(_sim_table, s, mo, steps)
                                              for k, (s, mo) in jobs.items()})
        if self._pool is None:
            self._cache.update({k: _sim_table(s, mo, steps) for k, (s, mo) in jobs.items()})
        for key in keys:
            self._wait(key)
        return [self._cache[key] for key in keys]

    def _wait(self, key: tuple) -> None:
        """Move a submitted run's result into the cache once it is done (no-op when cached)."""
        with self._shared.lock:
            fut = None if key in self._cache else self._shared.inflight[key]
        if fut is not None:
            table = fut.result()
            with self._shared.lock:
                self._cache[key] = table
                self._shared.inflight.pop(key, None)

    def concurrently(self, fn: Callable[[T], R], items: Sequence[T]) -> list[R]:
        """``[fn(x) for x in items]``, each in its own thread when the simulations run on a pool
        (independent searches then keep every worker busy: while one waits for its next point
        the others' runs are queued), else in turn. The results do not depend on which: every
        run is a deterministic function of its model and recording. Each thread counts its runs
        in the caller's :func:`stage`."""
        if self._pool is None or len(items) < 2:
            return [fn(x) for x in items]
        contexts = [contextvars.copy_context() for _ in items]  # each thread in the caller's stage
        with concurrent.futures.ThreadPoolExecutor(len(items)) as threads:
            return list(threads.map(lambda c, x: c.run(fn, x), contexts, items))

    def z_of(self, i: int, table: dict[str, Feature] | None) -> np.ndarray:
        """Residuals of recording ``i`` against a simulated table, at every gain."""
        if table is None:
            return np.full((GAIN_GRID.size, len(self.keys[i])), 3.0 * Z_CAP)
        return z_by_gain(self.measured[i].table, table, self.keys[i])

    def evaluate(self, models: Sequence[tuple[Model, dict[str, float], tuple[float, ...]]],
                 rows: Sequence[int] | None = None) -> list[Evaluation]:
        """Evaluate (model, values, u) triples on the recordings ``rows`` (all by default: else a
        partial evaluation, None in the others' place); runs not in the cache are simulated (in parallel)."""
        rows = self.rows if rows is None else list(rows)
        return self.evaluate_each(models, [rows] * len(models))

    def evaluate_each(self, models: Sequence[tuple[Model, dict[str, float], tuple[float, ...]]],
                      rows_each: Sequence[Sequence[int]]) -> list[Evaluation]:
        """Evaluate each (model, values, u) triple on its own recordings (``rows_each``, one list per
        triple; a partial evaluation, None in the others' place); every run not in the cache is
        simulated in one batch (in parallel)."""
        flat = self._run([(m, i) for (m, _, _), rows in zip(models, rows_each, strict=True) for i in rows],
                         self.steps)
        out, k = [], 0
        for (model, values, u), rows in zip(models, rows_each, strict=True):
            tables, z = [None] * len(self.measured), [None] * len(self.measured)
            for i in rows:
                tables[i], z[i] = flat[k], self.z_of(i, flat[k])
                k += 1
            out.append(Evaluation(dict(values), tuple(u), model, tables, z))
        return out

    def cached(self, request: tuple[Model, dict[str, float], tuple[float, ...]]) -> Evaluation | None:
        """The evaluation of a (model, values, u) request on the recordings whose runs of it are
        cached (a partial evaluation when some are not, :meth:`evaluate`; None when none is):
        nothing is simulated."""
        keys = [(i, _model_key(request[0], self.measured[i].spec, self.steps)) for i in self.rows]
        with self._shared.lock:
            rows = [i for i, key in zip(self.rows, keys, strict=True) if key in self._cache]
        return self.evaluate([request], rows)[0] if rows else None

    def one(self, model: Model, values: dict[str, float], u: tuple[float, ...]) -> Evaluation:
        """Evaluate one model."""
        return self.evaluate([(model, values, u)])[0]

    def rebased(self, base_eval: Evaluation) -> Evaluator:
        """A view whose baseline is the model of ``base_eval`` (a first named effect), sharing
        the recordings, the compared features, the cache, the run counter and the pool: the
        search for a second effect on top of a first."""
        view = self._view()
        view.base, view.base_eval = base_eval.model.params, base_eval
        return view

    def at_steps(self, steps: tuple[float | None, float]) -> Evaluator:
        """A view that simulates at ``steps`` (its baseline evaluated there, no finer step of its
        own), sharing the recordings, the compared features, the cache (keyed by the step too),
        the run counter and the pool: a fit checked at a finer step (:func:`.second.step_error`)."""
        view = self._view()
        view.steps, view.finer = steps, None
        view.base_eval = view.one(Model(self.base), {}, ())
        return view

    def _view(self) -> Evaluator:
        """A shallow copy sharing everything, the pool included, that does not close it."""
        view = copy.copy(self)
        view._close = None  # the pool belongs to this evaluator
        return view

    def held_out(self, runs: Sequence[tuple[Model, int]]) -> list[np.ndarray]:
        """Residuals (every gain) of each (model, recording index) run: recording i alone under
        the model (the runs simulated together)."""
        return [self.z_of(i, t) for (_, i), t in zip(runs, self._run(runs, self.steps), strict=True)]


def effect_values(effect: Effect, base: Params, u: Sequence[float]) -> dict[str, float]:
    return {p.name: p.from_u(x, base) for p, x in zip(effect.params, u, strict=True)}


def model_request(effect: Effect, base: Params,
                  u: Sequence[float]) -> tuple[Model, dict[str, float], tuple[float, ...]]:
    vals = effect_values(effect, base, u)
    return effect.model(base, vals), vals, tuple(float(x) for x in u)


def u_bounds(effect: Effect, base: Params) -> tuple[np.ndarray, np.ndarray]:
    b = [p.u_bounds(base) for p in effect.params]
    return np.array([x[0] for x in b]), np.array([x[1] for x in b])


def u_base(effect: Effect, base: Params) -> np.ndarray:
    return np.array([p.to_u(p.baseline(base), base) for p in effect.params])


def grid_points(effect: Effect, base: Params) -> list[np.ndarray]:
    """The screening grid over the bounds (fit coordinates), without the baseline itself."""
    lo, hi = u_bounds(effect, base)
    axes = [np.linspace(a, b, effect.grid_points) for a, b in zip(lo, hi, strict=True)]
    u0 = u_base(effect, base)
    return [np.array(u) for u in itertools.product(*axes) if not np.allclose(u, u0)]


def screening_points(effect: Effect, base: Params) -> list[np.ndarray]:
    """What the screening simulates of an effect (fit coordinates): first its typical-size probe
    (the first parameter moved, the others at the baseline), then its grid (:func:`grid_points`)."""
    probe = u_base(effect, base)
    probe[0] = effect.params[0].to_u(effect.params[0].probe(base), base)
    return [probe, *grid_points(effect, base)]


def grid_spacing(effect: Effect, base: Params) -> float:
    """Largest spacing of the screening grid (fit coordinates)."""
    lo, hi = u_bounds(effect, base)
    return float(np.max(hi - lo)) / (effect.grid_points - 1)
