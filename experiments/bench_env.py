"""Env throughput the way training pays for it: a TorchRL Collector with a random policy.

One process, one torch thread. One env-step = every robot of one env advanced 0.1 s, full
observations included (the 6-float state and the 80 x 80 occupancy map of each robot).
The headline row is the training setting (`privileged_info=False`, `compact_obs=False`:
training needs the episode facts under ("next", "info"), which compact_obs drops); the
other rows show what privileged info costs, what compact_obs would save and what a finer
world bitmap (`env.raster_resolution=0.025`) costs.
Each figure is the median of interleaved rounds. VMAS's `give_way` scenario (the nearest
public peer, `pip install -e .[bench]`) runs through TorchRL's `VmasEnv` and the same
collector at the same batch sizes. Prints one JSON object a line; `make bench` writes them
to results/bench_env.jsonl.

    python experiments/bench_env.py [--num-envs 1 16 64] [--seconds 4]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import torch
from torchrl.collectors import Collector
from torchrl.envs import EnvBase
from torchrl.envs.utils import RandomPolicy

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.env import GiveWayEnv  # noqa: E402

STEPS_PER_BATCH = 50


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if "model name" in line)
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, torch threads {torch.get_num_threads()}"


def measure(
    make: Callable[[int], EnvBase], num_envs: int, seconds: float, compact: bool = False
) -> float:
    env = make(num_envs)
    frames = num_envs * STEPS_PER_BATCH
    collector = Collector(
        env,
        RandomPolicy(env.full_action_spec),
        frames_per_batch=frames,
        total_frames=-1,
        compact_obs=compact,
    )
    batches = iter(collector)
    next(batches)  # warm-up: first reset, buffer allocation
    done, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds or done < 2:
        next(batches)
        done += 1
    rate = done * frames / (time.perf_counter() - start)
    collector.shutdown()
    env.close()
    return rate


def giveway(privileged: bool, **env: Any) -> Callable[[int], EnvBase]:
    """`env`: further EnvConfig fields (the defaults otherwise)."""
    return lambda n: GiveWayEnv(
        num_envs=n, num_robots=2, seed=0, device=None, privileged_info=privileged, **env
    )


def vmas(n: int) -> EnvBase:
    from torchrl.envs.libs.vmas import VmasEnv

    return VmasEnv(
        "give_way", num_envs=n, continuous_actions=True, max_steps=400, device="cpu", seed=0
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, nargs="+", default=[1, 16, 64])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--rounds", type=int, default=3, help="interleaved repeats; median kept")
    ap.add_argument("--no-vmas", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(1)
    where = machine()
    # first row per size: as training runs it (no privileged info, compact_obs off)
    impls: list[tuple[str, dict, Callable[[int], EnvBase]]] = [
        ("giveway", {"privileged_info": False, "compact_obs": False}, giveway(False)),
        ("giveway", {"privileged_info": True, "compact_obs": False}, giveway(True)),
        ("giveway", {"privileged_info": False, "compact_obs": True}, giveway(False)),
        # a finer world bitmap (env.raster_resolution): a moved gap mapped within 1.25 cm
        (
            "giveway",
            {"privileged_info": False, "compact_obs": False, "raster_resolution": 0.025},
            giveway(False, raster_resolution=0.025),
        ),
    ]
    if not args.no_vmas:
        if importlib.util.find_spec("vmas") is not None:
            impls.append(("vmas", {"scenario": "give_way", "compact_obs": False}, vmas))
        else:
            print(json.dumps({"impl": "vmas", "skipped": "vmas not installed ([bench] extra)"}))
    for n in args.num_envs:
        rates: list[list[float]] = [[] for _ in impls]
        for _ in range(args.rounds):  # interleaved, so load changes hit every impl alike
            for i, (_, extra, make) in enumerate(impls):
                rates[i].append(measure(make, n, args.seconds, extra["compact_obs"]))
        for (name, extra, _), runs in zip(impls, rates, strict=True):
            row = {
                "impl": name,
                "num_envs": n,
                "env_steps_per_s": round(statistics.median(runs), 1),
                **extra,
                "rounds": [round(r, 1) for r in runs],
                "machine": where,
            }
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
