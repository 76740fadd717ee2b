"""Sinusoid-tracking drive: the stepper follows amp sin(2 pi f t) through mgs_mj.control.env.

    python experiments/controller_tracking.py [--freq 1.1] [--amp 25] [--duration 20]
                                              [--aggressive-freq 2.5] [--out out/experiments]

The drive sends, each control step, the reference angle at the end of the step
(the driver then moves there at a constant rate within its limits); the amplitude
rises over ``ramp_s`` with a raised cosine, since a motor at rest cannot take the
sinusoid's full rate at t = 0 without slipping. It is run twice: at the rig's
excitation (it should track to well under 0.5 deg RMS with no missed step), and at
an over-aggressive frequency where the torque the arm needs exceeds the motor's
pull-out torque, so the stepper misses steps and the environment reports them.
Prints what it measured and writes a PNG (arm angle and tracking error vs time).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from mgs_mj.control.controllers import SinusoidDrive, steady_rms, tracking_error


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--freq", type=float, default=1.1, help="drive frequency [Hz]")
    ap.add_argument("--amp", type=float, default=25.0, help="drive amplitude [deg]")
    ap.add_argument("--aggressive-freq", type=float, default=2.5, help="over-aggressive frequency [Hz]")
    ap.add_argument("--duration", type=float, default=20.0, help="episode length [s]")
    ap.add_argument("--load", type=float, default=1200.0, help="load resistance [ohm]")
    ap.add_argument("--out", type=Path, default=Path("out/experiments"), help="output directory")
    args = ap.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mgs_mj.control import env as mgs_env

    runs = {}
    for label, freq in (("rig", args.freq), ("over-aggressive", args.aggressive_freq)):
        env = mgs_env.load(time_limit=args.duration, random=0)
        drive = SinusoidDrive(freq, args.amp, env.control_timestep(), load_ohm=args.load)
        out = mgs_env.rollout(env, drive)
        runs[label] = (freq, drive, out)
        err = np.degrees(tracking_error(out, drive))
        sel = out["time"] >= drive.ramp_s
        print(f"{label:>16}: {freq:g} Hz / {args.amp:g} deg for {args.duration:g} s: tracking error after the "
              f"{drive.ramp_s:g}-s ramp {math.degrees(steady_rms(out, drive)):.3f} deg RMS, "
              f"{np.max(np.abs(err[sel])):.3f} deg max; missed steps {int(out['missed_steps'][-1, 0])}; "
              f"{int(out['jumps'][-1, 0])} jumps, {out['harvested_energy'][-1, 0] * 1e6:.1f} uJ to "
              f"{args.load:g} ohm")

    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for ax, label in ((axes[0], "rig"), (axes[2], "over-aggressive")):
        freq, drive, out = runs[label]
        t = out["time"]
        ax.plot(t, np.degrees([drive.reference(x) for x in t]), "k--", lw=0.7, label="reference")
        ax.plot(t, np.degrees(out["arm_angle"][:, 0]), lw=0.9, label="arm (MuJoCo)")
        ax.set_ylabel("arm angle [deg]")
        ax.set_title(f"{label}: {freq:g} Hz / {args.amp:g} deg", fontsize=10)
    freq, drive, out = runs["rig"]
    axes[1].plot(out["time"], np.degrees(tracking_error(out, drive)), lw=0.8)
    axes[1].set_ylabel("arm - reference [deg]")
    axes[1].set_title(f"rig: tracking error ({math.degrees(steady_rms(out, drive)):.3f} deg RMS after the ramp)",
                      fontsize=10)
    for label, (freq, _, out) in runs.items():
        axes[3].plot(out["time"], out["missed_steps"][:, 0], lw=1.0, label=f"{label} ({freq:g} Hz)")
    axes[3].set_ylabel("missed full steps [-]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    for ax in (axes[0], axes[2], axes[3]):
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "controller_tracking.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
