"""A training run as a table of stretches: where its curriculum stood, how its episodes
ended and what its periodic evaluation read, every N env-steps (a run that mixed nominal and
randomised episodes, or layouts, gets a column per kind); or, with --evals, one row per
periodic evaluation beside the training since the one before. Reads a run directory (also
while it trains) or an exported CSV; several are one run continued, oldest first.

    python experiments/run_table.py runs/bootstrap_gap/seed0
    python experiments/run_table.py results/probes/s19_default_s0.csv --every 500000
    python experiments/run_table.py runs/bootstrap_gap/seed0 --evals --since 2500000
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.analysis.runs import (  # noqa: E402
    evaluations,
    evaluations_markdown,
    load_run,
    stretches,
    stretches_markdown,
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run dirs or exported CSVs, oldest first")
    ap.add_argument("--every", type=int, default=200_000, help="env-steps a row (200000)")
    ap.add_argument("--evals", action="store_true", help="a row per periodic evaluation")
    ap.add_argument("--since", type=int, default=0, help="with --evals: from this env-step")
    args = ap.parse_args(argv)
    try:
        table = load_run(args.runs if len(args.runs) > 1 else args.runs[0])
        if args.evals:
            text = evaluations_markdown(evaluations(table, args.since))
        else:
            text = stretches_markdown(stretches(table, args.every))
    except (OSError, ValueError) as err:
        ap.error(str(err).splitlines()[0])
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
