"""Ship a finished training run: the actor as `checkpoints/giveway_mappo.pt` (what
`policy=mappo` loads by default), the run's trimmed training CSV and a JSON record of what
produced it (command, commit, machine, frames, wall-clock, target reached or not) under
`results/training/`.

    python experiments/ship.py runs/bootstrap_gap/seed0            # -> the default paths
    python experiments/ship.py runs/a runs/b runs/c   # one run continued in new dirs, oldest first
    python experiments/ship.py results/training/bootstrap_gap.csv runs/tune  # continued elsewhere
    python experiments/ship.py RUN --policy out/p.pt --results out/ --name bootstrap_gap
    python experiments/ship.py RUN --checkpoint best.pt   # the best periodic evaluation's policy
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import numpy as np  # noqa: E402

from giveway.analysis.runs import export_run, load_run  # noqa: E402
from giveway.policies.learned import export_policy  # noqa: E402
from giveway.training.checkpoint import CheckpointError, load_checkpoint  # noqa: E402


def record(run_dirs: list[Path], checkpoint: str = "checkpoint.pt") -> dict[str, Any]:
    """The facts of a run, from its (last dir's) `checkpoint`: counters, curriculum state and
    provenance, which lists every start and resume with its command and commit. The logs
    (`last_logged`, the CSV) cover the whole run, also past an earlier `best.pt`."""
    run_dir = run_dirs[-1]
    state = load_checkpoint(run_dir / checkpoint)
    c = state["counters"]
    target = c.get("target_frames")
    table = load_run(run_dirs)
    last = {
        key: float(col[np.isfinite(col)][-1])
        for key in ("curriculum/k_mean", "curriculum/gap_mean", "eval/success")
        if (col := table.get(key)) is not None and np.isfinite(col).any()
    }
    return {
        "run_dir": str(run_dir),
        "checkpoint": checkpoint,
        "best_eval": c.get("best_eval"),  # the periodic evaluation that saved best.pt
        "chain": [str(d) for d in run_dirs],
        "provenance": state.get("provenance", []),
        "frames": int(c["frames"]),
        "batches": int(c["batches"]),
        "minutes": round(float(c["seconds"]) / 60, 2),
        "target_reached": target is not None,
        "target_frames": target,
        "last_logged": last,
        "config": state["config"],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "run_dir",
        type=Path,
        nargs="+",
        help="the run dir, or a chain of them (each resumed from the previous one), oldest "
        "first; the first may be an exported CSV (a committed run whose dirs are gone)",
    )
    ap.add_argument("--policy", type=Path, default=Path("checkpoints/giveway_mappo.pt"))
    ap.add_argument("--results", type=Path, default=Path("results/training"))
    ap.add_argument("--name", default=None, help="file stem (default: the curriculum name)")
    ap.add_argument(
        "--checkpoint",
        default="checkpoint.pt",
        help="which file of the last run dir to ship: checkpoint.pt (the end) or best.pt",
    )
    args = ap.parse_args(argv)
    try:
        info = record(args.run_dir, args.checkpoint)
    except CheckpointError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    name = args.name or info["config"]["curriculum"]["name"]
    meta = {k: info[k] for k in ("provenance", "frames", "minutes", "target_frames")}
    export_policy(args.run_dir[-1] / args.checkpoint, args.policy, **meta)
    args.results.mkdir(parents=True, exist_ok=True)
    export_run(args.run_dir, args.results / f"{name}.csv")
    info["policy_file"] = str(args.policy)
    (args.results / f"{name}.json").write_text(json.dumps(info, indent=1, default=str) + "\n")
    print(f"policy: {args.policy}  results: {args.results}/{name}.{{csv,json}}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
