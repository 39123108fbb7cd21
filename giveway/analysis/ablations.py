"""The ablation sweep at a glance: one row per run, read back from its exported CSV.

Fig. 5A shows the curves; this answers the questions asked of them, the same way for every
run: when did the bootstrap end (k reached 0), when did the gap reach its target, when did
the periodic evaluation at the target gap first reach the SPEC's `TARGET_SUCCESS`, and how
did the run end (its last evaluations and last batches). Runs are found by the layout
`results/ablations/<curriculum>/seed<k>.csv` that the issue's sweep writes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from giveway.analysis.runs import read_csv
from giveway.config import TARGET_SUCCESS
from giveway.curricula.curriculum import NAMES as CURRICULA  # the paper's order, Fig. 5A's

LAST_EVALS = 10  # "how it ended": the mean and minimum of the last periodic evaluations...
LAST_BATCHES = 40  # ...and the training episode rates over the last batches
_SEED_FILE = re.compile(r"seed(\d+)\.csv$")


@dataclass(frozen=True)
class Milestone:
    """Where in a run something first happened; `at_start` when it held from the first
    logged batch (no bootstrap to end, a gap fixed at the target)."""

    frames: int
    minutes: float
    at_start: bool = False


@dataclass(frozen=True)
class RunSummary:
    curriculum: str
    seed: int
    frames: int
    minutes: float
    bootstrap_done: Milestone | None  # k_mean first 0
    gap_at_target: Milestone | None  # gap_mean first at the target width
    final_gap: float  # gap_mean at the end (NaN if not logged)
    target_reached: Milestone | None  # the periodic evaluation first >= TARGET_SUCCESS
    last_eval_mean: float  # NaN when the run logged no evaluation
    last_eval_min: float
    goal_success: float  # training rates, % of the episodes ending in the last batches
    robot_collision: float
    obstacle_contact: float
    timeout: float


def _first(
    table: Mapping[str, np.ndarray], column: str, hit: Callable[[float], bool]
) -> Milestone | None:
    col = table.get(column)
    if col is None:
        return None
    logged = np.flatnonzero(np.isfinite(col))
    hits = [i for i in logged if hit(col[i])]
    if not hits:
        return None
    i = hits[0]
    minutes = table.get("time/minutes")
    return Milestone(
        frames=int(table["frames"][i]),
        minutes=float(minutes[i]) if minutes is not None else math.nan,
        at_start=i == logged[0],
    )


def _tail_mean(table: Mapping[str, np.ndarray], column: str, n: int) -> float:
    col = table.get(column)
    if col is None:
        return math.nan
    vals = col[np.isfinite(col)][-n:]
    return float(vals.mean()) if len(vals) else math.nan


def summarise(
    table: Mapping[str, np.ndarray], curriculum: str, seed: int, target_gap: float = 0.85
) -> RunSummary:
    """One run's row from its columns (`read_csv` / `load_run`)."""
    evals = table.get("eval/success", np.array([]))
    evals = evals[np.isfinite(evals)][-LAST_EVALS:]
    return RunSummary(
        curriculum=curriculum,
        seed=seed,
        frames=int(table["frames"][-1]),
        minutes=_tail_mean(table, "time/minutes", 1),
        bootstrap_done=_first(table, "curriculum/k_mean", lambda k: k <= 0.0),
        gap_at_target=_first(table, "curriculum/gap_mean", lambda g: g <= target_gap + 1e-6),
        final_gap=_tail_mean(table, "curriculum/gap_mean", 1),
        target_reached=_first(table, "eval/success", lambda s: s >= TARGET_SUCCESS),
        last_eval_mean=float(evals.mean()) if len(evals) else math.nan,
        last_eval_min=float(evals.min()) if len(evals) else math.nan,
        goal_success=_tail_mean(table, "train/goal_success", LAST_BATCHES),
        robot_collision=_tail_mean(table, "train/robot_collision", LAST_BATCHES),
        obstacle_contact=_tail_mean(table, "train/obstacle_contact", LAST_BATCHES),
        timeout=_tail_mean(table, "train/timeout", LAST_BATCHES),
    )


def seed_files(root: str | Path) -> dict[str, list[Path]]:
    """`<root>/<curriculum>/seed<k>.csv` by curriculum (the paper's first), each by seed."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no ablation results (expected <curriculum>/seed<k>.csv)")
    found: dict[str, list[tuple[int, Path]]] = {}
    for path in root.glob("*/seed*.csv"):
        if m := _SEED_FILE.search(path.name):
            found.setdefault(path.parent.name, []).append((int(m.group(1)), path))
    order = {c: i for i, c in enumerate(CURRICULA)}
    names = sorted(found, key=lambda c: (order.get(c, len(order)), c))
    return {c: [p for _, p in sorted(found[c])] for c in names}


def collect(root: str | Path, target_gap: float = 0.85) -> list[RunSummary]:
    """A summary of every run under `root` (see `seed_files`), in the same order."""
    return [
        summarise(read_csv(p), c, int(_SEED_FILE.search(p.name).group(1)), target_gap)
        for c, paths in seed_files(root).items()
        for p in paths
    ]


def _when(m: Milestone | None, start: str) -> str:
    if m is None:
        return "never"
    if m.at_start:
        return start
    return f"{m.frames / 1e6:.2f} M / {m.minutes:.1f} min"


def _pct(x: float) -> str:
    return "–" if math.isnan(x) else f"{x:.0f}"


def markdown(summaries: Sequence[RunSummary]) -> str:
    """The table, then per curriculum how many seeds reached the target."""
    lines = [
        "| curriculum | seed | env-steps / min | bootstrap ended (k = 0) | gap at target "
        f"| first evaluation ≥ {TARGET_SUCCESS:.0f} % "
        f"| last {LAST_EVALS} evaluations, mean (min) % "
        f"| last {LAST_BATCHES} batches: goal / RC / OC / TO % |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        gap = _when(s.gap_at_target, "fixed")
        if s.gap_at_target is None and not math.isnan(s.final_gap):
            gap += f" ({s.final_gap:.2f} m at the end)"
        last = (
            "–"
            if math.isnan(s.last_eval_mean)
            else f"{s.last_eval_mean:.1f} ({s.last_eval_min:.0f})"
        )
        rates = (s.goal_success, s.robot_collision, s.obstacle_contact, s.timeout)
        lines.append(
            f"| {s.curriculum} | {s.seed} | {s.frames / 1e6:.2f} M / {s.minutes:.1f} "
            f"| {_when(s.bootstrap_done, 'no bootstrap')} | {gap} "
            f"| {_when(s.target_reached, 'at the start')} | {last} "
            f"| {' / '.join(_pct(x) for x in rates)} |"
        )
    lines.append("")
    for c in dict.fromkeys(s.curriculum for s in summaries):
        runs = [s for s in summaries if s.curriculum == c]
        done = [s for s in runs if s.target_reached is not None]
        at = ", ".join(f"{s.target_reached.minutes:.1f}" for s in done)
        lines.append(
            f"- `{c}`: {len(done)} of {len(runs)} seeds reached ≥ {TARGET_SUCCESS:.0f} % "
            f"evaluation at the target gap" + (f" (at {at} minutes)." if done else ".")
        )
    return "\n".join(lines) + "\n"
