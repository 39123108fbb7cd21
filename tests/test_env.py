import gc
import os

import numpy as np
import pybullet as p
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from giveway.env import MIN_WALL, GiveWayEnv, make_slot_params
from giveway.sim.geometry import LAYOUTS


def act(env, td, actions):
    """Step with actions [num_envs, num_robots, 2]; returns the 'next' tensordict."""
    td = td.clone(False)
    td.set(
        ("agents", "action"),
        torch.as_tensor(actions, dtype=torch.float32).reshape(env.num_envs, env.num_robots, 2),
    )
    return env.step(td)["next"]


@pytest.mark.parametrize("num_envs", [1, 8])
@pytest.mark.parametrize("num_robots", [1, 2, 3])
def test_specs(num_envs, num_robots):
    env = GiveWayEnv(num_envs=num_envs, num_robots=num_robots, seed=0)
    check_env_specs(env)
    td = env.reset()
    obs = td["agents", "observation"]
    assert obs["state"].shape == (num_envs, num_robots, 6)
    assert obs["occupancy"].shape == (num_envs, num_robots, 80, 80)
    assert obs["occupancy"].dtype == torch.uint8
    assert env.full_action_spec["agents", "action"].shape == (num_envs, num_robots, 2)
    assert torch.allclose(env.full_action_spec["agents", "action"].space.high, torch.tensor(0.75))
    assert env.full_reward_spec["agents", "reward"].shape == (num_envs, num_robots, 1)
    assert env.full_done_spec["agents", "terminated"].shape == (num_envs, num_robots, 1)
    assert env.full_done_spec["done"].shape == (num_envs, 1)
    env.close()


def test_keyword_construction_and_config_overrides():
    env = GiveWayEnv(num_envs=4, num_robots=2, gap_width=0.85, seed=0)
    assert env.batch_size == torch.Size([4]) and env.cfg.gap_width == 0.85
    env.close()
    env = GiveWayEnv(config={"layout": "road", "gap_width": 1.0}, num_envs=2)
    env.reset()
    assert env.cfg.road_width == 3.0 and env.scenes[0].layout == "road"
    assert env.scenes[0].corridor_width == 3.0
    env.close()


def test_robot_robot_collision_terminates(quiet_env):
    env = quiet_env(num_robots=2)
    td = env.reset()
    env.place(0, [[-4.0, 0.6, -np.pi / 2], [-4.0, -0.6, np.pi / 2]])
    td = env.observation()
    for _ in range(10):
        nxt = act(env, td, [[[0.5, 0.0], [0.5, 0.0]]])
        td = nxt
        if nxt["done"].item():
            break
    assert nxt["terminated"].item() and nxt["info", "robot_collision"].item()
    assert nxt["agents", "terminated"].all() and not nxt["info", "success"].item()


def test_one_robot_on_a_wall_goes_on_both_on_walls_terminates(quiet_env):
    env = quiet_env(num_robots=2)
    env.reset()
    env.place(0, [[-4.0, 1.6, np.pi / 2], [-4.0, -1.6, 0.0]])
    td = env.observation()
    pushed = 0.0
    for _ in range(15):  # robot 0 drives into the left wall, robot 1 stands
        td = act(env, td, [[[0.75, 0.0], [0.0, 0.0]]])
        assert not td["done"].item()
        pushed += float(td["agents", "info", "obstacle_contact"][0, 0])
    assert pushed > 0 and td["info", "obstacle_contact"].item()
    # the wall contact costs collision_scale x delay x dt on top of the delay
    assert td["agents", "reward"][0, 0].item() == pytest.approx(-0.1 * 1.3, abs=1e-6)
    assert td["agents", "reward"][0, 1].item() == pytest.approx(-0.1, abs=1e-6)
    env.place(0, [[-4.0, 1.6, np.pi / 2], [-4.0, -1.6, -np.pi / 2]])
    td = env.observation()
    for _ in range(15):
        td = act(env, td, [[[0.75, 0.0], [0.75, 0.0]]])
        if td["done"].item():
            break
    assert td["terminated"].item() and not td["info", "robot_collision"].item()


def test_goal_reaching_reward_and_parking(quiet_env):
    env = quiet_env(num_robots=2)
    env.reset()
    env.place(0, [[2.5, 1.0, 0.0], [-4.0, -1.0, 0.0]], goals=[[4.0, 1.0], [4.0, -1.5]])
    td = env.observation()
    rewards = []
    for _ in range(20):
        td = act(env, td, [[[0.75, 0.0], [0.0, 0.0]]])
        rewards.append(td["agents", "reward"][0, 0].item())
        if td["agents", "info", "reached_goal"][0, 0]:
            break
    # 1.0 m to go at 0.075 m a step: inside 0.5 m of the goal after 14 steps
    assert len(rewards) == 14
    assert rewards[-1] == pytest.approx(1000 - 0.1, abs=1e-4)
    assert td["agents", "info", "time_to_goal"][0, 0].item() == pytest.approx(1.4, abs=1e-5)
    assert not td["done"].item()  # the other robot is still driving
    parked = td["agents", "info", "pose"][0, 0].clone()
    for _ in range(5):  # commands to a parked robot are ignored; it earns nothing more
        td = act(env, td, [[[0.75, 0.5], [0.0, 0.0]]])
        assert td["agents", "reward"][0, 0].item() == 0.0
    assert torch.allclose(td["agents", "info", "pose"][0, 0], parked)


