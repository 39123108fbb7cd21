"""A copy of a training checkpoint whose policy is the live actor rather than its average.

With `algo.actor_ema` a checkpoint's `actor` (what evaluation and ship read) is the moving
average; the live weights the collector acted with are the loss's. To measure the two on the
same trials:

    python experiments/live_actor.py runs/x/best.pt /tmp/best_live.pt
    python experiments/evaluate.py policy=mappo policy.checkpoint=/tmp/best_live.pt
"""

from __future__ import annotations

import sys
from pathlib import Path

from giveway.training.averaging import with_live_actor


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python experiments/live_actor.py CHECKPOINT OUT", file=sys.stderr)
        return 2
    try:
        out = with_live_actor(Path(argv[0]), Path(argv[1]))
    except (ValueError, OSError) as err:  # CheckpointError is a ValueError
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
