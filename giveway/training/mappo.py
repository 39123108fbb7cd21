"""MAPPO from TorchRL parts: MAPPOLoss (clipped PPO with a centralised critic), its default
MultiAgentGAE, RunningValueNorm on the critic targets, and a replay buffer that samples each
batch's robot-steps without replacement. Nothing here is a hand-written loss or advantage.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.envs import EnvBase
from torchrl.modules import RunningValueNorm
from torchrl.objectives import ValueEstimators
from torchrl.objectives.multiagent import MAPPOLoss

from giveway.config import AlgoConfig, ModelConfig
from giveway.policies.models import make_actor, make_critic


@dataclass
class Learner:
    actor: torch.nn.Module
    critic: torch.nn.Module
    loss: MAPPOLoss
    optimizer: torch.optim.Optimizer
    buffer: ReplayBuffer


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
    )
    loss.set_keys(
        action=("agents", "action"),
        sample_log_prob=("agents", "action_log_prob"),
        value=("agents", "state_value"),
        reward=("agents", "reward"),
        done=("agents", "done"),
        terminated=("agents", "terminated"),
    )

    # MultiAgentGAE, not `shifted`: that reads a slot's next value off the following step,
    # which after a time-out is the value of the next episode's start
    loss.make_value_estimator(ValueEstimators.MAGAE, gamma=algo.gamma, lmbda=algo.lmbda)
    optimizer = torch.optim.Adam(loss.parameters(), lr=algo.lr)
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(algo.frames_per_batch * max(1, algo.workers)),
        sampler=SamplerWithoutReplacement(),
        batch_size=max(1, algo.minibatch_size // env.num_robots),
    )
    return Learner(actor, critic, loss, optimizer, buffer)
