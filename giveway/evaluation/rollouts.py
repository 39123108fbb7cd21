"""Run a policy for a number of finished episodes on a batched env and count outcomes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type


@dataclass
class Outcomes:
    episodes: int
    success: float  # percent
    robot_collisions: int
    obstacle_collisions: int
    timeouts: int

    def as_dict(self, prefix: str = "") -> dict[str, float]:
        return {f"{prefix}{k}": float(v) for k, v in self.__dict__.items()}


@torch.no_grad()
def run_episodes(
    env: EnvBase,
    policy: Callable[[TensorDictBase], TensorDictBase],
    episodes: int,
    deterministic: bool = True,
) -> Outcomes:
    """Step `env` with `policy` until each of its slots has finished its share of `episodes`
    (ceil(episodes / num_envs) each; finished slots reset and go on).

    Counting each slot's first episodes, rather than the first episodes to end anywhere, keeps
    short outcomes (collisions) from crowding out long ones, and makes every method meet the
    same per-slot start draws."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    kind = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    slots = int(env.batch_size.numel()) if env.batch_size else 1
    quota = -(-episodes // slots)
    seen = torch.zeros(slots, dtype=torch.long)
    counts = {"success": 0, "rc": 0, "oc": 0, "timeout": 0}
    with set_exploration_type(kind):
        td = env.reset()
        while bool((seen < quota).any()):
            td, nxt = env.step_and_maybe_reset(policy(td))
            done = td["next", "done"].reshape(-1) & (seen < quota)
            if done.any():
                info = td["next", "info"]
                for name, key in (
                    ("success", "success"),
                    ("rc", "robot_collision"),
                    ("oc", "obstacle_contact"),
                ):
                    counts[name] += int(info[key].reshape(-1)[done].sum())
                counts["timeout"] += int(td["next", "truncated"].reshape(-1)[done].sum())
                seen += done.long()
            td = nxt
    total = int(seen.sum())
    return Outcomes(
        total, 100.0 * counts["success"] / total, counts["rc"], counts["oc"], counts["timeout"]
    )
