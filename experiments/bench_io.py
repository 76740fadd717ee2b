"""Peak memory and time of writing and reading long recordings (issue 15).

    python experiments/bench_io.py [--hours 1] [--csv-minutes 6] [--out DIR]

Writes a recording of ``--hours`` of 20-kHz load voltage (a synthetic pulse train,
streamed from a float64 file as a long run's sink holds it) in the binary form
(voltage.npy, float32), then reads it back and takes its mean power, each step in a
fresh process whose peak resident memory (ru_maxrss) is printed. As a baseline in the
same run, the same is done for ``--csv-minutes`` of voltage.csv (the text form).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RATE_HZ = 20_000.0

_WRITE = """
import json, resource, sys, time
import numpy as np
from mgs_mj.io.recording import BenchtopSpec, Recording
from mgs_mj.io.writer import write_recording_streamed
out, seconds, dtype, rate = sys.argv[1], float(sys.argv[2]), sys.argv[3], float(sys.argv[4])
n = int(seconds * rate) + 1
sink = np.lib.format.open_memmap(out + ".sink.npy", mode="w+", dtype="<f8", shape=(n,))
for s in range(0, n, 1_000_000):  # a pulse every 0.7 s: ringing at 600 Hz
    t = np.arange(s, min(n, s + 1_000_000)) / rate
    sink[s:s + t.size] = 2.0 * np.exp(-(t % 0.7) / 0.02) * np.sin(2 * np.pi * 600 * t)
sink.flush()
sink = np.load(out + ".sink.npy", mmap_mode="r")
head = Recording("benchtop", 1200.0, 1 / rate, np.arange(2) / rate, np.asarray(sink[:2]),
                 benchtop=BenchtopSpec(1.1, 25.0))
t0 = time.perf_counter()
write_recording_streamed(out, head, sink, rate, seconds, voltage_dtype=None if dtype == "csv" else dtype)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"wall_s": time.perf_counter() - t0, "peak_MiB": peak}))
"""

_READ = """
import json, resource, sys, time
from mgs_mj.io.reader import read_recording
t0 = time.perf_counter()
rec = read_recording(sys.argv[1])
p = rec.mean_power_W
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"wall_s": time.perf_counter() - t0, "peak_MiB": peak, "samples": int(rec.v_load_V.shape[0]),
                  "mean_power_W": p}))
"""


def _child(code: str, *args: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code, *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _size_mb(d: Path) -> float:
    return sum(f.stat().st_size for f in d.iterdir()) / 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0, help="length of the binary recording [h] (1)")
    ap.add_argument("--csv-minutes", type=float, default=6.0, help="length of the CSV baseline [min] (6)")
    ap.add_argument("--out", type=Path, default=None, help="work directory (default: a temporary one)")
    args = ap.parse_args()
    work = args.out or Path(tempfile.mkdtemp(prefix="mgs-bench-io-"))
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = []
    for name, seconds, dtype in (("npy", args.hours * 3600, "<f4"), ("csv", args.csv_minutes * 60, "csv")):
        target = work / f"rec-{name}"
        w = _child(_WRITE, str(target), str(seconds), dtype, str(RATE_HZ))
        (work / f"rec-{name}.sink.npy").unlink()
        r = _child(_READ, str(target))
        rows.append((name, seconds, w, r, _size_mb(target)))
        print(f"{name}: {seconds / 3600:.2f} h, {r['samples']:,} samples, {_size_mb(target):,.0f} MB on disk; "
              f"write {w['wall_s']:.1f} s peak {w['peak_MiB']:.0f} MiB; read {r['wall_s']:.1f} s peak "
              f"{r['peak_MiB']:.0f} MiB; mean power {r['mean_power_W'] * 1e6:.3f} uW", flush=True)
    (_, s_npy, _, r_npy, _), (_, s_csv, _, r_csv, _) = rows
    print(f"read peak: binary {r_npy['peak_MiB']:.0f} MiB for {s_npy / 3600:g} h (target for 1 h: < 1024 MiB); "
          f"the CSV baseline already needs {r_csv['peak_MiB']:.0f} MiB for {s_csv / 60:g} min")
    print(f"total {time.perf_counter() - t0:.0f} s; files in {work}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
