"""The paper scorecard: every claim of :data:`~mgs_mj.studies.claims.CLAIMS` measured on one
parameter set, with a verdict each (``mgs-mj scorecard``).

Verdicts: ``reproduced`` (the claim's rule holds), ``qualitative`` (the rule holds for a
claim the paper states without a number or a place: direction only), ``not reproduced``
(the rule fails; the measured numbers say by how much). :func:`run_scorecard` measures,
:func:`format_table` prints ``claim | paper | model | verdict``, :func:`write_scorecard`
writes ``scorecard.json`` and ``scorecard.png``.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.io.atomic import atomic_write_text
from mgs_mj.io.jsonsafe import json_safe
from mgs_mj.params import Params
from mgs_mj.studies import claims as claims_module
from mgs_mj.studies.claims import Claim
from mgs_mj.studies.lab import BENCH_AMPS_DEG, BENCH_FREQS_HZ, DAMPINGS, FULL, QUICK, TREADMILL, UW, Lab, Scale

FORMAT = "mgs-scorecard/1"
VERDICTS = ("reproduced", "qualitative", "not reproduced")
TABLE_COLUMNS = ("claim", "section", "paper", "model", "verdict")
"""The printed table's columns, in order."""
JSON_NAME, FIGURE_NAME = "scorecard.json", "scorecard.png"


@dataclasses.dataclass(frozen=True)
class Row:
    """One claim's result: the claim, what was measured, and the verdict."""

    claim: Claim
    values: dict[str, Any]
    model: str
    note: str
    verdict: str

    def cells(self) -> dict[str, str]:
        """The row's printed cells, keyed by :data:`TABLE_COLUMNS`."""
        c = self.claim
        return dict(zip(TABLE_COLUMNS, (c.id, c.section, c.paper, self.model, self.verdict), strict=True))


@dataclasses.dataclass(frozen=True)
class Scorecard:
    """The scored claims (``rows``), the scale, the runs simulated and the wall time [s]."""

    rows: list[Row]
    scale: Scale
    quick: bool
    params: dict[str, Any]
    n_runs: int
    wall_s: float

    def count(self, verdict: str) -> int:
        """How many claims got ``verdict``."""
        return sum(r.verdict == verdict for r in self.rows)


def verdict_of(claim: Claim, values: dict[str, Any]) -> str:
    """The verdict of ``claim`` on the measured ``values`` (see the module doc)."""
    if not claim.holds(values):
        return "not reproduced"
    return "qualitative" if claim.qualitative else "reproduced"


def run_scorecard(params: Params | None = None, quick: bool = False, claims: Sequence[Claim] | None = None,
                  on_claim: Callable[[str], None] | None = None, on_run: Callable[[], None] | None = None) -> Scorecard:
    """Measure every claim on ``params`` (nominal when None; its damping set is replaced by
    the paper's hybrid and viscous-only fits for the claims that compare them).

    Args:
        quick: the reduced :data:`~mgs_mj.studies.lab.QUICK` study (shorter runs, fewer subjects).
        claims: the claims to score (default :data:`~mgs_mj.studies.claims.CLAIMS`).
        on_claim: called with a claim's id after it is scored (progress); on_run after each run.
    """
    t0 = time.perf_counter()
    base = params or Params.nominal()
    sets = {d: base if base.damping == d else base.replace(damping=d) for d in DAMPINGS}
    scale = QUICK if quick else FULL
    lab = Lab(sets, scale, on_run)
    rows = []
    for claim in claims if claims is not None else claims_module.CLAIMS:
        m = claim.measure(lab)
        rows.append(Row(claim, m.values, m.model, m.note, verdict_of(claim, m.values)))
        if on_claim is not None:
            on_claim(claim.id)
    return Scorecard(rows, scale, quick, sets["hybrid"].as_dict(), lab.n_runs, time.perf_counter() - t0)


def format_table(card: Scorecard) -> str:
    """``claim | section | paper | model | verdict``, one line per claim, the notes of the claims
    not reproduced (what it would take), and the counts."""
    cells = [r.cells() for r in card.rows]
    width = {c: max(len(c), *(len(x[c]) for x in cells)) for c in TABLE_COLUMNS if c != "model"}
    lines = [" | ".join(c.ljust(width.get(c, 0)) for c in TABLE_COLUMNS)]
    for x in cells:
        lines.append(" | ".join(x[c].ljust(width.get(c, 0)) for c in TABLE_COLUMNS))
    lines += [f"  note {r.claim.id}: {r.note}" for r in card.rows if r.note and r.verdict == "not reproduced"]
    counts = ", ".join(f"{card.count(v)} {v}" for v in VERDICTS)
    lines.append(f"{len(card.rows)} claims: {counts} ({'quick' if card.quick else 'full'} study, "
                 f"{card.n_runs} runs in {card.wall_s:.0f} s)")
    return "\n".join(lines)


def as_json(card: Scorecard) -> dict[str, Any]:
    """The scorecard.json content (docs/model.md, "The paper scorecard")."""
    return json_safe({
        "format": FORMAT, "quick": card.quick, "scale": dataclasses.asdict(card.scale), "params": card.params,
        "n_runs": card.n_runs, "wall_s": card.wall_s,
        "counts": {v: card.count(v) for v in VERDICTS},
        "claims": [{"id": r.claim.id, "section": r.claim.section, "paper": r.claim.paper, "rule": r.claim.rule,
                    "qualitative": r.claim.qualitative, "model": r.model, "note": r.note, "verdict": r.verdict,
                    "values": r.values} for r in card.rows],
    })


