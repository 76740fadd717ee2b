"""The paper's checkable claims, as data: :data:`CLAIMS`, one :class:`Claim` each.

A claim names its place in the paper (section, figure or equation), what the paper
says (with its number when it gives one), the function that measures it on a
:class:`~mgs_mj.studies.lab.Lab`, and the rule that decides the verdict from the
measured numbers. Rules were written from the paper's words before the model was run;
they are not tuned to pass. A measurement also says, with numbers, what it saw
beside the verdict (``note``): for a claim the model misses, what the physics or the
excitation would need.

Bench power is the mean over a 40-s run from rest (the paper's bench protocol) unless a claim
says steady state (``Result.steady_power_W``: the first winding discarded, docs/model.md).
Treadmill and Fig. 14/15 power is that of the pre-wound twin (``Outcome.prewound_power_W``: the
spring starts at a seeded twist between the residual a release leaves and break-away, the
steady state): the paper's subjects did the tasks in sequence wearing the device, so no task
started with the spring relaxed (Section IV C). The from-rest numbers are shown beside.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.stats import ttest_ind

from mgs_mj.motion import human
from mgs_mj.studies.day import day_energy
from mgs_mj.studies.lab import (
    BENCH_AMPS_DEG,
    BENCH_FREQS_HZ,
    BENCH_LOADS_OHM,
    HARD_BENCH,
    TREADMILL,
    UW,
    Lab,
    Measured,
    cv,
    powers,
    zeroed,
)

JUMP_UJ = 90.0
"""Section III A: "the expectation of power output from a single spring jump is about 90 uJ"."""
JOG_UW = 500.0
"""Section V: jogging "with approximately 500 uW output on average"."""


@dataclasses.dataclass(frozen=True)
class Claim:
    """One checkable claim of the paper.

    Attributes:
        id: short name; section: where the paper says it ("III A", "V, Fig. 15").
        paper: the paper's statement (its number when it gives one).
        measure: measures it on a :class:`Lab`.
        rule: the verdict's rule, in words; holds: the rule on ``Measured.values``.
        qualitative: the paper gives no number or no place (the rule checks direction only).
    """

    id: str
    section: str
    paper: str
    measure: Callable[[Lab], Measured]
    rule: str
    holds: Callable[[dict[str, Any]], bool]
    qualitative: bool = False


# ---- bench (Sections III A, IV A, IV B) ------------------------------------------------------
def jump_energy(lab: Lab) -> Measured:
    """Mean single-release energy into 550 and 1200 ohm [J]; the bench's 1.25 Hz / 25 deg beside."""
    e = {f"E_{r:g}_J": float(lab.releases(r).mean()) for r in BENCH_LOADS_OHM}
    b = {f"bench_{r:g}_J": lab.bench(1.25, 25.0, r).mean_jump_energy_J for r in BENCH_LOADS_OHM}
    return Measured({**e, **b}, f"release {e['E_550_J'] * UW:.1f} / {e['E_1200_J'] * UW:.1f} uJ (550 / 1200 ohm); "
                                f"bench 1.25 Hz/25 deg {b['bench_550_J'] * UW:.1f} / {b['bench_1200_J'] * UW:.1f}")


JUMP_LOADS_OHM = (200.0, 500.0, 800.0, 1200.0, 1500.0, 3000.0)


def jump_energy_load(lab: Lab) -> Measured:
    """Single-release energy over loads of 200-3000 ohm [J]."""
    e = [float(lab.releases(r).mean()) for r in JUMP_LOADS_OHM]
    best = JUMP_LOADS_OHM[int(np.argmax(e))]
    inside = [(v, r) for r, v in zip(JUMP_LOADS_OHM, e, strict=True) if 500.0 <= r <= 1500.0]
    worst = min(inside)
    return Measured({"loads_ohm": list(JUMP_LOADS_OHM), "E_J": e, "best_ohm": best,
                     "inside_over_best": worst[0] / max(e)},
                    ", ".join(f"{r:g}: {v * UW:.0f}" for r, v in zip(JUMP_LOADS_OHM, e, strict=True)) + " uJ",
                    f"the release energy peaks near {best:g} ohm; {worst[1]:g} ohm gets "
                    f"{100 * worst[0] / max(e):.0f} % of it (the rule asks >= 85 % across 500-1500 ohm)")


