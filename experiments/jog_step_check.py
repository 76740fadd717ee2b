"""How accurate is the default IMU step on jogging? Mean power and jumps against finer steps.

For synthetic jogging subject 0 (wrist, 550 ohm, 60 s; the run `mgs-mj bench-speed` times) the
rigid step is halved down to 1/16 of the default; for subjects 1-3 the default is compared with
the 4x finer step (rigid step and rotor sub-step both divided by 4, as the benchmark does).

    python experiments/jog_step_check.py [--seconds 60] [--subjects 3]
"""

from __future__ import annotations

import argparse

from mgs_mj.motion.human import treadmill
from mgs_mj.params import Params
from mgs_mj.sim.simulate import default_timestep, run

LOAD_OHM = 550.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated time per run [s] (60)")
    ap.add_argument("--subjects", type=int, default=3, help="further subjects compared with the 4x finer step (3)")
    args = ap.parse_args()
    params = Params.nominal()
    _, table = treadmill("jog", 0, "wrist", duration_s=args.seconds)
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
