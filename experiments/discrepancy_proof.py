"""Blinded proof of ``mgs-mj diagnose``: hidden effects in synthetic recordings, found or not.

Each case is the nominal model plus one hidden effect drawn from the seed (kind and
size), or none (a control), simulated for 4-6 recordings (bench-top conditions from
weak to strong, 550 / 1200 ohm, 10-20 s; IMU arm swings where the effect needs them),
with measurement errors (5-20 mV white voltage noise, a gain error of up to 2 % in
half the cases, 20 or 25 kHz sampling), written as mgs-recording/1 directories and
diagnosed without being told anything. Some recordings are made by another
integrator: a 4x finer step, or the independent scipy reference
(:mod:`mgs_mj.sim.reference`, paper model, bench only), with or without an effect.
Case 0 is the paper's own story: a viscous-only baseline against data with Coulomb
friction on the weight (hybrid damping, T_c = 7.5e-5 N m). With ``--leave-one-out`` the
hidden family is removed from the named list (its cell of the effect grammar stays, as
a generated candidate without the hand-written name): the answer is right when it names
the hidden effect's place and form.

Prints a confusion table (true x found: "none", a confidently named effect, "ambiguous" or
"unexplained"), each effect case scored right / honest (unexplained, or ambiguous with a
truth among each named effect's rivals) / missed / confident wrong, the parameter recovery,
the held-out gains and the time per case. Cases are independent, run in parallel
(``--workers``) and saved one JSON file each under ``--out``; a rerun skips the
cases already there (resumable).

    python experiments/discrepancy_proof.py --cases 28 --seed 1 --workers 2
    python experiments/discrepancy_proof.py --cases 28 --seed 1 --leave-one-out
"""

from __future__ import annotations

import argparse
import concurrent.futures
import hashlib
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from mgs_mj.diagnose.effects import CATALOGUE
from mgs_mj.diagnose.grammar import by_id, candidates, cell_of
from mgs_mj.diagnose.second import STEP_ERROR
from mgs_mj.diagnose.verdict import top_stages
from mgs_mj.io.atomic import atomic_write_text
from mgs_mj.io.writer import write_recording
from mgs_mj.params import Params
from mgs_mj.sim.reference import ReferenceSolverError
from mgs_mj.sim.simulate import SimulationError
from mgs_mj.studies.executor import open_executor

WEAK = ((1.1, 25.0), (1.25, 18.0), (1.0, 35.0))
STRONG = ((1.25, 25.0), (1.5, 18.0), (1.5, 25.0), (2.0, 18.0))
LOADS = (550.0, 1200.0)
RECOVERY_TOL = 0.2
EFFECT_KINDS = tuple(e.id for e in CATALOGUE)
PAPER_ONLY = ("none", "weight_coulomb", "weight_viscous", "deadband", "spring_stiffness", "detent_torque", "flux")
"""Kinds the scipy reference (paper model) can make."""
PAIR_KINDS = tuple(k for k in EFFECT_KINDS if k != "imu_offset")
"""Kinds combined in two-effect cases (bench recordings: no IMU transform)."""
OOG_MODE_KINDS = ("diode_drop", "adc_clip", "gain_drift", "gear_ratio", "ac_coupling")
"""The out-of-grammar mode's cycle of kinds: effects constructed outside the grammar
(:func:`oog_distortion`), all in the measurement chain (a series diode drop, a clipping
amplifier, a drifting channel gain, an AC-coupled input), and a spring-to-rotor gear ratio
other than 12:60, which was out of the grammar until its transmission-ratio cell (``gear_ratio``)
was added in session 16 and is now scored as an effect in the grammar; it keeps its place in the
cycle (index 3 of every seed draws the case it drew before)."""
OOG_KINDS = tuple(k for k in OOG_MODE_KINDS if k not in {e.id for e in candidates()})
"""The kinds of the cycle that no candidate of the grammar realises: scored honest only as
"unexplained" or an ambiguity."""
MODES = ("single", "leave-one-out", "two-effects", "out-of-grammar", "controls")