def loads_on_bench(lab: Lab) -> Measured:
    """Bench-grid power at 1200 over 550 ohm (hybrid), summed over the grid."""
    p550, p1200 = zeroed(lab.grid(550.0)), zeroed(lab.grid(1200.0))
    ratio = float(p1200.sum() / p550.sum()) if p550.sum() > 0 else float("nan")
    s550, s1200 = (sum(lab.bench(f, a, r).steady_power_W for f in BENCH_FREQS_HZ for a in BENCH_AMPS_DEG)
                   for r in BENCH_LOADS_OHM)
    steady = s1200 / s550 if s550 > 0 else float("nan")
    wins = int(np.sum(p1200 > p550))
    live = int(np.sum((p550 > 0) | (p1200 > 0)))
    return Measured({"ratio_1200_550": ratio, "steady_ratio_1200_550": steady, "points_1200_higher": wins,
                     "points_nonzero": live},
                    f"P1200/P550 = {ratio:.3f} over the grid (steady state {steady:.3f}); 1200 ohm higher at {wins} "
                    f"of {live} non-zero points")


def grid_zeros(lab: Lab) -> Measured:
    """Which bench-grid points give no power (hybrid, both loads)."""
    g = {r: zeroed(lab.grid(r)) for r in BENCH_LOADS_OHM}
    low = [i for i, f in enumerate(BENCH_FREQS_HZ) if f <= 0.91]
    zero_low = all(bool(np.all(g[r][low] == 0.0)) for r in g)
    top = min(g[r][-1, -1] for r in g)
    zeros = [f"{f:g}/{a:g}" for i, f in enumerate(BENCH_FREQS_HZ) for j, a in enumerate(BENCH_AMPS_DEG)
             if g[550.0][i, j] == 0.0 and g[1200.0][i, j] == 0.0]
    return Measured({"zero_at_0.8_0.91": zero_low, "P_top_W": top, "zero_points": zeros,
                     "grid_550_W": g[550.0].tolist(), "grid_1200_W": g[1200.0].tolist()},
                    f"zero at {len(zeros)} of 12 (Hz/deg: {', '.join(zeros)}); 1.25/25: {top * UW:.1f} uW")


def grid_trends(lab: Lab) -> Measured:
    """Does hybrid bench power rise with amplitude and frequency? (tolerance 2 % of the top)"""
    falls = []
    for r in BENCH_LOADS_OHM:
        g = zeroed(lab.grid(r))
        tol = 0.02 * g.max()
        falls += [f"{r:g} ohm {BENCH_FREQS_HZ[i]:g}->{BENCH_FREQS_HZ[i + 1]:g} Hz at {a:g} deg"
                  for j, a in enumerate(BENCH_AMPS_DEG) for i in range(len(BENCH_FREQS_HZ) - 1)
                  if g[i + 1, j] < g[i, j] - tol]
        falls += [f"{r:g} ohm {BENCH_AMPS_DEG[j]:g}->{BENCH_AMPS_DEG[j + 1]:g} deg at {f:g} Hz"
                  for i, f in enumerate(BENCH_FREQS_HZ) for j in range(len(BENCH_AMPS_DEG) - 1)
                  if g[i, j + 1] < g[i, j] - tol]
    return Measured({"falls": falls}, "monotone rise in both" if not falls else f"falls: {'; '.join(falls)}")


def occasional_pulses(lab: Lab) -> Measured:
    """Steady-state pulses at 0.91 Hz over long runs (1200 ohm, hybrid): the releases after the
    first one, their rate per drive cycle after it, and how close the spring came to break-away."""
    T = lab.scale.long_bench_s
    runs = {a: lab.bench(0.91, a, 1200.0, duration_s=T) for a in BENCH_AMPS_DEG}
    steady = {a: max(o.n_jumps - 1, 0) for a, o in runs.items()}
    rate = {a: steady[a] / (0.91 * (T - o.steady_from_s)) if steady[a] else 0.0 for a, o in runs.items()}
    wound = max(o.wound_frac for o in runs.values())
    first = {a: o.steady_from_s for a, o in runs.items() if o.n_jumps}
    txt = ", ".join(f"{a:g} deg: {o.n_jumps}" for a, o in runs.items())
    note = (f"first release after {', '.join(f'{t:.0f} s ({a:g} deg)' for a, t in first.items())}: from rest a "
            f"{lab.scale.bench_s:g}-s run sees none" if first else
            f"the spring reaches at most {100 * wound:.0f} % of its break-away moment in {T:g} s at 0.91 Hz")
    return Measured({"steady_pulses_per_cycle": {str(a): v for a, v in rate.items()},
                     "steady_pulses": {str(a): n for a, n in steady.items()},
                     "n_jumps": {str(a): o.n_jumps for a, o in runs.items()}, "wound_frac": wound, "duration_s": T},
                    f"jumps in {T:g} s: {txt} ({sum(steady.values())} after the first winding)", note)


