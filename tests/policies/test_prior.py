import pytest
import torch

from giveway.config import EnvConfig, NoiseConfig
from giveway.env import GiveWayEnv
from giveway.evaluation.rollouts import run_episodes
from giveway.policies.prior import YIELD


def prior_env(robots, gap, n=8):
    env = GiveWayEnv(
        config=EnvConfig(noise=NoiseConfig(dropout=0.0)),
        num_envs=n,
        num_robots=robots,
        gap_width=gap,
        seed=1,
        device=None,
    )
    env.set_slot_params(bootstrap_weight=1.0)  # executed = clip(0 + 1 * prior)
    return env


def zero(env):
    return lambda td: td.set(("agents", "action"), torch.zeros(env.num_envs, env.num_robots, 2))


def test_prior_drives_one_robot_through_15_gap():
    env = prior_env(1, 1.5)
    out = run_episodes(env, zero(env), 16)
    assert out.success >= 90.0 and out.robot_collisions == 0


def test_prior_gives_way_with_two_robots_at_2m():
    env = prior_env(2, 2.0)
    td = env.reset()
    yielded = False
    for _ in range(100):
        td = env.step(zero(env)(td))["next"]
        yielded |= bool((env.prior.mode == YIELD).any())
    assert yielded
    out = run_episodes(env, zero(env), 32)
    assert out.success >= 70.0


def test_right_first_priority_lets_the_right_robot_go():
    import numpy as np

    from giveway.policies.prior import PriorController

    for prio, expect in (("right_first", [0, 1]), ("random", None)):
        ctrl = PriorController(1, 2, priority=prio)
        ctrl.reset(0, np.random.default_rng(0), np.array([1.0, -1.0]))  # robot 1 on the right
        if expect is not None:
            assert ctrl.priority[0].tolist() == expect  # robot 1 outranks robot 0
    with pytest.raises(ValueError, match="start positions"):
        PriorController(1, 2, priority="right_first").reset(0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown rule"):
        PriorController(1, 2, priority="left_first")
