"""Session 53: the prior, BRW and RR with the clearance-aware first arc (`prior.arc_radius`),
from starts pushed against a side wall (50 trials, seed 1) and from the benchmark's own
starts (100 trials, seed 0), at gaps 1.5 and 0.85 m.

python results/probes/s53_cands/prior_arc.py
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

from giveway.config import EnvConfig, PolicyConfig, RewardConfig, structured
from giveway.env import GiveWayEnv
from giveway.evaluation.harness import run_trials
from giveway.policies.registry import make_policy


def main() -> None:
    with initialize_config_dir(str(Path("conf").resolve()), version_base="1.3"):
        cfg = compose("benchmark")
    reward = structured(RewardConfig, cfg.reward, "reward")
    for gap in (1.5, 0.85):
        base = replace(structured(EnvConfig, cfg.env, "env"), gap_width=gap, num_envs=25)
        for frac, seed, trials in ((1.0, 1, 50), (0.0, 0, 100)):  # wall starts; the benchmark's
            for name in ("prior", "brw", "rr"):
                world = GiveWayEnv(
                    config=replace(base, start_wall_fraction=frac), reward=reward, seed=seed
                )
                policy = make_policy(PolicyConfig(name=name), world, seed=0)
                tr = run_trials(world, policy, trials)
                world.close()
                ok = 100 * np.mean([t.success for t in tr])
                oc = sum(t.obstacle_contact for t in tr)
                print(f"gap {gap} wall_fraction {frac} {name}: success {ok:.0f} %, OC {oc}")


if __name__ == "__main__":
    main()
