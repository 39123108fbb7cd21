"""Can the policy's map encoder read a moved narrow gap's position, when taught directly?

Supervised, no RL: random scenes as the robustness training draws them (gap centre +-0.6 m,
width 0.85-1.0 m, tunnel 4.5 +-0.75 m, gap wall 0.3 +-0.2 m; the env's 0.025 m raster) and
random robot poses in front of the gap (1-3.5 m before it, within 0.5 m of its centre line,
yaw +-0.3 rad); one noise-free 0.1 m map each. The network is the actor's map path (the
`OccupancyEncoder` to 64 features, then a 256 x 256 MLP) with one output: the robot's lateral
offset from the gap's centre line. Its held-out error against the 3.5 cm of clearance a side
says whether the encoder can carry the precision the task needs.

python results/probes/s48_cands/gap_regression.py [encoder=patch|conv] [minutes=6] [features=64]
    [threads=1]
"""

from __future__ import annotations

import sys
import time

import numpy as np
import torch
from torch import nn

from giveway.policies.models import OccupancyEncoder
from giveway.sim.geometry import Scene
from giveway.sim.occupancy import OccupancyMapper

WORLDS, POSES = 600, 60  # scenes, robot poses per scene


def draws(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The probe's scenes and poses: maps [W * P, 80, 80] uint8, poses [W, P, 3] (x, y, yaw)
    and gap offsets [W, 1]."""
    rng = np.random.default_rng(seed)
    m = OccupancyMapper(WORLDS, (-6.0, 4.0, -3.1, 3.1), world_resolution=0.025)
    poses = np.zeros((WORLDS, POSES, 3))
    offsets = np.zeros((WORLDS, 1))
    for w in range(WORLDS):
        width = rng.uniform(3.75, 5.25)
        gap = rng.uniform(0.85, 1.0)
        room = width / 2 - gap / 2 - 0.2
        off = float(np.clip(rng.uniform(-0.6, 0.6), -room, room))
        m.draw_scene(w, Scene("tunnel", width, gap, off, rng.uniform(0.1, 0.5), -5.5, 3.5))
        x = -rng.uniform(1.0, 3.5, POSES)
        e = rng.uniform(-0.5, 0.5, POSES)
        y = np.clip(off + e, -width / 2 + 0.5, width / 2 - 0.5)
        poses[w] = np.stack([x, y, rng.uniform(-0.3, 0.3, POSES)], 1)
        offsets[w] = off
    occ = m._lookup(poses, m._world_base)  # [W, P, 80, 80], no other robot drawn
    return occ.reshape(-1, 80, 80).copy(), poses, offsets


def dataset(seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Maps and the robot's lateral offset from the gap's centre line (m)."""
    occ, poses, offsets = draws(seed)
    target = poses[..., 1] - offsets
    return torch.from_numpy(occ), torch.tensor(target.reshape(-1), dtype=torch.float32)


def main(
    encoder: str = "patch", minutes: float = 6.0, features: int = 64, threads: int = 1
) -> None:
    torch.manual_seed(0)
    torch.set_num_threads(threads)
    x_tr, y_tr = dataset(0)
    x_te, y_te = dataset(1)
    enc = OccupancyEncoder(encoder, features)
    net = nn.Sequential(
        enc, nn.Linear(features, 256), nn.Tanh(), nn.Linear(256, 256), nn.Tanh(), nn.Linear(256, 1)
    )
    opt = torch.optim.Adam(net.parameters(), lr=3e-4)
    t0, step = time.time(), 0
    print(
        f"encoder {encoder}, {features} map features: {len(y_tr)} training maps, "
        f"{len(y_te)} held out; |offset| mean {y_te.abs().mean() * 100:.1f} cm"
    )
    while time.time() - t0 < minutes * 60:
        idx = torch.randint(0, len(y_tr), (256,))
        loss = ((net(x_tr[idx]).squeeze(-1) - y_tr[idx] * 10) ** 2).mean()  # decimetres
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        if step % 2000 == 0:
            with torch.no_grad():
                err = (net(x_te[:4000]).squeeze(-1) / 10 - y_te[:4000]).abs() * 100
            print(
                f"  {time.time() - t0:5.0f} s, step {step}: held-out |error| median "
                f"{err.median():.2f} cm, 90th pct {err.quantile(0.9):.2f} cm"
            )
    with torch.no_grad():
        err = (
            torch.cat(
                [
                    (net(x_te[i : i + 4000]).squeeze(-1) / 10 - y_te[i : i + 4000]).abs()
                    for i in range(0, len(y_te), 4000)
                ]
            )
            * 100
        )
    near = y_te.abs() < 0.1  # the robot nearly lined up: where the precision matters
    print(
        f"final ({step} steps): held-out |error| median {err.median():.2f} cm, 90th pct "
        f"{err.quantile(0.9):.2f} cm; within 10 cm of the centre line median "
        f"{err[near].median():.2f} cm, 90th pct {err[near].quantile(0.9):.2f} cm "
        f"(clearance 3.5 cm a side at 0.85 m)"
    )


if __name__ == "__main__":
    kw = dict(a.split("=") for a in sys.argv[1:])
    main(
        kw.get("encoder", "patch"),
        float(kw.get("minutes", 6)),
        int(kw.get("features", 64)),
        int(kw.get("threads", 1)),
    )
