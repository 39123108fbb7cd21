"""MAPPO from TorchRL parts: MAPPOLoss (clipped PPO with a centralised critic), its
MultiAgentGAE, RunningValueNorm on the critic targets, and a replay buffer that samples each
batch's robot-steps without replacement; `update` runs the PPO epochs over a collected
batch. Nothing here is a hand-written loss or advantage: `state_values` only decides on
which states the critic runs before TorchRL's GAE reads the values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.envs import EnvBase
from torchrl.modules import RunningValueNorm
from torchrl.objectives import ValueEstimators
from torchrl.objectives.multiagent import MAPPOLoss

from giveway.config import AlgoConfig, ModelConfig
from giveway.policies.models import make_actor, make_critic
from giveway.training.aux_gap import GapProbe

VALUE = ("agents", "state_value")  # the critic's output, the loss's and GAE's value key


@dataclass
class Learner:
    actor: torch.nn.Module
    critic: torch.nn.Module
    loss: MAPPOLoss
    optimizer: torch.optim.Optimizer
    buffer: ReplayBuffer
    aux: GapProbe | None = None  # `algo.aux_gap_coeff` > 0: the encoder's gap-position loss


def make_learner(model: ModelConfig, algo: AlgoConfig, env: EnvBase) -> Learner:
    """The networks, loss, optimiser and buffer for `env` (a `GiveWayEnv`, or the training's
    transformed one: its specs are what the networks are built for)."""
    actor = make_actor(model, env.full_action_spec, env.num_robots)
    critic = make_critic(model, env.num_robots)
    with torch.no_grad():  # materialise lazy shapes with one fake step
        td = env.fake_tensordict()[..., 0] if env.batch_size else env.fake_tensordict()
        actor(td.clone())
        critic(td.clone())
    loss = MAPPOLoss(
        actor,
        critic,
        clip_epsilon=algo.clip_epsilon,
        entropy_coeff=algo.entropy_coeff,
        critic_coeff=algo.critic_coeff,
        value_norm=RunningValueNorm(shape=1) if algo.value_norm else None,
        normalize_advantage=algo.normalize_advantage,
    )
    loss.set_keys(
        action=("agents", "action"),
        sample_log_prob=("agents", "action_log_prob"),
        value=VALUE,
        reward=("agents", "reward"),
        done=("agents", "done"),
        terminated=("agents", "terminated"),
    )

    # MultiAgentGAE on the values `state_values` writes into the batch (value_network=None:
    # the estimator reads them rather than calling the critic on every state and next state)
    loss.make_value_estimator(
        ValueEstimators.MAGAE, gamma=algo.gamma, lmbda=algo.lmbda, value_network=None
    )
    optimizer = torch.optim.Adam(loss.parameters(), lr=algo.lr)
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(algo.frames_per_batch * max(1, algo.workers)),
        sampler=SamplerWithoutReplacement(),
        batch_size=max(1, algo.minibatch_size // env.num_robots),
    )
    aux = GapProbe(actor, algo.aux_gap_coeff) if algo.aux_gap_coeff > 0 else None
    return Learner(actor, critic, loss, optimizer, buffer, aux)


def set_constants(loss: MAPPOLoss, algo: AlgoConfig) -> None:
    """Write the config's PPO and GAE constants into the loss. TorchRL keeps them as buffers,
    so they travel in the loss's state dict: without this, a resumed run would silently go on
    with the checkpoint's clip, critic weight, gamma and lambda whatever its config said (the
    entropy weight is set before every update by `schedule.apply`)."""
    with torch.no_grad():
        loss.clip_epsilon.fill_(algo.clip_epsilon)
        loss.critic_coeff.fill_(algo.critic_coeff)
        loss.value_estimator.gamma.fill_(algo.gamma)
        loss.value_estimator.lmbda.fill_(algo.lmbda)


LOSS_KEYS = (
    "loss_objective",
    "loss_critic",
    "loss_entropy",
    "entropy",
    "kl_approx",
    "clip_fraction",
)


def adapt_lr(optimizer: torch.optim.Optimizer, kl: float, algo: AlgoConfig) -> None:
    """KL-adaptive step size: shrink it when a minibatch moved the policy too far, grow it
    when the policy hardly moved."""
    for group in optimizer.param_groups:
        if kl > 2.0 * algo.desired_kl:
            group["lr"] = max(group["lr"] / 1.5, algo.lr_min)
        elif kl < algo.desired_kl / 2.0:
            group["lr"] = min(group["lr"] * 1.5, algo.lr_max)


@torch.no_grad()
def state_values(critic: torch.nn.Module, batch: Any) -> None:
    """Write the critic's values at every state and next state of a collected [slots, time]
    batch, running the critic once per state. A step's next state is the following step's
    state except where the episode ended (the collector reset the slot) and at the batch's
    last step, so only there does the critic read ("next", ...). TorchRL's two-call path runs
    it on every next state too (0.75 s of a 2.5 s update, session 21); its `shifted=True`
    path gives the same values but its scatter copies of the maps took as long (README,
    "Performance"). `tests/training/test_mappo.py` checks the values against TorchRL's."""
    if batch.names[-1] != "time":  # the collectors' layout; another would pair wrong steps
        raise ValueError(f"state_values needs time as the last batch dim, got {batch.names}")
    value = critic(batch.select(*critic.in_keys))[VALUE]
    ends = batch["next", "done"].squeeze(-1).clone()  # [slots, time]
    ends[..., -1] = True
    next_value = torch.empty_like(value)
    next_value[..., :-1, :, :] = value[..., 1:, :, :]
    next_value[ends] = critic(batch["next"].select(*critic.in_keys)[ends])[VALUE]
    batch.set(VALUE, value)
    batch.set(("next", *VALUE), next_value)


