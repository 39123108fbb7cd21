"""The training envs: the `GiveWayEnv` wrapped in the transforms the learner sees (episode
returns, reward scaling, map filter and history), and how collector workers build and seed
their own."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torchrl.envs import Compose, RewardScaling, RewardSum, TransformedEnv, UnaryTransform

from giveway.config import TrainConfig
from giveway.env import GiveWayEnv
from giveway.policies.history import map_history_transform
from giveway.policies.map_fusion import MapFusionTransform, make_fusion


def make_env(cfg: TrainConfig, params: Any, seed: int, slot_offset: int = 0) -> TransformedEnv:
    """The training env: episode returns summed in SPEC units (for the logs), then rewards
    scaled for the optimiser (with a +1000 goal, raw values are too large for Adam's steps);
    with `model.map_fusion`, the robot's own fused maps; with `model.map_history`, the
    last maps stacked."""
    env = GiveWayEnv(
        config=cfg.env,
        reward=cfg.reward,
        seed=seed,
        slot_params=params,
        device=None,
        slot_offset=slot_offset,
    )
    key = ("agents", "reward")
    transforms = [
        RewardSum(in_keys=[key], out_keys=[("agents", "episode_reward")]),
        RewardScaling(loc=0.0, scale=cfg.algo.reward_scale, in_keys=[key]),
    ]
    if cfg.algo.team_reward:
        transforms.append(UnaryTransform(in_keys=[key], out_keys=[key], fn=team_mean))
    if cfg.model.map_fusion.enabled:  # before the history: it stacks fused maps
        fusion = make_fusion(cfg.model.map_fusion, env.dt, cfg.env.noise.latency_steps)
        transforms.append(MapFusionTransform(fusion))
    if cfg.model.map_history > 1:
        transforms.append(map_history_transform(cfg.model.map_history))
    return TransformedEnv(env, Compose(*transforms))


def team_mean(reward: torch.Tensor) -> torch.Tensor:
    """[..., robots, 1] -> every robot gets the robots' mean reward (`algo.team_reward`)."""
    return reward.mean(dim=-2, keepdim=True).expand_as(reward).clone()


class EnvFactory:
    """Picklable env constructor for collector workers. Worker i holds the global slots
    i * num_envs ...: its streams are those slots' (disjoint from the other workers')."""

    def __init__(self, cfg: TrainConfig, params: Any, seed: int, slot_offset: int) -> None:
        self.cfg, self.params, self.seed, self.slot_offset = cfg, params, seed, slot_offset

    def __call__(self) -> TransformedEnv:
        return make_env(self.cfg, self.params, self.seed, self.slot_offset)


def worker_seed(cfg: TrainConfig, batches: int) -> int:
    """The workers' env seed. Their streams live in other processes and are not
    checkpointed, so a resumed multi_sync run draws fresh ones, seeded from (seed, batches
    done): reproducible, and not a replay of the episodes its first part already drew."""
    if batches == 0:
        return cfg.seed
    return int(np.random.SeedSequence([cfg.seed, batches]).generate_state(1)[0])
