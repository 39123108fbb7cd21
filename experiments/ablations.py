"""Summarise the ablation sweep: one row per run from `results/ablations/<curriculum>/seed<k>.csv`
(the CSVs the sweep's runs are exported to), written as `results/ablations/summary.md`.

    python experiments/ablations.py                       # -> results/ablations/summary.md
    python experiments/ablations.py --root other/ablations --out -   # print instead
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.analysis.ablations import collect, markdown  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--root", type=Path, default=Path("results/ablations"))
    ap.add_argument(
        "--out", default=None, help="the Markdown file (default <root>/summary.md; - prints)"
    )
    ap.add_argument("--target-gap", type=float, default=0.85)
    args = ap.parse_args(argv)
    runs = collect(args.root, args.target_gap)
    if not runs:
        ap.error(f"{args.root}: no <curriculum>/seed<k>.csv files")
    text = (
        "# Ablations: one row per run\n\n"
        f"From the CSVs under `{args.root}` (`python experiments/ablations.py`). Times are the "
        "run's own wall-clock on the 2-core development machine, one training at a time; "
        "evaluations are the periodic deterministic ones at the target gap (32 episodes each); "
        "goal / RC / OC / TO: the share of training episodes "
        "reaching the goal, with a robot–robot collision, touching an obstacle, timing out.\n\n"
        + markdown(runs)
    )
    if args.out == "-":
        print(text, end="")
    else:
        out = Path(args.out) if args.out else args.root / "summary.md"
        out.write_text(text)
        print(f"{len(runs)} runs -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