def test_all_reached_is_success(quiet_env):
    env = quiet_env(num_robots=1)
    env.reset()
    env.place(0, [[3.0, 0.0, 0.0]], goals=[[4.0, 0.0]])
    td = env.observation()
    for _ in range(10):
        td = act(env, td, [[[0.75, 0.0]]])
        if td["done"].item():
            break
    assert td["terminated"].item() and td["info", "success"].item()


def test_truncation_at_the_time_limit(quiet_env):
    env = quiet_env(num_robots=1, episode_seconds=1.0)
    td = env.reset()
    for i in range(10):
        td = act(env, td, [[[0.0, 0.0]]])
        assert td["done"].item() == (i == 9)
    assert td["truncated"].item() and not td["terminated"].item()
    assert td["info", "time"].item() == pytest.approx(1.0)


def test_crossing_goals():
    env = GiveWayEnv(num_envs=8, num_robots=2, seed=3)
    for _ in range(5):
        td = env.reset()
        pose = td["agents", "info", "pose"]
        goal = td["agents", "info", "goal"]
        left = pose[..., 1].argmax(-1)
        idx = torch.arange(8)
        assert (goal[idx, left, 1] < goal[idx, 1 - left, 1]).all()
    env.close()


def test_out_of_range_actions_are_clipped(quiet_env):
    env = quiet_env(num_robots=1)
    env.reset()
    env.place(0, [[-4.0, 0.0, 0.0]], goals=[[4.0, 0.0]])
    td = act(env, env.observation(), [[[5.0, -9.0]]])
    v, w = td["agents", "info", "velocity"][0, 0].tolist()
    assert v == pytest.approx(0.75, abs=1e-3) and w == pytest.approx(-0.75, abs=1e-3)
    state = td["agents", "observation", "state"][0, 0]
    assert state[0].item() == pytest.approx(-0.75, abs=1e-3)  # [w, v, roll, pitch, gx, gy]
    assert state[1].item() == pytest.approx(0.75, abs=1e-3)


