"""How accurate is the default IMU step on jogging? Mean power and jumps against finer steps.

For synthetic jogging subject 0 (wrist, 550 ohm, 60 s; the run `mgs-mj bench-speed` times) the
rigid step is halved down to 1/16 of the default; for subjects 1-3 the default is compared with
the 4x finer step (rigid step and rotor sub-step both divided by 4, as the benchmark does).
With ``--where``, subject 0's jumps at the default step and at the 4x finer step are matched by
start time (within JUMP_MATCH_S) and the stretches where the two sequences part are printed.
With ``--perturb``, subject 0 is run at each rigid step of 2, 1, 1/2 and 1/4 times the default,
each also scaled by 1 + eps for the eps of PERTURB (steps that differ by a tenth of a percent):
a jump count that one such run shows can be a coin toss at a release threshold, while the
counts and the mean power over the perturbed runs show the step's bias.

    python experiments/jog_step_check.py [--seconds 60] [--subjects 3] [--where | --perturb]
"""

from __future__ import annotations

import argparse

import numpy as np

from mgs_mj.motion.human import treadmill
from mgs_mj.params import Params
from mgs_mj.sim.simulate import default_timestep, run

LOAD_OHM = 550.0
JUMP_MATCH_S = 0.05
"""Two jumps whose start times differ by less than this [s] are the same jump in both runs."""


def unmatched(a: np.ndarray, b: np.ndarray) -> list[tuple[str, float]]:
    """Start times [s] of the jumps of two runs (sorted) that have no partner in the other run
    within JUMP_MATCH_S, as ("default" or "finer", time), in time order."""
    out, i, j = [], 0, 0
    while i < len(a) or j < len(b):
        if i < len(a) and j < len(b) and abs(a[i] - b[j]) < JUMP_MATCH_S:
            i, j = i + 1, j + 1
        elif j >= len(b) or (i < len(a) and a[i] < b[j]):
            out.append(("default", float(a[i])))
            i += 1
        else:
            out.append(("finer", float(b[j])))
            j += 1
    return out


PERTURB = (0.0, 1e-4, -1e-4, 3e-4, -3e-4, 1e-3, -1e-3)
"""Relative changes of a rigid step for ``--perturb`` (each far too small to matter to the physics)."""


def perturbed(table, params: Params, seconds: float) -> None:
    """Print subject 0's jump counts and mean power over the PERTURB steps around each of 2, 1,
    1/2 and 1/4 times the default rigid step (the default rotor sub-step throughout)."""
    dt = default_timestep(table)
    print(f"subject 0, {seconds:g} s: each rigid step also scaled by 1 + eps, eps in {PERTURB}")
    for f in (2.0, 1.0, 0.5, 0.25):
        runs = [run(table, params, LOAD_OHM, seconds, timestep=f * dt * (1 + eps)) for eps in PERTURB]
        power = np.array([r.mean_power_W * 1e6 for r in runs])
        print(f"  rigid step {f * dt:.3g} s: jumps {[r.n_jumps for r in runs]}, mean power {power.mean():.2f} "
              f"+- {power.std():.2f} uW (range {power.min():.2f}-{power.max():.2f})", flush=True)


def where(table, params: Params, seconds: float) -> None:
    """Print where subject 0's jumps at the default step and at the 4x finer step part."""
    a = run(table, params, LOAD_OHM, seconds)
    b = run(table, params, LOAD_OHM, seconds, timestep=a.timestep / 4, rotor_substep=a.rotor_substep / 4)
    odd = unmatched(a.jumps.start_s, b.jumps.start_s)
    print(f"subject 0: {a.n_jumps} jumps at the default step, {b.n_jumps} at the 4x finer step; "
          f"{len(odd)} without a partner within {JUMP_MATCH_S:g} s:")
    for who, t in odd:
        print(f"  {who:>7s} only: {t:.3f} s")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated time per run [s] (60)")
    ap.add_argument("--subjects", type=int, default=3, help="further subjects compared with the 4x finer step (3)")
    only = ap.add_mutually_exclusive_group()
    only.add_argument("--where", action="store_true", help="only: where subject 0's jump sequences part")
    only.add_argument("--perturb", action="store_true", help="only: subject 0 at perturbed steps (the step's bias)")
    args = ap.parse_args()
    params = Params.nominal()
    _, table = treadmill("jog", 0, "wrist", duration_s=args.seconds)
    if args.where or args.perturb:
        (where if args.where else perturbed)(table, params, args.seconds)
        return 0
    dt = default_timestep(table)
    print(f"subject 0, jogging, wrist, {LOAD_OHM:g} ohm, {args.seconds:g} s; default rigid step {dt:g} s")
    for k in range(5):
        r = run(table, params, LOAD_OHM, args.seconds, timestep=dt / 2**k)
        print(f"  rigid step {dt / 2**k:.3g} s: {r.mean_power_W * 1e6:.3f} uW, {r.n_jumps} jumps", flush=True)
    for subject in range(1, 1 + args.subjects):
        _, table = treadmill("jog", subject, "wrist", duration_s=args.seconds)
        a = run(table, params, LOAD_OHM, args.seconds)
        b = run(table, params, LOAD_OHM, args.seconds, timestep=a.timestep / 4, rotor_substep=a.rotor_substep / 4)
        rel = 100 * (a.mean_power_W / b.mean_power_W - 1)
        print(f"subject {subject}: default {a.mean_power_W * 1e6:.2f} uW, {a.n_jumps} jumps; 4x finer "
              f"{b.mean_power_W * 1e6:.2f} uW, {b.n_jumps} jumps ({rel:+.2f} %)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
