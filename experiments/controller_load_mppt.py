"""Load controller that finds the best load while running (perturb and observe).

    python experiments/controller_load_mppt.py [--duration 120] [--freq 1.25] [--amp 25]
                                               [--start 1200] [--out out/experiments]

The arm runs the sinusoid-tracking drive of ``controller_tracking.py``; the load
controller watches the environment's ``jumps`` and ``harvested_energy``. The
energy arrives in spring jumps, so it measures the harvest rate jump end to jump
end: the energy of ``window_jumps`` complete jumps over the time they took, all at
one load. After each window it perturbs the load by a factor exp(step) and keeps
going the same way while the rate rises, turns round (and shortens the step) when
it falls. Rate rather than energy per jump, because a load that lets the rotor
run further unwinds the spring further per jump: more energy per jump, fewer
jumps, and the spring then works at a lower torque (with a quarter of the nominal
rotor drag, energy per jump peaks at 2-3x the load that maximises power).

It is compared with fixed loads on the same excitation (same drive, same seed) for
two generators: the nominal one, where the paper's 1200 ohm is within 0.3 % of the
best load (about 1400 ohm), so no controller can do much better and the run shows
only that perturbing costs little; and the same generator rewound with twice the
turns (flux x2, coil resistance x4), whose dynamics are identical at 4x the load
(best near 5.6 kohm), where the paper's 550 and 1200 ohm are badly matched and
the controller has to find the load.
Prints what it measured and writes a PNG (load and harvest vs time).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mgs_mj.control.controllers import compare_loads, rewound


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--freq", type=float, default=1.25, help="drive frequency [Hz]")
    ap.add_argument("--amp", type=float, default=25.0, help="drive amplitude [deg]")
    ap.add_argument("--duration", type=float, default=120.0, help="episode length [s]")
    ap.add_argument("--start", type=float, default=1200.0, help="controller's first load [ohm]")
    ap.add_argument("--out", type=Path, default=Path("out/experiments"), help="output directory")
    args = ap.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mgs_mj.params import Params

    nominal = Params.nominal()
    # the paper's two loads, and the best fixed load (found by a sweep, unknown to the controller)
    devices = {"nominal generator": (nominal, (550.0, 1200.0, 1400.0)),
               "rewound generator (flux x2, R_c x4)": (rewound(nominal), (550.0, 1200.0, 5600.0))}
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True)
    for col, (name, (params, fixed)) in enumerate(devices.items()):
        runs = compare_loads(params, args.freq, args.amp, args.duration, fixed, args.start)
        print(f"{name}: {args.freq:g} Hz / {args.amp:g} deg, {args.duration:g} s, same drive and seed")
        fixed_e = {r: runs[f"{r:g} ohm fixed"][0]["harvested_energy"][-1, 0] for r in fixed}
        for label, (out, ctl) in runs.items():
            e = out["harvested_energy"][-1, 0]
            extra = ""
            if ctl is not None:
                loads = [row[1] for row in ctl.log]
                versus = ", ".join(f"{100 * (e / fe - 1):+.2f} % vs {r:g} ohm" for r, fe in fixed_e.items())
                extra = (f"; {len(ctl.log)} measurements, load {loads[0]:.0f} -> {ctl.load_ohm:.0f} ohm "
                         f"(median of the last half {np.median(loads[len(loads) // 2:]):.0f} ohm); {versus}")
            print(f"  {label:>16}: {e * 1e6:8.1f} uJ ({e / args.duration * 1e6:.2f} uW), "
                  f"{int(out['jumps'][-1, 0])} jumps{extra}")
            axes[1, col].plot(out["time"], out["harvested_energy"][:, 0] * 1e3, lw=1.0, label=label)
            axes[0, col].plot(out["time"][:-1], out["action"][:, 1], lw=1.0, drawstyle="steps-post", label=label)
        axes[0, col].set_title(name, fontsize=10)
        axes[0, col].set_yscale("log")
        axes[0, col].set_ylabel("load resistance [ohm]")
        axes[1, col].set_ylabel("harvested energy [mJ]")
        axes[1, col].set_xlabel("time [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(f"Perturb-and-observe load control through mgs_mj.control.env ({args.freq:g} Hz / {args.amp:g} deg)")
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "controller_load_mppt.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