def test_goal_in_the_robot_frame(quiet_env):
    env = quiet_env(num_robots=1)
    env.reset()
    env.place(0, [[-4.0, 0.0, np.pi / 2]], goals=[[4.0, 1.0]])
    state = env.observation()["agents", "observation", "state"][0, 0]
    # facing +y: the goal (8 m ahead in x, 1 m left in y) is 1 m forward and 8 m to the right
    assert state[4].item() == pytest.approx(1.0, abs=1e-5)
    assert state[5].item() == pytest.approx(-8.0, abs=1e-5)


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"gap_width": 4.6}, "env.gap_width"),
        ({"gap_width": 0.0}, "env.gap_width"),
        ({"gap_width": -0.3}, "env.gap_width"),
        ({"layout": "maze"}, "env.layout"),
        ({"start_separation": [3.9, 4.0]}, "env.start_separation"),
        ({"layout": "road", "start_separation": [2.5, 3.0]}, "env.start_separation"),
        ({"gap_offset_spread": -0.1}, "env.gap_offset_spread"),
        ({"start_distance_spread": -0.1}, "env.start_distance_spread"),
        ({"start_distance_spread": 3.5}, "env.start_distance - env.start_distance_spread"),
        ({"goal_distance_spread": 3.5}, "env.goal_distance - env.goal_distance_spread"),
        ({"layout_mix": ["tunnel", "maze"]}, "env.layout_mix"),
        ({"corridor_width_spread": -0.5}, "env.corridor_width_spread"),
        ({"wall_thickness_spread": -0.1}, "env.wall_thickness_spread"),
        ({"wall_thickness": 0.04}, "env.wall_thickness must be"),
        ({"wall_thickness_draw": "thinner"}, "env.wall_thickness_draw"),
        ({"randomised_gap_width": [1.2]}, "env.randomised_gap_width"),
        ({"randomised_gap_width": [1.6, 1.2]}, "env.randomised_gap_width"),
        ({"layout_mix": ["tunnel", "road"], "randomised_gap_width": [1.0, 3.2]}, "env.road_width"),
        # the nearest start must clear the thickest wall drawn (1.05 m without the spread)
        ({"wall_thickness_spread": 0.25, "start_distance": 1.1}, "env.start_distance - env"),
        ({"raster_resolution": 0.0}, "env.raster_resolution"),
        ({"raster_resolution": 0.2}, "env.raster_resolution"),
        ({"corridor_width_spread": 3.6}, "env.corridor_width_spread"),
        ({"layout_mix": ["road"], "corridor_width_spread": 1.1}, "env.layout_mix / env.corridor"),
        # the gap must fit every layout of the mix (the road is narrower than the tunnel)
        ({"layout_mix": ["tunnel", "road"], "gap_width": 2.0, "gap_offset": 0.6}, "env.road_width"),
    ],
)
def test_bad_config_names_the_field(kw, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        GiveWayEnv(num_envs=1, **kw)


def test_unknown_or_ill_typed_config_field():
    with pytest.raises(ValueError, match="gap_widht"):
        GiveWayEnv(config={"gap_widht": 1.0})
    with pytest.raises(ValueError, match="env.num_robots"):
        GiveWayEnv(config={"num_robots": "two"})


def test_upper_start_separation_is_clamped_not_refused():
    env = GiveWayEnv(num_envs=4, config={"layout": "road", "start_separation": [1.0, 9.0]})
    td = env.reset()
    y = td["agents", "info", "pose"][..., 1]
    assert ((y.abs() + 0.39) <= 1.5 - 0.1 + 1e-4).all()
    env.close()


def test_non_finite_actions_are_refused():
    env = GiveWayEnv(num_envs=2, num_robots=2)
    td = env.reset()
    bad = torch.zeros(2, 2, 2)
    bad[1, 0, 1] = float("nan")
    with pytest.raises(ValueError, match=r"\('agents', 'action'\).*non-finite"):
        act(env, td, bad)
    env.close()


def test_gap_changes_per_slot_between_episodes():
    env = GiveWayEnv(num_envs=3, num_robots=2, gap_width=0.85, seed=0)
    td = env.reset()
    env.set_slot_params(slots=[1], gap_width=1.5)
    # takes effect at that slot's next reset, not mid-episode
    td = act(env, td, torch.zeros(3, 2, 2))
    assert td["info", "gap_width"].squeeze(-1).tolist() == pytest.approx([0.85, 0.85, 0.85])
    reset = torch.tensor([[False], [True], [False]])
    td = env.reset(td.set("_reset", reset))
    assert td["info", "gap_width"].squeeze(-1).tolist() == pytest.approx([0.85, 1.5, 0.85])
    assert env.scenes[1].gap_width == 1.5 and env.scenes[0].gap_width == 0.85
    # the new opening is in the world bitmap the maps are read from
    ix = int((0.0 - env.mapper.x0) / env.mapper.res)
    iy = int((0.6 - env.mapper.y0) / env.mapper.res)  # 0.6 m: wall at 0.85, free at 1.5
    assert env.mapper.bitmap[0, ix, iy] == 1 and env.mapper.bitmap[1, ix, iy] == 0
    with pytest.raises(ValueError, match="env.gap_width"):
        env.set_slot_params(gap_width=0.0)
    with pytest.raises(KeyError, match="unknown slot parameter"):
        env.set_slot_params(gap=1.0)
    env.close()


def test_gap_offset_spread_moves_the_gap_per_episode_within_the_corridor():
    def offsets(spread, seed=0):
        env = GiveWayEnv(
            num_envs=4, num_robots=2, gap_width=1.0, gap_offset_spread=spread, seed=seed
        )
        out = [env.reset()["info", "gap_offset"].squeeze(-1).tolist() for _ in range(3)]
        lo, hi = env.scenes[0].gap_edges
        assert -2.25 < lo and hi < 2.25
        env.close()
        return np.array(out)

    fixed, spread = offsets(0.0), offsets(1.5)
    assert (fixed == 0.0).all()
    assert len(np.unique(spread.round(4))) == spread.size  # a new centre each episode
    assert np.abs(spread).max() <= 2.25 - 0.5 - 0.05 + 1e-6  # clamped inside the corridor
    np.testing.assert_array_equal(spread, offsets(1.5))  # the same seed, the same gaps


def test_start_and_goal_distance_spreads_draw_per_episode():
    def draws(spread, seed=0):
        env = GiveWayEnv(
            num_envs=4,
            num_robots=2,
            seed=seed,
            start_distance_spread=spread,
            goal_distance_spread=spread,
        )
        out = []
        for _ in range(3):
            info = env.reset()["agents", "info"]
            out.append([info["pose"][..., 0].numpy(), info["goal"][..., 0].numpy()])
        # the end walls stay behind the farthest start and past the farthest goal
        assert env.scenes[0].x_min == pytest.approx(-(4.0 + spread + 3.0))
        assert env.scenes[0].x_max == pytest.approx(4.0 + spread + 3.0)
        env.close()
        return np.array(out)  # [episode, start | goal, slot, robot]

    fixed, spread = draws(0.0), draws(1.0)
    assert (fixed[:, 0] == -4.0).all() and (fixed[:, 1] == 4.0).all()
    # side by side: both robots of an episode share the draw; episodes and slots differ
    assert (spread[..., 0] == spread[..., 1]).all()
    assert len(np.unique(spread[:, 0].round(4))) == 12
    assert ((spread[:, 0] >= -5.0) & (spread[:, 0] <= -3.0)).all()
    assert ((spread[:, 1] >= 3.0) & (spread[:, 1] <= 5.0)).all()
    np.testing.assert_array_equal(spread, draws(1.0))  # the same seed, the same episodes


def test_layout_mix_and_corridor_spread_draw_per_episode():
    def scenes(seed=0):
        env = GiveWayEnv(
            num_envs=4,
            num_robots=2,
            seed=seed,
            gap_width=0.85,
            layout_mix=["tunnel", "road"],
            corridor_width_spread=0.4,
            gap_offset_spread=0.5,
        )
        out = []
        for _ in range(6):
            td = env.reset()
            y = td["agents", "info", "pose"][..., 1].numpy()
            for e, scene in enumerate(env.scenes):
                base = 4.5 if scene.layout == "tunnel" else 3.0
                assert abs(scene.corridor_width - base) <= 0.4 + 1e-9
                lo, hi = scene.gap_edges
                assert -scene.half_width < lo and hi < scene.half_width
                assert (np.abs(y[e]) + 0.39 <= scene.half_width).all()  # starts inside it
                # the map shows this episode's scene: a side wall / road edge just outside
                ix = int((-2.0 - env.mapper.x0) / env.mapper.res)
                iy = int((scene.half_width + 0.1 - env.mapper.y0) / env.mapper.res)
                assert env.mapper.bitmap[e, ix, iy] == 1
                # and the info names it, for the training log's split by layout
                assert LAYOUTS[int(td["info", "layout"][e])] == scene.layout
            out.append([(s.layout, round(s.corridor_width, 6)) for s in env.scenes])
        env.close()
        return out

    drawn = scenes()
    layouts = {layout for episode in drawn for layout, _ in episode}
    widths = {width for episode in drawn for _, width in episode}
    assert layouts == {"tunnel", "road"} and len(widths) == 24
    assert drawn == scenes()  # the same seed, the same scenes


def test_wall_thickness_spread_draws_the_gap_wall_per_episode():
    def run(spread, seed=0, draw="both"):
        env = GiveWayEnv(
            num_envs=4,
            num_robots=2,
            seed=seed,
            wall_thickness_spread=spread,
            wall_thickness_draw=draw,
        )
        walls, mapped = [], []
        for _ in range(4):
            env.reset()
            walls.append([s.wall_thickness for s in env.scenes])
            # the map shows this episode's wall: its occupied cells across x, 1 m beside the gap
            m = env.mapper
            iy, ix = int((1.0 - m.y0) / m.res), [int((x - m.x0) / m.res) for x in (-1.0, 1.0)]
            mapped.append(m.bitmap[:, ix[0] : ix[1], iy].sum(axis=1) * m.res)
        env.close()
        return np.array(walls), np.array(mapped)

    walls, mapped = run(0.2)
    assert ((walls >= 0.1 - 1e-9) & (walls <= 0.5 + 1e-9)).all() and len(np.unique(walls)) == 16
    assert np.abs(mapped - walls).max() <= 0.05  # within two raster cells
    again, _ = run(0.2)
    np.testing.assert_array_equal(walls, again)  # the same seed, the same walls
    off, _ = run(0.0)
    assert (off == 0.3).all()
    # thicker: only walls at least the nominal 0.3 m, over the whole +spread range
    thick, mapped = run(0.2, draw="thicker")
    assert ((thick >= 0.3 - 1e-9) & (thick <= 0.5 + 1e-9)).all() and thick.max() > 0.45
    assert (walls < 0.3).any() and np.abs(mapped - thick).max() <= 0.05
    # a spread past the nominal wall is cut at MIN_WALL: the draws reach 0.6 m and above
    wide, _ = run(0.35)
    assert wide.min() >= MIN_WALL - 1e-9 and wide.max() <= 0.65 + 1e-9 and wide.max() > 0.55


def test_randomised_fraction_mixes_nominal_and_randomised_episodes():
    """`env.randomised_fraction`: with 0.5 about half the episodes are drawn with the spreads,
    the others are the nominal scene and starts; 0 gives only nominal ones."""

    def draws(fraction, seed=0):
        env = GiveWayEnv(
            num_envs=4,
            num_robots=2,
            seed=seed,
            gap_offset_spread=0.5,
            start_distance_spread=1.0,
            heading_noise=0.2,
            layout_mix=["tunnel", "road"],
            randomised_fraction=fraction,
        )
        out = []
        for _ in range(8):
            info = env.reset()["agents", "info"]
            for e, scene in enumerate(env.scenes):
                nominal = scene.layout == "tunnel" and scene.gap_offset == 0.0
                nominal = nominal and bool((info["pose"][e, :, 0] == -4.0).all())
                nominal = nominal and bool((info["pose"][e, :, 2] == 0.0).all())
                out.append(nominal)
        env.close()
        return out

    assert all(draws(0.0)) and not any(draws(1.0))
    mixed = draws(0.5)
    assert 8 <= sum(mixed) <= 24  # of 32 episodes
    assert mixed == draws(0.5)  # the same seed, the same mix
    with pytest.raises(ValueError, match=r"env\.randomised_fraction"):
        GiveWayEnv(num_envs=1, randomised_fraction=1.5)


def test_noise_on_randomised_false_keeps_randomised_episodes_clean():
    """`env.noise.on_randomised: false`: the episodes drawn with the randomisation are
    noise-free, the nominal ones noisy with `episode_fraction`; true leaves the two independent."""

    def draws(on_randomised):
        env = GiveWayEnv(
            num_envs=4,
            num_robots=2,
            seed=1,
            gap_offset_spread=0.5,
            heading_noise=0.2,
            randomised_fraction=0.5,
            config={"noise": {**NOISY, "episode_fraction": 0.75, "on_randomised": on_randomised}},
        )
        out = []
        for _ in range(10):
            info = env.reset()["agents", "info"]
            for e, scene in enumerate(env.scenes):
                nominal = scene.gap_offset == 0.0 and bool((info["pose"][e, :, 2] == 0.0).all())
                out.append((nominal, bool(env.noisy[e])))
        env.close()
        return out

    clean = draws(False)
    assert not any(noisy for nominal, noisy in clean if not nominal)
    assert any(noisy for nominal, noisy in clean if nominal)
    assert any(not nominal for nominal, _ in clean)
    mixed = draws(True)
    assert any(noisy for nominal, noisy in mixed if not nominal)


def test_randomisation_slot_parameter_scales_the_spreads():
    """The `randomisation` slot parameter (the randomisation curriculum's output): 0 draws
    the nominal scene and starts, 1 (the default) the env's spreads in full, 0.3 a layout
    from the mix about 0.3 of the time and at most 0.3 of each spread. Each episode reports
    the share it was drawn at, for the curriculum to tell the stale ones."""

    def draws(scale, episodes=10):
        env = GiveWayEnv(
            num_envs=4,
            num_robots=2,
            seed=1,
            gap_offset_spread=0.5,
            start_distance_spread=1.0,
            heading_noise=0.2,
            layout_mix=["road"],
        )
        if scale is not None:
            env.set_slot_params(randomisation=scale)
        out = []
        for _ in range(episodes):
            td = env.reset()
            share = td["info", "randomisation"]
            assert share.shape == (4, 1) and (share == (1.0 if scale is None else scale)).all()
            info = td["agents", "info"]
            for e, scene in enumerate(env.scenes):
                pose = info["pose"][e]
                out.append(
                    (
                        scene.layout,
                        scene.gap_offset,
                        float(pose[:, 0].min()),
                        float(pose[:, 2].abs().max()),
                    )
                )
        env.close()
        return out

    nominal = draws(0.0)
    assert {d[0] for d in nominal} == {"tunnel"} and {d[1] for d in nominal} == {0.0}
    assert all(d[2] == -4.0 and d[3] == 0.0 for d in nominal)
    assert draws(1.0) == draws(None)  # the default is the full randomisation
    assert {d[0] for d in draws(1.0)} == {"road"}
    part = draws(0.3)
    roads = sum(d[0] == "road" for d in part)
    assert 2 <= roads <= 25  # of 40
    assert max(abs(d[1]) for d in part) <= 0.15 + 1e-9 and any(d[1] != 0.0 for d in part)
    assert all(-4.3 - 1e-6 <= d[2] and d[3] <= 0.06 + 1e-6 for d in part)
    with pytest.raises(ValueError, match="randomisation"):
        GiveWayEnv(num_envs=1).set_slot_params(randomisation=1.5)


def test_end_walls_follow_each_episodes_starts_and_goals():
    """`env.end_walls`: fixed keeps the end walls behind the farthest start the spread allows
    in every episode; follow puts them `corridor_margin` behind this episode's starts and past
    its goals, with the same starts and goals as fixed draws."""

    def episodes(end_walls):
        env = GiveWayEnv(
            num_envs=3,
            num_robots=2,
            seed=2,
            start_distance_spread=1.5,
            goal_distance_spread=1.0,
            end_walls=end_walls,
        )
        out = []
        for _ in range(4):
            info = env.reset()["agents", "info"]
            for e, scene in enumerate(env.scenes):
                out.append(
                    (scene.x_min, scene.x_max, info["pose"][e].clone(), info["goal"][e].clone())
                )
        env.close()
        return out

    fixed, follow = episodes("fixed"), episodes("follow")
    assert {(x0, x1) for x0, x1, _, _ in fixed} == {(-8.5, 8.0)}
    for (_, _, pose, goal), (x0, x1, pose2, goal2) in zip(fixed, follow, strict=True):
        assert torch.equal(pose, pose2) and torch.equal(goal, goal2)
        assert x0 == pytest.approx(float(pose2[:, 0].min()) - 3.0, abs=1e-5)
        assert x1 == pytest.approx(float(goal2[:, 0].max()) + 3.0, abs=1e-5)
    assert len({x0 for x0, _, _, _ in follow}) > 1
    with pytest.raises(ValueError, match="env.end_walls"):
        GiveWayEnv(num_envs=1, end_walls="open")


NOISY = {
    "dropout": 0.15,
    "false_positive": 0.005,
    "pose_std": [0.03, 0.02],
    "action_scale": [0.85, 1.0],
    "latency_steps": 1,
}


def test_start_wall_fraction_pushes_that_share_of_starts_against_a_side_wall():
    """`env.start_wall_fraction`: that share of episodes starts with the outer robot 0.1 m from
    one side wall (either side); 0 leaves the starts exactly those of the seed."""

    def starts(fraction):
        env = GiveWayEnv(num_envs=8, num_robots=2, seed=2, start_wall_fraction=fraction)
        out = [env.reset()["agents", "info"]["pose"][..., 1].clone() for _ in range(4)]
        env.close()
        return torch.cat(out)  # [32 episodes, 2 robots]

    reach = 2.25 - 0.1 - 0.39
    base, hug, half = starts(0.0), starts(1.0), starts(0.5)
    assert torch.equal(base, starts(0.0))  # the same seed, the same starts
    left = torch.isclose(hug.max(1).values, torch.tensor(reach), atol=1e-5)
    right = torch.isclose(hug.min(1).values, torch.tensor(-reach), atol=1e-5)
    assert (left | right).all() and left.any() and right.any()
    near = (half.abs() > reach - 1e-5).any(1)
    assert 4 <= int(near.sum()) <= 28  # about half of 32
    with pytest.raises(ValueError, match=r"env\.start_wall_fraction"):
        GiveWayEnv(num_envs=1, start_wall_fraction=-0.1)


def test_noise_episode_fraction_mixes_clean_and_noisy_episodes():
    def run(noise):
        env = GiveWayEnv(num_envs=8, num_robots=2, seed=3, config={"noise": noise})
        td = env.reset()
        maps = [td["agents", "observation", "occupancy"].clone()]
        for _ in range(3):
            td = act(env, td, torch.full((8, 2, 2), 0.5))
            maps.append(td["agents", "observation", "occupancy"].clone())
        out = (torch.stack(maps, 1), env.noisy.copy(), env.action_scale.copy())
        env.close()
        return out

    clean, _, _ = run({"dropout": 0.0})
    mixed, noisy, scale = run({**NOISY, "episode_fraction": 0.5})
    assert 0 < noisy.sum() < 8  # some slots of each kind
    same = (mixed == clean).flatten(1).all(-1)
    # a clean episode sees exactly the noise-free maps and is not slipped; a noisy one differs
    assert same[~noisy].all() and not same[noisy].any()
    assert (scale[~noisy] == 1.0).all() and (scale[noisy] < 1.0).all()
    full = run({**NOISY, "episode_fraction": 1.0})
    assert full[1].all()
    again = run({**NOISY, "episode_fraction": 0.5})
    assert torch.equal(again[0], mixed)
    assert (again[1] == noisy).all()  # the same seed, the same draws
    with pytest.raises(ValueError, match=r"env\.noise\.episode_fraction"):
        GiveWayEnv(num_envs=1, config={"noise": {"episode_fraction": 1.5}})


def _make_env(params):
    return GiveWayEnv(num_envs=2, num_robots=2, seed=0, episode_seconds=0.5, slot_params=params)


def test_gap_and_noise_change_inside_collector_workers():
    from functools import partial

    from torchrl.collectors import MultiSyncCollector
    from torchrl.envs.utils import RandomPolicy

    from giveway.config import EnvConfig

    params = make_slot_params(2, EnvConfig(gap_width=0.85))
    spec = GiveWayEnv(num_envs=2, num_robots=2).full_action_spec
    collector = MultiSyncCollector(
        [partial(_make_env, params)] * 2,
        RandomPolicy(spec),
        frames_per_batch=40,
        total_frames=-1,
    )
    batches = iter(collector)
    first = next(batches)
    assert torch.allclose(first["next", "info", "gap_width"], torch.tensor(0.85))
    params["gap_width"][:] = torch.tensor([1.2, 1.7], dtype=torch.float64)
    params["dropout"][:] = 0.0
    seen = set()
    for _ in range(3):
        batch = next(batches)
        seen |= {round(g, 3) for g in batch["next", "info", "gap_width"].flatten().tolist()}
    collector.shutdown()
    assert {1.2, 1.7} <= seen


def test_same_seed_same_episode_bit_for_bit():
    def run(seed):
        env = GiveWayEnv(num_envs=3, num_robots=2, seed=seed)  # training noise on
        gen = torch.Generator().manual_seed(0)
        td = env.reset()
        out = [td.select(("agents", "observation"), ("agents", "info")).clone()]
        for _ in range(30):
            a = torch.rand(3, 2, 2, generator=gen) * 1.5 - 0.75
            td = act(env, td, a)
            out.append(td.select(("agents", "observation"), ("agents", "info")).clone())
        env.close()
        return torch.stack(out)

    a, b, c = run(7), run(7), run(8)
    for key in a.keys(True, True):  # bit for bit (NaN where time_to_goal is not reached yet)
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, equal_nan=True)
    assert not torch.equal(a["agents", "info", "pose"][0], c["agents", "info", "pose"][0])


