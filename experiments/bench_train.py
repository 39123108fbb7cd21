"""End-to-end training throughput with the default config: env-steps per second, collection
and update together, and the split between them. Runs `train()` for a fixed number of
batches (the first is a warm-up and not counted) and reads its own log.

    python experiments/bench_train.py [--batches 6] [overrides ...]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import tempfile

from hydra import compose, initialize_config_dir

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from experiments.bench_env import machine  # noqa: E402
from giveway.training.loop import train  # noqa: E402


def series(run_dir: str, name: str) -> list[float]:
    with open(os.path.join(run_dir, "logs", "scalars", f"{name}.csv")) as f:
        return [float(row[1]) for row in csv.reader(f)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batches", type=int, default=6)
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    run_dir = tempfile.mkdtemp(prefix="bench-train-")
    with initialize_config_dir(config_dir=os.path.join(ROOT, "conf"), version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                f"run_dir={run_dir}",
                "progress=false",
                "eval.every_batches=1000000",
                *args.overrides,
            ],
        )
    cfg.algo.total_frames = cfg.algo.frames_per_batch * args.batches
    train(cfg)
    collect = series(run_dir, "time/collect_s")[1:]
    update = series(run_dir, "time/update_s")[1:]
    frames = cfg.algo.frames_per_batch * len(collect)
    total = sum(collect) + sum(update)
    print(
        json.dumps(
            {
                "bench": "train",
                "config": "default" if not args.overrides else " ".join(args.overrides),
                "env_steps_per_s": round(frames / total, 1),
                "collect_env_steps_per_s": round(frames / sum(collect), 1),
                "update_env_steps_per_s": round(frames / sum(update), 1),
                "collect_share": round(sum(collect) / total, 3),
                "batches": len(collect),
                "frames_per_batch": cfg.algo.frames_per_batch,
                "epochs": cfg.algo.epochs,
                "torch_threads": cfg.algo.torch_threads,
                "machine": machine(),
            }
        )
    )


if __name__ == "__main__":
    main()
