"""The auxiliary gap-position loss (`algo.aux_gap_coeff`): labels in the robot's frame, a
gradient into the actor's encoder only through its own head, state kept across a resume."""

import math

import torch

from giveway.analysis.runs import export_run, read_csv
from giveway.training.aux_gap import gap_targets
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