def test_render_shows_walls_robots_and_goals(quiet_env):
    env = quiet_env(num_robots=2)
    env.reset()
    env.place(0, [[-4.0, 1.0, 0.0], [-4.0, -1.0, 0.0]], goals=[[4.0, -1.0], [4.0, 1.0]])
    img = env.render(0, pixels_per_metre=20)
    h, w, _ = img.shape
    assert img.dtype == np.uint8 and img.shape[2] == 3

    def px(x, y):  # world metres -> pixel, x right, y up
        col = int((x - (env.x_min - 0.3 - 0.5)) * 20)
        row = int(((env.cfg.corridor_width / 2 + 0.3 + 0.5) - y) * 20)
        return img[row, col]

    assert tuple(px(0.0, 1.5)) == (90, 90, 90)  # gap wall
    assert tuple(px(0.0, 0.0)) == (255, 255, 255)  # the opening
    assert tuple(px(-4.2, 1.0)) == (31, 119, 180)  # robot 0 (rear half)
    assert tuple(px(-4.2, -1.0)) == (255, 127, 14)  # robot 1
    ring = [tuple(px(4.0 + dx, -1.5 + dy)) for dx in (-0.05, 0, 0.05) for dy in (-0.05, 0, 0.05)]
    assert (31, 119, 180) in ring  # robot 0's goal ring, 0.5 m below its goal
    assert tuple(px(-6.0, 0.0)) == (255, 255, 255)


