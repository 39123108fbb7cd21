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
    """Step `env` with `policy` until `episodes` episodes have finished (the first ones to
    finish count); finished slots are reset and go on."""
    kind = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    counts = {"success": 0, "rc": 0, "oc": 0, "timeout": 0}
    seen = 0
    with set_exploration_type(kind):
        td = env.reset()
        while seen < episodes:
            td, nxt = env.step_and_maybe_reset(policy(td))
            done = td["next", "done"].reshape(-1)
            if done.any():
                info = td["next", "info"]
                idx = done.nonzero().flatten()[: episodes - seen]
                counts["success"] += int(info["success"].reshape(-1)[idx].sum())
                counts["rc"] += int(info["robot_collision"].reshape(-1)[idx].sum())
                counts["oc"] += int(info["obstacle_contact"].reshape(-1)[idx].sum())
                counts["timeout"] += int(td["next", "truncated"].reshape(-1)[idx].sum())
                seen += idx.numel()
            td = nxt
    return Outcomes(
        seen,
        100.0 * counts["success"] / max(seen, 1),
        counts["rc"],
        counts["oc"],
        counts["timeout"],
    )
