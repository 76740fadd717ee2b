"""Paired before/after timing: one workload in this tree and in a baseline revision, run at the
same time on the two cores and swapped each round.

On this kind of shared 2-core VM the wall time of one process drifts by +-30 % between runs of
the same code (README, "Speed"), more than most changes to the step loop make. Two processes
that run at the same time, one per core, see the same drift; swapping their cores every round
cancels a faster core (one-off, this VM: the same run took 0.12 s on core 0 and 0.18 s on
core 1 at the same time). Each pair of rounds, one each way, gives the ratio of the two trees'
times as the geometric mean of the two rounds' ratios, in which the cores' speeds and the
drift common to both processes cancel. With ``--baseline`` the same revision as the working
tree (an A/A run), the spread of that ratio is the method's own noise.

    python experiments/paired_timing.py [--baseline main] [--workload bench|jog|diagnose]
        [--pairs 3] [--repeat N] [--case SEED:INDEX:MODE]

The baseline is ``git archive REV`` unpacked into a temporary directory (the working tree is
not touched); each tree's processes import their own ``mgs_mj`` and fill their own numba
cache in a warm-up round that is not timed. Workloads (their inputs are built before the
clock starts, in both trees the same way):

* ``bench``: the 40-s bench run of ``mgs-mj bench-speed`` (1.25 Hz, 25 deg, 1200 ohm);
* ``jog``: the 60-s synthetic jogging run (subject 0, wrist, 550 ohm);
* ``diagnose``: ``mgs_mj.diagnose.diagnose`` on one worker of a proof case's recordings
  (``experiments/discrepancy_proof.py``, ``--case``, short size), made once by this tree and
  read by both; each tree's verdict and simulation count are printed beside its time.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

WORKLOADS = {
    "bench": ("from mgs_mj.motion.excitation import BenchExcitation\n"
              "from mgs_mj.params import Params\n"
              "from mgs_mj.sim.simulate import run\n"
              "job = warm = lambda: run(BenchExcitation(1.25, 25.0), Params.nominal(), 1200.0, 40.0)\n"
              "tell = lambda r: {'power_uW': r.mean_power_W * 1e6, 'jumps': r.n_jumps}\n"),
    "jog": ("from mgs_mj.motion.human import treadmill\n"
            "from mgs_mj.params import Params\n"
            "from mgs_mj.sim.simulate import run\n"
            "_, table = treadmill('jog', 0, 'wrist', duration_s=60.0)\n"
            "job = warm = lambda: run(table, Params.nominal(), 550.0, 60.0)\n"
            "tell = lambda r: {'power_uW': r.mean_power_W * 1e6, 'jumps': r.n_jumps}\n"),
    "diagnose": ("from mgs_mj.diagnose import diagnose\n"
                 "from mgs_mj.motion.excitation import BenchExcitation\n"
                 "from mgs_mj.sim.simulate import run\n"
                 "dirs, baseline = ARGS['dirs'], ARGS['baseline']\n"
                 "job = lambda: diagnose(dirs, baseline, workers=1)\n"
                 "warm = lambda: run(BenchExcitation(1.0, 10.0), None, 1200.0, 0.05)\n"
                 "tell = lambda d: {'verdict': d.verdict, 'effect': d.effect, 'n_runs': d.n_runs}\n"),
}
"""Per workload: Python that defines ``job()`` (the timed call), ``warm()`` (called once before
the clock starts: numba's cache, the compiled scenes) and ``tell(result)`` (what is printed
beside the time). It uses only the public API both trees share."""

REPEAT = {"bench": 5, "jog": 5, "diagnose": 1}
"""Timed calls per tree and round by default (the best counts)."""

CHILD = """import json, os, sys, time
os.sched_setaffinity(0, {{{core}}})
ARGS = json.loads({args!r})
{setup}
warm()
print("ready", flush=True)
sys.stdin.readline()  # both trees start the clock together
times, out = [], None
for _ in range({repeat}):
    t0 = time.perf_counter()
    out = job()
    times.append(time.perf_counter() - t0)
