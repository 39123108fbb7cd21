"""BRW and RR on scripted situations, and gap_follow / prior / rules alone through 1.5 m."""

import numpy as np
import pytest

from giveway.evaluation.harness import run_trials
from giveway.policies.base import ControllerPolicy, RobotView
from giveway.policies.gap_follow import GapFollow
from giveway.policies.prior import Prior
from giveway.policies.rules import BRW, RR, seen_regions


def view(poses, velocity=None, t=0.0):
    poses = np.asarray(poses, dtype=float)[None]
    r = poses.shape[1]
    vel = np.full((1, r, 2), 0.5) if velocity is None else np.asarray(velocity, float)[None]
    return RobotView(
        pose=poses,
        velocity=vel,
        goal=np.tile([[4.0, 0.0]], (1, r, 1)),
        reached=np.zeros((1, r), bool),
        occupancy=np.zeros((1, r, 80, 80), np.uint8),
        gap=np.array([[1.5, 0.0]]),
        time=np.array([t]),
        dt=0.1,
    )


def run(ctrl, poses, steps, velocity=None):
    ctrl.reset(0, np.random.default_rng(0))
    out = []
    for i in range(steps):
        out.append(ctrl.act(view(poses, velocity, t=0.1 * i)))
    return np.stack(out)[:, 0]  # [T, R, 2]


def test_regions_follow_the_spec():
    # robot 1 beside robot 0, on its right; robot 2 ahead of robot 0
    front, left, right = seen_regions(view([[-3, 0, 0], [-3, -1.0, 0], [-1.5, 0.6, 0]]))
    assert front[0, 0] and right[0, 0] and not left[0, 0]
    assert left[0, 1] and not right[0, 1] and not front[0, 1]
    assert not (front[0, 2] or left[0, 2] or right[0, 2])  # robots 0, 1 are behind it
    # every labelled cell beyond the side region's 2 m: not seen
    _, left, right = seen_regions(view([[-3, 0, 0], [-3, -2.5, 0]]))
    assert not right[0, 0]


def test_rr_yields_only_to_the_right_for_half_a_second():
    acts = run(RR(1, 2), [[-3, 1.0, 0], [-3, -0.2, 0]], 5)
    assert np.allclose(acts[:, 0], [-0.5, 0.0])  # robot 0 has robot 1 on its right: reverses
    assert (acts[:, 1, 0] > 0).all()  # robot 1 has robot 0 on its left: drives on
    # once the other robot is gone, 0.5 s of reverse is all
    ctrl = RR(1, 2)
    ctrl.reset(0, np.random.default_rng(0))
    ctrl.act(view([[-3, 1.0, 0], [-3, -0.2, 0]]))
    acts = [ctrl.act(view([[-3, 1.0, 0], [3, -0.2, 0]], t=0.1 * i)) for i in range(1, 6)]
    v = np.array([a[0, 0, 0] for a in acts])
    assert (v[:4] == -0.5).all() and v[4] > 0


def test_rr_reverses_for_a_robot_in_front():
    acts = run(RR(1, 2), [[-3, 0, 0], [-1.5, 0.1, 0]], 3)
    assert np.allclose(acts[:, 0], [-0.5, 0.0])


def test_brw_reverses_half_a_second_then_waits_a_random_time():
    ctrl = BRW(1, 2)
    acts = run(ctrl, [[-3, 1.0, 0], [-3, -0.2, 0]], 5)
    assert np.allclose(acts[:, :, 0], -0.5)  # both see each other at the side: both back up
    ctrl.act(view([[-3, 1.0, 0], [-3, -0.2, 0]], t=0.5))
    assert (ctrl.mode[0] == 2).all()  # then both wait ...
    assert ((ctrl.wait[0] >= 0) & (ctrl.wait[0] <= 6)).all()
    assert ctrl.wait[0, 0] != ctrl.wait[0, 1]  # ... for different random times


def test_brw_checks_only_every_half_second_and_ignores_still_robots():
    ctrl = BRW(1, 2)
    ctrl.reset(0, np.random.default_rng(0))
    a = ctrl.act(view([[-3, 1.0, 0], [-3, -0.2, 0]], t=0.2))  # not a check instant
    assert (a[0, :, 0] > 0).all()
    a = ctrl.act(view([[-3, 1.0, 0], [-3, -0.2, 0]], velocity=[[0.5, 0], [0, 0]], t=0.5))
    assert a[0, 0, 0] > 0  # robot 1 stands still: no conflict for robot 0
    assert a[0, 1, 0] == -0.5  # robot 0 moves: robot 1 backs up


@pytest.mark.parametrize("ctrl", [GapFollow, Prior, BRW, RR])
def test_each_controller_drives_one_robot_through_a_1_5_m_gap(quiet_env, ctrl):
    env = quiet_env(num_envs=3, num_robots=1, gap_width=1.5, seed=0)
    trials = run_trials(env, ControllerPolicy(ctrl(3, 1), seed=0), 3)
    assert all(t.success for t in trials), [t.ttg for t in trials]


def test_gap_follow_has_no_give_way_rule(quiet_env):
    env = quiet_env(num_envs=4, num_robots=2, gap_width=1.5, seed=0)
    trials = run_trials(env, ControllerPolicy(GapFollow(4, 2), seed=0), 4)
    assert sum(t.robot_collision for t in trials) >= 3  # side by side, both take the gap