def coulomb_cutoff(lab: Lab) -> Measured:
    """At the weakest grid point: the weight's relative RMS speed, hybrid vs viscous-only (1200 ohm)."""
    h, v = lab.bench(0.8, 12.5, 1200.0, "hybrid"), lab.bench(0.8, 12.5, 1200.0, "viscous")
    return Measured({"phid_rms_hybrid": h.phid_rms_rad_s, "phid_rms_viscous": v.phid_rms_rad_s,
                     "P_hybrid_W": float(zeroed(np.array(h.mean_power_W)))},
                    f"0.8 Hz/12.5 deg: weight RMS {h.phid_rms_rad_s:.3f} rad/s hybrid vs {v.phid_rms_rad_s:.3f} "
                    f"viscous; hybrid {h.mean_power_W * UW:.2f} uW")


def viscous_overpredicts(lab: Lab) -> Measured:
    """Viscous-only vs hybrid on the 1200-ohm grid: zeros and the weak points (0.8, 0.91 Hz)."""
    h, v = zeroed(lab.grid(1200.0, "hybrid")), zeroed(lab.grid(1200.0, "viscous"))
    low = [i for i, f in enumerate(BENCH_FREQS_HZ) if f <= 0.91]
    over = int(np.sum(v[low] > h[low]))
    wound = {d: lab.bench(0.91, 25.0, 1200.0, d).wound_frac for d in ("hybrid", "viscous")}
    T = lab.scale.long_bench_s
    steady = {d: lab.bench(0.91, 25.0, 1200.0, d, duration_s=T).steady_power_W for d in ("hybrid", "viscous")}
    note = (f"at 0.91 Hz / 25 deg the viscous-only weight winds the spring to {100 * wound['viscous']:.0f} % of its "
            f"break-away moment in {lab.scale.bench_s:g} s (hybrid {100 * wound['hybrid']:.0f} %): it winds more, "
            f"but a run from rest ends before the first release; over {T:g} s the steady state is "
            f"{steady['viscous'] * UW:.2f} uW viscous-only against {steady['hybrid'] * UW:.2f} uW hybrid")
    return Measured({"viscous_zeros": int(np.sum(v == 0.0)), "weak_over": over, "weak_points": v[low].size,
                     "grid_viscous_W": v.tolist(), "wound_frac_091_25": wound, "steady_091_25_W": steady},
                    note=note,
                    model=f"viscous-only zero at {int(np.sum(v == 0.0))} of 12 points; above hybrid at {over} of "
                    f"{v[low].size} weak points (max {v[low].max() * UW:.1f} uW)")


def extended_jumps(lab: Lab) -> Measured:
    """Extended jumps on the bench, from the grid's top setting upward (1200 ohm)."""
    n = {f"{f:g} Hz/{a:g} deg": lab.bench(f, a, 1200.0, duration_s=lab.scale.hard_s) for f, a in HARD_BENCH}
    first = next((k for k, o in n.items() if o.n_extended), None)
    txt = ", ".join(f"{k}: {o.n_extended}/{o.n_jumps}" for k, o in n.items())
    return Measured({"extended": {k: o.n_extended for k, o in n.items()}, "first": first},
                    f"extended/all: {txt}")