print(json.dumps({{"times": times, "tell": None if out is None else tell(out)}}, default=str))
"""


def unpack_revision(rev: str, into: Path, repo: Path = ROOT) -> Path:
    """``git archive rev`` of ``repo`` unpacked under ``into``; returns the tree's root. Raises
    ValueError naming the revision when git cannot read it."""
    proc = subprocess.run(["git", "-C", str(repo), "archive", "--format=tar", rev], capture_output=True)
    if proc.returncode != 0:
        msg = proc.stderr.decode(errors="replace").strip().splitlines()
        raise ValueError(f"cannot read revision {rev!r} from git in {repo}: {msg[-1] if msg else 'git failed'}")
    tree = into / "baseline"
    tree.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(proc.stdout)) as tar:  # our own archive; "data" where Python has it
        tar.extractall(tree, **({"filter": "data"} if hasattr(tarfile, "data_filter") else {}))
    return tree


def schedule(pairs: int) -> list[tuple[int, int]]:
    """The cores (this tree's, the baseline's) of each timed round: two rounds per pair, swapped."""
    return [(r % 2, 1 - r % 2) for r in range(2 * pairs)]


def ratios(new: list[float], base: list[float]) -> dict[str, float]:
    """The ratio baseline / this tree (> 1: this tree is faster) of each pair of rounds (rounds
    2k and 2k + 1, run on swapped cores): the geometric mean of the two rounds' ratios, which a
    core's speed and a drift common to both trees cancel from. Returns the pairs' median ratio,
    their min and max, and each tree's median time [s]."""
    r = [b / n for n, b in zip(new, base, strict=True)]
    pairs = [math.sqrt(r[k] * r[k + 1]) for k in range(0, len(r) - 1, 2)]
    return {"median": statistics.median(pairs), "min": min(pairs), "max": max(pairs), "pairs": len(pairs),
            "new_s": statistics.median(new), "base_s": statistics.median(base)}


