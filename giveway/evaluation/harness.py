"""One evaluation for every method: trials per gap on a batched env, the same draws for all.

Trial k of slot e is the k-th episode of the env's slot e, whose starts and goals come from
the slot's own generator seeded by (`eval.seed`, e): so every method, whatever its episodes'
lengths, meets the same start and goal draws, and the same seed gives the same table. The
trials of a gap run `eval.num_envs` at a time in one batched `GiveWayEnv` (the policy's torch
work uses both cores); slots that have done their share keep stepping unrecorded.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase, ParallelEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type
from tqdm import tqdm

from giveway.config import EnvConfig, EvaluationConfig, PolicyConfig, RewardConfig, replace
from giveway.env import GiveWayEnv
from giveway.evaluation.metrics import Trial, summarise
from giveway.policies.registry import make_policy
from giveway.sim.geometry import LAYOUTS, footprint_clearance, opening_clearance

Policy = Callable[[TensorDictBase], TensorDictBase]


def quotas(trials: int, slots: int) -> np.ndarray:
    """Trials per slot, summing to `trials` (the first `trials % slots` slots do one more)."""
    q = np.full(slots, trials // slots, dtype=np.int64)
    q[: trials % slots] += 1
    return q


def _clearance(pose: np.ndarray) -> np.ndarray:
    """Smallest footprint clearance between any two robots, per env [E] (inf for one)."""
    r = pose.shape[1]
    out = np.full(pose.shape[0], math.inf)
    for i in range(r):
        for j in range(i + 1, r):
            out = np.minimum(out, footprint_clearance(pose[:, i], pose[:, j]))
    return out


def _opening(pose: np.ndarray, info: TensorDictBase) -> np.ndarray:
    """Tightest clearance of any robot to the gap's edges inside the gap wall, per env [E]
    (inf while none is in it, and on the road, which has no gap wall)."""
    width = info["gap_width"].numpy()[:, 0].astype(float)
    centre = info["gap_offset"].numpy()[:, 0].astype(float)
    half_wall = info["wall_thickness"].numpy()[:, 0].astype(float) / 2
    lo, hi = (centre - width / 2)[:, None], (centre + width / 2)[:, None]
    right, left = opening_clearance(pose, lo, hi, half_wall[:, None])  # [E, R]
    out = np.minimum(right, left).min(1)
    return np.where(info["layout"].numpy()[:, 0] == LAYOUTS.index("tunnel"), out, np.inf)


@torch.no_grad()
def run_trials(
    env: EnvBase,
    policy: Policy,
    trials: int,
    *,
    record: bool = False,
    on_trial: Callable[[Trial], None] | None = None,
    setup: Callable[[GiveWayEnv, int], None] | None = None,
    deterministic: bool = True,
) -> list[Trial]:
    """`trials` finished episodes of `policy` on `env` (privileged info on), deterministic
    actions unless `deterministic=False`. `setup(env, slot)` runs whenever a slot starts an
    episode (e.g. `env.place` for a fixed layout). With `record`, each trial keeps its
    trajectory: time [T], pose [T, R, 3], velocity [T, R, 2], action [T, R, 2] (what the
    policy asked for), reached [T, R], goal [T, R, 2], contact [T, R] (touching an obstacle).

    `env` is a `GiveWayEnv` [n] or a TorchRL `ParallelEnv` of them [workers, n / workers]
    (see `make_parallel`): slots are numbered in flattened order either way."""
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    shape = env.batch_size
    n = int(shape.numel())
    quota, seen = quotas(trials, n), np.zeros(n, dtype=np.int64)
    out: list[Trial] = []
    min_sep = np.full(n, math.inf)
    opening = np.full(n, math.inf)
    frames: list[list[dict[str, np.ndarray]]] = [[] for _ in range(n)]

    def start(td: TensorDictBase, slots: np.ndarray) -> None:
        pose = td["agents", "info", "pose"].numpy()
        min_sep[slots] = _clearance(pose[slots])
        opening[slots] = _opening(pose, td["info"])[slots]
        for e in slots:
            frames[e] = []

    def prepare(td: TensorDictBase, slots: np.ndarray) -> TensorDictBase:
        if setup is not None and slots.size:
            for e in slots:
                setup(env, int(e))
            td = env.observation()
        start(td, slots)
        return td

    kind = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    with set_exploration_type(kind):
        td = env.reset().reshape(-1)
        if ("agents", "info") not in td.keys(include_nested=True):
            raise ValueError("run_trials needs an env built with privileged_info=true")
        td = prepare(td, np.arange(n))
        while bool((seen < quota).any()):
            td = policy(td)
            td, nxt = env.step_and_maybe_reset(td.reshape(shape))
            td, nxt = td.reshape(-1), nxt.reshape(-1)
            step = td["next"]
            info = step["agents", "info"]
            pose = info["pose"].numpy()
            min_sep[:] = np.minimum(min_sep, _clearance(pose))
            opening[:] = np.minimum(opening, _opening(pose, step["info"]))
            if record:
                prev = td["agents", "info"]
                for e in np.flatnonzero(seen < quota):
                    if not frames[e]:  # the episode's first frame
                        frames[e].append(_frame(td["info", "time"], prev, None, e))
                    frames[e].append(_frame(step["info", "time"], info, td["agents", "action"], e))
            done = step["done"].numpy()[:, 0]
            for e in np.flatnonzero(done & (seen < quota)):
                trial = Trial(
                    slot=int(e),
                    index=int(seen[e]),
                    success=bool(step["info", "success"][e]),
                    robot_collision=bool(step["info", "robot_collision"][e]),
                    obstacle_contact=bool(step["info", "obstacle_contact"][e]),
                    timeout=bool(step["truncated"][e]),
                    ttg=[float(t) for t in info["time_to_goal"][e, :, 0]],
                    min_separation=float(min_sep[e]),
                    opening_clearance=float(opening[e]),
                    trajectory=_stack(frames[e]) if record else None,
                )
                seen[e] += 1
                out.append(trial)
                if on_trial is not None:
                    on_trial(trial)
            if done.any():
                nxt = prepare(nxt, np.flatnonzero(done))
            td = nxt
    return sorted(out, key=lambda t: (t.slot, t.index))


def _frame(
    t: torch.Tensor, info: TensorDictBase, action: torch.Tensor | None, e: int
) -> dict[str, np.ndarray]:
    pose = info["pose"][e].numpy().copy()
    return {
        "time": np.float64(t[e, 0]),
        "pose": pose,
        "velocity": info["velocity"][e].numpy().copy(),
        "action": np.zeros((pose.shape[0], 2)) if action is None else action[e].numpy().copy(),
        "reached": info["reached_goal"][e, :, 0].numpy().copy(),
        "goal": info["goal"][e].numpy().copy(),
        "contact": info["obstacle_contact"][e, :, 0].numpy().copy(),
    }


def _stack(frames: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    traj = {k: np.stack([f[k] for f in frames]) for k in frames[0]}
    traj["action"][:-1] = traj["action"][1:].copy()  # action[t] was taken at frame t
    traj["action"][-1] = 0.0
    return traj


class _Slots:
    """Picklable constructor of a worker's share of the slots, drawing as those slots."""

    def __init__(self, cfg: EnvConfig, reward: RewardConfig | None, seed: int, offset: int):
        self.cfg, self.reward, self.seed, self.offset = cfg, reward, seed, offset

    def __call__(self) -> GiveWayEnv:
        return GiveWayEnv(
            config=self.cfg, reward=self.reward, seed=self.seed, slot_offset=self.offset
        )


