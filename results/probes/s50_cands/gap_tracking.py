"""Does the learned policy steer for a moved narrow gap, and what touches when it fails?

Each trial of the robustness evaluation's nominal task (seed 1, noise-free, 0.85 m gap) is
run with the gap's centre moved by each of a few offsets, the side walls kept. For every
robot that gets there, its lateral position relative to the gap's centre line and its yaw
are read when its centre first crosses each x (the wall's faces are at x = -0.15 and
+0.15 m, so at x = -0.85 m a straight robot's front reaches it): a policy that tracks the
gap holds the same small error at every offset; one that steers for the nominal place is off
by minus the offset. What decides a contact is the footprint inside the gap wall's slab, so
also each robot's tightest clearance to the opening's left and right edges while in it
(`sim.geometry.opening_clearance`: 3.5 cm a side when centred and straight; a yaw of 3
degrees in the 0.3 m wall costs about 0.8 cm a side). For each failed trial, the first
obstacle contact: which robot (the first or second through the gap), where (its centre
before x = 0, entering, or after, leaving) and its lateral error and yaw then.

python results/probes/s50_cands/gap_tracking.py CHECKPOINT [trials=20] [x=-2.0,-1.2,-0.8]
    [offsets=-0.1,-0.05,0,0.05,0.1] [tunnel_width=4.5]
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

from giveway.config import EnvConfig, EvaluationConfig, PolicyConfig, RewardConfig, structured
from giveway.evaluation.harness import evaluate
from giveway.sim.geometry import opening_clearance


def base_env() -> tuple[EnvConfig, RewardConfig]:
    """conf/robustness.yaml's env and reward (the matrix's nominal task)."""
    with initialize_config_dir(str(Path("conf").resolve()), version_base="1.3"):
        cfg = compose("robustness")
    return structured(EnvConfig, cfg.env, "env"), structured(RewardConfig, cfg.reward, "reward")


def margins(trials: list, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's tightest clearance (m) to the opening's left and right edges while any
    part of it is inside the gap wall (`opening_clearance`); about 0 where it touched."""
    left, right = [], []
    for t in trials:
        pose = t.trajectory["pose"]  # [T, R, 3]
        r, lft = opening_clearance(pose, offset - 0.425, offset + 0.425, 0.15)  # [T, R]
        seen = np.isfinite(r).any(0)
        left += list(lft.min(0)[seen])
        right += list(r.min(0)[seen])
    return np.asarray(left), np.asarray(right)


def crossings(trials: list, x: float, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Lateral error (m) and yaw (rad) of each robot at its first crossing of x, interpolated."""
    lat, yaw = [], []
    for t in trials:
        pose = t.trajectory["pose"]  # [T, R, 3]
        for r in range(pose.shape[1]):
            px = pose[:, r, 0]
            idx = np.flatnonzero((px[:-1] < x) & (px[1:] >= x))
            if idx.size:
                i = idx[0]
                f = (x - px[i]) / (px[i + 1] - px[i])
                p = pose[i, r] + f * (pose[i + 1, r] - pose[i, r])
                lat.append(p[1] - offset)
                yaw.append(p[2])
    return np.asarray(lat), np.asarray(yaw)


def first_contact(trial, offset: float) -> tuple[int, str, float, float]:
    """(order through the gap 1 / 2, 'entering' / 'leaving', lateral error m, yaw rad)."""
    tr = trial.trajectory
    i, r = np.argwhere(tr["contact"])[0]
    through = [np.flatnonzero(tr["pose"][:, k, 0] > 0.0) for k in range(tr["pose"].shape[1])]
    when = [w[0] if w.size else np.inf for w in through]
    order = 1 + sorted(range(len(when)), key=lambda k: when[k]).index(r)
    p = tr["pose"][i, r]
    return order, "entering" if p[0] < 0 else "leaving", p[1] - offset, p[2]


def main(path: str, trials: int, xs: list[float], offsets: list[float], width: float = 4.5) -> None:
    env0, reward = base_env()
    env0 = replace(env0, tunnel_width=width)
    ev = EvaluationConfig(
        gaps=[0.85], trials=trials, seed=1, num_envs=min(20, trials), progress=False
    )
    pol = PolicyConfig(name="mappo", checkpoint=path)
    print(f"{path}: {trials} trials a row, 0.85 m gap, {width} m tunnel")
    cols = " | ".join(f"x = {v:g} m" for v in xs)
    print(
        "\nLateral error (cm: mean / |median| / |90th pct|) and |yaw| (degrees, median) at "
        "each x, every robot that crosses it\n"
    )
    print(
        f"| gap offset (cm) | success % | robots | {cols} | clearance left / right (cm, median) |"
    )
    print("|---|---|---|" + "---|" * (len(xs) + 1))
    failures = []
    for off in offsets:
        res = evaluate(pol, replace(env0, gap_offset=off), ev, reward, record=True)
        tr = res["trials"][0.85]
        ok = 100 * np.mean([t.success for t in tr])
        cells = []
        for x in xs:
            lat, yaw = crossings(tr, x, off)
            e = np.abs(lat) * 100
            cells.append(
                f"{lat.mean() * 100:+.1f} / {np.median(e):.1f} / {np.quantile(e, 0.9):.1f}, "
                f"{np.degrees(np.median(np.abs(yaw))):.1f}°"
            )
        left, right = margins(tr, off)
        cells.append(f"{np.median(left) * 100:+.1f} / {np.median(right) * 100:+.1f}")
        print(f"| {off * 100:+.0f} | {ok:.0f} | {lat.size} | {' | '.join(cells)} |", flush=True)
        touched = [t for t in tr if t.trajectory["contact"].any()]
        failures.append((off, [first_contact(t, off) for t in touched]))
    print("\nFirst obstacle contact of each trial that touched\n")
    print(
        "| gap offset (cm) | trials | robot: 1st / 2nd through | entering / leaving | "
        "lateral error (cm, median) | yaw (degrees, median; entering / leaving) |"
    )
    print("|---|---|---|---|---|---|")
    for off, rows in failures:
        if not rows:
            print(f"| {off * 100:+.0f} | 0 | | | | |")
            continue
        order = np.array([r[0] for r in rows])
        where = np.array([r[1] for r in rows])
        lat = np.array([r[2] for r in rows]) * 100
        yaw = np.degrees([r[3] for r in rows])

        def med(a: np.ndarray) -> str:
            return f"{np.median(a):+.1f}" if a.size else "–"

        print(
            f"| {off * 100:+.0f} | {len(rows)} | {(order == 1).sum()} / {(order == 2).sum()} | "
            f"{(where == 'entering').sum()} / {(where == 'leaving').sum()} | {med(lat)} | "
            f"{med(yaw[where == 'entering'])} / {med(yaw[where == 'leaving'])} |"
        )


if __name__ == "__main__":
    kw = dict(a.split("=") for a in sys.argv[2:])
    main(
        sys.argv[1],
        int(kw.get("trials", 20)),
        [float(v) for v in kw.get("x", "-2.0,-1.2,-0.8").split(",")],
        [float(v) for v in kw.get("offsets", "-0.1,-0.05,0,0.05,0.1").split(",")],
        float(kw.get("tunnel_width", 4.5)),
    )
