"""The paper's Fig. 14: MGS power vs the rectifier's deadband angle for the treadmill tasks.

Drives the wrist with the synthetic arm swing (mgs_mj/human.py) of --subjects subjects for each
of slow walking (2.5 mph), fast walking (3.5 mph) and jogging (5.5 mph), --duration s each, and
sweeps deadband_deg over 0-10 deg (hybrid damping, --load ohm). The harvester bound does not
depend on the rectifier, so it is one line per task. Writes out/deadband_study/results.csv and
deadband.png (mean over subjects, with the subjects' range).

    python experiments/deadband_study.py [--subjects 5] [--duration 60] [--load 550]
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mgs_mj.motion import human  # noqa: E402
from mgs_mj.studies.experiment import treadmill_study  # noqa: E402

DEADBANDS = (0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0)


def main() -> int:
    args, specs, by_key = treadmill_study("deadband_study", __doc__.splitlines()[0], "deadband_deg", DEADBANDS)
    fig, ax = plt.subplots(figsize=(7, 4.8))
    print(f"{'task':<10} {'deadband [deg]':>14} {'mean P [uW]':>12} {'min':>8} {'max':>8} {'mean bound [uW]':>16} "
          f"{'max closure':>12}")
    for i, (task, task_specs) in enumerate(specs.items()):
        mean, lo, hi = [], [], []
        for db in DEADBANDS:
            rows = [by_key[s.key] for s in task_specs if dict(s.params)["deadband_deg"] == db]
            p = np.array([r["mean_power_W"] for r in rows]) * 1e6
            bound = np.mean([r["bound_W"] for r in rows]) * 1e6
            closure = max(r["closure_rel"] for r in rows)
            mean.append(p.mean())
            lo.append(p.min())
            hi.append(p.max())
            print(f"{task:<10} {db:14g} {p.mean():12.2f} {p.min():8.2f} {p.max():8.2f} {bound:16.2f} {closure:12.4f}")
        c = f"C{i}"
        ax.plot(DEADBANDS, mean, "o-", color=c, label=f"{task} ({human.TREADMILL_MPH[task]} mph), mean")
        ax.fill_between(DEADBANDS, lo, hi, color=c, alpha=0.15)
        ax.axhline(bound, color=c, ls="--", alpha=0.7, label=f"{task} bound")
    ax.set_xlabel("rectifier deadband [deg]")
    ax.set_ylabel("mean power [uW]")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_ylim(bottom=0)
    ax.set_title(f"Power vs deadband, wrist, {args.subjects} synthetic subjects (cf. Fig. 14)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "deadband.png", dpi=120)
    print("paper (Fig. 14): walking power rises as the deadband shrinks; jogging barely depends on it")
    print(f"wrote {args.out / 'deadband.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
