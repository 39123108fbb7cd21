"""How well do a trained actor's own map features hold a moved narrow gap's position?

A linear read-out (least squares, no RL, the encoder frozen), and a 256 x 256 MLP one, from
a checkpoint's 64 map features to where the gap is, on session 48's probe scenes
(`s48_cands/gap_regression.py`'s draws: 36,000 noise-free maps, 36,000 held out): the
robot's lateral offset from the gap's centre line (world frame, that probe's target) and the
gap centre's lateral position in the robot's frame (what the `algo.aux_gap_coeff` head
predicts, also linearly). Measured the same way on every file, a fresh (random) encoder as
the floor.

python results/probes/s49_cands/encoder_readout.py NAME=CHECKPOINT ...
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from giveway.policies.models import OccupancyEncoder
from giveway.training.aux_gap import gap_targets

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s48_cands"))
from gap_regression import draws  # noqa: E402

PREFIX = "module.0.module.0.module.encoder."


def dataset(seed: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """`gap_regression.draws` (the same maps): maps, the world-frame lateral offset and the
    robot-frame lateral position of the gap centre."""
    occ, poses, offsets = draws(seed)
    pose = torch.tensor(poses, dtype=torch.float32)
    off = torch.tensor(offsets, dtype=torch.float32)
    world = (pose[..., 1] - off).reshape(-1)
    robot = gap_targets(pose, off)[0][..., 1].reshape(-1)
    return torch.from_numpy(occ), world, robot


def encoder_of(path: str | None) -> OccupancyEncoder:
    enc = OccupancyEncoder("patch", 64)
    if path is not None:
        actor = torch.load(path, map_location="cpu", weights_only=False)["actor"]
        enc.load_state_dict({k[len(PREFIX) :]: v for k, v in actor.items() if k.startswith(PREFIX)})
    return enc.eval()


@torch.no_grad()
def features(enc: OccupancyEncoder, maps: torch.Tensor) -> torch.Tensor:
    out = torch.cat([enc(maps[i : i + 4000]) for i in range(0, len(maps), 4000)])
    return torch.cat([out, torch.ones(len(out), 1)], dim=1)  # a bias column


def mlp_fit(f_tr: torch.Tensor, y: torch.Tensor, steps: int = 4000) -> torch.nn.Module:
    """A 256 x 256 tanh MLP on the frozen features (the actor's head shape), decimetres."""
    torch.manual_seed(0)
    net = torch.nn.Sequential(
        torch.nn.Linear(f_tr.shape[1], 256),
        torch.nn.Tanh(),
        torch.nn.Linear(256, 256),
        torch.nn.Tanh(),
        torch.nn.Linear(256, 1),
    )
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    for _ in range(steps):
        idx = torch.randint(0, len(y), (256,))
        loss = ((net(f_tr[idx]).squeeze(-1) - 10 * y[idx]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return net


def main(files: dict[str, str | None]) -> None:
    torch.manual_seed(0)
    x_tr, *y_tr = dataset(0)
    x_te, *y_te = dataset(1)
    near = y_te[0].abs() < 0.1  # the robot nearly lined up: where the precision matters
    print(
        f"{len(x_tr)} training maps, {len(x_te)} held out; linear read-out of the 64 map "
        "features; held-out |error| median / 90th pct (cm), all, then within 10 cm of the line"
    )
    for name, path in files.items():
        enc = encoder_of(path)
        f_tr, f_te = features(enc, x_tr), features(enc, x_te)
        live = int((f_tr[:, :-1].std(0) > 0).sum())
        parts = []
        for what, a, b in zip(("world offset", "robot-frame gap"), y_tr, y_te, strict=True):
            w = torch.linalg.lstsq(f_tr, a[:, None], driver="gelsd").solution
            err = (f_te @ w).squeeze(-1).sub(b).abs() * 100
            parts.append(
                f"{what} {err.median():.1f} / {err.quantile(0.9):.1f}, "
                f"{err[near].median():.1f} / {err[near].quantile(0.9):.1f}"
            )
        net = mlp_fit(f_tr, y_tr[0])
        with torch.no_grad():
            err = (net(f_te).squeeze(-1) / 10 - y_te[0]).abs() * 100
        parts.append(
            f"world offset by an MLP {err.median():.1f} / {err.quantile(0.9):.1f}, "
            f"{err[near].median():.1f} / {err[near].quantile(0.9):.1f}"
        )
        print(f"{name}: {'; '.join(parts)}; {live} of 64 features active")


if __name__ == "__main__":
    named = dict(a.split("=", 1) for a in sys.argv[1:])
    main({"random": None, **named})
