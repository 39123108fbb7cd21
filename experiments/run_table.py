"""A training run as a table of stretches: where its curriculum stood, how its episodes
ended and what its periodic evaluation read, every N env-steps. Reads a run directory (also
while it trains) or an exported CSV; several are one run continued, oldest first.

    python experiments/run_table.py runs/bootstrap_gap/seed0
    python experiments/run_table.py results/probes/s19_default_s0.csv --every 500000
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.analysis.runs import load_run, stretches, stretches_markdown  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run dirs or exported CSVs, oldest first")
    ap.add_argument("--every", type=int, default=200_000, help="env-steps a row (200000)")
    args = ap.parse_args(argv)
    try:
        rows = stretches(load_run(args.runs if len(args.runs) > 1 else args.runs[0]), args.every)
    except (OSError, ValueError) as err:
        ap.error(str(err).splitlines()[0])
    print(stretches_markdown(rows), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
