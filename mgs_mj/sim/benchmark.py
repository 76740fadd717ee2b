"""Speed benchmark (``mgs-mj bench-speed``): ratios measured in one run, never asserted.

Times a 40-s bench-top run at default accuracy (after a warm-up that compiles the
hook), reports its realtime factor, the same run at a 4x finer step (the default's
accuracy: power and jump-count differences), and the speed-up over the scipy reference
integrator (:mod:`mgs_mj.sim.reference`, adaptive DOP853 with restarts) on the same run
at its default rtol 1e-8 and at rtol 1e-6, with every result so the accuracy is visible.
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
    out.update(_finer_step(exc, params, duration_s, res))
    if with_reference:
        out.update(_reference(exc, params, duration_s, res, wall, rtol=1e-8, label="reference", target=25.0))
        out.update(_reference(exc, params, duration_s, res, wall, rtol=1e-6, label="DOP853 1e-6", target=None))
    return out


def _finer_step(exc, params, duration_s: float, res) -> dict[str, float]:
    """The same run at a 4x finer rigid step and rotor sub-step: the accuracy of the default."""
    from mgs_mj.sim.simulate import DEFAULT_ROTOR_SUBSTEP, DEFAULT_TIMESTEP, run

    fine = run(exc, params, 1200.0, duration_s, timestep=DEFAULT_TIMESTEP / 4, rotor_substep=DEFAULT_ROTOR_SUBSTEP / 4)
    dp = (res.mean_power_W - fine.mean_power_W) / fine.mean_power_W
    print(f"4x finer: the same run at dt/4 in {fine.wall_s:.2f} s: mean power {fine.mean_power_W * 1e6:.3f} uW "
          f"({100 * dp:+.2f} % default vs fine), {fine.n_jumps} jumps ({res.n_jumps - fine.n_jumps:+d})")
    return {"fine_wall_s": fine.wall_s, "power_vs_fine_rel": dp, "jumps_vs_fine": res.n_jumps - fine.n_jumps}


def _reference(exc, params, duration_s: float, res, wall: float, rtol: float, label: str,
               target: float | None) -> dict[str, float]:
    """The scipy reference integrator (adaptive DOP853 with restarts) at ``rtol`` on the same run."""
    from mgs_mj.sim.reference import simulate_reference

    t0 = time.perf_counter()
    ref = simulate_reference(params, exc, 1200.0, duration_s, rtol=rtol)
    ref_wall = time.perf_counter() - t0
    want = f" (target >= {target:g}x)" if target else ""
    print(f"{label}: scipy solve_ivp DOP853 at rtol {rtol:g} in {ref_wall:.2f} s -> mgs-mj is "
          f"{ref_wall / wall:.1f}x faster{want}")
    dp = (res.mean_power_W - ref.mean_power_W) / ref.mean_power_W
    print(f"          mean power {ref.mean_power_W * 1e6:.3f} uW ({100 * dp:+.2f} % mgs-mj vs it), "
          f"{len(ref.jumps)} jumps")
    key = f"rtol_{rtol:g}"
    return {f"{key}_wall_s": ref_wall, f"{key}_speedup": ref_wall / wall, f"{key}_power_rel": dp}
if __name__ == "__main__":
    bench_speed()
