"""Where a policy touches an obstacle at a wide gap (benchmark seed 0, noise-free): every
failed trial's first contact, the robot, its pose and the time, against the gap's position.

    python results/probes/s47_cands/wide_gap_contacts.py <checkpoint> [gap=1.5] [trials=100]
"""

import sys
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

from giveway.config import EvaluateConfig, structured
from giveway.evaluation.harness import evaluate

CONF = Path(__file__).resolve().parents[3] / "conf"

ckpt = sys.argv[1]
gap = float(sys.argv[2]) if len(sys.argv) > 2 else 1.5
trials = int(sys.argv[3]) if len(sys.argv) > 3 else 100
with initialize_config_dir(str(CONF), version_base="1.3"):
    over = [f"policy.checkpoint={ckpt}", f"eval.gaps=[{gap}]", f"eval.trials={trials}"]
    c = structured(EvaluateConfig, compose("evaluate", over), "config")
env = c.env
res = evaluate(c.policy, env, c.eval, c.reward, record=True)
print(f"{ckpt} at {gap} m: gap wall at x = 0 (tunnel frame), walls y = +-{env.tunnel_width / 2}")
for t in res["trials"][gap]:
    if t.success:
        continue
    tr = t.trajectory
    hit = np.argwhere(tr["contact"])
    if not hit.size:
        print(f"slot {t.slot} trial {t.index}: failed without contact (timeout {t.timeout})")
        continue
    k, r = hit[0]
    x, y, th = tr["pose"][k, r]
    print(
        f"slot {t.slot} trial {t.index}: robot {r} first touches at t={tr['time'][k]:.1f} s, "
        f"pose ({x:+.2f}, {y:+.2f}, {np.degrees(th):+.0f} deg), goal {tr['goal'][k, r]}, "
        f"contact steps {int(tr['contact'][:, r].sum())}"
    )
