"""Roll the give-way world with a random policy and draw the last frame: a smoke test of the
whole env stack from Hydra (the trainer, `experiments/train.py`, is the main job once it lands).

    python experiments/rollout.py env=road env.gap_width=1.2 rollout.episodes=2
"""

from __future__ import annotations

import os
import sys

import hydra
import matplotlib
import torch
from omegaconf import DictConfig
from tqdm import tqdm

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.env import GiveWayEnv  # noqa: E402

matplotlib.use("Agg")


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    torch.manual_seed(cfg.seed)
    env = GiveWayEnv.from_config(cfg.env, cfg.reward, seed=cfg.seed, num_envs=1)
    spec = env.full_action_spec
    with tqdm(total=cfg.rollout.episodes, desc="episodes") as bar:
        for ep in range(cfg.rollout.episodes):
            td = env.reset()
            ret, steps = 0.0, 0
            while True:
                td = env.step(spec.rand().update(td))
                ret += float(td["next", "agents", "reward"].sum())
                steps += 1
                if bool(td["next", "done"].all()):
                    break
                td = td["next"]
            info = td["next", "info"]
            bar.write(
                f"episode {ep}: {steps} steps, return {ret:.1f}, "
                f"success={bool(info['success'])}, "
                f"robot_collision={bool(info['robot_collision'])}, "
                f"obstacle_contact={bool(info['obstacle_contact'])}"
            )
            bar.update()
    import matplotlib.pyplot as plt

    os.makedirs(os.path.dirname(cfg.rollout.out) or ".", exist_ok=True)
    plt.imsave(cfg.rollout.out, env.render(0))
    print(f"last frame: {cfg.rollout.out}")
    env.close()


if __name__ == "__main__":
    main()