def check_out(out: Path, force: bool) -> None:
    """Refuse an output directory that is a file, or that holds files the scorecard does not
    write, unless ``force`` (the scorecard then writes only its own two files beside them)."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: exists and is not a directory; refusing to replace it")
    theirs = sorted(p.name for p in out.iterdir() if p.name not in (JSON_NAME, FIGURE_NAME)
                     and not p.name.startswith(".")) if out.is_dir() else []
    if theirs and not force:
        raise ValueError(f"{out}: holds files the scorecard did not write ({', '.join(theirs[:5])}); choose "
                         f"another --out, or force it (--force; only {JSON_NAME} and {FIGURE_NAME} are written)")


def new_out_dir(parent: Path = Path("out"), stem: str = "scorecard") -> Path:
    """The first of parent/stem, parent/stem-2, parent/stem-3, ... that does not exist."""
    n = 1
    while (parent / (stem if n == 1 else f"{stem}-{n}")).exists():
        n += 1
    return parent / (stem if n == 1 else f"{stem}-{n}")


def write_scorecard(card: Scorecard, out: Path) -> tuple[Path, Path]:
    """Write scorecard.json and scorecard.png into the directory ``out`` (created), each atomically."""
    out.mkdir(parents=True, exist_ok=True)
    js = out / JSON_NAME
    atomic_write_text(js, json.dumps(as_json(card), indent=2) + "\n")
    return js, _figure(card, out / FIGURE_NAME)


def _figure(card: Scorecard, path: Path) -> Path:
    """Bench grid, human tasks, Fig. 14 and Fig. 15 as measured, and the verdicts."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = {r.claim.id: r.values for r in card.rows}
    fig, ax = plt.subplots(2, 3, figsize=(17, 8.5))
    if "grid_zeros" in v:
        for k, load in enumerate(("550", "1200")):
            g = np.array(v["grid_zeros"][f"grid_{load}_W"]) * UW
            for j, a in enumerate(BENCH_AMPS_DEG):
                ax[0, 0].plot(BENCH_FREQS_HZ, g[:, j], "o-" if k else "s--", color=f"C{j}",
                              label=f"{a:g} deg, {load} ohm")
        ax[0, 0].set(xlabel="drive frequency [Hz]", ylabel="mean power [uW]", title="bench grid, hybrid (Fig. 8)")
        ax[0, 0].legend(fontsize=7)
    if "human_loads" in v:
        tasks = list(v["human_loads"])
        p = [v["human_loads"][t]["P550_W"] * UW for t in tasks]
        ax[0, 1].bar(range(len(tasks)), p, label="wrist 550 ohm (mean, pre-wound)")
        if "upper_arm" in v:
            ax[0, 1].plot(range(len(tasks)), [v["upper_arm"][t]["arm_W"] * UW for t in tasks], "D", color="C3",
                          label="upper arm (median, pre-wound)")
        ax[0, 1].axhline(500, color="gray", ls=":", label="paper: jogging ~500 uW")
        ax[0, 1].set_xticks(range(len(tasks)), tasks)
        ax[0, 1].set(ylabel="mean power [uW]", title="treadmill tasks (synthetic subjects)")
        ax[0, 1].legend(fontsize=7)
    if "fig14_walking" in v:
        d = v["fig14_walking"]
        for i, t in enumerate(TREADMILL):
            ax[1, 0].plot(d["deadbands_deg"], np.array(d["P_W"][t]) * UW, "o-", color=f"C{i}", label=t)
        ax[1, 0].set(xlabel="deadband [deg]", ylabel="mean power [uW]", yscale="symlog", title="Fig. 14")
        ax[1, 0].legend(fontsize=7)
    if "fig15_doubles" in v:
        _fig15_panel(ax[1, 1], v["fig15_doubles"])
    ax[0, 2].remove()
    ax[1, 2].remove()
    _verdict_panel(fig.add_subplot(1, 3, 3), card)
    fig.suptitle(f"mgs-mj paper scorecard ({'quick' if card.quick else 'full'}): "
                 + ", ".join(f"{card.count(x)} {x}" for x in VERDICTS))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _fig15_panel(ax, d: dict[str, Any]) -> None:
    """Fig. 15: mean wrist power at radius x1.0 and x1.1 per treadmill task, the ratio above."""
    tasks = list(d)
    x = np.arange(len(tasks))
    for k, (key, lab) in enumerate((("P_1.0_W", "radius x1.0"), ("P_1.1_W", "radius x1.1"))):
        ax.bar(x + (k - 0.5) * 0.38, [d[t][key] * UW for t in tasks], 0.38, label=lab)
    for i, t in enumerate(tasks):
        r = d[t]["ratio"]
        ax.text(i, max(d[t]["P_1.1_W"], d[t]["P_1.0_W"]) * UW, f"x{r:.2f}" if r == r else "0 -> 0",
                ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x, tasks)
    ax.set(ylabel="mean power [uW]", title='Fig. 15 (paper: x1.1 radius "doubles" walking)')
    ax.legend(fontsize=7)


def _verdict_panel(ax, card: Scorecard) -> None:
    colour = dict(zip(VERDICTS, ("tab:green", "tab:olive", "tab:red"), strict=True))
    n = len(card.rows)
    for i, r in enumerate(card.rows):
        ax.barh(n - 1 - i, 1, color=colour[r.verdict])
        ax.text(0.02, n - 1 - i, f"{r.claim.id} ({r.claim.section}): {r.verdict}", va="center", fontsize=7)
    ax.set(xlim=(0, 1), yticks=[], xticks=[], title="verdicts")