def update(learner: Learner, batch: Any, algo: AlgoConfig) -> dict[str, float]:
    """GAE, then PPO epochs over minibatches sampled without replacement."""
    state_values(learner.critic, batch)
    with torch.no_grad():
        learner.loss.value_estimator(batch)
    learner.buffer.empty()
    # the loss reads the advantage and value target GAE wrote: "next" (half the maps) stays out
    learner.buffer.extend(batch.exclude("next").reshape(-1))
    n_mb = max(1, batch.numel() // learner.buffer.batch_size)
    sums = dict.fromkeys(LOSS_KEYS, 0.0)
    aux_sums: dict[str, float] = {}
    aux_steps, steps, kl, grad_norm = 0, 0, 0.0, 0.0
    for _ in range(algo.epochs):
        for _ in range(n_mb):
            sample = learner.buffer.sample()
            out = learner.loss(sample)
            total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
            if learner.aux is not None:  # its gradient reaches the actor's encoder too
                aux_loss, aux_out = learner.aux.loss(sample)
                total = total + aux_loss
                for k, v in aux_out.items():
                    aux_sums[k] = aux_sums.get(k, 0.0) + v
                aux_steps += bool(aux_out)  # a minibatch with no robot on the approach: none
            learner.optimizer.zero_grad(set_to_none=True)
            total.backward()
            norm = torch.nn.utils.clip_grad_norm_(learner.loss.parameters(), algo.max_grad_norm)
            grad_norm += float(norm)  # before clipping: above max_grad_norm, the step was cut
            learner.optimizer.step()
            if learner.aux is not None:
                learner.aux.step()
            steps += 1
            for k in LOSS_KEYS:
                sums[k] += float(out[k].detach().mean()) if k in out.keys() else 0.0
            kl = float(out["kl_approx"].detach().mean())
            if algo.lr_schedule == "kl_adaptive":
                adapt_lr(learner.optimizer, kl, algo)
            if algo.target_kl is not None and kl > algo.target_kl:
                break  # the policy moved far enough from the one that collected the batch
        else:
            continue
        break
    out_metrics = {f"train/{k}": v / steps for k, v in sums.items()}
    out_metrics |= {f"train/{k}": v / aux_steps for k, v in aux_sums.items()}
    out_metrics["train/grad_norm"] = grad_norm / steps
    out_metrics["train/epochs_run"] = steps / n_mb
    out_metrics["train/lr"] = learner.optimizer.param_groups[0]["lr"]
    return out_metrics
