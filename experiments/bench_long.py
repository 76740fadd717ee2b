"""Long IMU runs in bounded memory: wall time and peak memory from 1 minute to 1 hour.

Each duration runs in a fresh process (so its peak resident memory is its own) on a
synthetic fast-walk wrist table (mgs_mj.motion.human), streaming voltage and trace to disk
with :class:`mgs_mj.sim.simulate.DiskSink`. Prints wall time, realtime factor and peak
memory per run and the growth ratios: wall time should grow linearly with simulated
time, memory should stay flat. Targets (issue 7): the 1-hour run under 1 GiB and at
least 60x faster than real time.

    python experiments/bench_long.py [--durations 60,600,3600]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, sys, tempfile, time
from mgs_mj.motion.human import treadmill
from mgs_mj.sim.simulate import DiskSink, peak_memory_mib, run
dur = float(sys.argv[1])
_, table = treadmill("fast_walk", 3, "wrist", duration_s=dur + 1.0)
exc = table
run(exc, duration_s=1.0)  # load the compiled hook
with tempfile.TemporaryDirectory() as tmp:
    t0 = time.perf_counter()
    r = run(exc, duration_s=dur, sink=DiskSink(tmp), trace_rate_hz=100.0)
    wall = time.perf_counter() - t0
    print(json.dumps({"sim_s": dur, "wall_s": wall, "peak_MiB": peak_memory_mib(), "jumps": r.n_jumps,
                      "mean_power_uW": r.mean_power_W * 1e6, "closure": r.audit["closure_rel"]}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--durations", default="60,600,3600", help="simulated seconds, comma separated")
    args = ap.parse_args()
    rows = []
    for dur in (float(x) for x in args.durations.split(",")):
        out = subprocess.run([sys.executable, "-c", CHILD, str(dur)], capture_output=True, text=True, check=True)
        row = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(row)
        print(f"{row['sim_s']:7.0f} s simulated: wall {row['wall_s']:7.2f} s ({row['sim_s'] / row['wall_s']:5.1f}x "
              f"real time), peak memory {row['peak_MiB']:6.1f} MiB, {row['jumps']} jumps, "
              f"{row['mean_power_uW']:.2f} uW, audit closure {100 * row['closure']:.3f} %", flush=True)
    a, b = rows[0], rows[-1]
    print(f"growth {a['sim_s']:g} s -> {b['sim_s']:g} s (x{b['sim_s'] / a['sim_s']:g}): "
          f"wall x{b['wall_s'] / a['wall_s']:.1f}, peak memory x{b['peak_MiB'] / a['peak_MiB']:.2f}")
    ok_mem = b["peak_MiB"] < 1024
    ok_speed = b["sim_s"] / b["wall_s"] >= 60
    print(f"longest run: peak memory {b['peak_MiB']:.0f} MiB ({'<' if ok_mem else '>='} 1024 MiB target), "
          f"{b['sim_s'] / b['wall_s']:.1f}x real time ({'>=' if ok_speed else '<'} 60x target)")


if __name__ == "__main__":
    main()
