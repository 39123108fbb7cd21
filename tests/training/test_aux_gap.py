"""The auxiliary gap-position loss (`algo.aux_gap_coeff`): labels in the robot's frame, a
gradient into the actor's encoder only through its own head, state kept across a resume."""

import math

import torch

from giveway.analysis.runs import export_run, read_csv
from giveway.config import ModelConfig
from giveway.env import GiveWayEnv
from giveway.policies.models import make_actor
from giveway.training.aux_gap import GapProbe, gap_targets
from giveway.training.checkpoint import load_checkpoint
from giveway.training.loop import train
from tests.training.test_train import cfg, scalars


def test_the_gap_centre_is_given_in_each_robots_frame_on_the_approach_only():
    pose = torch.tensor(
        [
            [[-2.0, 0.1, 0.0], [-2.0, -0.3, math.pi / 2]],  # facing the gap; turned left
            [[-4.0, 0.0, 0.0], [0.5, 0.0, 0.0]],  # too far back; past the gap
        ]
    )
    offset = torch.tensor([[0.2], [0.0]])
    target, near = gap_targets(pose, offset)
    assert torch.allclose(target[0, 0], torch.tensor([2.0, 0.1]), atol=1e-6)
    # turned left by 90 degrees: the gap 2 m ahead in the world is 2 m to the robot's right
    assert torch.allclose(target[0, 1], torch.tensor([0.5, -2.0]), atol=1e-6)
    assert near.tolist() == [[True, True], [False, False]]


def test_its_gradient_reaches_the_encoder_and_its_head_not_the_actors_heads():
    env = GiveWayEnv(num_envs=1, gap_width=0.85, privileged_info=True, seed=0)
    env.reset()
    env.place(0, [[-2.0, 0.6, 0.0], [-2.0, -0.6, 0.0]])  # on the approach, 2 m before the gap
    td = env.observation()
    env.close()
    actor = make_actor(ModelConfig(), env.full_action_spec, env.num_robots)
    actor(td.clone())  # materialise lazy shapes
    probe = GapProbe(actor, coeff=1.0)
    loss, out = probe.loss(td)
    assert out and loss > 0
    loss.backward()
    grads = {n: p.grad for n, p in actor.named_parameters()}
    assert all(g is not None and g.abs().sum() > 0 for n, g in grads.items() if "encoder" in n)
    assert all(g is None for n, g in grads.items() if "encoder" not in n)
    assert probe.head.weight.grad.abs().sum() > 0


def test_the_loss_trains_the_encoder_and_its_head_and_resumes_with_them(tmp_path):
    run_dir = train(cfg(tmp_path / "aux", "algo.aux_gap_coeff=1.0"))
    lateral = [v for _, v in scalars(run_dir, "train/aux_gap_lat_cm")]
    assert len(lateral) == 4 and all(math.isfinite(v) and v >= 0 for v in lateral)
    ckpt = load_checkpoint(run_dir / "checkpoint.pt")
    head = ckpt["aux_gap"]["head"]
    assert set(head) == {"head.weight", "head.bias", "scale"}  # the encoder is the actor's
    assert not any("head.weight" == k for k in ckpt["actor"])  # the actor is unchanged

    assert "train/aux_gap_lat_cm" in read_csv(export_run(run_dir, tmp_path / "aux.csv"))

    plain_dir = train(cfg(tmp_path / "plain"))
    plain = load_checkpoint(plain_dir / "checkpoint.pt")
    assert plain["aux_gap"] is None
    assert "train/aux_gap_lat_cm" not in read_csv(export_run(plain_dir, tmp_path / "p.csv"))
    assert plain["actor"].keys() == ckpt["actor"].keys()

    more = train(
        cfg(
            tmp_path / "more",
            "algo.aux_gap_coeff=1.0",
            f"resume={run_dir / 'checkpoint.pt'}",
            "algo.total_frames=320",
        )
    )
    again = load_checkpoint(more / "checkpoint.pt")["aux_gap"]
    assert again["optimizer"]["state"][0]["step"] > ckpt["aux_gap"]["optimizer"]["state"][0]["step"]
