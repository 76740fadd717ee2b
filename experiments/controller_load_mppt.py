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
import math
from pathlib import Path

import numpy as np
from controller_tracking import SinusoidDrive  # the sibling script (experiments/ is on sys.path)


class PerturbObserveLoad:
    """Policy ``time_step -> [arm_target, load_ohm]``: the drive's target, and a load
    found by perturb and observe on the harvest rate between jump ends.

    Args:
        drive: the arm's drive (a :class:`SinusoidDrive`; gives the target and the clock).
        start_ohm: load until the first measurement [ohm].
        step: first perturbation, in ln(ohm) (0.3: x1.35).
        min_step: smallest perturbation, ln(ohm).
        shrink: the step is multiplied by this at every reversal.
        window_jumps: complete jumps per measurement.
        bounds_ohm: (low, high) loads it may choose [ohm].
    Attributes:
        log: one row per measurement: (time s, load ohm, harvest rate W).
    """

    def __init__(self, drive: SinusoidDrive, start_ohm: float = 1200.0, step: float = 0.3, min_step: float = 0.05,
                 shrink: float = 0.6, window_jumps: int = 2, bounds_ohm: tuple[float, float] = (100.0, 20_000.0)):
        self.drive, self.start_ohm = drive, start_ohm
        self.step0, self.min_step, self.shrink, self.window = step, min_step, shrink, window_jumps
        self.lo, self.hi = (math.log(b) for b in bounds_ohm)
        self.log: list[tuple[float, float, float]] = []

    def _restart(self) -> None:
        self.ln_r, self.step, self.direction = math.log(self.start_ohm), self.step0, 1.0
        self.jumps, self.mark, self.p_prev = 0, None, None
        self.log = []

    @property
    def load_ohm(self) -> float:
        """The load it is holding [ohm]."""
        return math.exp(self.ln_r)

    def __call__(self, time_step) -> np.ndarray:
        if time_step.first():
            self._restart()
        target = self.drive.target(time_step)
        t = self.drive.now
        n = int(time_step.observation["jumps"][0])
        if n > self.jumps:
            self.jumps = n
            e = float(time_step.observation["harvested_energy"][0])
            if self.mark is None:  # the first jump ends the start-up wind; measure from here
                self.mark = (t, e, n)
            elif n - self.mark[2] >= self.window:
                rate = (e - self.mark[1]) / (t - self.mark[0])
                self.log.append((t, self.load_ohm, rate))
                if self.p_prev is not None and rate < self.p_prev:
                    self.direction = -self.direction
                    self.step = max(self.min_step, self.step * self.shrink)
                self.p_prev = rate
                self.ln_r = min(max(self.ln_r + self.direction * self.step, self.lo), self.hi)
                self.mark = (t, e, n)
        return np.array([target, self.load_ohm])


def rewound(params):
    """The same generator with twice the turns: flux x2, coil resistance x4."""
    return params.replace(Phi_max_Vs=2 * params.Phi_max_Vs, R_c_ohm=4 * params.R_c_ohm)


def compare(params, freq_hz: float, amp_deg: float, duration_s: float, fixed_ohm, start_ohm: float = 1200.0,
            seed: int = 0) -> dict:
    """Fixed loads and the load controller on one excitation; rollouts keyed by label."""
    from mgs_mj.control import env as mgs_env

    env = mgs_env.load(params=params, time_limit=duration_s, random=seed)
    runs = {}
    for r in fixed_ohm:
        runs[f"{r:g} ohm fixed"] = (mgs_env.rollout(env, SinusoidDrive(freq_hz, amp_deg, env.control_timestep(),
                                                                       load_ohm=r)), None)
    ctl = PerturbObserveLoad(SinusoidDrive(freq_hz, amp_deg, env.control_timestep()), start_ohm=start_ohm)
    runs["P&O controller"] = (mgs_env.rollout(env, ctl), ctl)
    return runs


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
        runs = compare(params, args.freq, args.amp, args.duration, fixed, args.start)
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
