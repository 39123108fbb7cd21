"""The robot's own map filter: odometry moves maps the right way, compensates a late map,
averages out pose jitter, restarts per slot, and runs the same in training and evaluation."""

import math

import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from giveway.config import MapFusionConfig, NoiseConfig
from giveway.env import GiveWayEnv
from giveway.policies.map_fusion import (
    OCCUPANCY,
    FusedPolicy,
    MapFusion,
    MapFusionTransform,
    check_fusion,
    make_fusion,
)

DT = 0.1


def _state(v: float, w: float, shape=(1, 1)) -> torch.Tensor:
    s = torch.zeros(*shape, 6)
    s[..., 0], s[..., 1] = w, v
    return s


def _block(rows: slice, cols: slice) -> torch.Tensor:
    m = torch.zeros(1, 1, 80, 80, dtype=torch.uint8)
    m[0, 0, rows, cols] = 1
    return m


def test_driving_one_cell_forward_moves_the_map_one_row_back():
    """Row 0 is the robot's front: 0.1 m forward brings what is ahead one row nearer."""
    fusion = MapFusion(alpha=1.0, latency_steps=1, threshold=0.5, dt=DT)
    occ = _block(slice(10, 15), slice(30, 50))
    fusion.restart(occ, torch.ones(1, dtype=torch.bool))
    out = fusion.step(occ, _state(v=1.0, w=0.0))  # the late map, moved by 0.1 m
    assert torch.equal(out, torch.roll(occ, 1, dims=-2))


def test_turning_left_brings_what_was_ahead_to_the_right():
    fusion = MapFusion(alpha=1.0, latency_steps=1, threshold=0.5, dt=DT)
    occ = _block(slice(10, 14), slice(38, 42))  # 2.6-2.9 m ahead, on the centre line
    fusion.restart(occ, torch.ones(1, dtype=torch.bool))
    out = fusion.step(occ, _state(v=0.0, w=(math.pi / 2) / DT))[0, 0].float()
    rows, cols = torch.nonzero(out, as_tuple=True)
    assert 36 <= rows.float().mean() <= 43  # now beside the robot...
    assert cols.float().mean() > 60  # ...on its right (column 0 is its left)


def _twins(noise: NoiseConfig, turn: float, steps: int = 30):
    """The same episodes twice, one with `noise` on the maps, one without: the raw maps of
    both, step by step, and the noisy env's states (same seed, same open-loop actions: the
    maps do not change the motion)."""
    kw = {"num_envs": 4, "num_robots": 2, "seed": 3, "episode_seconds": 10.0}
    noisy = GiveWayEnv(noise=noise, **kw)
    clean = GiveWayEnv(noise=NoiseConfig(name="none", dropout=0.0), **kw)
    out = []
    tn, tc = noisy.reset(), clean.reset()
    action = torch.tensor([0.4, turn]).expand(4, 2, 2).clone()  # forward, turning
    for _ in range(steps):
        tn["agents", "action"], tc["agents", "action"] = action, action.clone()
        tn, tc = noisy.step(tn)["next"], clean.step(tc)["next"]
        assert torch.allclose(
            tn["agents", "observation", "state"], tc["agents", "observation", "state"]
        )
        out.append((tn[OCCUPANCY], tc[OCCUPANCY], tn["agents", "observation", "state"]))
    noisy.close()
    clean.close()
    return out


def _mismatch(fusion: MapFusion, frames) -> tuple[float, float]:
    """Cells wrong against the noise-free map, raw and fused, over the frames after the 5th."""
    raw = fused = 0.0
    fusion.restart(frames[0][0], torch.ones(4, dtype=torch.bool))
    for i, (occ, truth, state) in enumerate(frames[1:]):
        out = fusion.step(occ, state)
        if i >= 5:
            raw += (occ != truth).sum().item()
            fused += (out != truth).sum().item()
    return raw, fused


def test_odometry_brings_a_late_map_closer_to_the_current_one():
    frames = _twins(NoiseConfig(name="late", dropout=0.0, latency_steps=1), turn=0.5)
    raw, fused = _mismatch(MapFusion(1.0, 1, 0.5, DT), frames)
    assert fused < 0.6 * raw  # measured 0.36


