"""An exponential moving average of the actor's weights (`algo.actor_ema`): the policy the
periodic evaluation measures and `best.pt` / the shipped file hold, while the collector keeps
acting with the live actor.

Why: at 0.85 m a robot has 3.5 cm to spare at each side, and the deterministic policy's
success swings by up to 30 points between nearby batches (`results/probes/README.md`,
session 7) although each update moves the policy little (KL ≈ 0.006 a batch). An average of
the recent weights sits between those swings. It is torch's `AveragedModel` with its EMA
rule, updated once a batch (after the update), so `1 / (1 - decay)` batches is its horizon.
`with_live_actor` writes a checkpoint's live actor as its policy, to measure the two.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn

from giveway.training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint


def make_average(actor: torch.nn.Module, decay: float) -> AveragedModel:
    """A copy of `actor` that `update_parameters(actor)` moves towards it by `1 - decay`
    (the first call copies it); `.module` is the averaged actor, `state_dict()` what a
    checkpoint keeps (with `n_averaged`)."""
    return AveragedModel(actor, multi_avg_fn=get_ema_multi_avg_fn(decay), use_buffers=True)


LIVE_PREFIX = "actor_network_params."  # how MAPPOLoss's state dict names the live actor


def live_actor(state: dict[str, Any]) -> dict[str, torch.Tensor]:
    """The live actor's weights in a training checkpoint: the loss trains them and the
    collector acts with them (its `actor` entry is the average when there is one)."""
    live = {k[len(LIVE_PREFIX) :]: v for k, v in state["loss"].items() if k.startswith(LIVE_PREFIX)}
    if live.keys() != state["actor"].keys():
        raise CheckpointError("its loss does not hold an actor shaped as its policy")
    return live


def with_live_actor(src: Path, dst: Path) -> Path:
    """Copy training checkpoint `src` to `dst` with the live actor as its policy."""
    state = load_checkpoint(src)
    if state.get("actor_ema") is None:
        raise CheckpointError(f"{src} has no actor average (algo.actor_ema): its actor is live")
    try:
        state["actor"] = live_actor(state)
    except CheckpointError as err:
        raise CheckpointError(f"{src}: {err}") from None
    state["actor_ema"] = None
    save_checkpoint(dst, state)
    return dst
