"""The learned actor and centralised critic (the paper's Fig. 2), from TorchRL parts.

Each robot's 80 x 80 map goes through a small CNN to 64 features and is joined with its
6-float state. The actor is shared by all robots and sees only its own robot's features
(decentralised); the critic sees every robot's features (centralised, MultiAgentMLP with
`centralized=True`). Parameters are shared across robots.

Encoder cost decides throughput on 2 CPU cores (LEARNING.md). Measured fwd+bwd at 1,024
maps on one thread: 3 x 5x5 stride-2 convs 0.15 s, 2 x stride-4 convs 0.11 s, the default
`patch` encoder (8 x 8 patch embedding, one matmul) 0.04 s; `model.encoder=conv` keeps the
paper-like stack available.
"""

from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Composite
from torchrl.modules import (
    IndependentNormal,
    MultiAgentMLP,
    NormalParamExtractor,
    ProbabilisticActor,
    TanhNormal,
)

from giveway.config import ModelConfig

# Fixed input scaling of the state [w, v, roll, pitch, goal x, goal y]: unit-ish ranges.
STATE_SCALE = torch.tensor([1 / 0.75, 1 / 0.75, 1.0, 1.0, 1 / 5.0, 1 / 5.0])
ENCODERS = ("patch", "conv")
ENCODER_DTYPES = {"float32": torch.float32, "bfloat16": torch.bfloat16}
DISTRIBUTIONS = ("tanh_normal", "normal")


class PatchEmbedding(nn.Module):
    """80 x 80 -> 10 x 10 patches of 8 x 8 cells, each linearly embedded (ViT-style), ReLU.

    A stride-8 8 x 8 convolution written as one reshape and one matmul: the patch
    rearrangement happens on the uint8 map (a quarter of the bytes of float32), and no cell is
    pooled away before the linear layer sees it.
    """

    def __init__(
        self, channels: int = 32, patch: int = 8, map_size: int = 80, frames: int = 1
    ) -> None:
        super().__init__()
        self.patch, self.grid, self.frames = patch, map_size // patch, frames
        self.embed = nn.Linear(frames * patch * patch, channels)
        self.out_features = self.grid * self.grid * channels

    def forward(self, occ: torch.Tensor) -> torch.Tensor:  # [B, H, M, M] uint8
        b, h, g, p = occ.shape[0], self.frames, self.grid, self.patch
        x = occ.reshape(b, h, g, p, g, p).permute(0, 2, 4, 1, 3, 5).reshape(b, g * g, h * p * p)
        return torch.relu(self.embed(x.to(torch.float32))).reshape(b, -1)


