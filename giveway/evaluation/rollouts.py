"""Outcome counts of a policy over a number of finished episodes: the periodic evaluation
during training (a thin view of `harness.run_trials`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from giveway.evaluation.harness import run_trials


@dataclass
class Outcomes:
    episodes: int
    success: float  # percent
    robot_collisions: int
    obstacle_collisions: int
    timeouts: int

    def as_dict(self, prefix: str = "") -> dict[str, float]:
        return {f"{prefix}{k}": float(v) for k, v in self.__dict__.items()}


def run_episodes(
    env: EnvBase,
    policy: Callable[[TensorDictBase], TensorDictBase],
    episodes: int,
    deterministic: bool = True,
) -> Outcomes:
    """Outcome counts of `policy` over each of `env`'s slots' first ceil(episodes /
    num_envs) episodes (finished slots reset and go on): `run_trials` with equal per-slot
    quotas. Counting each slot's first episodes, rather than the first episodes to end
    anywhere, keeps short outcomes (collisions) from crowding out long ones, and makes every
    method meet the same per-slot start draws."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    slots = int(env.batch_size.numel()) if env.batch_size else 1
    trials = run_trials(env, policy, -(-episodes // slots) * slots, deterministic=deterministic)
    total = len(trials)
    return Outcomes(
        total,
        100.0 * sum(t.success for t in trials) / total,
        sum(t.robot_collision for t in trials),
        sum(t.obstacle_contact for t in trials),
        sum(t.timeout for t in trials),
    )