def _spawn(tree: Path, workload: str, core: int, repeat: int, args: dict) -> subprocess.Popen:
    """``tree``'s workload in a child process pinned to the ``core``-th core this process may use."""
    allowed = sorted(os.sched_getaffinity(0))
    code = CHILD.format(core=allowed[core % len(allowed)], args=json.dumps(args), setup=WORKLOADS[workload],
                        repeat=repeat)
    env = {**os.environ, "PYTHONPATH": str(tree), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
    return subprocess.Popen([sys.executable, "-c", code], cwd=tree, env=env, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _ready(proc: subprocess.Popen, label: str) -> None:
    """Wait until ``proc`` has warmed up (its "ready" line)."""
    if proc.stdout.readline().strip() != "ready":
        _collect(proc, label)  # it failed before: raises with its error
        raise RuntimeError(f"the {label} tree's workload did not start")


def _collect(proc: subprocess.Popen, label: str, go: str | None = "go\n") -> dict:
    """The workload's {"times", "tell"} once ``proc`` has run it (``go``: its start line, None
    when it was told to start already)."""
    out, err = proc.communicate(go)
    if proc.returncode != 0:
        raise RuntimeError(f"the {label} tree's workload failed:\n{err.strip()[-2000:]}")
    return json.loads(out.strip().splitlines()[-1])


def paired_round(trees: tuple[Path, Path], cores: tuple[int, int], workload: str, repeat: int,
                 args: dict) -> tuple[dict, dict]:
    """Both trees' workload at once, this tree on ``cores[0]``, the baseline on ``cores[1]`` (indices
    into the cores this process may use; in turn when there is one): their {"times", "tell"}."""
    labels = ("new", "baseline")
    if len(os.sched_getaffinity(0)) < 2:
        return tuple(_collect(_spawn(t, workload, 0, repeat, args), label)
                     for t, label in zip(trees, labels, strict=True))
    procs = [_spawn(t, workload, c, repeat, args) for t, c in zip(trees, cores, strict=True)]
    for p, label in zip(procs, labels, strict=True):
        _ready(p, label)
    for p in procs:  # both warm: start them together
        p.stdin.write("go\n")
        p.stdin.flush()
    return tuple(_collect(p, label, None) for p, label in zip(procs, labels, strict=True))


def _diagnose_args(case: str, tmp: Path) -> dict:
    """The recording directories of proof case SEED:INDEX:MODE (short size), made by this tree."""
    sys.path.insert(0, str(HERE))
    import discrepancy_proof as proof

    try:
        seed, index, mode = case.split(":")
        spec = proof.case_spec(int(seed), int(index), True, mode)
    except ValueError as exc:
        raise ValueError(f"--case must be SEED:INDEX:MODE with a mode of {proof.MODES}, got {case!r} ({exc})") from None
    dirs, _ = proof.make_recordings(spec, tmp / "recordings")
    return {"dirs": [str(d) for d in dirs], "baseline": spec["baseline"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="main", help="git revision to compare with (main)")
    ap.add_argument("--workload", choices=sorted(WORKLOADS), default="bench", help="what is timed (bench)")
    ap.add_argument("--pairs", type=int, default=3, help="pairs of timed rounds, one each way round the cores (3)")
    ap.add_argument("--repeat", type=int, help="timed calls per tree and round, the best counts (5; diagnose 1)")
    ap.add_argument("--case", default="4711:3:two-effects", help="the diagnose workload's proof case")
    args = ap.parse_args(argv)
    args.repeat = REPEAT[args.workload] if args.repeat is None else args.repeat
    if args.pairs < 1 or args.repeat < 1:
        print(f"paired_timing: --pairs and --repeat must be >= 1, got {args.pairs} and {args.repeat}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="mgs-paired-") as tmp:
        try:
            base = unpack_revision(args.baseline, Path(tmp))
            extra = _diagnose_args(args.case, Path(tmp)) if args.workload == "diagnose" else {}
        except ValueError as exc:
            print(f"paired_timing: {exc}", file=sys.stderr)
            return 2
        report(run_rounds((ROOT, base), args.workload, args.pairs, args.repeat, extra), args)
    return 0


def run_rounds(trees: tuple[Path, Path], workload: str, pairs: int, repeat: int, extra: dict) -> list:
    """A warm-up round (each tree's ``warm()`` only: the baseline fills its numba cache) and
    ``pairs`` pairs of timed ones."""
    print(f"warm-up: both trees compile ({workload})", flush=True)
    paired_round(trees, (0, 1), workload, 0, extra)
    done = []
    rounds = schedule(pairs)
    for r, cores in enumerate(rounds):
        new, base = paired_round(trees, cores, workload, repeat, extra)
        done.append((new, base))
        print(f"round {r + 1}/{len(rounds)} (this tree on core {cores[0]}): this tree {min(new['times']):.3f} s, "
              f"baseline {min(base['times']):.3f} s; {new['tell']} vs {base['tell']}", flush=True)
    return done


def report(done: list, args: argparse.Namespace) -> None:
    """Print the per-round ratio summary."""
    s = ratios([min(n["times"]) for n, _ in done], [min(b["times"]) for _, b in done])
    print(f"{args.workload}: this tree {s['new_s']:.3f} s, baseline {args.baseline} {s['base_s']:.3f} s (medians of "
          f"{len(done)} rounds, best of {args.repeat} each); baseline / this tree = {s['median']:.3f}, the median of "
          f"{s['pairs']} swapped pairs ({s['min']:.3f}-{s['max']:.3f}; > 1: this tree is faster)")


if __name__ == "__main__":
    raise SystemExit(main())
