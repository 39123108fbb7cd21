import numpy as np
import pytest

from giveway.config import NoiseConfig
from giveway.env import GiveWayEnv
from giveway.evaluation.harness import run_trials
from giveway.policies.base import SENSE_RANGE, V_MAX, W_MAX, ControllerPolicy, RobotView
from giveway.policies.orca import ORCA


def view_of(pose, velocity=None, reached=None, gap=(1.5, 0.0)) -> RobotView:
    """A one-slot RobotView from poses [R, 3] (and measured (v, w) [R, 2])."""
    pose = np.asarray(pose, dtype=np.float64)[None]
    r = pose.shape[1]
    return RobotView(
        pose=pose,
        velocity=np.zeros((1, r, 2)) if velocity is None else np.asarray(velocity)[None],
        goal=np.zeros((1, r, 2)),
        reached=np.zeros((1, r), dtype=bool) if reached is None else np.asarray(reached)[None],
        occupancy=np.zeros((1, r, 80, 80), dtype=np.uint8),
        gap=np.asarray(gap, dtype=np.float64)[None],
        time=np.zeros(1),
        dt=0.1,
    )


def run_one(seed: int, layout: str) -> bool:
    """One 1-robot episode through a 1.5 m gap; True on success."""
    width = 4.5 if layout == "tunnel" else 3.0
    env = GiveWayEnv(
        num_envs=1,
        num_robots=1,
        gap_width=1.5,
        seed=seed,
        layout=layout,
        noise=NoiseConfig(name="none", dropout=0.0),
    )
    policy = ControllerPolicy(ORCA(1, 1, layout=layout, corridor_width=width), seed=seed)
    try:
        (trial,) = run_trials(env, policy, 1)
    finally:
        env.close()
    return trial.success


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_robot_passes_15_gap_tunnel(seed):
    assert run_one(seed, "tunnel")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_robot_passes_15_gap_road(seed):
    assert run_one(seed, "road")


def test_head_on_agents_get_collision_free_velocities():
    # 1.9 m apart (within sensing), driving at each other at 0.4 m/s, preferring full speed
    ctl = ORCA(1, 2)
    view = view_of([[-4.0, 0.05, 0.0], [-2.1, -0.05, np.pi]], velocity=[[0.4, 0.0], [0.4, 0.0]])
    pref = np.array([[[V_MAX, 0.0], [-V_MAX, 0.0]]])
    u = ctl.orca_velocity(view, pref)[0]
    assert (np.linalg.norm(u, axis=-1) <= V_MAX + 1e-4).all()
    assert u[0, 1] * u[1, 1] < 0  # they sidestep to opposite sides
    # ORCA's guarantee: at these velocities the discs (1.6 m together) do not meet within
    # the time horizon
    rel, vel = view.pose[0, 1, :2] - view.pose[0, 0, :2], u[1] - u[0]
    t = np.linspace(0.0, ctl.params["time_horizon"], 301)[:, None]
    gap = np.linalg.norm(rel + vel * t, axis=-1).min()
    assert gap >= 2 * ctl.params["agent_radius"] - 1e-3


def test_head_on_agents_pass_without_meeting():
    # holonomic rollout of the ORCA layer alone: swap sides along one line, far from the wall
    ctl = ORCA(1, 2)
    pose = np.array([[-5.0, 0.02, 0.0], [-1.5, -0.02, np.pi]])
    speed = np.zeros(2)
    goal = np.array([[-1.5, 0.0], [-5.0, 0.0]])
    closest = np.inf
    for _ in range(120):
        view = view_of(pose, velocity=np.stack([speed, np.zeros(2)], -1))
        d = goal - pose[:, :2]
        pref = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
        pref *= np.minimum(V_MAX, np.linalg.norm(d, axis=-1, keepdims=True))
        u = ctl.orca_velocity(view, pref[None])[0]
        pose[:, :2] += u * 0.1
        speed = np.linalg.norm(u, axis=-1)
        moving = speed > 1e-6
        pose[moving, 2] = np.arctan2(u[moving, 1], u[moving, 0])
        closest = min(closest, float(np.linalg.norm(pose[0, :2] - pose[1, :2])))
    assert closest >= 2 * ctl.params["agent_radius"] - 0.05
    assert pose[0, 0] > -2.0 and pose[1, 0] < -4.5  # both got past each other


def test_neighbours_only_within_sensing_range():
    ctl = ORCA(1, 2)
    far = SENSE_RANGE + 0.2
    view = view_of([[-5.0, 0.0, 0.0], [-5.0 + far, 0.0, np.pi]], velocity=[[0.5, 0], [0.5, 0]])
    pref = np.array([[[V_MAX, 0.0], [-V_MAX, 0.0]]])
    u = ctl.orca_velocity(view, pref)[0]
    np.testing.assert_allclose(u, pref[0], atol=1e-5)  # unseen: nothing to avoid


def test_reached_robot_becomes_map_and_stops():
    ctl = ORCA(1, 2)
    view = view_of([[-3.0, 0.0, 0.0], [3.0, 1.0, 0.3]], reached=[False, True])
    action = ctl.act(view)
    np.testing.assert_array_equal(action[0, 1], 0.0)
    assert ctl.sims[0][1] is None
    sim, ids = ctl.sims[0][0]
    assert ids == {0: 0} and sim.get_num_agents() == 1
    plain = ORCA(1, 2)
    plain.act(view_of([[-3.0, 0.0, 0.0], [3.0, 1.0, 0.3]]))
    assert sim.get_num_obstacle_vertices() > plain.sims[0][0][0].get_num_obstacle_vertices()


def test_swing_guard_keeps_the_rear_off_the_side_wall():
    ctl = ORCA(1, 2)
    # robot 0 0.11 m from the right-hand wall, robot 1 in the open; both turn left hard
    view = view_of([[-4.0, -1.75, 0.0], [-4.0, 1.0, 0.0]])
    out = ctl.swing_guard(view, np.array([[[0.5, W_MAX], [0.5, W_MAX]]]))
    assert 0.0 <= out[0, 0, 1] < W_MAX
    assert out[0, 1, 1] == W_MAX
    np.testing.assert_array_equal(out[..., 0], 0.5)


def test_batched_envs_run_within_bounds():
    env = GiveWayEnv(
        num_envs=3,
        num_robots=2,
        gap_width=1.5,
        seed=0,
        noise=NoiseConfig(name="none", dropout=0.0),
    )
    env.set_slot_params(slots=1, gap_width=1.0, gap_offset=0.3)
    ctl = ORCA(3, 2)
    policy = ControllerPolicy(ctl, seed=0)
    td = env.reset()
    for _ in range(15):
        td = policy(td)
        a = td["agents", "action"].numpy()
        assert a.shape == (3, 2, 2) and np.isfinite(a).all()
        assert (np.abs(a[..., 0]) <= V_MAX + 1e-6).all() and (
            np.abs(a[..., 1]) <= W_MAX + 1e-6
        ).all()
        td, nxt = env.step_and_maybe_reset(td)
        td = nxt
    np.testing.assert_allclose(ctl.built_gap, [[1.5, 0.0], [1.0, 0.3], [1.5, 0.0]], atol=1e-6)
    env.close()


def test_interface():
    assert ORCA.name == "orca"
    with pytest.raises(TypeError, match="unknown tunable"):
        ORCA(1, 1, radiuss=0.3)
    with pytest.raises(ValueError, match="layout"):
        ORCA(1, 1, layout="maze")
