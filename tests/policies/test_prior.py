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


def test_first_arc_widens_only_where_the_tail_would_reach_the_wall():
    import numpy as np

    from giveway.policies.prior import MAX_RADIUS, MIN_RADIUS, arc_radius, swing_clearance

    # robots 0.1 m (the SPEC's spare) and 0.6 m from the left wall of a 3 m corridor, both
    # left of the centre line: each swings its tail towards the left wall
    pose = np.array([[-5.0, 1.5 - 0.39 - 0.1, 0.0], [-5.0, 0.51, 0.0]])
    clearance = swing_clearance(pose, gap_offset=0.0, corridor_width=3.0)
    assert clearance == pytest.approx([0.1, 0.6])
    radius = arc_radius(clearance)
    assert radius[1] == MIN_RADIUS and MIN_RADIUS < radius[0] < MAX_RADIUS
    # the widened arc's outer rear corner stays inside the room: sqrt((r + W/2)^2 + (L/2)^2)
    reach = np.hypot(radius[0] + 0.39, 0.7) - (radius[0] + 0.39)
    assert reach < 0.1 and np.hypot(MIN_RADIUS + 0.39, 0.7) - (MIN_RADIUS + 0.39) > 0.1
    # right of the line the tail swings right; no room at all takes the widest arc
    right = swing_clearance(np.array([[-5.0, -1.0, 0.0]]), 0.0, 3.0)
    assert right == pytest.approx([0.11]) and arc_radius(np.array([-0.1]))[0] == MAX_RADIUS


def test_prior_leaves_a_start_against_the_side_wall_without_touching_it():
    env = GiveWayEnv(
        config=EnvConfig(start_wall_fraction=1.0, privileged_info=True),
        num_envs=4,
        gap_width=1.5,
        seed=1,
    )
    env.set_slot_params(bootstrap_weight=1.0)
    out = run_episodes(env, zero(env), 8)
    assert out.obstacle_collisions == 0 and out.success >= 75.0