def test_close_releases_pybullet_and_resets_do_not_leak():
    env = GiveWayEnv(num_envs=2, num_robots=2)
    cid = env.world._cid
    for _ in range(100):
        env.reset()
    gc.collect()
    before = _rss_mb()
    for i in range(1000):
        env.set_slot_params(gap_width=0.85 + 0.1 * (i % 5))
        env.reset()
    gc.collect()
    assert _rss_mb() - before < 20
    env.close()
    assert not p.isConnected(cid)


def _rss_mb() -> float:
    with open(f"/proc/{os.getpid()}/status") as f:
        line = next(line for line in f if line.startswith("VmRSS"))
    return int(line.split()[1]) / 1024


def test_progress_shaping_telescopes_to_the_progress_made(quiet_env):
    """reward.progress adds shaping * (path before - path after) each step: over an episode
    through the gap to the goal it sums to the path length at the start."""
    import torch

    kw = dict(num_envs=1, num_robots=1, gap_width=2.0, seed=0)
    plain = quiet_env(**kw)
    shaped = quiet_env(**kw, reward={"progress": 10.0})
    start = None
    total = [0.0, 0.0]
    for i, env in enumerate((plain, shaped)):
        env.set_slot_params(bootstrap_weight=1.0)  # the prior drives, the policy adds 0
        td = env.reset()
        if i:
            start = float(env._path_length(env.world.pose)[0, 0])
        for _ in range(400):
            td["agents", "action"] = torch.zeros(1, 1, 2)
            out = env.step(td)
            total[i] += float(out["next", "agents", "reward"].sum())
            td = out["next"]
            if bool(td["done"].all()):
                break
        assert bool(td["info", "all_reached"].all())  # through the gap, at the goal
    end = float(shaped._path_length(shaped.world.pose)[0, 0])
    assert end < 0.5
    assert total[1] - total[0] == pytest.approx(10.0 * (start - end), rel=1e-4)