def _truth(kind: str, rng: np.random.Generator, base: Params) -> dict[str, float]:
    """Hidden parameter values of an effect of ``kind`` (sizes that leave a clear signature)."""
    up = rng.random() < 0.5

    def rel(name, lo_up, hi_up, lo_dn, hi_dn):
        f = rng.uniform(lo_up, hi_up) if up else rng.uniform(lo_dn, hi_dn)
        return {name: getattr(base, name) * f}

    if kind == "weight_coulomb":
        return rel("T_c_Nm", 1.35, 2.0, 0.4, 0.7)
    if kind == "weight_viscous":
        return {"b_m_Nms": rng.uniform(6e-6, 2.5e-5)}
    if kind == "deadband":
        return {"deadband_deg": rng.uniform(15.0, 24.0) if up else rng.uniform(3.0, 6.0)}
    if kind == "spring_stiffness":
        return rel("k_Nm_per_rad", 1.2, 1.45, 0.7, 0.83)
    if kind == "gear_ratio":  # the draws of the out-of-grammar kind it was
        return rel("eta2", 1.15, 1.3, 0.75, 0.87)
    if kind == "detent_torque":
        return rel("T_D_Nm", 1.12, 1.3, 0.78, 0.9)
    if kind == "flux":
        return rel("Phi_max_Vs", 1.15, 1.4, 0.72, 0.87)
    if kind == "coil_inductance":
        return {"L_coil_H": rng.uniform(0.06, 0.3)}
    if kind == "rotor_quadratic_drag":
        return {"b_gt2_Nms2": rng.uniform(1.5e-12, 8e-12)}
    if kind == "rotor_coulomb":
        return {"T_cgt_Nm": rng.uniform(3e-7, 1.5e-6)}
    if kind == "detent_imbalance":
        return {"detent_asym": rng.uniform(0.12, 0.4)}
    if kind == "imu_offset":
        r, a = rng.uniform(0.06, 0.09), rng.uniform(0, 2 * math.pi)
        return {"r_x_m": r * math.cos(a), "r_y_m": r * math.sin(a)}
    raise ValueError(kind)


