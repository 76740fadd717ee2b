"""Overhead of the dm_control environment over the plain testbench (target <= 1.5x).

    python experiments/bench_env.py

Times, in one process on one core and after a warm-up, a 40-s episode at
1.25 Hz / 25 deg / 1200 ohm: (a) ``mgs_mj.sim.simulate.run`` driving the exact sinusoid,
(b) the same excitation through ``mgs_mj.control.env`` as a plain dm_env loop
(``ts = env.step(policy(ts))`` until ``ts.last()``) with the sinusoid-tracking drive
of ``controller_tracking.py`` as the policy (policy, stepper-motor model,
observations, dm_env bookkeeping all included). The two are interleaved so both see
the same machine load. Prints both wall times (best of ``--repeats``), the ratio,
and the process CPU times' ratio as a check on a busy machine.
"""

from __future__ import annotations

import argparse
import os
import time

from mgs_mj.control.controllers import SinusoidDrive


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=40.0, help="episode length [s]")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--control-timestep", type=float, default=None, help="[s] (env default when omitted)")
    args = ap.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    from mgs_mj.control import env as mgs_env
    from mgs_mj.motion.excitation import BenchExcitation
    from mgs_mj.sim.simulate import run

    freq, amp, load_ohm = 1.25, 25.0, 1200.0
    options = {"time_limit": args.duration, "random": 0}
    if args.control_timestep is not None:
        options["control_timestep"] = args.control_timestep
    env = mgs_env.load(**options)
    exc = BenchExcitation(freq, amp)

    def plain():
        r = run(exc, load_ohm=load_ohm, duration_s=args.duration)
        return r.n_jumps, r.load_energy_J

    def through_env():
        drive = SinusoidDrive(freq, amp, env.control_timestep(), load_ohm=load_ohm)
        ts = env.reset()
        while not ts.last():
            ts = env.step(drive(ts))
        return int(ts.observation["jumps"][0]), float(ts.observation["harvested_energy"][0])

    run(exc, load_ohm=load_ohm, duration_s=1.0)  # numba compile / cache load
    mgs_env.rollout(mgs_env.load(time_limit=0.5), SinusoidDrive(freq, amp, 0.01))
    walls, cpus, found = {"plain": [], "env": []}, {"plain": [], "env": []}, {}
    for _ in range(args.repeats):  # interleaved, so both see the same machine load
        for name, fn in (("plain", plain), ("env", through_env)):
            t0, c0 = time.perf_counter(), time.process_time()
            found[name] = fn()
            walls[name].append(time.perf_counter() - t0)
            cpus[name].append(time.process_time() - c0)
    w_plain, w_env = min(walls["plain"]), min(walls["env"])
    n_ctl = round(args.duration / env.control_timestep())
    (nj_p, e_p), (nj_e, e_e) = found["plain"], found["env"]
    print(f"plain testbench : {args.duration:g} s at {freq} Hz / {amp} deg / {load_ohm:g} ohm in {w_plain:.3f} s "
          f"(best of {args.repeats}); {nj_p} jumps, {e_p * 1e6:.1f} uJ")
    print(f"dm_control env  : same episode, {n_ctl} control steps of {env.control_timestep() * 1e3:g} ms, tracking "
          f"drive in the loop, in {w_env:.3f} s; {nj_e} jumps, {e_e * 1e6:.1f} uJ")
    print(f"ratio env/plain : {w_env / w_plain:.2f}x wall (target <= 1.5x), "
          f"{min(cpus['env']) / min(cpus['plain']):.2f}x CPU; "
          f"{(w_env - w_plain) / n_ctl * 1e6:.1f} us extra per control step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