def test_robot_collision_penalty_is_paid_once_by_the_driving_robots(quiet_env):
    """reward.robot_collision (optional, 0 in the main result) is charged on the colliding
    step only: the SPEC's own collision ends the episode without a penalty."""
    import torch

    def crash(penalty):
        env = quiet_env(
            num_envs=1, num_robots=2, gap_width=2.0, seed=0, reward={"robot_collision": penalty}
        )
        env.reset()
        env.place(0, np.array([[-3.0, 1.0, -np.pi / 2], [-3.0, -1.0, np.pi / 2]]))
        td = env.observation()
        for _ in range(40):  # drive into each other
            td["agents", "action"] = torch.tensor([[[0.75, 0.0], [0.75, 0.0]]])
            out = env.step(td)["next"]
            if bool(out["done"].all()):
                return out
            td = out
        raise AssertionError("no collision")

    plain, charged = crash(0.0), crash(500.0)
    assert bool(plain["info", "robot_collision"].all())
    diff = plain["agents", "reward"] - charged["agents", "reward"]
    assert torch.allclose(diff, torch.full_like(diff, 500.0))
    with pytest.raises(ValueError, match="reward.robot_collision"):
        quiet_env(num_envs=1, reward={"robot_collision": -1.0})


def test_raster_resolution_reaches_the_mapper():
    env = GiveWayEnv(num_envs=1, raster_resolution=0.025, seed=0)
    assert env.mapper.res == 0.025
    assert env.reset()["agents", "observation", "occupancy"].shape[-2:] == (80, 80)


