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
