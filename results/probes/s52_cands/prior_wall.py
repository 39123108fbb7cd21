"""Session 52: the prior (and so BRW / RR, which add their rules to its tracker) from starts
pushed against a side wall, at several first-arc radii (`MIN_RADIUS`, monkeypatched), and from
the benchmark's own starts; gap 1.5 m.

python results/probes/s52_cands/prior_wall.py RADIUS [RADIUS ...]
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

import giveway.policies.prior as prior
from giveway.config import EnvConfig, PolicyConfig, RewardConfig, structured
from giveway.env import GiveWayEnv
from giveway.evaluation.harness import run_trials
from giveway.policies.registry import make_policy


def main(radii: list[float]) -> None:
    with initialize_config_dir(str(Path("conf").resolve()), version_base="1.3"):
        cfg = compose("benchmark")
    base = replace(structured(EnvConfig, cfg.env, "env"), gap_width=1.5, num_envs=25)
    reward = structured(RewardConfig, cfg.reward, "reward")
    for frac, seed, trials in ((1.0, 1, 50), (0.0, 0, 100)):  # wall starts; the benchmark's
        for r in radii:
            prior.MIN_RADIUS = r
            world = GiveWayEnv(
                config=replace(base, start_wall_fraction=frac), reward=reward, seed=seed
            )
            tr = run_trials(world, make_policy(PolicyConfig(name="prior"), world, seed=0), trials)
            world.close()
            ok = 100 * np.mean([t.success for t in tr])
            oc = sum(t.obstacle_contact for t in tr)
            print(f"wall_fraction {frac} MIN_RADIUS {r}: success {ok:.0f} %, OC {oc}")


if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]])
