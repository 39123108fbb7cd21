"""The behaviour scenarios of SPEC section 9: a fixed start and scripted windows.

A scenario places the robots (e.g. 1.2 m apart, side by side) instead of drawing them, and
may take a robot away from the policy for a time window (reverse, stop, or drive straight),
handing it back afterwards: the paper's way of provoking a behaviour ("we often
preprogrammed one robot to create a conflicting scenario"). Any method runs them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from giveway.config import EnvConfig, PolicyConfig, ScenarioConfig, replace
from giveway.env import GiveWayEnv
from giveway.evaluation.harness import run_trials
from giveway.evaluation.metrics import Trial
from giveway.policies.base import V_MAX
from giveway.policies.registry import make_policy
from giveway.sim.episode import GOAL_WALL_MARGIN
from giveway.sim.geometry import Scene, footprint_clearance, footprint_corners

ACTIONS = ("reverse", "stop", "straight")
ROLES = ("leader", "follower")


def check_scenario(sc: ScenarioConfig, num_robots: int) -> None:
    """Refuse a scenario that cannot run, naming the field."""
    for i, step in enumerate(sc.script):
        where = f"scenario.script[{i}]"
        if step.action not in ACTIONS:
            raise ValueError(f"{where}.action: unknown {step.action!r}; known: {list(ACTIONS)}")
        if step.robot not in ROLES and not (
            str(step.robot).isdigit() and int(step.robot) < num_robots
        ):
            raise ValueError(
                f"{where}.robot: {step.robot!r} is neither {list(ROLES)} nor a robot index "
                f"below {num_robots}"
            )
        if not 0 <= step.start < step.end:
            raise ValueError(f"{where}: needs 0 <= start < end, got {step.start}, {step.end}")
        if not 0 <= step.speed <= V_MAX:
            raise ValueError(f"{where}.speed={step.speed}: must lie in [0, {V_MAX}] m/s")
    if sc.poses is not None and len(sc.poses) != num_robots:
        raise ValueError(f"scenario.poses: {len(sc.poses)} poses for {num_robots} robots")
    if sc.separation is not None and sc.separation <= 0.78:
        raise ValueError(f"scenario.separation={sc.separation}: robots 0.78 m wide overlap")


def check_layout(poses: np.ndarray, env: GiveWayEnv) -> None:
    """A fixed start must fit as drawn ones do (SPEC 2): 0.1 m from the side walls and
    between footprints."""
    half = env.cfg.corridor_width / 2 - 0.1
    corners = footprint_corners(poses)
    if (np.abs(corners[..., 1]) > half).any():
        raise ValueError(
            f"scenario: the fixed start does not fit the {env.cfg.corridor_width} m corridor "
            "with 0.1 m to spare"
        )
    for i in range(len(poses)):
        for j in range(i + 1, len(poses)):
            if footprint_clearance(poses[i], poses[j]) < 0.1:
                raise ValueError(f"scenario: robots {i} and {j} start within 0.1 m of each other")


def start_layout(sc: ScenarioConfig, env: GiveWayEnv) -> tuple[np.ndarray, np.ndarray] | None:
    """Fixed (poses [R, 3], goals [R, 2]) of a scenario, or None for drawn ones."""
    cfg, r = env.cfg, env.num_robots
    off = cfg.gap_offset
    if sc.poses is not None:
        poses = np.asarray(sc.poses, dtype=float)
    elif sc.separation is not None:
        ys = off + sc.separation * (np.arange(r)[::-1] - (r - 1) / 2)  # robot 0 leftmost
        poses = np.stack([np.full(r, -cfg.start_distance), ys, np.zeros(r)], -1)
    else:
        return None
    check_layout(poses, env)
    if sc.goals is not None:
        goals = np.asarray(sc.goals, dtype=float)
    else:  # crossing: the leftmost start gets the rightmost goal
        order = np.argsort(-poses[:, 1])
        lat = off + 1.2 * np.linspace(-1, 1, r) if r > 1 else np.array([off])
        reach = cfg.corridor_width / 2 - GOAL_WALL_MARGIN  # as drawn goals keep from the walls
        lat = np.clip(lat, -reach, reach)
        goals = np.zeros((r, 2))
        goals[order, 0] = cfg.goal_distance
        goals[order, 1] = lat
    return poses, goals


class ScriptedOverride(TensorDictModuleBase):
    """The policy's actions, overwritten for the scripted robots inside their windows."""

    def __init__(self, policy: Callable, sc: ScenarioConfig, num_envs: int) -> None:
        super().__init__()
        self.policy, self.sc = policy, sc
        self.in_keys = list(getattr(policy, "in_keys", []))
        self.out_keys = [("agents", "action")]
        self.who: list[dict[int, int]] = [{} for _ in range(num_envs)]  # window -> robot

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        td = self.policy(td)
        if not self.sc.script:
            return td
        t = td["info", "time"][:, 0].numpy()
        x = td["agents", "info", "pose"][..., 0].numpy()
        action = td["agents", "action"].clone()
        for e in range(len(t)):
            if t[e] <= 1e-6:
                self.who[e] = {}
            for i, step in enumerate(self.sc.script):
                if not step.start - 1e-6 <= t[e] < step.end - 1e-6:
                    continue
                if i not in self.who[e]:
                    order = np.argsort(-x[e])  # nearest the gap first
                    self.who[e][i] = (
                        int(order[0])
                        if step.robot == "leader"
                        else int(order[-1])
                        if step.robot == "follower"
                        else int(step.robot)
                    )
                r = self.who[e][i]
                v = {"reverse": -step.speed, "stop": 0.0, "straight": step.speed}[step.action]
                action[e, r] = torch.tensor([v, 0.0])
        td.set(("agents", "action"), action)
        return td


def run_scenario(
    policy: PolicyConfig, env_cfg: EnvConfig, sc: ScenarioConfig, seed: int = 0, trials: int = 1
) -> tuple[list[Trial], Scene]:
    """`trials` recorded episodes of scenario `sc` with `policy` (one env slot per trial),
    and the scene they ran in (for plots)."""
    cfg = replace(env_cfg, num_envs=trials, privileged_info=True)
    env = GiveWayEnv(config=cfg, seed=seed)
    try:
        check_scenario(sc, env.num_robots)
        layout = start_layout(sc, env)

        def setup(world: GiveWayEnv, slot: int) -> None:
            if layout is not None:
                world.place(slot, *layout)

        pol = ScriptedOverride(make_policy(policy, env, seed=seed), sc, env.num_envs)
        out = run_trials(env, pol, trials, record=True, setup=setup)
        return out, env.scenes[0]
    finally:
        env.close()
