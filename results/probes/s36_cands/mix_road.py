"""Session 36 probe: with the prior mixed into a policy's action at weight w (the randomised
episodes' bootstrap, `randomised_bootstrap_road`), how do road episodes end? 32 stochastic
episodes (as in training) a weight, 8 slots, env seed 11, one torch thread; the road at the
given gap, every episode "randomised" (randomised_fraction 1, no spreads: the nominal road).

    python results/probes/s36_cands/mix_road.py CHECKPOINT [GAP] [W ...]
"""

import sys

import numpy as np
import torch

from giveway.config import PolicyConfig
from giveway.env import GiveWayEnv
from giveway.evaluation.harness import run_trials
from giveway.policies.registry import make_policy

torch.set_num_threads(1)
ck = sys.argv[1]
gap = float(sys.argv[2]) if len(sys.argv) > 2 else 1.5
weights = [float(w) for w in sys.argv[3:]] or [0.0, 0.25, 0.5, 1.0]
print(f"road, gap {gap} m, {ck}")
for w in weights:
    env = GiveWayEnv(
        num_envs=8,
        num_robots=2,
        seed=11,
        gap_width=gap,
        layout="road",
        randomised_fraction=1.0,
        privileged_info=True,
    )
    env.set_slot_params(randomised_bootstrap_road=w)
    pol = make_policy(PolicyConfig(name="mappo", checkpoint=ck), env)
    trials = run_trials(env, pol, 32, deterministic=False)
    goal = np.mean([not np.isnan(t.ttg).any() and not t.robot_collision for t in trials])
    print(
        f"w {w:.2f}: success {np.mean([t.success for t in trials]) * 100:.0f}%, "
        f"goal {goal * 100:.0f}%, "
        f"RC {sum(t.robot_collision for t in trials)}, "
        f"contact {sum(t.obstacle_contact for t in trials)}, "
        f"timeout {sum(t.timeout for t in trials)} of {len(trials)}"
    )
    env.close()
