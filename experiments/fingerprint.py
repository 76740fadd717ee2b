"""Fingerprint the testbench's outputs: a bench run, an IMU run, a sweep row and a
diagnose JSON, each hashed after the wall-clock fields are removed.

Used to show that a restructuring leaves behaviour bit-identical: run it before and
after and compare the printed lines (``diff``). It drives only the ``mgs-mj`` command,
so it works on any version of the package.

    python experiments/fingerprint.py [--out DIR] [--skip-diagnose]
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

# Fields that depend on the machine's speed or the process, not on the physics.
WALL_KEYS = {"wall_s", "realtime_factor", "peak_memory_MiB", "elapsed_s", "wall_time_s", "seconds", "created",
             "host", "written_at", "mgs_mj_version", "sim_wall_s"}
WALL_COLUMNS = {"wall_s", "realtime_factor", "peak_memory_MiB"}


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in sorted(obj.items()) if k not in WALL_KEYS and "wall" not in k}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def _json_sha(path: Path) -> str:
    return _sha(json.dumps(_strip(json.loads(path.read_text())), sort_keys=True).encode())


def _mgs(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "mgs_mj.cli", *args], check=True, stdout=subprocess.DEVNULL)


def _run_dir_lines(name: str, d: Path) -> list[str]:
    lines = []
    for f in sorted(d.iterdir()):
        if f.suffix == ".csv":
            lines.append(f"{name}/{f.name} {_sha(f.read_bytes())}")
        elif f.name == "summary.json":
            lines.append(f"{name}/{f.name} {_json_sha(f)}")
        elif f.suffix == ".npz":
            with np.load(f) as z:
                for k in sorted(z.files):
                    lines.append(f"{name}/{f.name}:{k} {_sha(np.ascontiguousarray(z[k]).tobytes())}")
    return lines


def _imu_table(path: Path) -> None:
    """A 12-s, 200 Hz wrist-like IMU table (a swinging, turning housing), deterministic."""
    t = np.arange(0, 12.0, 0.005)
    w = 2 * np.pi * 1.4
    th = 0.9 * np.sin(w * t)
    thd, thdd = 0.9 * w * np.cos(w * t), -0.9 * w * w * np.sin(w * t)
    r, g = 0.6, 9.81
    ax, ay = r * thdd + g * np.sin(th), r * thd**2 + g * np.cos(th)
    cols = [t, ax, ay, 0.3 * np.sin(3 * t), 0.1 * np.cos(t), 0.05 * np.sin(2 * t), thd]
    with open(path, "w") as f:
        f.write("t_s,ax,ay,az,gx,gy,gz\n")
        for row in zip(*cols, strict=True):
            f.write(",".join(f"{v:.9g}" for v in row) + "\n")


def _sweep_lines(d: Path) -> list[str]:
    with open(d / "results.csv") as f:
        rows = list(csv.DictReader(f))
    out = []
    for row in sorted(rows, key=lambda r: r["key"]):
        kept = {k: v for k, v in sorted(row.items()) if k not in WALL_COLUMNS}
        out.append(f"sweep/results.csv:{row['key']} {_sha(json.dumps(kept).encode())}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="work directory (default: a temporary one)")
    ap.add_argument("--skip-diagnose", action="store_true", help="leave out the diagnose JSON (minutes)")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="mgs-fingerprint-"))
    out.mkdir(parents=True, exist_ok=True)
    _mgs("bench", "--freq", "1.25", "--amp", "25", "--load", "1200", "--duration", "10", "--out", str(out / "bench"))
    _imu_table(out / "imu.csv")
    _mgs("imu", str(out / "imu.csv"), "--load", "550", "--out", str(out / "imu"))
    _mgs("sweep", "--freq", "1.1,1.25", "--amp", "25", "--load", "550", "--damping", "hybrid",
         "--duration", "8", "--workers", "1", "--out", str(out / "sweep"))
    lines = _run_dir_lines("bench", out / "bench") + _run_dir_lines("imu", out / "imu") + _sweep_lines(out / "sweep")
    if not args.skip_diagnose:
        _mgs("diagnose", str(out / "bench"), "--json", str(out / "diagnosis.json"), "--quiet")
        lines.append(f"diagnose/diagnosis.json {_json_sha(out / 'diagnosis.json')}")
    print("\n".join(lines))
    print(f"# work directory: {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
