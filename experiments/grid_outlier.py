"""Why the bench grid's 1.25 Hz / 18 deg / 550 ohm hybrid point misses "within 1 % of a 4x finer step".

``python experiments/bench_grid.py --accuracy`` finds 47/48 grid points within 1 % of a 4x
finer step with the same jump count; this point has 8 jumps at both steps but 16.901 against
17.628 uW. This script prints, at the default step, 4x and 16x finer:

1. every jump of the 40-s run (start [s], energy to the load [uJ], the rectifier's net work on
   the spring during the jump [uJ]): the jumps come in two kinds, "L" (about 83.8 uJ, 5.5 drive
   periods after the previous) and "H" (about 89.6 uJ, 6 periods: the release waits for the
   next half-swing, which winds the spring during the jump). Each step makes each kind with
   the same energy; the steps differ in *which* kind each jump is;
2. the power, jump count and kinds (after the first jump) over amplitudes 17.9-18.1 deg and
   loads 545-555 ohm: the point sits on the switch between the two kinds, so its mean power
   over 40 s changes by several per cent for a 0.1 % change of the amplitude, at every step.

    python experiments/grid_outlier.py [--workers 2]
"""

from __future__ import annotations

import argparse

import numpy as np

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params
from mgs_mj.physics import layout
from mgs_mj.sim.simulate import BENCH_TIMESTEP, DEFAULT_ROTOR_SUBSTEP, run
from mgs_mj.studies.executor import open_executor

FREQ_HZ, AMP_DEG, LOAD_OHM, DAMPING, DURATION_S = 1.25, 18.0, 550.0, "hybrid", 40.0
STEPS = {name: (BENCH_TIMESTEP / div, DEFAULT_ROTOR_SUBSTEP / div) for name, div in
         (("default", 1), ("4x finer", 4), ("16x finer", 16))}
"""(rigid step, rotor sub-step) [s] compared: the default step and 4x and 16x finer ones."""
SCAN = [(a, LOAD_OHM) for a in (17.9, 17.95, 17.98, 17.99, 18.0, 18.01, 18.02, 18.05, 18.1)]
SCAN += [(AMP_DEG, r) for r in (545.0, 555.0)]
"""(amplitude [deg], load [ohm]) of the scan around the point."""
H_UJ = 86.5
"""A jump delivering more than this [uJ] is of the "H" kind (the two kinds: ~83.8 and ~89.6 uJ)."""


def _one(job: tuple[float, float, str]) -> tuple[float, np.ndarray]:
    """(mean power [W], jump log) of the point at amplitude [deg], load [ohm] and a step of STEPS."""
    amp, load, step = job
    dt, sub = STEPS[step]
    res = run(BenchExcitation(FREQ_HZ, amp), Params.nominal(DAMPING), load, DURATION_S, timestep=dt,
              rotor_substep=sub)
    return res.mean_power_W, np.asarray(res.jumps)


def kinds(jumps: np.ndarray) -> str:
    """The kinds ("L"/"H") of the jumps after the first (the first winds a relaxed spring)."""
    return "".join("H" if e * 1e6 > H_UJ else "L" for e in jumps[1:, layout.J_E])


def _jump_table(name: str, power_W: float, jumps: np.ndarray) -> list[str]:
    period = 1.0 / FREQ_HZ
    gaps = np.diff(jumps[:, layout.J_T0]) / period
    return [f"{name} step: {power_W * 1e6:.3f} uW, {len(jumps)} jumps, kinds {kinds(jumps)}",
            "  start s   " + " ".join(f"{x:7.3f}" for x in jumps[:, layout.J_T0]),
            "  gap T     " + "        " + " ".join(f"{x:7.2f}" for x in gaps),
            "  energy uJ " + " ".join(f"{x * 1e6:7.2f}" for x in jumps[:, layout.J_E]),
            "  spring uJ " + " ".join(f"{x * 1e6:7.2f}" for x in jumps[:, layout.J_WIND])]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    jobs = [(a, r, s) for a, r in SCAN for s in STEPS]
    ex, close = open_executor(args.workers)
    try:
        out = dict(zip(jobs, ex.map(_one, jobs), strict=True))
    finally:
        close()
    print(f"{FREQ_HZ:g} Hz / {AMP_DEG:g} deg / {LOAD_OHM:g} ohm, {DAMPING}, {DURATION_S:g} s "
          f"(gap T: drive periods since the previous jump)")
    for s in STEPS:
        print("\n".join(_jump_table(s, *out[(AMP_DEG, LOAD_OHM, s)])))
    for kind, pick in (("L", lambda e: e <= H_UJ), ("H", lambda e: e > H_UJ)):
        e = {s: [x * 1e6 for x in out[(AMP_DEG, LOAD_OHM, s)][1][1:, layout.J_E] if pick(x * 1e6)] for s in STEPS}
        print(f"mean energy of an {kind} jump: " + ", ".join(
            f"{s} {np.mean(v):.2f} uJ ({len(v)})" if v else f"{s} -" for s, v in e.items()))
    print("\nscan: power uW, jumps, kinds after the first jump")
    print(f"{'amp deg':>8s} {'load':>5s} " + " ".join(f"{s:>26s}" for s in STEPS))
    for a, r in SCAN:
        cells = [f"{out[(a, r, s)][0] * 1e6:8.3f} {len(out[(a, r, s)][1]):2d} {kinds(out[(a, r, s)][1]):<14s}"
                 for s in STEPS]
        print(f"{a:8.2f} {r:5.0f} " + " ".join(f"{c:>26s}" for c in cells))
    ref = [out[(a, LOAD_OHM, "16x finer")][0] for a in (17.98, 18.02)]
    print(f"16x finer step: 17.98 -> 18.02 deg (0.22 %) changes the power by {100 * (ref[1] / ref[0] - 1):+.2f} %; "
          f"4x finer vs 16x finer at the point: "
          f"{100 * (out[(AMP_DEG, LOAD_OHM, '4x finer')][0] / out[(AMP_DEG, LOAD_OHM, '16x finer')][0] - 1):+.2f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
