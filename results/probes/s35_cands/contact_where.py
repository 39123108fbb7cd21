"""Session 35 probe: where do the nominal episodes at 0.85 m touch an obstacle? For each
episode with a contact, the first contact's robot position, sorted into the gap (the robot's
centre within 1.2 m of the wall's plane, x = 0), before it, or past it; and where each robot's
centre crosses the wall's plane (the gap is centred at y = 0). 32 episodes,
deterministic (as the evaluation), 8 slots, env seed 11, one torch thread.

    python results/probes/s35_cands/contact_where.py CHECKPOINT [GAP] [LAYOUT]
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
gap = float(sys.argv[2]) if len(sys.argv) > 2 else 0.85
layout = sys.argv[3] if len(sys.argv) > 3 else "tunnel"
env = GiveWayEnv(
    num_envs=8, num_robots=2, seed=11, gap_width=gap, layout=layout, privileged_info=True
)
pol = make_policy(PolicyConfig(name="mappo", checkpoint=ck), env)
trials = run_trials(env, pol, 32, record=True, deterministic=True)
where = {"before the gap": 0, "at the gap": 0, "past the gap": 0}
lateral, steps = [], []
for t in trials:
    contact = np.asarray(t.trajectory["contact"])  # [T, R]
    if not contact.any():
        continue
    step, robot = np.argwhere(contact)[0]
    x, y, yaw = np.asarray(t.trajectory["pose"])[step, robot, :3]
    key = "at the gap" if abs(x) < 1.2 else ("before the gap" if x < 0 else "past the gap")
    where[key] += 1
    lateral.append((round(float(x), 2), round(float(y), 2), round(float(np.degrees(yaw)))))
    steps.append(int(contact[:, robot].sum()))
cross = []  # each robot's lateral position where its centre crosses the wall's plane
for t in trials:
    pose = np.asarray(t.trajectory["pose"])
    for r in range(pose.shape[1]):
        past = np.flatnonzero(pose[:, r, 0] >= 0)
        if past.size:
            cross.append(float(pose[past[0], r, 1]))
print(f"{layout}, gap {gap} m, {ck}")
print(f"crossing y (m): mean {np.mean(cross):+.3f}, sd {np.std(cross):.3f}, n {len(cross)}")
print(
    f"success {np.mean([t.success for t in trials]) * 100:.0f}% of {len(trials)}; "
    f"RC {sum(t.robot_collision for t in trials)}; episodes with contact {sum(where.values())}; "
    f"robots that reached the goal {sum(int(t.trajectory['reached'][-1].sum()) for t in trials)}"
    f" of {2 * len(trials)}; episode ends (s): "
    f"{sorted(round(float(t.trajectory['time'][-1])) for t in trials)}"
)
print("first contact:", where)
print("  its robot's (x m, y m, yaw deg):", lateral)
print("  that robot's contact steps in the episode:", steps)
env.close()
