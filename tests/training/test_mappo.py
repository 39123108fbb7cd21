"""The learner's GAE: the critic run once per state gives TorchRL's values, advantages and
targets on a collected batch whose episodes end (and the collector resets slots) inside it."""

import pytest
import torch
from torchrl.collectors import Collector
from torchrl.objectives import ValueEstimators

from giveway.config import AlgoConfig, TrainConfig, replace
from giveway.env import make_slot_params
from giveway.training.envs import make_env
from giveway.training.mappo import make_learner, state_values, update


def _collected(map_history: int = 1, algo: AlgoConfig | None = None):
    cfg = TrainConfig()
    cfg.model = replace(cfg.model, map_history=map_history)
    # 1.5 s episodes: every slot times out (and some robots collide) inside the 40-step batch
    cfg.env = replace(
        cfg.env, num_envs=4, episode_seconds=1.5, privileged_info=False, prior_weight_obs=True
    )
    torch.manual_seed(0)
    env = make_env(cfg, make_slot_params(cfg.env.num_envs, cfg.env), seed=0)
    learner = make_learner(cfg.model, algo or AlgoConfig(minibatch_size=64), env)
    collector = Collector(
        env,
        learner.actor,
        frames_per_batch=160,
        total_frames=-1,
        compact_obs=False,
        auto_register_policy_transforms=False,
    )
    batch = next(iter(collector))
    collector.shutdown()
    return learner, batch


@pytest.mark.parametrize("map_history", [1, 2])
def test_state_values_match_torchrl_two_call_gae(map_history):
    learner, batch = _collected(map_history)
    assert batch.shape == (4, 40)
    assert int(batch["next", "done"].sum()) >= 4  # every slot reset inside the batch
    ours = batch.clone()
    state_values(learner.critic, ours)
    learner.loss.value_estimator(ours)
    theirs = batch.clone()
    learner.loss.make_value_estimator(ValueEstimators.MAGAE, gamma=0.99, lmbda=0.95)
    with torch.no_grad():
        learner.loss.value_estimator(theirs)  # the critic on every state and next state
    for key in [("agents", "state_value"), ("next", "agents", "state_value"), "advantage"]:
        torch.testing.assert_close(ours[key], theirs[key], rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(ours["value_target"], theirs["value_target"])
    # the ends were not a copy of the following step's value: a reset's next state is its own
    ends = batch["next", "done"].squeeze(-1)[:, :-1]
    nv, v = ours["next", "agents", "state_value"][:, :-1], ours["agents", "state_value"][:, 1:]
    assert not torch.allclose(nv[ends], v[ends])


def test_update_trains_on_a_batch_without_its_next_states():
    learner, batch = _collected()
    before = [p.detach().clone() for p in learner.loss.parameters()]
    out = update(learner, batch, AlgoConfig(minibatch_size=64, epochs=1))
    assert "next" not in learner.buffer[:].keys()
    assert torch.isfinite(torch.tensor(out["train/loss_objective"]))
    assert 0.0 < out["train/grad_norm"] < float("inf")
    after = list(learner.loss.parameters())
    assert any(not torch.equal(a, p) for a, p in zip(before, after, strict=True))
    with pytest.raises(ValueError, match="time as the last batch dim"):
        state_values(learner.critic, batch.transpose(0, 1))  # steps would pair with slots


@pytest.mark.parametrize("normalize", [True, False])
def test_normalize_advantage_makes_the_objective_scale_free(normalize):
    """`algo.normalize_advantage` reaches MAPPOLoss: standardised advantages leave the
    objective unchanged when every advantage is scaled; raw ones scale with it."""
    learner, batch = _collected(algo=AlgoConfig(minibatch_size=64, normalize_advantage=normalize))
    state_values(learner.critic, batch)
    with torch.no_grad():
        learner.loss.value_estimator(batch)
    sample = batch.exclude("next").reshape(-1)[:32]
    scaled = sample.clone()
    scaled["advantage"] = 10.0 * sample["advantage"]
    with torch.no_grad():
        a = learner.loss(sample)["loss_objective"]
        b = learner.loss(scaled)["loss_objective"]
    assert torch.allclose(a, b, atol=1e-6) == normalize


def test_grad_norm_is_reported_before_clipping():
    """The logged norm is what `clip_grad_norm_` found, so a norm above `algo.max_grad_norm`
    shows that the steps were cut."""
    learner, batch = _collected()
    out = update(learner, batch, AlgoConfig(minibatch_size=64, epochs=1, max_grad_norm=1e-6))
    assert out["train/grad_norm"] > 1e-3