def make_parallel(
    cfg: EnvConfig, reward: RewardConfig | None, seed: int, workers: int
) -> ParallelEnv:
    """`cfg.num_envs` slots over `workers` processes (TorchRL `ParallelEnv`, batch
    [workers, num_envs / workers]); worker w holds slots w * m ... and draws as they would in
    one env, so the trials are the same as single-process ones."""
    m = cfg.num_envs // workers
    part = replace(cfg, num_envs=m)
    return ParallelEnv(
        workers, [_Slots(part, reward, seed, w * m) for w in range(workers)], serial_for_single=True
    )


def evaluate(
    policy: PolicyConfig,
    env: EnvConfig,
    cfg: EvaluationConfig,
    reward: RewardConfig | None = None,
    *,
    record: bool = False,
) -> dict[str, Any]:
    """Every gap of `cfg.gaps`: {"method", "rows", "trials_per_minute" (stepping time
    only: env and policy construction excluded), "trials" (per gap, the Trial objects)}."""
    if not cfg.gaps:
        raise ValueError("eval.gaps is empty: give at least one gap width")
    if cfg.trials < 1:
        raise ValueError(f"eval.trials must be >= 1, got {cfg.trials}")
    if cfg.num_envs < 1:
        raise ValueError(f"eval.num_envs must be >= 1, got {cfg.num_envs}")
    if cfg.torch_threads < 1:
        raise ValueError(f"eval.torch_threads must be >= 1, got {cfg.torch_threads}")
    if any(g <= 0 for g in cfg.gaps):
        raise ValueError(f"eval.gaps must be positive widths in metres, got {list(cfg.gaps)}")
    torch.set_num_threads(cfg.torch_threads)
    rows, per_gap, seconds = [], {}, 0.0
    bar = tqdm(
        total=cfg.trials * len(cfg.gaps), unit="trial", disable=not cfg.progress, desc=policy.name
    )
    try:
        for gap in cfg.gaps:
            n = min(cfg.num_envs, cfg.trials)
            workers = max(1, min(cfg.workers, n))
            while n % workers:  # whole slots per worker, and the same slots as in-process
                workers -= 1
            e_cfg = replace(env, gap_width=float(gap), num_envs=n, privileged_info=True)
            template = GiveWayEnv(config=e_cfg, reward=reward, seed=cfg.seed)
            if workers == 1:
                world: EnvBase = template
            else:  # the policy is built for all n slots; the slots step in worker processes
                world = make_parallel(e_cfg, reward, cfg.seed, workers)
            try:
                try:
                    pol = make_policy(policy, template, seed=cfg.seed)
                finally:
                    if workers > 1:  # the template only served to build the policy
                        template.close()
                bar.set_postfix(gap=gap)
                t0 = time.perf_counter()
                trials = run_trials(
                    world, pol, cfg.trials, record=record, on_trial=lambda _: bar.update(1)
                )
                seconds += time.perf_counter() - t0
            finally:
                world.close(raise_if_closed=False)
            rows.append(summarise(gap, trials))
            per_gap[float(gap)] = trials
    finally:
        bar.close()
    return {
        "method": policy.name,
        "rows": rows,
        "trials_per_minute": 60.0 * cfg.trials * len(cfg.gaps) / max(seconds, 1e-9),
        "trials": per_gap,
    }