def test_randomised_gap_width_widens_only_the_randomised_episodes():
    def run(seed=0, wide=(1.2, 1.6)):
        env = GiveWayEnv(
            num_envs=8,
            num_robots=2,
            seed=seed,
            randomised_gap_width=list(wide),
            randomised_fraction=0.5,
            gap_offset_spread=0.3,
        )
        widths, reported, shares = [], [], []
        for _ in range(4):
            td = env.reset()
            widths.append([s.gap_width for s in env.scenes])
            reported.append(td["info", "gap_width"][:, 0].tolist())
            shares.append(td["info", "randomisation"][:, 0].tolist())
        env.close()
        return np.array(widths), np.array(reported), np.array(shares)

    widths, reported, shares = run()
    nominal = np.isclose(widths, 0.85)
    wide = ~nominal
    # the info tells the kinds apart: the share drawn at (1), -1 for a nominal episode
    assert (shares[wide] == 1.0).all() and (shares[nominal] == -1.0).all()
    assert nominal.sum() >= 4 and wide.sum() >= 4  # about half of the 32 episodes each way
    assert ((widths[wide] >= 1.2 - 1e-9) & (widths[wide] <= 1.6 + 1e-9)).all()
    assert len(np.unique(widths[wide])) == wide.sum()  # drawn, not one fixed width
    np.testing.assert_allclose(reported, widths)  # the info says the episode's own gap
    np.testing.assert_array_equal(widths, run()[0])  # the same seed, the same gaps
    # never narrower than the slot's gap: [0.5, 0.7] below the 0.85 m gap leaves it as is
    assert np.isclose(run(wide=(0.5, 0.7))[0], 0.85).all()


