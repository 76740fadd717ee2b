"""Speed benchmark (``mgs-mj bench-speed``): ratios measured in one run, never asserted.

Times a 40-s bench-top run at default accuracy (after a warm-up that compiles the
hook), reports its realtime factor, and the speed-up over the scipy reference
integrator (:mod:`mgs_mj.sim.reference`) on the same run, with both results so the
accuracy match is visible.
"""

from __future__ import annotations

import os
import time

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.params import Params


def _one_core() -> None:
    """Pin this process to one core (the target is "on one core")."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def bench_speed(duration_s: float = 40.0, with_reference: bool = True, repeats: int = 3) -> dict[str, float]:
    """Measure and print the speed figures; returns them."""
    from mgs_mj.sim.simulate import run

    _one_core()
    exc = BenchExcitation(1.25, 25.0)
    params = Params.nominal()
    run(exc, params, 1200.0, 1.0)  # compile / load the numba cache
    walls, res = [], None
    for _ in range(repeats):
        res = run(exc, params, 1200.0, duration_s)
        walls.append(res.wall_s)
    wall = min(walls)
    out = {"sim_s": duration_s, "mgs_mj_wall_s": wall, "realtime_factor": duration_s / wall}
    print(f"mgs-mj  : {duration_s:g} s bench (1.25 Hz, 25 deg, 1200 ohm) in {wall:.3f} s (best of {repeats}) "
          f"-> {duration_s / wall:.1f}x real time on one core (target >= 60x)")
    print(f"          mean power {res.mean_power_W * 1e6:.3f} uW, {res.n_jumps} jumps, "
          f"mean jump {res.mean_jump_energy_J * 1e6:.2f} uJ")
    if with_reference:
        from mgs_mj.sim.reference import simulate_reference

        t0 = time.perf_counter()
        ref = simulate_reference(params, exc, 1200.0, duration_s)
        ref_wall = time.perf_counter() - t0
        out.update(reference_wall_s=ref_wall, speedup_vs_reference=ref_wall / wall)
        print(f"reference: same run with scipy solve_ivp in {ref_wall:.2f} s -> mgs-mj is "
              f"{ref_wall / wall:.1f}x faster (target >= 25x)")
        dp = (res.mean_power_W - ref.mean_power_W) / ref.mean_power_W
        print(f"          mean power {ref.mean_power_W * 1e6:.3f} uW ({100 * dp:+.2f} % mgs-mj vs reference), "
              f"{len(ref.jumps)} jumps")
    return out


if __name__ == "__main__":
    bench_speed()
