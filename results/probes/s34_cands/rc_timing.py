"""Session 34 probe: when do episodes end in a robot-robot collision, and was any robot
touching an obstacle in the second before? 24 stochastic episodes (as in training) at 1.5 m,
8 slots, env seed 11, one torch thread.

    python results/probes/s34_cands/rc_timing.py CHECKPOINT "road:{}" \
        "tunnel:dict(tunnel_width=3.0)"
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
for arg in sys.argv[2:]:
    layout, kw = arg.split(":", 1)[0], eval(arg.split(":", 1)[1])
    env = GiveWayEnv(
        num_envs=8, num_robots=2, seed=11, layout=layout, gap_width=1.5, privileged_info=True, **kw
    )
    pol = make_policy(PolicyConfig(name="mappo", checkpoint=ck), env)
    trials = run_trials(env, pol, 24, record=True, deterministic=False)
    rc = [t for t in trials if t.robot_collision]
    end = [float(t.trajectory["time"][-1]) for t in rc]
    touched = [bool(t.trajectory["contact"][-11:-1].any()) for t in rc]
    print(
        layout,
        kw,
        f"success {np.mean([t.success for t in trials]) * 100:.0f}%",
        f"RC {len(rc)}/{len(trials)}",
        "RC at s:",
        np.round(end, 1).tolist(),
    )
    print("   contact in the last second before RC:", touched)
    env.close()