# ---- human motion (Sections IV C, V) -----------------------------------------------------------
def _load_test(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(ratio of means b/a (nan for a zero mean a), Welch's t-test p (1 when all equal))."""
    ratio = float(b.mean() / a.mean()) if a.mean() > 0 else float("nan")
    return ratio, float(ttest_ind(a, b, equal_var=False).pvalue) if np.ptp(np.r_[a, b]) > 0 else 1.0


def human_loads(lab: Lab) -> Measured:
    """Treadmill wrist power at 1200 vs 550 ohm, pre-wound (from rest beside): ratio of means and
    Welch's t-test p."""
    out, txt = {}, []
    for task in TREADMILL:
        g550, g1200 = lab.group(task, load_ohm=550.0), lab.group(task, load_ohm=1200.0)
        a, b = powers(g550, "prewound"), powers(g1200, "prewound")
        ratio, p = _load_test(a, b)
        rest_ratio, rest_p = _load_test(powers(g550), powers(g1200))
        out[task] = {"P550_W": float(a.mean()), "P1200_W": float(b.mean()), "ratio": ratio, "p": p,
                     "rest_ratio": rest_ratio, "rest_p": rest_p}
        txt.append(f"{task} x{ratio:.2f} (p {p:.2f}; from rest x{rest_ratio:.2f})")
    return Measured(out, "1200/550 pre-wound: " + ", ".join(txt))


def imu_amplitudes(lab: Lab) -> Measured:
    """Wrist in-plane acceleration amplitude at the dominant frequency, synthetic subjects and the
    real BasicMotions clips [m/s^2]."""
    out = {}
    for task in (*TREADMILL, "walk_real", "run_real"):
        try:
            fa = lab.amplitudes(task)
        except FileNotFoundError:
            continue
        out[task] = {"f_median_hz": float(np.median(fa[:, 0])), "a_median": float(np.median(fa[:, 1])),
                     "a_min": float(fa[:, 1].min()), "a_max": float(fa[:, 1].max())}
    stride = {t: float(np.median([human.subject_swing(human.TREADMILL_MPH[t], i).cadence_hz
                                  for i in range(lab.scale.subjects)])) for t in TREADMILL}
    for t in TREADMILL:
        out[t]["stride_hz"] = stride[t]
    note = "; ".join(f"{t} peaks at {out[t]['f_median_hz']:.2f} Hz, x{out[t]['f_median_hz'] / stride[t]:.1f} its "
                     f"{stride[t]:.2f} Hz arm swing" for t in TREADMILL)
    return Measured(out, ", ".join(f"{t} {v['a_median']:.1f} ({v['a_min']:.1f}-{v['a_max']:.1f}) m/s2 at "
                                   f"{v['f_median_hz']:.2f} Hz" for t, v in out.items()),
                    note + " (x1: the arm swing dominates; x2: the trunk's bounce and the swing's centripetal part; "
                    "the swing is calibrated by experiments/motion_calibration.py)")


def _amplitudes_hold(v: dict) -> bool:
    walk = [v[t] for t in ("slow_walk", "fast_walk")]
    return (all(w["a_median"] < 2.0 and w["a_min"] >= 0.2 and w["a_max"] <= 3.0 for w in walk)
            and v["jog"]["a_max"] > 10.0)


SWING_FACTORS = (1.0, 2.0)
"""Jogging shoulder-swing amplitudes, x the synthetic subject's, of the what-it-would-take scan."""


def swing_scan(lab: Lab, factors: tuple[float, ...] = SWING_FACTORS) -> dict[float, tuple[float, float, float]]:
    """factor -> (mean power [W], weight RMS speed [rad/s], jumps per second [1/s]) of the Fig. 14/15
    jogging subjects (550 ohm) with their shoulder swing amplitude multiplied by ``factor``."""
    s = lab.scale
    out = {}
    for f in factors:
        runs = []
        for i in range(s.design_subjects):
            sw = human.subject_swing(human.TREADMILL_MPH["jog"], i)
            table = human.arm_swing_imu(dataclasses.replace(sw, amp_deg=sw.amp_deg * f), "wrist", s.design_s)
            runs.append(lab.run(table, 550.0, s.design_s))
        out[f] = (float(powers(runs).mean()), float(np.mean([o.phid_rms_rad_s for o in runs])),
                  float(np.mean([o.n_jumps for o in runs])) / s.design_s)
    return out


def jogging_power(lab: Lab) -> Measured:
    """Mean wrist jogging power (550 ohm), steady state beside, the real running clips, and what
    500 uW would take: releases per second, and whether a larger arm swing gets there."""
    jog = lab.group("jog")
    p, ps, p0 = powers(jog, "prewound"), powers(jog, "steady"), powers(jog)
    try:
        real = float(powers(lab.group("run_real")).mean())
    except FileNotFoundError:
        real = float("nan")
    w = float(np.mean([o.phid_rms_rad_s for o in jog]))
    rate = float(np.mean([o.prewound_n_jumps for o in jog])) / lab.scale.human_s
    e_jump = float(np.nanmean([o.mean_jump_energy_J for o in jog]))
    scan = swing_scan(lab)
    big = max(scan)
    note = (f"500 uW is x{JOG_UW / (p.mean() * UW):.1f} the model: {JOG_UW / (e_jump * UW):.1f} releases/s of "
            f"{e_jump * UW:.0f} uJ against {rate:.1f}/s; the weight moves at {w:.1f} rad/s RMS. A x{big:g} shoulder "
            f"swing gives {scan[big][0] * UW:.0f} uW ({scan[big][2]:.1f} releases/s, weight {scan[big][1]:.1f} "
            f"rad/s RMS): in this model a stronger swing barely speeds the weight up, so more excitation alone "
            f"does not reach 500 uW")
    return Measured({"P_W": float(p.mean()), "P_rest_W": float(p0.mean()), "P_steady_W": float(ps.mean()),
                     "min_W": float(p.min()),
                     "max_W": float(p.max()), "P_real_run_W": real, "phid_rms_rad_s": w, "releases_per_s": rate,
                     "swing_scan": {str(f): v for f, v in scan.items()}},
                    f"{p.mean() * UW:.0f} uW pre-wound (range {p.min() * UW:.0f}-{p.max() * UW:.0f}; from rest "
                    f"{p0.mean() * UW:.0f}, first winding discarded {ps.mean() * UW:.0f}); real running "
                    f"{real * UW:.0f} uW from rest", note)


def consistency(lab: Lab) -> Measured:
    """Coefficient of variation of wrist power between subjects, per treadmill task (550 ohm),
    pre-wound (from rest beside)."""
    c = {task: cv(powers(lab.group(task), "prewound")) for task in TREADMILL}
    c0 = {task: cv(powers(lab.group(task))) for task in TREADMILL}
    return Measured({"cv": c, "cv_rest": c0}, "CV pre-wound " + ", ".join(f"{t} {v:.2f}" for t, v in c.items())
                    + "; from rest " + ", ".join(f"{t} {v:.2f}" for t, v in c0.items()))


def walking_zero(lab: Lab) -> Measured:
    """Share of walking subjects with no power, and the spread (550 ohm, wrist), pre-wound (from
    rest beside)."""
    out = {}
    for task in ("slow_walk", "fast_walk"):
        g = lab.group(task)
        p, p0 = powers(g, "prewound"), powers(g)
        out[task] = {"zero_share": float(np.mean(p == 0.0)), "cv": cv(p), "max_W": float(p.max()),
                     "rest_zero_share": float(np.mean(p0 == 0.0)), "rest_cv": cv(p0),
                     "releases": int(sum(o.prewound_n_jumps for o in g)),
                     "wound_frac_median": float(np.median([o.wound_frac for o in g]))}
    try:
        real = [o.wound_frac for o in lab.group("walk_real")]
        seen = (f"; the real BasicMotions walking clips wind it to {100 * np.median(real):.0f} % (up to "
                f"{100 * max(real):.0f} %) in their 10 s")
    except FileNotFoundError:
        seen = ""
    return Measured(out, ", ".join(f"{t}: {100 * v['zero_share']:.0f} % zero, CV {v['cv']:.2f} pre-wound "
                                   f"(from rest {100 * v['rest_zero_share']:.0f} %)" for t, v in out.items()),
                    "; ".join(f"{t}: {v['releases']} releases pre-wound; from rest the median subject winds the "
                              f"spring to {100 * v['wound_frac_median']:.0f} % of break-away"
                              + (", no subject releases: no spread" if v["max_W"] == 0 else "")
                              for t, v in out.items()) + seen)


def upper_arm(lab: Lab) -> Measured:
    """Median upper-arm power over mean wrist power per treadmill task (550 ohm), as the paper reports,
    pre-wound (from rest beside)."""
    out = {}
    speed = {loc: float(np.mean([o.phid_rms_rad_s for o in lab.group("jog", loc)])) for loc in ("wrist", "upper_arm")}
    for task in TREADMILL:
        gw, ga = lab.group(task), lab.group(task, "upper_arm")
        w, a = powers(gw, "prewound"), powers(ga, "prewound")
        out[task] = {"wrist_W": float(w.mean()), "arm_W": float(np.median(a)),
                     "ratio": float(np.median(a) / w.mean()) if w.mean() > 0 else float("nan"),
                     "rest_wrist_W": float(powers(gw).mean()), "rest_arm_W": float(np.median(powers(ga)))}
    return Measured(out, ", ".join(f"{t} {v['arm_W'] * UW:.1f} vs {v['wrist_W'] * UW:.1f} uW (from rest "
                                   f"{v['rest_arm_W'] * UW:.1f} vs {v['rest_wrist_W'] * UW:.1f})"
                                   for t, v in out.items()) + " pre-wound",
                    f"jogging: the upper-arm weight moves at {speed['upper_arm']:.1f} rad/s RMS against "
                    f"{speed['wrist']:.1f} on the wrist. {_percussion_note()}")


def _percussion_note(task: str = "jog", subjects: int = 10) -> str:
    """Why a device on the upper arm sees little: a point r from the shoulder on an arm swinging
    at w feels the in-plane specific force tilt by (1 - w^2 r / g) times the arm's swing angle
    (gravity's tangential part against the tangential acceleration); near r = g / w^2 nothing."""
    sw = [human.subject_swing(human.TREADMILL_MPH[task], i) for i in range(subjects)]
    w2 = np.array([(2 * np.pi * s.cadence_hz) ** 2 for s in sw])
    r_arm = np.array([human.CUFF_FRAC * s.upper_arm_m for s in sw])
    f_arm = float(np.median(np.abs(1 - w2 * r_arm / human.G)))
    sh = float(np.median([(1 - s.elbow_share) * s.amp_deg for s in sw]))
    return (f"At the {task}'s stride the upper-arm device ({1e2 * np.median(r_arm):.0f} cm below the shoulder) sees "
            f"the specific force tilt by {f_arm:.2f} x the shoulder's {sh:.0f} deg swing (g / w^2 = "
            f"{1e2 * human.G / np.median(w2):.0f} cm, the length of a simple pendulum at that frequency); it "
            f"would need the device near the elbow, or trunk motion in the face plane the synthetic gait does "
            f"not have, to match the wrist")


def deadband_trend(lab: Lab) -> Measured:
    """Fig. 14: mean wrist power (550 ohm) per task at each deadband of the scale [W], pre-wound
    (``P_W``) and from rest (``P_rest_W``)."""
    dbs = lab.scale.deadbands_deg
    runs = {task: [lab.group(task, design=True, deadband_deg=d) for d in dbs] for task in TREADMILL}
    out = {t: [float(powers(g, "prewound").mean()) for g in gs] for t, gs in runs.items()}
    rest = {t: [float(powers(g).mean()) for g in gs] for t, gs in runs.items()}
    fast = dict(zip(dbs, runs["fast_walk"], strict=True))
    jumps = {d: sum(o.prewound_n_jumps for o in g) for d, g in fast.items()}
    wound = {d: float(np.median([o.wound_frac for o in g])) for d, g in fast.items()}
    return Measured({"deadbands_deg": list(dbs), "P_W": out, "P_rest_W": rest,
                     "fast_walk_jumps": {str(d): n for d, n in jumps.items()}},
                    "pre-wound " + "; ".join(f"{t} " + "/".join(f"{v * UW:.1f}" for v in p) for t, p in out.items())
                    + f" uW at {'/'.join(f'{d:g}' for d in dbs)} deg; from rest "
                    + "; ".join(f"{t} " + "/".join(f"{v * UW:.1f}" for v in p) for t, p in rest.items()),
                    f"fast walk, all subjects pre-wound: {jumps[dbs[0]]} releases at {dbs[0]:g} deg, "
                    f"{jumps[dbs[-1]]} at {dbs[-1]:g} deg; from rest the median subject's spring reaches "
                    f"{100 * wound[dbs[0]]:.0f} % of break-away "
                    f"at {dbs[0]:g} deg, {100 * wound[dbs[-1]]:.0f} % at {dbs[-1]:g} deg " + (
                        f"(a smaller deadband winds the spring further, but not to a release in "
                        f"{lab.scale.design_s:g} s)" if wound[dbs[0]] > wound[dbs[-1]] else
                        "(without the deadband's free run-up the weight stalls against the spring)"))


def scaling_doubles(lab: Lab) -> Measured:
    """Fig. 15: mean wrist power (550 ohm) at radius x1.1 over x1.0 per task, pre-wound (from rest beside)."""
    out = {}
    for task in TREADMILL:
        g0, g1 = lab.group(task, design=True), lab.group(task, design=True, radius_scale=1.1)
        p0, p1 = float(powers(g0, "prewound").mean()), float(powers(g1, "prewound").mean())
        r0, r1 = float(powers(g0).mean()), float(powers(g1).mean())
        out[task] = {"P_1.0_W": p0, "P_1.1_W": p1, "ratio": p1 / p0 if p0 > 0 else float("nan"),
                     "rest_ratio": r1 / r0 if r0 > 0 else float("nan"),
                     "releasing": [sum(o.prewound_n_jumps > 0 for o in g) for g in (g0, g1)],
                     "releases": [sum(o.prewound_n_jumps for o in g) for g in (g0, g1)],
                     "releases_rest": [sum(o.n_jumps for o in g) for g in (g0, g1)]}
    note = "; ".join(f"{t}: subjects releasing {v['releasing'][0]} -> {v['releasing'][1]} of {len(g0)}, releases "
                     f"{v['releases'][0]} -> {v['releases'][1]} (from rest {v['releases_rest'][0]} -> "
                     f"{v['releases_rest'][1]})" for t, v in out.items() if t != "jog") + \
        " (x1.0 -> x1.1, pre-wound): the power follows the release count, zero below the threshold and steep above it"
    return Measured(out, "pre-wound " + ", ".join(
        f"{t} x{v['ratio']:.2f} ({v['P_1.0_W'] * UW:.1f}->{v['P_1.1_W'] * UW:.1f} uW; from rest x{v['rest_ratio']:.2f})"
        for t, v in out.items()), note)


def _fig14_walking(v: dict) -> bool:
    return all(p[0] >= 1.2 * p[-1] and p[0] > 0 for t, p in v["P_W"].items() if t != "jog")


def _fig14_jogging(v: dict) -> bool:
    p = v["P_W"]["jog"]
    return p[-1] > 0 and abs(p[0] / p[-1] - 1.0) <= 0.2


CLAIMS: tuple[Claim, ...] = (
    Claim("jump_energy", "III A", "about 90 uJ per spring jump (550 and 1200 ohm)", jump_energy,
          "single release within 15 % of 90 uJ at both loads",
          lambda v: all(abs(v[k] * UW / JUMP_UJ - 1) <= 0.15 for k in ("E_550_J", "E_1200_J"))),
    Claim("jump_load", "III A", "per-pulse energy nearly optimal from about 500 to 1500 ohm", jump_energy_load,
          "every load in 500-1500 ohm gives >= 85 % of the best of 200-3000 ohm",
          lambda v: v["inside_over_best"] >= 0.85),
    Claim("bench_loads", "IV B, Fig. 8", "550 and 1200 ohm nearly identical, 1200 ohm slightly more",
          loads_on_bench, "1.00 < P1200/P550 <= 1.25 summed over the hybrid grid",
          lambda v: 1.0 < v["ratio_1200_550"] <= 1.25),
    Claim("grid_zeros", "IV B, Fig. 8", "no power at weak excitation; 0.91 Hz and below denoted zero", grid_zeros,
          "hybrid power 0 at every 0.8 and 0.91 Hz point, > 0 at 1.25 Hz / 25 deg, both loads",
          lambda v: v["zero_at_0.8_0.91"] and v["P_top_W"] > 0),
    Claim("grid_trends", "IV B, Figs. 8-9", "power rises with amplitude and with frequency", grid_trends,
          "hybrid grid never falls by > 2 % of its top along either axis (both loads)", lambda v: not v["falls"]),
    Claim("pulses_091", "IV B", "0.91 Hz: a pulse only occasionally and inconsistently", occasional_pulses,
          "steady state: at some amplitude >= 1 pulse after the first winding, < 0.2 per drive cycle",
          lambda v: any(v["steady_pulses"][a] > 0 and r < 0.2 for a, r in v["steady_pulses_per_cycle"].items())),
    Claim("coulomb_cutoff", "IV B, eq. (5)", "Coulomb torque holds the weight still at weak excitation: no power",
          coulomb_cutoff, "at 0.8 Hz / 12.5 deg hybrid power 0 and weight RMS speed < 1/2 the viscous-only one",
          lambda v: v["P_hybrid_W"] == 0 and v["phid_rms_hybrid"] < 0.5 * v["phid_rms_viscous"]),
    Claim("viscous_over", "IV B, Fig. 9", "viscous-only: no cut-off, over-predicts weak excitations",
          viscous_overpredicts, "viscous-only power > 0 at every grid point and above hybrid at every weak point",
          lambda v: v["viscous_zeros"] == 0 and v["weak_over"] == v["weak_points"]),
    Claim("extended_jumps", "IV A, Fig. 7", "extended jumps when the weight moves sufficiently fast", extended_jumps,
          "extended jumps appear somewhere from 1.25 Hz / 25 deg upward (where is not given)",
          lambda v: v["first"] is not None, qualitative=True),
    Claim("human_loads", "IV C", "550 vs 1200 ohm on humans: no significant difference (p 0.24-0.91)",
          human_loads, "per treadmill task, Welch p > 0.05 and means within x0.8-1.25 (where > 1 uW)",
          lambda v: all(t["p"] > 0.05 and (t["P550_W"] < 1e-6 or 0.8 <= t["ratio"] <= 1.25) for t in v.values())),
    Claim("imu_amplitudes", "IV C", "wrist X/Y acceleration at the dominant frequency: walking < 2 m/s2 "
          "(0.2-3), jogging beyond 10 m/s2", imu_amplitudes,
          "synthetic walking: median < 2 and every subject within 0.2-3 m/s2; some jogging subject > 10 m/s2",
          _amplitudes_hold),
    Claim("jog_500", "V", "jogging about 500 uW on average (wrist)", jogging_power,
          "mean over synthetic wrist subjects, 550 ohm, within 350-650 uW", lambda v: 350e-6 <= v["P_W"] <= 650e-6),
    Claim("jog_consistent", "IV C", "jogging the most consistent task", consistency,
          "jogging has the smallest between-subject CV of the treadmill tasks (each task with power)",
          lambda v: all(c == c for c in v["cv"].values())
          and v["cv"]["jog"] < min(c for t, c in v["cv"].items() if t != "jog")),
    Claim("walking_zero", "IV C, V", "walking (2.5, 3.5 mph) often zero, large spread", walking_zero,
          ">= 30 % of subjects at zero and CV >= 1 at both walking speeds",
          lambda v: all(t["zero_share"] >= 0.3 and t["cv"] >= 1.0 for t in v.values())),
    Claim("upper_arm", "IV C", "upper arm performs equally well as the wrist on the treadmill", upper_arm,
          "upper-arm median within x0.5-2 of the wrist mean for every task where the wrist gives > 1 uW",
          lambda v: all(0.5 <= t["ratio"] <= 2.0 for t in v.values() if t["wrist_W"] > 1e-6)),
    Claim("fig14_walking", "V, Fig. 14", "walking power rises as the deadband shrinks", deadband_trend,
          "at both walking speeds, mean power at the smallest deadband >= 1.2 x at 10 deg", _fig14_walking),
    Claim("fig14_jogging", "V, Fig. 14", "deadband has no apparent effect on jogging", deadband_trend,
          "jogging power at the smallest deadband within 20 % of that at 10 deg", _fig14_jogging),
    Claim("fig15_doubles", "V, Fig. 15", "a 10 % larger radius doubles walking power (2.5, 3.5 mph)",
          scaling_doubles, "P(1.1)/P(1.0) within 1.5-2.5 at both walking speeds",
          lambda v: all(1.5 <= v[t]["ratio"] <= 2.5 for t in ("slow_walk", "fast_walk"))),
    Claim("daily_energy", "I", "600 mJ/day (Kinetron); ~5 uW average (432 mJ); 1.1 J measured in a day",
          day_energy, "steady-state day within x0.5-2 of 600 mJ (300-1200 mJ)",
          lambda v: 0.3 <= v["steady_J"] <= 1.2),
)
"""Every checkable claim, in the paper's order of argument."""