def measure(
    method: str,
    env: EnvConfig,
    cfg: EvaluationConfig,
    reward: RewardConfig | None,
    *,
    checkpoint: str | None = None,
    measured: str = "",
) -> dict[str, Any]:
    """One method through `evaluate`, as a results-file row: `result_json` without the
    per-trial lists, plus `measured` (the command and machine that produced it)."""
    from omegaconf import OmegaConf

    policy = PolicyConfig(name=method, checkpoint=checkpoint if method == "mappo" else None)
    res = evaluate(policy, env, cfg, reward)
    config = OmegaConf.to_container(
        OmegaConf.structured({"env": env, "policy": policy, "eval": cfg})
    )
    obj = result_json(res, config)
    obj.pop("per_trial")
    obj["measured"] = measured
    return obj


def result_json(result: dict[str, Any], config: dict[str, Any]) -> dict[str, Any]:
    """The JSON results object (README schema): method, config, rows; then the throughput,
    the machine, and every trial (slot, index, outcome, times to goal)."""
    from giveway.evaluation.tables import machine

    return {
        "method": result["method"],
        "config": config,
        "rows": result["rows"],
        "trials_per_minute": result["trials_per_minute"],
        "machine": machine(),
        "per_trial": {
            f"{gap:g}": [t.as_dict() for t in trials] for gap, trials in result["trials"].items()
        },
    }