class ConvStack(nn.Module):
    """Three 5 x 5 stride-2 convolutions (80 -> 40 -> 20 -> 10), the paper-like encoder."""

    def __init__(self, map_size: int = 80, frames: int = 1) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(frames, 16, 5, stride=2, padding=2),
            nn.ReLU(),
            nn.Conv2d(16, 32, 5, stride=2, padding=2),
            nn.ReLU(),
            nn.Conv2d(32, 32, 5, stride=2, padding=2),
            nn.ReLU(),
            nn.Flatten(),
        )
        self.out_features = 32 * (map_size // 8) ** 2

    def forward(self, occ: torch.Tensor) -> torch.Tensor:  # [B, H, M, M] uint8
        return self.net(occ.to(torch.float32))


class OccupancyEncoder(nn.Module):
    """[..., 80, 80] uint8 occupancy (or [..., H, 80, 80], the last `frames` maps) ->
    [..., features] float."""

    def __init__(
        self,
        kind: str = "patch",
        features: int = 64,
        map_size: int = 80,
        frames: int = 1,
        patch_channels: int | None = None,
        dtype: str = "float32",
    ) -> None:
        super().__init__()
        if kind not in ENCODERS:
            raise ValueError(f"model.encoder: unknown encoder {kind!r}; known: {list(ENCODERS)}")
        if frames < 1:
            raise ValueError(f"model.map_history must be >= 1, got {frames}")
        if dtype not in ENCODER_DTYPES:
            raise ValueError(
                f"model.encoder_dtype: unknown {dtype!r}; known: {list(ENCODER_DTYPES)}"
            )
        self.dtype = ENCODER_DTYPES[dtype]
        if kind != "patch" and patch_channels is not None:
            # a width the conv stack has no use for would otherwise be ignored in silence
            raise ValueError(
                f"model.patch_channels={patch_channels} sets the patch encoder's width; "
                f"model.encoder={kind} has none: leave it null (conf/model/{kind}.yaml does)"
            )
        if patch_channels is not None and patch_channels < 1:
            raise ValueError(f"model.patch_channels must be >= 1, got {patch_channels}")
        self.frames = frames
        if kind == "patch":  # null: PatchEmbedding's own width
            width = {} if patch_channels is None else {"channels": patch_channels}
            self.body: nn.Module = PatchEmbedding(map_size=map_size, frames=frames, **width)
        else:
            self.body = ConvStack(map_size, frames=frames)
        self.head = nn.Sequential(nn.Linear(self.body.out_features, features), nn.ReLU())

    def forward(self, occupancy: torch.Tensor) -> torch.Tensor:
        map_dims = 2 if self.frames == 1 else 3  # one map, or a window of maps
        lead = occupancy.shape[:-map_dims]
        x = occupancy.reshape(-1, self.frames, *occupancy.shape[-2:])
        if self.dtype == torch.float32:
            return self.head(self.body(x)).reshape(*lead, -1)
        with torch.autocast(x.device.type, dtype=self.dtype):
            y = self.head(self.body(x))
        return y.float().reshape(*lead, -1)


def state_inputs(cfg: ModelConfig) -> int:
    """Width of the per-robot state features: the scaled state, plus the goal's distance and
    bearing (cos, sin) with `model.goal_polar`."""
    return len(STATE_SCALE) + 3 * int(cfg.goal_polar)


class AgentFeatures(nn.Module):
    """(state [..., 6], occupancy [..., 80, 80]) -> [..., state_inputs + features], per robot.

    With `goal_polar` the goal (robot frame) is also given as distance / 5 m and the bearing's
    cos and sin: the same information as goal x, y, but homing on it (turn by the bearing's
    sine) is linear in the inputs, where from x / 5, y / 5 the network must learn a division.
    """

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.encoder = OccupancyEncoder(
            cfg.encoder,
            cfg.map_features,
            frames=cfg.map_history,
            patch_channels=cfg.patch_channels,
            dtype=cfg.encoder_dtype,
        )
        self.goal_polar = cfg.goal_polar
        self.register_buffer("scale", STATE_SCALE.clone())

    def forward(self, state: torch.Tensor, occupancy: torch.Tensor) -> torch.Tensor:
        parts = [state * self.scale]
        if self.goal_polar:
            goal = state[..., 4:6]
            dist = goal.norm(dim=-1, keepdim=True)
            bearing = nn.functional.normalize(goal, dim=-1, eps=1e-6)  # (cos, sin)
            parts.append(torch.cat([dist / 5.0, bearing], dim=-1))
        return torch.cat([*parts, self.encoder(occupancy)], dim=-1)


OBS_KEYS = [("agents", "observation", "state"), ("agents", "observation", "occupancy")]


def _head(
    cfg: ModelConfig, outputs: int, num_robots: int, centralized: bool, extra_inputs: int = 0
) -> MultiAgentMLP:
    """Per-robot MLP over the robots' features, parameters shared across robots."""
    return MultiAgentMLP(
        n_agent_inputs=state_inputs(cfg) + cfg.map_features + extra_inputs,
        n_agent_outputs=outputs,
        n_agents=num_robots,
        centralized=centralized,
        share_params=True,
        num_cells=list(cfg.hidden),
        activation_class=nn.Tanh,
    )


def make_actor(cfg: ModelConfig, action_spec: Composite, num_robots: int) -> ProbabilisticActor:
    """Decentralised shared actor: TanhNormal over (v, w) within the action bounds."""
    feat = TensorDictModule(AgentFeatures(cfg), in_keys=OBS_KEYS, out_keys=[("agents", "pfeat")])
    head = _head(cfg, 4, num_robots, centralized=False)
    params = TensorDictModule(
        nn.Sequential(
            head, NormalParamExtractor(scale_mapping=f"biased_softplus_{cfg.init_scale}")
        ),
        in_keys=[("agents", "pfeat")],
        out_keys=[("agents", "loc"), ("agents", "scale")],
    )
    if cfg.distribution not in DISTRIBUTIONS:
        raise ValueError(
            f"model.distribution: unknown {cfg.distribution!r}; known: {list(DISTRIBUTIONS)}"
        )
    spec = action_spec["agents", "action"]
    if cfg.distribution == "normal":
        # a Gaussian in action units, clipped by the env: no tanh to saturate, and a
        # closed-form entropy; tanh_loc keeps the mean within ~1.5x the bounds
        dist, kwargs = IndependentNormal, {"tanh_loc": cfg.tanh_loc, "upscale": 1.0}
    else:
        # tanh_loc bounds the pre-squash mean, so the mean cannot saturate the tanh
        dist = TanhNormal
        kwargs = {
            "low": spec.space.low[0, 0],
            "high": spec.space.high[0, 0],
            "tanh_loc": cfg.tanh_loc,
        }
    return ProbabilisticActor(
        TensorDictSequential(feat, params),
        in_keys=[("agents", "loc"), ("agents", "scale")],
        out_keys=[("agents", "action")],
        spec=action_spec,
        distribution_class=dist,
        distribution_kwargs=kwargs,
        return_log_prob=True,
        log_prob_key=("agents", "action_log_prob"),
    )


class _WithPriorWeight(nn.Module):
    """Critic features plus the MA_bootstrap weight k/k0 of the robot's env slot."""

    def forward(self, feat: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
        return torch.cat([feat, weight.to(feat.dtype)], dim=-1)


def make_critic(cfg: ModelConfig, num_robots: int) -> TensorDictSequential:
    """Centralised critic: every robot's features in, one value per robot out. With
    `model.critic_prior_weight` it also reads the slot's bootstrap weight (training-only
    information: the prior's share is part of the dynamics, so values depend on it)."""
    feat = TensorDictModule(AgentFeatures(cfg), in_keys=OBS_KEYS, out_keys=[("agents", "vfeat")])
    extra = int(cfg.critic_prior_weight)
    head = _head(cfg, 1, num_robots, centralized=True, extra_inputs=extra)
    value = TensorDictModule(
        head, in_keys=[("agents", "vfeat")], out_keys=[("agents", "state_value")]
    )
    if not extra:
        return TensorDictSequential(feat, value)
    join = TensorDictModule(
        _WithPriorWeight(),
        in_keys=[("agents", "vfeat"), ("agents", "prior_weight")],
        out_keys=[("agents", "vfeat")],
    )
    return TensorDictSequential(feat, join, value)