def test_randomised_bootstrap_weight_mixes_the_prior_into_randomised_episodes_of_its_layout():
    """The `randomised_bootstrap_<layout>` slot parameters: the prior's weight in an episode
    drawn randomised of that layout (the larger of it and `bootstrap_weight`), nothing in a
    nominal episode or one of another layout; the critic's `prior_weight` shows the same."""
    env = GiveWayEnv(
        num_envs=8,
        num_robots=2,
        seed=3,
        layout_mix=["tunnel", "road"],
        randomised_fraction=0.5,
        prior_weight_obs=True,
    )
    env.set_slot_params(randomised_bootstrap_road=0.5)
    td = env.reset()
    randomised = td["info", "randomisation"][:, 0].numpy() >= 0
    road = td["info", "layout"][:, 0].numpy() == LAYOUTS.index("road")
    expected = np.where(randomised & road, 0.5, 0.0)
    assert (randomised & road).any() and (~(randomised & road)).any()
    assert np.allclose(td["agents", "prior_weight"][:, :, 0].numpy(), expected[:, None])
    td["agents", "action"] = torch.zeros(8, 2, 2)
    nxt = env.step(td)["next"]
    moved = (nxt["agents", "info", "velocity"][..., 0].abs() > 1e-3).any(-1).numpy()
    assert (moved == (expected > 0)).all()  # a zero policy action moves only where mixed
    env.set_slot_params(bootstrap_weight=0.8)  # the SPEC's weight, larger: everywhere
    nxt["agents", "action"] = torch.zeros(8, 2, 2)
    assert np.allclose(env.step(nxt)["next", "agents", "prior_weight"], 0.8)
    env.close()
