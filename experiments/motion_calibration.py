"""The synthetic arm swing against the real wrist recordings and the paper's IMU figures.

Prints, per source, the median (min-max) of the statistics of ``mgs_mj.motion.gait_stats``
(stride frequency, swing amplitude about the face normal, in-plane gravity-free acceleration
at the stride frequency and at twice it, the swing's stride-to-stride amplitude CV and centre
rms) for the real BasicMotions walking and running
clips (20 each, 10 s at 10 Hz) and the synthetic treadmill tasks (wrist and upper arm, two
10-s clips per subject, sampled the same way), and the synthetic wrist's in-plane
acceleration amplitude at its dominant frequency (with gravity, 20 s, as Section IV C reads
its IMU data) against the paper's "below 2 m/s^2 (0.2-3) walking, beyond 10 m/s^2 jogging".
Then psi, the in-plane specific force's direction (what turns the weight), for the real clips
(gravity restored) and 10-s synthetic wrist tables sampled as the clips are: its amplitude, the
rms of its slow part, its fast part and its stride band, and its amplitude without its linear
trend; and how far the real clips wind the spring with the nominal model.
The matched pairs are slow walk ~ BasicMotions Walking and jog ~ BasicMotions Running;
the fast walk's swing is set by the paper's amplitude (docs/model.md section 18.1).

    python experiments/motion_calibration.py [--subjects 10]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from mgs_mj.motion import human
from mgs_mj.motion.gait_stats import (
    STATS,
    calibration_table,
    clip_stats,
    dominant_amplitude,
    driver_table,
    without_slow_turn,
)
from mgs_mj.params import Params
from mgs_mj.sim.simulate import run

UNITS = {"stride_hz": "Hz", "swing_deg": "deg", "acc1": "m/s2", "acc2": "m/s2", "swing_cv": "-", "centre_deg": "deg",
         "dominant": "m/s2"}


def main() -> None:
    """Print the calibration table."""
    ap = argparse.ArgumentParser(prog="experiments/motion_calibration.py", description=__doc__.splitlines()[0])
    ap.add_argument("--subjects", type=int, default=10, help="synthetic subjects per task (10)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    table = calibration_table(args.subjects, args.seed)
    cols = (*STATS, "dominant")
    print(f"{'source':28s} | " + " | ".join(f"{c} [{UNITS[c]}]".ljust(20) for c in cols))
    for source, stats in table.items():
        cells = [f"{stats[c][0]:.2f} ({stats[c][1]:.2f}-{stats[c][2]:.2f})" if c in stats else "-" for c in cols]
        print(f"{source:28s} | " + " | ".join(c.ljust(20) for c in cells))
    slow, fast = (human.subject_swing(human.TREADMILL_MPH[t], 0).amp_deg for t in ("slow_walk", "fast_walk"))
    alt = [dominant_amplitude(human.arm_swing_imu(dataclasses.replace(
        sw, amp_deg=sw.amp_deg * slow / fast), "wrist", 20.0))[1]
        for sw in (human.subject_swing(human.TREADMILL_MPH["fast_walk"], s, args.seed) for s in range(args.subjects))]
    print(f"fast walk with the slow walk's swing (x{slow / fast:.2f}): dominant {np.median(alt):.2f} "
          f"({min(alt):.2f}-{max(alt):.2f}) m/s2")
    print("\npsi, the in-plane specific force's direction in the housing frame (what turns the weight; gravity "
          "restored for the real clips), median (min-max) over clips/subjects [deg]:")
    heads = ("amplitude", "rms < 0.75 x stride", "rms > 3.5 x stride", "rms 0.75-3.5 x stride", "amplitude, detrended")
    print(f"{'source':28s} | " + " | ".join(h.ljust(20) for h in heads))
    for source, d in driver_table(args.subjects, args.seed).items():
        print(f"{source:28s} | " + " | ".join(f"{d[0, i]:.1f} ({d[1, i]:.1f}-{d[2, i]:.1f})".ljust(20)
                                            for i in range(d.shape[1])))
    drift_check()
    print("paper (Section IV C): dominant < 2 m/s2 in general walking at 2.5 and 3.5 mph (extremes 0.2 and 3), "
          "> 10 m/s2 possible jogging at 5.5 mph")


def drift_check(load_ohm: float = 550.0) -> None:
    """Print how far the real walking and running clips wind the spring (nominal model, 550 ohm) as
    they are and with psi's slow part (below 0.75 x the stride) turned out: the slow part is at
    least in part the gravity restoration's uncorrected gyro drift."""
    p = Params.nominal()
    for activity in ("Walking", "Running"):
        raw = (a for n, a in human.read_basicmotions() if n == activity)
        clips = zip(human.basicmotions(activity), raw, strict=True)
        wound = []
        for (_, t), arr in clips:
            f0 = clip_stats(arr[:3].T, arr[3:].T, 10.0)[0]
            wound.append([_wound(run(x, p, load_ohm, x.span_s), p) for x in (t, without_slow_turn(t, f0))])
        w = np.median(wound, axis=0)
        print(f"real {activity}: the spring wound to {100 * w[0]:.0f} % of break-away in 10 s (median), "
              f"{100 * w[1]:.0f} % without psi's slow part")


def _wound(r, p: Params) -> float:
    """The largest spring moment of a run over the break-away moment T_D / eta2 [-]."""
    from mgs_mj.sim.coupling import TR_ALPHA, TR_BETA

    tw = r.trace[:, TR_BETA] - p.eta2 * r.trace[:, TR_ALPHA]
    return float(np.max(np.abs(tw))) * p.k_Nm_per_rad * p.eta2 / p.T_D_Nm


if __name__ == "__main__":
    main()
