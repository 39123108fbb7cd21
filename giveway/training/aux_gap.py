"""An auxiliary gap-position loss on the actor's map encoder (`algo.aux_gap_coeff`).

Session 48 measured that one robot's map places a 0.85 m gap to about +-1.5 cm, but the
trained policies fail a gap moved 5 cm: the encoder does not carry what the map holds, and a
contact costing 30 against a goal's 1000 teaches it only indirectly. Here a linear head on
the actor's map features predicts where the gap's centre is in the robot's frame (forward,
lateral), trained with privileged labels from the training env's ground truth; its gradient
flows into the shared encoder, so the features PPO reads are made to hold the gap's position.
Training only: the actor, what it reads and what is shipped stay as they are.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from giveway.policies.models import AgentFeatures

POSE = ("agents", "info", "pose")  # x, y, yaw in the world's frame (the gap at x = 0)
GAP_OFFSET = ("info", "gap_offset")  # [..., 1] the gap centre's y
OCCUPANCY = ("agents", "observation", "occupancy")
# robot x (m) where a label counts: on the approach, 3.5 m to 0.2 m before the gap's centre
APPROACH = (-3.5, -0.2)
# loss units: forward metres / 2, lateral decimetres (a centimetre lateral error is what the
# 3.5 cm clearance a side at 0.85 m is made of)
SCALE = (0.5, 10.0)
HEAD_LR = 1e-3  # the linear head's Adam rate (the encoder keeps the PPO optimiser's)


def gap_targets(pose: torch.Tensor, gap_offset: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """(pose [..., R, 3], gap offset [..., 1]) -> the gap centre in each robot's frame
    [..., R, 2] (forward, lateral, metres) and the mask [..., R] of robots on the approach."""
    x, y, yaw = pose.unbind(-1)
    dx, dy = -x, gap_offset - y
    c, s = torch.cos(yaw), torch.sin(yaw)
    target = torch.stack([c * dx + s * dy, -s * dx + c * dy], dim=-1)
    return target, (x > APPROACH[0]) & (x < APPROACH[1])


class GapProbe(nn.Module):
    """The head and its own optimiser, beside the actor's encoder (which it does not own)."""

    def __init__(self, actor: nn.Module, coeff: float) -> None:
        super().__init__()
        feats = [m for m in actor.modules() if isinstance(m, AgentFeatures)]
        if len(feats) != 1:
            raise ValueError(f"algo.aux_gap_coeff: expected one map encoder, found {len(feats)}")
        self._encoder = [feats[0].encoder]  # a list: not a submodule, not in this state dict
        width = feats[0].encoder.head[0].out_features
        self.head = nn.Linear(width, 2)
        self.coeff = coeff
        self.register_buffer("scale", torch.tensor(SCALE))
        self.optimizer = torch.optim.Adam(self.head.parameters(), lr=HEAD_LR)

    def loss(self, sample: Any) -> tuple[torch.Tensor, dict[str, float]]:
        """`coeff` x the mean squared error (scaled units) on a minibatch's approach
        robot-steps, and the lateral error's median in cm (zero loss when none is near)."""
        target, near = gap_targets(sample[POSE], sample[GAP_OFFSET])  # [N, 1]: one gap
        if not bool(near.any()):
            return torch.zeros(()), {}
        pred = self.head(self._encoder[0](sample[OCCUPANCY][near]))
        diff = pred - target[near] * self.scale
        mse = (diff**2).mean()
        lateral_cm = 100.0 * float((diff[:, 1].detach() / self.scale[1]).abs().median())
        return self.coeff * mse, {"aux_gap_mse": float(mse.detach()), "aux_gap_lat_cm": lateral_cm}

    def step(self) -> None:
        self.optimizer.step()
        self.optimizer.zero_grad(set_to_none=True)

    def checkpoint_state(self) -> dict[str, Any]:
        return {"head": self.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_checkpoint_state(self, state: dict[str, Any]) -> None:
        self.load_state_dict(state["head"])
        self.optimizer.load_state_dict(state["optimizer"])