def _kind(seed: int, index: int, mode: str, rng: np.random.Generator) -> str:
    """The hidden kind of case ``index``: a catalogue id, "none", "A+B" (two effects at
    different places) or an out-of-grammar kind (:data:`OOG_KINDS`)."""
    if mode == "controls":
        return "none"
    if mode == "two-effects":
        a = list(np.random.default_rng(seed).permutation(PAIR_KINDS))[index % len(PAIR_KINDS)]
        others = [k for k in PAIR_KINDS if cell_of(k)[0] != cell_of(a)[0]]
        return f"{a}+{others[int(rng.integers(len(others)))]}"
    if mode == "out-of-grammar":
        return OOG_MODE_KINDS[index % len(OOG_MODE_KINDS)]
    order = list(np.random.default_rng(seed).permutation(EFFECT_KINDS))
    if index == 0:
        return "weight_coulomb"
    if index % 4 == 1:
        return "none"
    return order[(index - 2 - (index - 1) // 4) % len(order)]


def _oog_truth(kind: str, rng: np.random.Generator, base: Params) -> dict[str, float]:
    """Sizes of a constructed out-of-grammar effect (see :func:`oog_distortion`)."""
    if kind == "diode_drop":
        return {"drop_V": rng.uniform(0.08, 0.2)}
    if kind == "adc_clip":
        return {"clip_fraction": rng.uniform(0.45, 0.7)}
    if kind == "gain_drift":
        return {"gain_drift": rng.uniform(-0.3, -0.15)}
    if kind == "ac_coupling":
        return {"corner_hz": rng.uniform(100.0, 300.0)}
    raise ValueError(kind)


def case_truth(kind: str, index: int, rng: np.random.Generator, base: Params) -> dict[str, float]:
    """Hidden values of case ``index`` of ``kind`` (Params fields, or a distortion's sizes)."""
    if index == 0 and kind == "weight_coulomb" and base.T_c_Nm == 0:
        return {"T_c_Nm": 7.5e-5, "b_m_Nms": 1.5e-6}
    if kind == "none":
        return {}
    if kind in OOG_KINDS:
        return _oog_truth(kind, rng, base)
    return {k: v for part in kind.split("+") for k, v in _truth(part, rng, base).items()}


def _conditions(rng: np.random.Generator, kind: str, short: bool) -> list[dict]:
    """The case's 4-6 recordings: one or two weak bench conditions, then strong ones, then
    the IMU arm swings (three for an IMU offset, else one in a quarter of the cases; --short
    has none, except the IMU offset's three: on the bench it does nothing, so a short case
    without them could only be "none")."""
    n_rec = 4 if short else int(rng.integers(4, 7))
    n_imu = 3 if kind == "imu_offset" else 0 if short else int(rng.random() < 0.25)
    conds = []
    weak = rng.permutation(len(WEAK))[: 1 + int(rng.random() < 0.5 and n_rec - n_imu > 3)]
    for w in weak:
        conds.append({"kind": "benchtop", "freq_hz": WEAK[w][0], "amp_deg": WEAK[w][1]})
    for s in rng.permutation(len(STRONG))[: max(0, n_rec - n_imu - len(conds))]:
        conds.append({"kind": "benchtop", "freq_hz": STRONG[s][0], "amp_deg": STRONG[s][1]})
    for j in range(n_imu):
        conds.append({"kind": "imu", "freq_hz": float(rng.choice([1.3, 1.4, 1.5])),
                      "amp_deg": float(rng.uniform(40, 48)), "mount_deg": float((-60, 0, 60)[j % 3])})
    for c in conds:
        c["load_ohm"] = float(rng.choice(LOADS))
        c["duration_s"] = 10.0 if short else float(rng.integers(10, 21))
    return conds


def _integrator(kind: str, index: int, n_imu: int, short: bool, mode: str) -> str:
    """Which integrator makes the recordings: the controls cycle through the default step,
    a 4x finer one and the scipy reference (paper model, bench only); so do the effect
    cases of the single mode that the reference can make."""
    if mode not in ("single", "leave-one-out"):
        if kind == "none":
            return ("reference", "fine", "default")[index % 3] if n_imu == 0 else "fine"
        return "default" if short else ("default", "fine")[index % 2]
    paper_only = kind in PAPER_ONLY and n_imu == 0
    if kind == "none":
        return "reference" if short else ("default", "fine", "reference")[(index // 4) % 3]
    if short:
        return "default"
    return ("fine", "", "default", "reference" if paper_only else "default")[index % 4]


def case_spec(seed: int, index: int, short: bool = False, mode: str = "single") -> dict:
    """The blinded case ``index`` of ``seed`` in ``mode`` (one of :data:`MODES`; independent
    of how many cases are run). Single mode: case 0 is the paper's story (viscous
    baseline), every fourth a control."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    classic = mode in ("single", "leave-one-out")  # these draw as before the other modes existed
    rng = np.random.default_rng([seed, index] if classic else [seed, index, MODES.index(mode)])
    kind = _kind(seed, index, mode, rng)
    baseline = "viscous" if index == 0 and classic else "hybrid"
    base = Params.nominal(baseline)
    truth = case_truth(kind, index, rng, base)
    conds = _conditions(rng, kind, short)
    n_imu = sum(c["kind"] == "imu" for c in conds)
    integrator = _integrator(kind, index, n_imu, short, mode)
    spec = {"seed": seed, "index": index, "kind": kind, "baseline": baseline, "truth": truth,
            "conditions": conds, "integrator": integrator,
            "noise_v": float(rng.uniform(0.005, 0.02)),
            "gain": float(1 + rng.uniform(-0.02, 0.02)) if rng.random() < 0.5 else 1.0,
            "rate_hz": 25_000.0 if rng.random() < 0.25 else 20_000.0}
    if mode != "single":
        spec["mode"] = mode
    return spec


def _spec_key(spec: dict) -> str:
    """The key a saved case is reused under: its spec and the steps of the model runs and of the
    synthetic recordings (a case saved at other steps is run again)."""
    from mgs_mj.diagnose.compare import FINE_STEPS, MODEL_STEPS
    from mgs_mj.diagnose.synth import RECORDING_STEPS

    steps = {"model_steps": MODEL_STEPS, "fine_steps": FINE_STEPS, "recording_steps": RECORDING_STEPS}
    return hashlib.sha256(json.dumps({**spec, **steps}, sort_keys=True).encode()).hexdigest()[:12]


def oog_distortion(kind: str, truth: dict[str, float]):
    """``distort(t, v)`` of an out-of-grammar kind acting on the load voltage (None for any other
    kind): a series diode drop, a clipping amplifier (at a fraction of the recording's clean peak),
    a channel gain drifting linearly over the run, or an AC-coupled input: a first-order RC
    high-pass of corner ``corner_hz`` (at 100 Hz it takes 5-10 % of a bench run's load energy,
    at 300 Hz 20-40 %: tests/diagnose/test_discrepancy_proof.py)."""
    if kind == "diode_drop":
        return lambda t, v: np.sign(v) * np.maximum(np.abs(v) - truth["drop_V"], 0.0)
    if kind == "adc_clip":
        def clip(t: np.ndarray, v: np.ndarray) -> np.ndarray:
            level = truth["clip_fraction"] * np.abs(v).max()
            return np.clip(v, -level, level)
        return clip
    if kind == "gain_drift":
        return lambda t, v: v * (1.0 + truth["gain_drift"] * t / max(t[-1], 1e-9))
    if kind == "ac_coupling":
        def high_pass(t: np.ndarray, v: np.ndarray) -> np.ndarray:
            rc, dt = 1.0 / (2.0 * math.pi * truth["corner_hz"]), float(t[1] - t[0])
            a = rc / (rc + dt)
            return lfilter([a, -a], [1.0, -a], v)
        return high_pass
    return None


def truth_params(spec: dict) -> Params:
    """The parameters the case's recordings are made with: its baseline with the hidden Params
    fields set (a viscous baseline's recordings start from the hybrid set: the paper's story)."""
    base = Params.nominal(spec["baseline"])
    fields = {k: v for k, v in spec["truth"].items() if hasattr(base, k)}
    return Params.nominal("hybrid").replace(**fields) if base.T_c_Nm == 0 else base.replace(**fields)


def make_recordings(spec: dict, tmp: Path) -> tuple[list[Path], list[str]]:
    """Simulate and write the case's recordings; returns their directories and the integrators used."""
    from mgs_mj.diagnose.synth import Condition, make_recording

    truth = spec["truth"]
    params = truth_params(spec)
    offset = (truth.get("r_x_m", 0.0), truth.get("r_y_m", 0.0))
    distort = oog_distortion(spec["kind"], truth)
    dirs, used = [], []
    for j, c in enumerate(spec["conditions"]):
        cond = Condition(**c)
        integ = spec["integrator"] if not (spec["integrator"] == "reference" and cond.kind == "imu") else "fine"
        kw = dict(imu_offset_m=offset, noise_v=spec["noise_v"], gain=spec["gain"], rate_hz=spec["rate_hz"],
                  seed=1000 * spec["index"] + j, label=f"case {spec['index']} run {j}", distort=distort)
        try:
            rec = make_recording(cond, params, integrator=integ, **kw)
        except (ReferenceSolverError, SimulationError) as exc:
            # the scipy reference gave up, or the default step failed its guards (rotor dry
            # friction at 1.25 Hz / 18 deg breaks the 5 % audit): make it with the fine step
            if integ == "fine":
                raise
            print(f"  case {spec['index']} run {j}: {integ} failed ({exc}); using the fine step", flush=True)
            integ = "fine"
            rec = make_recording(cond, params, integrator=integ, **kw)
        used.append(integ)
        dirs.append(write_recording(tmp / f"run-{j}", rec))
    return dirs, used


def measured_case(spec: dict) -> tuple[list, list[str]]:
    """The case's recordings made (in a temporary directory, written and read back as a user's
    would be) and measured as the diagnosis measures them (:func:`mgs_mj.diagnose.compare.measure`),
    with the integrators used: for the scripts that study one case."""
    from mgs_mj.diagnose.compare import measure
    from mgs_mj.diagnose.inputs import load_recordings

    with tempfile.TemporaryDirectory() as tmp:
        dirs, used = make_recordings(spec, Path(tmp))
        accepted, _ = load_recordings(dirs)
    return [measure(rec, name, i) for i, (name, rec) in enumerate(accepted)], used


def _recovery(spec: dict, doc: dict) -> dict[str, float]:
    """Relative errors of the fitted values of the hidden parameters that were named."""
    truth, values = spec["truth"], {}
    for e in doc["effects"]:
        values.update({k: d["value"] for k, d in e["parameters"].items()})
    if "r_x_m" in values and "r_x_m" in truth:
        fr, tr = np.array([values["r_x_m"], values["r_y_m"]]), np.array([truth["r_x_m"], truth["r_y_m"]])
        return {"r_m": float(np.linalg.norm(fr - tr) / np.linalg.norm(tr))}
    return {k: abs(values[k] / v - 1) for k, v in truth.items() if k in values}


def _primary(kind: str) -> str | None:
    """The parameter whose recovery is reported: the first effect's first parameter."""
    if kind == "none" or kind in OOG_KINDS:
        return None
    first = kind.split("+")[0]
    return "r_m" if first == "imu_offset" else by_id(first).params[0].name


def _cpu_s() -> float:
    """CPU time [s] (user + system) of this process and of its children that have ended (a
    diagnosis's pool workers end with it)."""
    import resource

    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def named_candidates(spec: dict) -> list[str] | None:
    """The candidate ids a case's diagnosis may name: a leave-one-out case's hidden family
    removed from the named list (its grammar cell stays); None (every one) otherwise."""
    if spec.get("mode") == "leave-one-out" and spec["kind"] != "none":
        return [e.id for e in candidates(without=[spec["kind"]])]
    return None


def case_arguments(ap: argparse.ArgumentParser) -> None:
    """The arguments that pick one case (``--seed``, ``--index``, ``--mode``, ``--short``), for
    the scripts that study a single proof case (:func:`case_from`)."""
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--index", type=int, default=0)
    ap.add_argument("--mode", choices=MODES, default="single", help="the proof's mode of the case (single)")
    ap.add_argument("--short", action="store_true")


def case_from(args: argparse.Namespace) -> dict:
    """The case picked by :func:`case_arguments` (:func:`case_spec`)."""
    return case_spec(args.seed, args.index, args.short, args.mode)


def run_case(spec: dict, workers: int = 1) -> dict:
    """Simulate the case's recordings, diagnose them blind, score the answer."""
    from mgs_mj.diagnose import diagnose

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="mgs-proof-") as tmp:
        dirs, used = make_recordings(spec, Path(tmp))
        t_gen = time.perf_counter() - t0
        cpu0 = _cpu_s()
        d = diagnose(dirs, spec["baseline"], effects=named_candidates(spec), workers=workers)
        cpu = _cpu_s() - cpu0
    doc = d.to_json()
    found, named = outcome(doc)
    verdict = score(spec["kind"], found, named, groups(doc))
    errors = _recovery(spec, doc) if verdict in ("right", "partial") else {}
    return {"spec": spec, "key": _spec_key(spec), "found": found, "named": named, "correct": verdict == "right",
            "score": verdict, "verdict": doc["verdict"], "effects": [e["id"] for e in doc["effects"]],
            "closest": [c["id"] for c in doc.get("closest", [])], "second": doc["second_effect_search"],
            "parameters": {k: v for e in doc["effects"] for k, v in e["parameters"].items()}, "errors": errors,
            "primary_error": errors.get(_primary(spec["kind"])) if _primary(spec["kind"]) else None,
            "held_out_gain": doc["held_out_gain"], "chi2_before": doc["before"]["chi2"],
            "chi2_after": (doc["after"] or {}).get("chi2"), "n_features": doc["before"]["n_features"],
            "explanation": doc["explanation"],
            "runners_up": [{k: r.get(k) for k in ("effect", "parameters", "chi2", "penalised_chi2", "held_out_gain",
                                                  "why_lost")} for r in doc["runners_up"][:3]],
            "ambiguous_with": [r["id"] for r in doc["ambiguous_with"]],
            "form_rivals": [r["id"] for r in doc["ambiguous_with"] if r["rival_form"]], "groups": groups(doc),
            "diagnose_s": doc["wall_s"], "diagnose_cpu_s": cpu, "generate_s": t_gen, "n_runs": doc["n_runs"],
            "runs_by_stage": doc["runs_by_stage"], "model_steps": doc["model_steps_s"],
            "integrators_used": used,
            "n_recordings": len(spec["conditions"]),
            "recording_s": sum(c["duration_s"] for c in spec["conditions"])}


def outcome(doc: dict) -> tuple[str, list[str]]:
    """(what the diagnosis said, the effects it named): the confidently named effects joined
    by "+" (one, or two when a second was added), "ambiguous" (rivals named beside the
    first), "unexplained" or "none"."""
    if doc["verdict"] != "missing_physics":
        return doc["verdict"], []
    effects = [e["id"] for e in doc["effects"]]
    rivals = [r["id"] for r in doc["ambiguous_with"]]
    return ("ambiguous" if rivals else "+".join(effects)), effects + rivals


def groups(doc: dict) -> list[list[str]]:
    """Each named effect with the rivals listed in its place (``instead_of``), the first's
    including the rivals at other places: what an ambiguity leaves open, effect by effect."""
    return [[e["id"], *(r["id"] for r in doc["ambiguous_with"] if r.get("instead_of", doc["effect"]) == e["id"])]
            for e in doc["effects"]]


SCORES = ("right", "partial", "honest", "missed", "confident_wrong", "false_alarm")


def score(kind: str, found: str, named: list[str], groups: list[list[str]] | None = None) -> str:
    """One of :data:`SCORES`. Controls: right ("none") or false_alarm. In the grammar (one or
    two hidden effects, "A+B"): right (exactly the truths' places and forms named), partial
    (one of two named, nothing else), honest ("unexplained", or an ambiguity naming a truth's
    place and form), missed ("none") or confident_wrong (a mechanism that is not there named
    without doubt, or an ambiguity without any truth). With ``groups`` (:func:`groups`) an
    ambiguity is honest only when every named effect's group holds a truth: a pair whose first
    is right, with rivals, and whose second is wrong, without any, names a wrong mechanism
    without doubt. Out of the grammar there is no right name: honest ("unexplained" or an
    ambiguity), missed or confident_wrong."""
    if kind == "none":
        return "right" if found == "none" else "false_alarm"
    if found == "none":
        return "missed"
    if kind in OOG_KINDS:
        return "honest" if found in ("unexplained", "ambiguous") else "confident_wrong"
    truths = {cell_of(k) for k in kind.split("+")}
    if found == "ambiguous" and groups:
        return "honest" if all(any(cell_of(x) in truths for x in g) for g in groups) else "confident_wrong"
    if found == "unexplained" or (found == "ambiguous" and any(cell_of(x) in truths for x in named)):
        return "honest"
    if found == "ambiguous":
        return "confident_wrong"
    got = {cell_of(x) for x in found.split("+")}
    if got == truths:
        return "right"
    return "partial" if got < truths else "confident_wrong"


def _job(args: tuple[dict, str, int]) -> dict:
    spec, out, workers = args
    res = run_case(spec, workers)
    atomic_write_text(Path(out) / f"case-{spec['seed']}-{spec['index']:03d}.json", json.dumps(res, indent=1) + "\n")
    return res


def _load_done(out: Path, specs: list[dict]) -> dict[int, dict]:
    done = {}
    for s in specs:
        p = out / f"case-{s['seed']}-{s['index']:03d}.json"
        if p.exists():
            try:
                res = json.loads(p.read_text())
            except json.JSONDecodeError:
                continue
            if res.get("key") == _spec_key(s):
                done[s["index"]] = res
    return done


def _confusion(results: list[dict]) -> list[str]:
    """The confusion table (rows: true kind, columns: what was found)."""
    kinds = ["none", *EFFECT_KINDS, "ambiguous", "unexplained"]
    kinds += sorted(({r["found"] for r in results} | {r["spec"]["kind"] for r in results}) - set(kinds))
    present = [k for k in kinds if any(r["spec"]["kind"] == k or r["found"] == k for r in results)]
    width = max(len(k) for k in present) + 1
    lines = ["confusion table (rows: true effect, columns: found)",
             " " * width + " ".join(f"{k[:9]:>9s}" for k in present)]
    for t in present:
        row = [sum(1 for r in results if r["spec"]["kind"] == t and r["found"] == f) for f in present]
        if sum(row):
            lines.append(f"{t:<{width}s}" + " ".join(f"{n:>9d}" for n in row))
    return lines


def _score(r: dict) -> str:
    """A row's score (:func:`score`; rows made before session 11 have no ``groups``)."""
    return score(r["spec"]["kind"], r["found"], r.get("named", []), r.get("groups"))


def _mode(r: dict) -> str:
    """A result row's proof mode (rows of single mode carry none)."""
    return r["spec"].get("mode", "single")


def _rates(results: list[dict]) -> list[str]:
    """The numbers against the issue's targets, by what the case hid."""
    def pct(k: int, n: int) -> str:
        return f"{k}/{n} = {100 * k / max(n, 1):.0f} %"

    controls = [r for r in results if r["spec"]["kind"] == "none"]
    effects = [r for r in results if r["spec"]["kind"] != "none"]
    oog = [r for r in effects if _mode(r) == "out-of-grammar"]
    groups = {"single effects": [r for r in effects if _mode(r) == "single"],
              "leave-one-out (named by place and form)": [r for r in effects if _mode(r) == "leave-one-out"],
              "two effects (both named)": [r for r in effects if _mode(r) == "two-effects"],
              "out of grammar (honest: unexplained or ambiguous)": [r for r in oog if r["spec"]["kind"] in OOG_KINDS],
              "gear ratio (a generated cell, named by place and form)":
                  [r for r in oog if r["spec"]["kind"] not in OOG_KINDS]}
    target = dict(zip(groups, (">= 90 %", ">= 80 %", ">= 70 %", "all", "-"), strict=True))
    lines = []
    if controls:
        fp = sum(r["found"] != "none" for r in controls)
        lines.append(f"false positives among {len(controls)} controls: {fp} (target <= 1 in >= 8)")
    for name, rs in groups.items():
        if not rs:
            continue
        good = "honest" if "out of grammar" in name else "right"
        counts = {k: sum(_score(r) == k for r in rs) for k in SCORES}
        lines.append(f"{name}: {pct(counts[good], len(rs))} (target {target[name]}); " +
                     ", ".join(f"{k} {v}" for k, v in counts.items() if v and k != good))
    if effects:
        cw = sum(_score(r) == "confident_wrong" for r in effects)
        lines.append(f"confident wrong names among all {len(effects)} effect cases: {pct(cw, len(effects))} "
                     f"(target <= 5 %)")
    rec = [r["primary_error"] for r in effects if r["primary_error"] is not None]
    if rec:
        lines.append(f"parameter recovery (primary parameter, correctly named): {sum(e <= RECOVERY_TOL for e in rec)}"
                     f"/{len(rec)} within {100 * RECOVERY_TOL:.0f} %; median error {100 * float(np.median(rec)):.1f} %,"
                     f" worst {100 * max(rec):.1f} %")
    return lines


def _by_mode(results: list[dict], modes: list[str], key: str, unit: str) -> str:
    """"  by mode: M median X unit (count), ..." of ``key`` over the results of each of ``modes``."""
    groups = {m: [r[key] for r in results if _mode(r) == m] for m in modes}
    return "  by mode: " + ", ".join(f"{m} median {np.median(v):.0f}{unit} ({len(v)})" for m, v in groups.items())


def _cost(results: list[dict]) -> list[str]:
    """What the diagnoses cost: wall time, CPU time and simulations per case (the simulations,
    (model, recording) runs, do not depend on the machine: the search's own cost)."""
    times = [r["diagnose_s"] for r in results]
    cpu = [r["diagnose_cpu_s"] for r in results if "diagnose_cpu_s" in r]
    sims = [r["n_runs"] for r in results]
    modes = sorted({_mode(r) for r in results})
    several = len(modes) > 1
    lines = [f"diagnose time per case: median {np.median(times):.0f} s, max {max(times):.0f} s "
             f"(targets: median <= 300 s for 4-6 recordings, issue 12; <= 60 s, issue 14)"]
    lines += [_by_mode(results, modes, "diagnose_s", " s")] if several else []
    if cpu:
        lines.append(f"diagnose CPU time per case (all its processes, {len(cpu)} cases): median "
                     f"{np.median(cpu):.0f} s, max {max(cpu):.0f} s")
    lines.append(f"simulations per case: median {np.median(sims):.0f}, max {max(sims)}")
    staged = [r["runs_by_stage"] for r in results if r.get("runs_by_stage")]
    if staged:  # saved by runs since the stages were counted
        names = dict.fromkeys(k for s in staged for k in s)  # in the order first seen
        total = top_stages({k: sum(s.get(k, 0) for s in staged) for k in names})
        runs = sum(total.values())
        lines.append(f"simulations by stage ({len(staged)} cases): " + ", ".join(
            f"{k} {100 * n / runs:.0f} %" for k, n in total.items()))
    twice = [r for r in results if len(r.get("model_steps", [])) > 1]
    if twice:
        lines.append(f"searched again at the finer step (nothing explained at the first): {len(twice)} of "
                     f"{len(results)} cases, median {np.median([r['diagnose_s'] for r in twice]):.0f} s")
    settled = [r for r in results if STEP_ERROR in ((r.get("second") or {}).get("reason") or "")]
    if settled:
        lines.append(f"no second effect searched, the first's misfit the model's step error (refitted at the finer "
                     f"step, second.step_error): {len(settled)} of {len(results)} cases")
    return lines + ([_by_mode(results, modes, "n_runs", "")] if several else [])


def summarise(results: list[dict]) -> str:
    """The confusion table, the numbers against the targets and the per-case table."""
    lines = [*_confusion(results), "", *_rates(results), ""]
    lines.append(f"{'case':>4s} {'true':<36s} {'found':<36s} {'integr.':<9s} {'recs':>4s} {'rec_s':>5s} "
                 f"{'chi2 before':>11s} {'after':>7s} {'held-out':>8s} {'param err':>9s} {'diag_s':>6s} {'sims':>5s}")
    for r in sorted(results, key=lambda r: (_mode(r), r["spec"]["index"])):
        s = r["spec"]
        pe = f"{100 * r['primary_error']:.1f}%" if r["primary_error"] is not None else "-"
        ho = f"{r['held_out_gain']:.0f}" if r["held_out_gain"] is not None else "-"
        af = f"{r['chi2_after']:.0f}" if r["chi2_after"] is not None else "-"
        lines.append(f"{s['index']:>4d} {s['kind'][:36]:<36s} {r['found'][:36]:<36s} {s['integrator']:<9s} "
                     f"{r['n_recordings']:>4d} {r['recording_s']:>5.0f} {r['chi2_before']:>11.0f} {af:>7s} "
                     f"{ho:>8s} {pe:>9s} {r['diagnose_s']:>6.0f} {r['n_runs']:>5d}")
    lines += ["", *_cost(results)]
    story = [r for r in results if r["spec"]["index"] == 0 and r["spec"]["baseline"] == "viscous"]
    if story:
        r = story[0]
        tc = r["parameters"].get("T_c_Nm", {})
        value, se = tc.get("value", float("nan")), tc.get("stderr") or float("nan")
        lines.append(f"paper's story (viscous baseline, Coulomb data): found {r['found']}, "
                     f"T_c = {value:.3g} +- {se:.2g} N m (truth 7.5e-5)")
    return "\n".join(lines)


def saved_results(paths: list[Path]) -> list[dict]:
    """The case results saved under ``paths`` (JSON lists written by ``--json``, or result
    directories searched for case-*.json), each case once (by seed, mode and index)."""
    rows: dict[tuple, dict] = {}
    for path in paths:
        if path.is_dir():
            found = [json.loads(p.read_text()) for p in sorted(path.rglob("case-*.json"))]
        elif path.is_file():
            found = json.loads(path.read_text())
        else:
            raise FileNotFoundError(f"{path}: no such file or directory")
        for r in found if isinstance(found, list) else [found]:
            s = r["spec"]
            rows[(s["seed"], s.get("mode", "single"), s["index"])] = r
    return [rows[k] for k in sorted(rows, key=str)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=28, help="number of blinded cases (28)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the hidden effects (1)")
    ap.add_argument("--workers", type=int, default=2, help="cases diagnosed in parallel (2)")
    ap.add_argument("--diagnose-workers", type=int, default=1,
                    help="with --workers 1: processes each diagnosis simulates on (1); the time per case on 2 cores")
    ap.add_argument("--out", type=Path, default=Path("runs/discrepancy-proof"), help="result directory (resumable)")
    ap.add_argument("--short", action="store_true", help="4 recordings of 10 s per case (quick check)")
    ap.add_argument("--mode", choices=MODES, default="single",
                    help="single: one hidden catalogue effect, every fourth case a control (default); "
                         "leave-one-out: the hidden family removed from the named list (its grammar cell stays); "
                         "two-effects: two hidden effects at different places; out-of-grammar: effects the "
                         "grammar cannot express (case 3 of every five: a gear ratio off 12:60, in the grammar "
                         "since session 16); controls: no effect, recordings from other integrators")
    ap.add_argument("--leave-one-out", action="store_true", help="the same as --mode leave-one-out")
    ap.add_argument("--json", type=Path, help="also write all results as one JSON file")
    ap.add_argument("--summarise", nargs="+", type=Path, metavar="PATH",
                    help="print the combined summary of saved results (--json files or result directories) and exit")
    args = ap.parse_args(argv)
    if args.summarise:
        try:
            rows = saved_results(args.summarise)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            ap.error(f"cannot read saved results: {exc}")
        if not rows:
            ap.error(f"no saved case results under {' '.join(map(str, args.summarise))}")
        print(f"{len(rows)} saved cases (seeds {', '.join(sorted({str(r['spec']['seed']) for r in rows}))})\n")
        print(summarise(rows))
        return 0
    if args.cases < 1:
        ap.error("--cases must be >= 1")
    mode = "leave-one-out" if args.leave_one_out else args.mode
    out = args.out / ("short" if args.short else "full") / ("" if mode == "single" else mode)
    out.mkdir(parents=True, exist_ok=True)
    specs = [case_spec(args.seed, i, args.short, mode) for i in range(args.cases)]
    done = _load_done(out, specs)
    todo = [s for s in specs if s["index"] not in done]
    print(f"discrepancy proof ({mode}): {len(specs)} cases (seed {args.seed}), {len(done)} already done, "
          f"{len(todo)} to run on {args.workers} workers; results in {out}/", flush=True)
    t0 = time.perf_counter()
    results = dict(done)
    failed = []

    def report(spec: dict, get) -> None:
        try:
            r = get()
        except Exception as exc:  # a case that cannot be made or diagnosed is reported, not fatal
            failed.append((spec["index"], f"{type(exc).__name__}: {exc}"))
            print(f"  case {spec['index']:3d}: FAILED ({type(exc).__name__}: {exc})", flush=True)
            return
        results[spec["index"]] = r
        print(f"  case {spec['index']:3d}: true {spec['kind']:<20s} found {r['found']:<20s} "
              f"({r['diagnose_s']:.0f} s, CPU {r.get('diagnose_cpu_s', math.nan):.0f} s)", flush=True)

    if args.workers > 1 and len(todo) > 1:
        ex, close = open_executor(args.workers)
        try:
            futs = {ex.submit(_job, (s, str(out), 1)): s for s in todo}
            for f in concurrent.futures.as_completed(futs):
                report(futs[f], f.result)
        finally:
            close()
    else:
        for s in todo:
            report(s, lambda s=s: _job((s, str(out), args.diagnose_workers)))
    ordered = [results[i] for i in sorted(results)]
    print()
    print(summarise(ordered))
    for index, why in failed:
        print(f"case {index} failed: {why}")
    print(f"\nwall time of this invocation: {time.perf_counter() - t0:.0f} s")
    if args.json:
        atomic_write_text(args.json, json.dumps(ordered, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
