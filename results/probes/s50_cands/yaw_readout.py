"""Do a trained actor's map features hold the robot's heading to the tunnel?

`gap_tracking.py` finds the moved narrow gaps failed with the robot 1-2 cm off and 2-3
degrees of yaw at the wall, where the clearance is 3.5 cm a side. The robot's yaw to the
tunnel is not among its state inputs (odometry starts at its own heading): it must be read
from the walls' slant in the map. As `s49_cands/encoder_readout.py` does for the gap's
lateral offset: each file's encoder frozen on session 48's probe maps (noise-free, yaw drawn
in +-0.3 rad), an MLP read-out of the yaw from its 64 features, held-out |error| in degrees
(all, then where |yaw| < 5 degrees), a random encoder as the floor.

python results/probes/s50_cands/yaw_readout.py NAME=CHECKPOINT ...
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s48_cands"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s49_cands"))
from encoder_readout import encoder_of, features, mlp_fit  # noqa: E402
from gap_regression import draws  # noqa: E402


def dataset(seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Maps and each map's robot yaw (rad)."""
    occ, poses, _ = draws(seed)
    return torch.from_numpy(occ), torch.tensor(poses[..., 2].reshape(-1), dtype=torch.float32)


def main(files: dict[str, str | None]) -> None:
    torch.manual_seed(0)
    torch.set_num_threads(1)
    x_tr, y_tr = dataset(0)
    x_te, y_te = dataset(1)
    small = y_te.abs() < np.radians(5)
    print(
        f"{len(x_tr)} training maps, {len(x_te)} held out; yaw read out of the 64 map features "
        "by a 256 x 256 MLP; held-out |error| median / 90th pct (degrees), all, then |yaw| < 5°"
    )
    for name, path in files.items():
        enc = encoder_of(path)
        f_tr, f_te = features(enc, x_tr), features(enc, x_te)
        net = mlp_fit(f_tr, y_tr)  # fitted to 10 x yaw (rad)
        with torch.no_grad():
            err = torch.rad2deg((net(f_te).squeeze(-1) / 10 - y_te).abs())
        print(
            f"{name}: {err.median():.2f} / {err.quantile(0.9):.2f}, "
            f"{err[small].median():.2f} / {err[small].quantile(0.9):.2f}",
            flush=True,
        )


if __name__ == "__main__":
    named = dict(a.split("=", 1) for a in sys.argv[1:])
    main({"random": None, **named})
