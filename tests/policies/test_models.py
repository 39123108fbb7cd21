import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from giveway.config import ModelConfig
from giveway.env import GiveWayEnv
from giveway.policies.models import ConvStack, OccupancyEncoder, make_actor, make_critic


def test_encoders_map_80x80_to_64_features():
    occ = (torch.rand(5, 2, 80, 80) < 0.1).to(torch.uint8)
    for kind in ("patch", "conv"):
        assert OccupancyEncoder(kind)(occ).shape == (5, 2, 64)


def test_bfloat16_encoder_matches_float32_closely_and_trains():
    """The autocast encoder computes the same features to bf16's precision, in float32 out,
    and its weights (float32, cast per call) get gradients."""
    occ = (torch.rand(64, 80, 80) < 0.1).to(torch.uint8)
    torch.manual_seed(0)
    fp32 = OccupancyEncoder("patch")
    bf16 = OccupancyEncoder("patch", dtype="bfloat16")
    bf16.load_state_dict(fp32.state_dict())
    a, b = fp32(occ), bf16(occ)
    assert b.dtype == torch.float32 and b.shape == a.shape
    assert torch.allclose(a, b, atol=0.02 * float(a.detach().abs().max()))
    b.sum().backward()
    assert all(p.grad is not None and p.grad.dtype == torch.float32 for p in bf16.parameters())


def test_encoder_rejects_bad_dtype_and_channels():
    import pytest

    with pytest.raises(ValueError, match="encoder_dtype"):
        OccupancyEncoder(dtype="float16x")
    with pytest.raises(ValueError, match="patch_channels"):
        OccupancyEncoder(patch_channels=0)


def test_patch_channels_under_conv_is_an_error_not_ignored():
    import os

    import pytest
    from hydra import compose, initialize_config_dir

    from giveway.config import structured
    from giveway.policies.models import AgentFeatures

    with pytest.raises(ValueError, match="patch_channels=16.*encoder=conv"):
        OccupancyEncoder("conv", patch_channels=16)
    conf = os.path.join(os.path.dirname(__file__), "..", "..", "conf")
    with initialize_config_dir(config_dir=os.path.abspath(conf), version_base="1.3"):
        conv = compose("config", overrides=["model=conv"]).model
        wide = compose("config", overrides=["model=conv", "model.patch_channels=16"]).model
    assert conv.patch_channels is None
    assert isinstance(AgentFeatures(structured(ModelConfig, conv, "model")).encoder.body, ConvStack)
    with pytest.raises(ValueError, match="patch_channels"):
        AgentFeatures(structured(ModelConfig, wide, "model"))


def test_patch_channels_sets_the_embedding_width():
    enc = OccupancyEncoder("patch", patch_channels=16)
    assert enc.body.embed.out_features == 16 and enc.head[0].in_features == 100 * 16
    assert enc((torch.rand(3, 80, 80) < 0.1).to(torch.uint8)).shape == (3, 64)


def test_actor_is_decentralised_and_bounded_critic_centralised():
    env = GiveWayEnv(num_envs=3, num_robots=2, seed=0)
    actor = make_actor(ModelConfig(), env.full_action_spec, 2)
    critic = make_critic(ModelConfig(), 2)
    td = env.reset()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a = actor(td.clone())
        other = td.clone()
        other["agents", "observation", "occupancy"][:, 1] = 1  # change robot 1 only
        other["agents", "observation", "state"][:, 1] += 3.0
        b = actor(other.clone())
    act = a["agents", "action"]
    assert act.shape == (3, 2, 2) and act.abs().max() <= 0.75
    assert torch.equal(act[:, 0], b["agents", "action"][:, 0])  # robot 0 sees only itself
    assert not torch.equal(act[:, 1], b["agents", "action"][:, 1])
    va = critic(td.clone())["agents", "state_value"]
    vb = critic(other.clone())["agents", "state_value"]
    assert va.shape == (3, 2, 1) and not torch.equal(va[:, 0], vb[:, 0])  # sees both robots
    env.close()


def test_goal_polar_adds_distance_and_bearing_of_the_goal():
    from giveway.policies.models import AgentFeatures

    feat = AgentFeatures(ModelConfig(goal_polar=True))
    state = torch.tensor([[0.0, 0.0, 0.0, 0.0, 3.0, -4.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    out = feat(state, torch.zeros(2, 80, 80, dtype=torch.uint8))
    assert out.shape == (2, 6 + 3 + 64)
    assert torch.allclose(out[0, 6:9], torch.tensor([1.0, 0.6, -0.8]))  # 5 m / 5, cos, sin
    assert torch.isfinite(out[1]).all()  # on the goal: no division by zero
    env = GiveWayEnv(num_envs=2, num_robots=2, seed=0)
    actor = make_actor(ModelConfig(goal_polar=True), env.full_action_spec, 2)
    critic = make_critic(ModelConfig(goal_polar=True), 2)
    td = env.reset()
    assert actor(td.clone())["agents", "action"].shape == (2, 2, 2)
    assert critic(td.clone())["agents", "state_value"].shape == (2, 2, 1)
    env.close()