@pytest.mark.parametrize(
    "noise",
    [
        NoiseConfig(name="jitter", dropout=0.0, pose_std=[0.03, 0.02]),
        NoiseConfig(name="dropout", dropout=0.15),
    ],
    ids=["pose_jitter", "dropout"],
)
def test_averaging_brings_noisy_maps_closer_to_the_true_ones(noise):
    raw, fused = _mismatch(MapFusion(0.2, 0, 0.5, DT), _twins(noise, turn=0.1))
    assert fused < 0.8 * raw  # measured 0.66 (jitter), 0.68 (dropout)


def test_restart_renews_only_the_slots_that_begin_an_episode():
    fusion = MapFusion(alpha=0.5, latency_steps=1, threshold=0.5, dt=DT)
    a = torch.zeros(2, 2, 80, 80, dtype=torch.uint8)
    b = torch.ones_like(a)
    fusion.restart(a, torch.ones(2, dtype=torch.bool))
    before = fusion.step(a, _state(0.5, 0.2, (2, 2))).clone()
    out = fusion.restart(b, torch.tensor([False, True]))
    assert torch.equal(out[0], before[0])  # slot 0 carries on as it was
    assert torch.equal(out[1], b[1])  # slot 1 starts from its first map
    assert fusion.motions[0][1].abs().sum() == 0 and fusion.motions[0][0].abs().sum() > 0


def test_the_training_transform_and_the_evaluated_policy_see_the_same_maps(spy):
    """On the training env (the transform, resets through "_reset") and inside the policy
    on a plain env (resets seen from the time): the same fused maps, step by step, across
    episodes (1.5 s episodes: every slot resets within the rollout)."""
    noise = NoiseConfig(name="noisy", dropout=0.1, pose_std=[0.03, 0.02], latency_steps=1)
    kw = {"num_envs": 3, "num_robots": 2, "seed": 4, "episode_seconds": 1.5, "noise": noise}
    cfg = MapFusionConfig(enabled=True)
    spy_a, spy_b = spy(), spy()
    env_a = GiveWayEnv(privileged_info=True, **kw)
    trained = TransformedEnv(env_a, MapFusionTransform(make_fusion(cfg, DT, 1)))
    pol_a = TensorDictModule(spy_a, in_keys=[OCCUPANCY], out_keys=[("agents", "action")])
    trained.rollout(40, pol_a, break_when_any_done=False)
    plain = GiveWayEnv(privileged_info=True, **kw)
    pol_b = FusedPolicy(
        TensorDictModule(spy_b, in_keys=[OCCUPANCY], out_keys=[("agents", "action")]),
        make_fusion(cfg, DT, 1),
    )
    td = plain.rollout(40, pol_b, break_when_any_done=False)
    assert len(spy_a.seen) == len(spy_b.seen) == 40
    for a, b in zip(spy_a.seen, spy_b.seen, strict=True):
        assert torch.equal(a, b)
    raw = td[OCCUPANCY]  # the env's own entries are left as the env gave them
    assert not all(torch.equal(raw[:, i], spy_b.seen[i]) for i in range(40))
    trained.close()
    plain.close()


def test_fused_policy_needs_the_time(spy):
    env = GiveWayEnv(num_envs=2, num_robots=2)
    pol = FusedPolicy(
        TensorDictModule(spy(), in_keys=[OCCUPANCY], out_keys=[("agents", "action")]),
        MapFusion(0.2, 0, 0.5, DT),
    )
    with pytest.raises(KeyError, match="info', 'time'"):
        pol(env.reset().exclude(("info", "time")))
    env.close()


@pytest.mark.parametrize(
    "field,value", [("alpha", 0.0), ("alpha", 1.5), ("threshold", 0.0), ("latency_steps", -1)]
)
def test_settings_the_filter_cannot_mean_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=f"model.map_fusion.{field}"):
        check_fusion(MapFusionConfig(**{field: value}))


def test_null_latency_follows_the_env_noise_profile():
    assert make_fusion(MapFusionConfig(), DT, 1).latency == 1
    assert make_fusion(MapFusionConfig(), DT, 0).latency == 0
    assert make_fusion(MapFusionConfig(latency_steps=2), DT, 0).latency == 2


