"""A day's energy from the MGS for an activity mix, against the daily figures the paper cites.

The day (hours): sleep 8 h (no motion, 0 W, not simulated), standing still 10.25 h
(BasicMotions Standing), office 4 h (seglearn shoulder exercises, the proxy for the
office routine), slow walk 1 h, fast walk 0.5 h (about 3,400 steps), jog 0.25 h
(synthetic arm swing): an office worker's day with a short jog, an assumption, not a
measurement. Each activity's power is the mean over its subjects or clips (wrist,
hybrid damping, 550 ohm). The energy is sum(P x hours x 3600 s). The paper's
Section I cites Kinetron's 600 mJ/day, "roughly 5 uW on a daily average" (432 mJ/day)
and a 1.1-J full-day measurement.
"""

from __future__ import annotations

from mgs_mj.studies.lab import UW, Lab, Measured, powers

MIX_H = {"sleep": 8.0, "still_real": 10.25, "office_real": 4.0, "slow_walk": 1.0, "fast_walk": 0.5, "jog": 0.25}
"""Hours per activity of the assumed day (24 h)."""
KINETRON_J = 0.600
"""Kinetron's claim, J per day (Section I, [11])."""
PAPER_AVG_W = 5e-6
"""The "roughly 5 uW on a daily average basis" of Section I ([12]) [W]."""
MEASURED_DAY_J = 1.1
"""A full-day measurement of the Kinetron MGS cited in Section I ([14]) [J]."""
LOAD_OHM = 550.0
"""The day's load resistance [ohm]."""


def day_energy(lab: Lab) -> Measured:
    """The mix's energy per day, from rest and in steady state [J]; a missing real data set counts 0 W."""
    per, missing = {}, []
    for task, hours in MIX_H.items():
        if task == "sleep":
            continue
        try:
            g = lab.group(task, load_ohm=LOAD_OHM)
        except FileNotFoundError:
            missing.append(task)
            continue
        per[task] = {"hours": hours, "P_W": float(powers(g).mean()), "P_steady_W": float(powers(g, "steady").mean())}
    e = sum(v["P_W"] * v["hours"] for v in per.values()) * 3600.0
    es = sum(v["P_steady_W"] * v["hours"] for v in per.values()) * 3600.0
    jog = per.get("jog", {}).get("P_steady_W", 0.0) * MIX_H["jog"] * 3600.0
    note = (f"{100 * jog / es:.0f} % of the steady day comes from {MIX_H['jog']:g} h of jogging" if es > 0 else "")
    miss = f"; no data for {', '.join(missing)} (0 W)" if missing else ""
    return Measured({"J": e, "steady_J": es, "per_activity": per, "missing": missing},
                    f"{e * 1e3:.0f} mJ/day from rest, {es * 1e3:.0f} steady ({es / 86400 * UW:.1f} uW mean){miss}",
                    note)
