"""The paper's Fig. 15: MGS power vs the weight's radius scale factor at constant thickness.

``Params.scaled(s)``: mass x s^2, eccentricity x s, inertia x s^4; the generator unchanged.
Drives the wrist with the synthetic arm swing of --subjects subjects for the three treadmill
tasks (--duration s each, hybrid damping, --load ohm). For each task a least-squares power law
P = c s^n is fitted to the subjects' mean power (in linear power, all points), and the paper's
claim "a 10 % larger radius doubles walking power" is tested both from the fit (1.1^n) and
directly (mean P at s = 1.1 over mean P at s = 1.0). The bound is fitted the same way.
Writes out/scaling_study/results.csv and scaling.png.

    python experiments/scaling_study.py [--subjects 5] [--duration 60] [--load 550]
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import curve_fit  # noqa: E402

from mgs_mj.studies.experiment import treadmill_study  # noqa: E402

SCALES = (0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5)


def power_law(s: np.ndarray, p: np.ndarray) -> tuple[float, float] | None:
    """Least-squares (c, n >= 0) of p = c s^n over all points, in linear power (so the near-zero
    points of an excitation threshold do not dominate, as they would in log-log); None
    when the power is zero throughout."""
    if not np.any(p > 0):
        return None
    ok = p > 0
    n0, logc0 = np.polyfit(np.log(s[ok]), np.log(p[ok]), 1) if ok.sum() > 1 else (1.0, math.log(p.max()))
    (c, n), _ = curve_fit(lambda x, c, n: c * x**n, s, p, p0=(math.exp(logc0), float(np.clip(n0, 0.5, 50))),
                          bounds=([0.0, 0.0], [np.inf, 100.0]), maxfev=20000)
    return float(c), float(n)


def main() -> int:
    args, specs, by_key = treadmill_study("scaling_study", __doc__.splitlines()[0], "radius_scale", SCALES)
    s_arr = np.array(SCALES)
    fig, ax = plt.subplots(figsize=(7, 4.8))
    fine = np.linspace(min(SCALES), max(SCALES), 100)
    print(f"{'task':<10} {'quantity':<6} " + " ".join(f"{'s=' + format(s, 'g'):>9}" for s in SCALES)
          + "  fit n    1.1^n  direct P(1.1)/P(1.0)")
    for i, (task, task_specs) in enumerate(specs.items()):
        c = f"C{i}"
        for what, col, style in (("MGS", "mean_power_W", "o"), ("bound", "bound_W", "s")):
            mean = np.array([np.mean([by_key[s.key][col] for s in task_specs if dict(s.params)["radius_scale"] == k])
                             for k in SCALES]) * 1e6
            fit = power_law(s_arr, mean)
            i1, i0 = SCALES.index(1.1), SCALES.index(1.0)
            direct = mean[i1] / mean[i0] if mean[i0] > 0 else float("nan")
            fit_txt = f"{fit[1]:6.2f} {1.1 ** fit[1]:8.2f}" if fit else f"{'-':>6} {'-':>8}"
            print(f"{task:<10} {what:<6} " + " ".join(f"{v:9.2f}" for v in mean) + f"  {fit_txt}  {direct:10.2f}")
            ax.plot(s_arr, mean, style, color=c, alpha=1.0 if what == "MGS" else 0.5,
                    label=f"{task} {what}" + (f" (fit n = {fit[1]:.1f})" if fit else " (no fit: all zero)"))
            if fit:
                ax.plot(fine, fit[0] * fine ** fit[1], "-" if what == "MGS" else "--", color=c,
                        alpha=1.0 if what == "MGS" else 0.5)
    ax.set_xlabel("weight radius scale factor s [-]")
    ax.set_ylabel("mean power [uW]")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_ylim(bottom=0)
    ax.set_title(f"Power vs weight radius (constant thickness), wrist, {args.subjects} subjects (cf. Fig. 15)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "scaling.png", dpi=120)
    print("paper (Section V): for walking at 2.5 and 3.5 mph a 10 % larger radius doubles the power "
          "(1.1^n = 2 means n = 7.3); compare the 1.1^n and direct columns above")
    print(f"wrote {args.out / 'scaling.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
