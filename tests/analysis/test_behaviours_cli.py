"""The scenarios from Hydra: plots, GIFs, printed behaviours, the gallery page, bad input."""

import os
import subprocess
import sys

import pytest
from omegaconf import OmegaConf

from giveway.config import ScenarioConfig, ScriptConfig, structured
from giveway.evaluation.scenarios import check_scenario

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(*args):
    return subprocess.run(
        [sys.executable, "experiments/behaviours.py", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_scenario_runs_from_hydra_and_writes_plot_gif_and_gallery(tmp_path):
    p = run("policy=rr", "scenario=all", "env.episode_seconds=12", f"out_dir={tmp_path}")
    assert p.returncode == 0, p.stderr
    for name in "ABCD":
        assert (tmp_path / f"rr_{name}.png").stat().st_size > 10_000
        assert (tmp_path / f"rr_{name}.gif").exists()
        assert f"scenario {name} (" in p.stdout
    assert "give_way" in p.stdout  # RR's right-hand rule makes one robot yield
    index = (tmp_path / "index.md").read_text()
    assert "rr_A.png" in index and "the paper saw" in index


def test_every_scenario_config_is_valid():
    for name in "ABCD":
        sc = structured(ScenarioConfig, OmegaConf.load(f"{ROOT}/conf/scenario/{name}.yaml"), "s")
        check_scenario(sc, 2)
        assert sc.expect


@pytest.mark.parametrize(
    "step, message",
    [
        (ScriptConfig(action="dance", start=0, end=1), "action"),
        (ScriptConfig(robot="7", start=0, end=1), "robot"),
        (ScriptConfig(start=2, end=1), "start < end"),
    ],
)
def test_bad_scripts_are_refused(step, message):
    with pytest.raises(ValueError, match=message):
        check_scenario(ScenarioConfig(script=[step]), 2)


def test_fixed_start_crossing_goals_and_scripted_window(quiet_env):
    import numpy as np

    from giveway.config import PolicyConfig
    from giveway.evaluation.harness import run_trials
    from giveway.evaluation.scenarios import ScriptedOverride, start_layout
    from giveway.policies.registry import make_policy

    env = quiet_env(num_envs=1, num_robots=2, gap_width=1.5, seed=0)
    sc = ScenarioConfig(
        separation=1.2, script=[ScriptConfig(robot="leader", start=1.0, end=2.0, action="reverse")]
    )
    poses, goals = start_layout(sc, env)
    np.testing.assert_allclose(poses[:, 1], [0.6, -0.6])  # robot 0 on the left
    assert goals[0, 1] < 0 < goals[1, 1]  # crossing
    pol = ScriptedOverride(make_policy(PolicyConfig(name="rr"), env), sc, 1)
    (t,) = run_trials(env, pol, 1, record=True, setup=lambda w, s: w.place(s, poses, goals))
    traj = t.trajectory
    np.testing.assert_allclose(traj["pose"][0, :, :2], poses[:, :2], atol=1e-5)
    np.testing.assert_allclose(traj["goal"][0], goals, atol=1e-5)
    window = (traj["time"] >= 1.0 - 1e-6) & (traj["time"] < 2.0 - 1e-6)
    x_at_1s = traj["pose"][int(round(10)), :, 0]
    leader = int(np.argmax(x_at_1s))
    assert np.allclose(traj["action"][window, leader], [-0.5, 0.0])
    assert not np.allclose(traj["action"][~window, leader][:5], [-0.5, 0.0])


def test_crossing_goals_keep_off_the_road_edges_as_drawn_goals_do(quiet_env):
    from giveway.evaluation.scenarios import start_layout
    from giveway.sim.episode import GOAL_WALL_MARGIN

    env = quiet_env(num_envs=1, num_robots=2, gap_width=0.85, layout="road", gap_offset=0.3)
    _, goals = start_layout(ScenarioConfig(separation=1.2), env)
    assert abs(goals[:, 1]).max() == pytest.approx(1.5 - GOAL_WALL_MARGIN)
    assert goals[0, 1] < goals[1, 1]  # still crossing


def test_start_that_does_not_fit_is_refused(quiet_env):
    from giveway.evaluation.scenarios import start_layout

    env = quiet_env(num_envs=1, num_robots=2, gap_width=1.5, seed=0)
    with pytest.raises(ValueError, match="does not fit"):
        start_layout(ScenarioConfig(separation=4.0), env)
    with pytest.raises(ValueError, match="speed"):
        check_scenario(ScenarioConfig(script=[ScriptConfig(start=0, end=1, speed=2.0)]), 2)