def test_each_episode_is_compensated_for_its_own_latency():
    """`latency_steps: null` follows the env's ("info", "map_latency"): with half the
    episodes noisy, only their (late) maps are moved forward; the others pass as they are."""
    noise = NoiseConfig(name="half", dropout=0.0, latency_steps=1, episode_fraction=0.5)
    env = GiveWayEnv(num_envs=8, num_robots=2, seed=1, noise=noise)
    fusion = make_fusion(MapFusionConfig(alpha=1.0), DT, 1)
    td = env.reset()
    late = td["info", "map_latency"].reshape(-1)
    assert set(late.tolist()) == {0, 1}
    fusion.restart(td[OCCUPANCY], torch.ones(8, dtype=torch.bool))
    moved = torch.zeros(8, dtype=torch.bool)
    for _ in range(10):
        td["agents", "action"] = torch.tensor([0.4, 0.5]).expand(8, 2, 2).clone()
        td = env.step(td)["next"]
        out = fusion.step(td[OCCUPANCY], td["agents", "observation", "state"], late)
        same = (out == td[OCCUPANCY]).flatten(1).all(1)
        assert same[late == 0].all()
        moved |= ~same
    assert moved[late == 1].all()
    with pytest.raises(ValueError, match="2 steps late"):
        fusion.step(td[OCCUPANCY], td["agents", "observation", "state"], late + 1)
    env.close()


def test_a_slot_k_steps_late_moves_by_its_last_k_motions():
    """Latency 2 kept, slots 0 / 1 / 2 steps late: each gets what a filter of its own
    latency gives it."""
    occ = (torch.rand(3, 2, 80, 80, generator=torch.Generator().manual_seed(0)) < 0.2).to(
        torch.uint8
    )
    states = [_state(0.5, 0.3 * k, (3, 2)) for k in range(1, 4)]
    late = torch.tensor([0, 1, 2])
    mixed = MapFusion(1.0, 2, 0.5, DT)
    own = [MapFusion(1.0, k, 0.5, DT) for k in range(3)]
    for f in (mixed, *own):
        f.restart(occ, torch.ones(3, dtype=torch.bool))
    for st in states:
        out = mixed.step(occ, st, late)
        for k, f in enumerate(own):
            assert torch.equal(out[k], f.step(occ, st)[k])


def test_soft_maps_read_a_half_cell_move_as_a_half_occupied_row():
    """`soft`: the average itself, so a wall edge between cell centres reads as a fraction
    (a thresholded map can only say which centre it passed); thresholding it gives back
    what the hard filter gives."""
    occ = _block(slice(10, 15), slice(30, 50))
    soft, hard = MapFusion(1.0, 1, 0.5, DT, soft=True), MapFusion(1.0, 1, 0.5, DT)
    for f in (soft, hard):
        f.restart(occ, torch.ones(1, dtype=torch.bool))
    out = soft.step(occ, _state(v=0.5, w=0.0))  # 0.05 m: half a cell nearer
    assert out.dtype == torch.float32
    col = out[0, 0, :, 40]
    assert torch.allclose(col[10], torch.tensor(0.5)) and torch.allclose(col[15], torch.tensor(0.5))
    assert torch.equal(col[11:15], torch.ones(4)) and col[:10].sum() == 0
    assert torch.equal((out >= 0.5).to(torch.uint8), hard.step(occ, _state(v=0.5, w=0.0)))


def test_the_soft_transform_declares_float_maps():
    """The collector's buffers follow the spec: soft maps must be declared float32 in
    [0, 1], or the averages would be stored as uint8 zeros."""
    noise = NoiseConfig(name="jitter", dropout=0.0, pose_std=[0.03, 0.02])
    env = GiveWayEnv(num_envs=2, num_robots=2, seed=5, noise=noise)
    fused = TransformedEnv(env, MapFusionTransform(make_fusion(MapFusionConfig(soft=True), DT, 0)))
    spec = fused.observation_spec[OCCUPANCY]
    assert spec.dtype == torch.float32
    check_env_specs(fused, seed=0)
    maps = fused.rollout(10)[("next", *OCCUPANCY)]
    assert ((maps > 0) & (maps < 1)).any()  # the jittered edges average to fractions
    fused.close()
