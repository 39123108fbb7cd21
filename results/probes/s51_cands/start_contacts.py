"""Where do the aux-trained files lose their wide-gap trials? The benchmark's nominal task
(seed 0, noise-free), one gap: for each trial that touched an obstacle, the first contact:
when, which robot, its start (lateral position, clearance to the side wall), and its pose,
clearance to the side wall and commanded (v, w) then. A robot 0.36 m from a side wall that
turns on the spot sweeps its rear corner into the wall after about 40 degrees.

python results/probes/s51_cands/start_contacts.py CHECKPOINT [gap=1.5] [trials=100] [seed=0]
    [tunnel_width=4.5] [sampled=0]
With sampled=1 the actions are drawn from the policy's distribution, as in training, not its
mean (the evaluation's).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

from giveway.config import EnvConfig, PolicyConfig, RewardConfig, structured
from giveway.env import GiveWayEnv
from giveway.evaluation.harness import run_trials
from giveway.policies.registry import make_policy
from giveway.sim.geometry import ROBOT_HALF, footprint_corners


def main(path: str, gap: float, trials: int, seed: int, tunnel_width: float, sampled: bool) -> None:
    with initialize_config_dir(str(Path("conf").resolve()), version_base="1.3"):
        cfg = compose("benchmark")
    env = replace(
        structured(EnvConfig, cfg.env, "env"),
        tunnel_width=tunnel_width,
        gap_width=gap,
        num_envs=20,
        privileged_info=True,
    )
    reward = structured(RewardConfig, cfg.reward, "reward")
    world = GiveWayEnv(config=env, reward=reward, seed=seed)
    pol = make_policy(PolicyConfig(name="mappo", checkpoint=path), world, seed=seed)
    tr = run_trials(world, pol, trials, record=True, deterministic=not sampled)
    world.close()
    wall = env.tunnel_width / 2
    ok = 100 * np.mean([t.success for t in tr])
    print(
        f"{path}: {trials} trials at {gap} m, tunnel {tunnel_width} m, seed {seed}"
        f"{', sampled actions' if sampled else ''}: {ok:.0f} %"
    )
    print(
        "\n| slot/index | t (s) | robot | start y (m), wall clearance | x, y (m) | yaw (°) "
        "| side-wall clearance (m) | v, w commanded |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for t in tr:
        c = t.trajectory["contact"]
        if not c.any():
            continue
        i, r = np.argwhere(c)[0]
        p0 = t.trajectory["pose"][0, r]
        p = t.trajectory["pose"][i, r]
        v, w = t.trajectory["action"][max(i - 1, 0), r]  # the step that led into contact
        side = wall - np.abs(footprint_corners(p)[:, 1]).max()
        print(
            f"| {t.slot}/{t.index} | {t.trajectory['time'][i]:.1f} | {r} | {p0[1]:+.2f}, "
            f"{wall - abs(p0[1]) - ROBOT_HALF[1]:.2f} | {p[0]:+.2f}, {p[1]:+.2f} | "
            f"{np.degrees(p[2]):+.0f} | {side:+.2f} | {v:+.2f}, {w:+.2f} |"
        )


if __name__ == "__main__":
    kw = dict(a.split("=") for a in sys.argv[2:])
    main(
        sys.argv[1],
        float(kw.get("gap", 1.5)),
        int(kw.get("trials", 100)),
        int(kw.get("seed", 0)),
        float(kw.get("tunnel_width", 4.5)),
        bool(int(kw.get("sampled", 0))),
    )
