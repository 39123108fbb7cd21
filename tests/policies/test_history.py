"""The map history: CatFrames on the training env and the policy's own window agree."""

import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.envs import TransformedEnv

from giveway.config import ModelConfig
from giveway.env import GiveWayEnv
from giveway.policies.history import OCCUPANCY, WindowedPolicy, map_history_transform
from giveway.policies.models import OccupancyEncoder, make_actor


def _env(**kw) -> GiveWayEnv:
    kw = {"num_envs": 3, "num_robots": 2, "seed": 4, "episode_seconds": 1.5, **kw}
    return GiveWayEnv(privileged_info=True, **kw)


def test_catframes_and_windowed_policy_see_the_same_maps_across_resets(spy):
    """The window the training's CatFrames builds is the one an evaluated policy keeps:
    oldest first, restarted from the first map when a slot's episode starts (1.5 s
    episodes: every slot resets within the rollout)."""
    frames, steps = 3, 40
    spy_a, spy_b = spy(), spy()
    trained = TransformedEnv(_env(), map_history_transform(frames))
    pol_a = TensorDictModule(spy_a, in_keys=[OCCUPANCY], out_keys=[("agents", "action")])
    trained.rollout(steps, pol_a, break_when_any_done=False)
    plain = _env()
    pol_b = WindowedPolicy(
        TensorDictModule(spy_b, in_keys=[OCCUPANCY], out_keys=[("agents", "action")]), frames
    )
    plain.rollout(steps, pol_b, break_when_any_done=False)
    assert len(spy_a.seen) == len(spy_b.seen) == steps
    assert spy_a.seen[0].shape == (3, 2, frames, 80, 80)
    for a, b in zip(spy_a.seen, spy_b.seen, strict=True):
        assert torch.equal(a, b)
    # a moving robot's maps differ within the window, and the first step repeats its map
    assert not torch.equal(spy_a.seen[5][:, :, 0], spy_a.seen[5][:, :, -1])
    assert all(torch.equal(spy_a.seen[0][:, :, i], spy_a.seen[0][:, :, -1]) for i in range(2))


def test_windowed_policy_leaves_the_env_entries_alone_and_needs_the_time():
    env = _env()
    actor = make_actor(ModelConfig(map_history=2), env.full_action_spec, 2)
    pol = WindowedPolicy(actor, 2)
    td = pol(env.reset())
    assert td["agents", "action"].shape == (3, 2, 2)
    assert td[OCCUPANCY].shape == (3, 2, 80, 80)
    with pytest.raises(KeyError, match="privileged_info"):
        pol(td.exclude("info"))
    with pytest.raises(ValueError, match="at least 2"):
        WindowedPolicy(actor, 1)
    env.close()


def test_one_frame_encoder_is_the_windowed_one_with_zero_weights_on_older_maps():
    """A window's newest map goes through the same patch weights as a single map: the patch
    layout is [frames, 8, 8] per patch, the newest last."""
    torch.manual_seed(0)
    occ = (torch.rand(4, 2, 3, 80, 80) < 0.2).to(torch.uint8)
    for kind in ("patch", "conv"):
        one, three = OccupancyEncoder(kind), OccupancyEncoder(kind, frames=3)
        state = one.state_dict()
        for name, w in three.state_dict().items():
            if w.shape == state[name].shape:
                w.copy_(state[name])
            else:  # the first layer: newest-frame weights from `one`, zeros for the others
                w.zero_()
                if kind == "patch":
                    w.view(w.shape[0], 3, 64)[:, -1] = state[name]
                else:
                    w[:, -1:] = state[name]
        assert torch.allclose(three(occ), one(occ[:, :, -1]), atol=1e-5)
        assert three(occ).shape == (4, 2, 64)
    with pytest.raises(ValueError, match="map_history"):
        OccupancyEncoder(frames=0)


@pytest.mark.parametrize("encoder", ["patch", "conv"])
def test_a_widened_one_map_learner_acts_as_before_on_a_window(encoder):
    """`widen_history`: a one-map run's networks, widened to 3 maps, give the same actions
    and values on a window as the old ones on its newest map (so a resumed run starts from
    the old policy); an impossible widening names the layer."""
    from giveway.config import AlgoConfig
    from giveway.policies.history import widen_history
    from giveway.training.mappo import make_learner

    torch.manual_seed(0)
    model = ModelConfig(encoder=encoder)
    plain = _env(num_envs=2)
    windowed = TransformedEnv(_env(num_envs=2), map_history_transform(3))
    one = make_learner(model, AlgoConfig(), plain)
    three = make_learner(ModelConfig(encoder=encoder, map_history=3), AlgoConfig(), windowed)
    three.loss.load_state_dict(widen_history(one.loss.state_dict(), three.loss.state_dict(), 3))
    td = windowed.rollout(4, break_when_any_done=False)[..., -1]
    newest = td.clone().set(OCCUPANCY, td[OCCUPANCY][..., -1, :, :])
    a3 = three.actor(td.clone())
    a1 = one.actor(newest.clone())
    assert torch.allclose(a3["agents", "loc"], a1["agents", "loc"], atol=1e-5)
    v3, v1 = three.loss.critic_network(td.clone()), one.loss.critic_network(newest.clone())
    assert torch.allclose(v3["agents", "state_value"], v1["agents", "state_value"], atol=1e-5)
    with pytest.raises(ValueError, match="cannot widen"):
        widen_history(one.loss.state_dict(), three.loss.state_dict(), 2)
    plain.close()
    windowed.close()
