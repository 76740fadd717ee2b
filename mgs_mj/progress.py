"""The one progress reporter of long work (runs, renders, sweeps, diagnoses).

On a terminal it redraws one bar with an ETA; when stderr is redirected (a log file,
a batch job) it prints a plain line at most every ``every_s`` seconds and at the end,
so a redirected job is never silent for long.
"""

from __future__ import annotations

import os
import sys
import time

EVERY_S = float(os.environ.get("MGS_PROGRESS_EVERY_S", "5"))
"""Seconds between lines when stderr is not a terminal (environment MGS_PROGRESS_EVERY_S)."""


class Progress:
    """Progress of ``total`` units of work named ``what`` (``unit`` names a unit).

    Call it with the completed fraction (``progress(0.4)``, the callback form that
    :func:`mgs_mj.sim.simulate.run` and the renderer take), or :meth:`step` once per
    finished unit (sweeps).
    """

    def __init__(self, what: str, total: int = 0, unit: str = "", enabled: bool = True,
                 every_s: float = EVERY_S) -> None:
        self.what, self.total, self.unit, self.enabled, self.every_s = what, total, unit, enabled, every_s
        self.n = 0
        self.t0 = self.last = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self._open = False

    def __call__(self, frac: float) -> None:
        """Report that the fraction ``frac`` (0..1) of the work is done."""
        self._show(frac, f"{100 * frac:5.1f}%")

    def step(self) -> None:
        """Report one more finished unit of ``total``."""
        self.n += 1
        self._show(self.n / self.total, f"{self.n}/{self.total} {self.unit}".rstrip())

    def done(self) -> None:
        """End the bar's line on a terminal."""
        if self._open:
            print(file=sys.stderr, flush=True)
            self._open = False

    def _show(self, frac: float, count: str) -> None:
        now = time.perf_counter()
        final = frac >= 1.0
        if not self.enabled or (not self.tty and now - self.last < self.every_s and not final):
            return
        self.last = now
        el = now - self.t0
        eta = el * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * min(frac, 1.0))
        msg = f"{self.what} [{bar:<30}] {count}  {el:6.1f} s  eta {eta:6.1f} s"
        if self.tty:
            print(f"\r{msg}", end="", file=sys.stderr, flush=True)
            self._open = True
            if final:
                self.done()
        else:
            print(msg, file=sys.stderr, flush=True)
