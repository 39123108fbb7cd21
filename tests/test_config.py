import os

import pytest
from hydra import compose, initialize_config_dir

from giveway.env import GiveWayEnv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONF = os.path.join(ROOT, "conf")


def cfg(*overrides):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("config", overrides=list(overrides))


def test_defaults_are_the_spec():
    c = cfg()
    assert c.env.layout == "tunnel" and c.env.tunnel_width == 4.5 and c.env.gap_width == 0.85
    assert c.env.noise.name == "train" and c.env.noise.dropout == 0.05
    assert c.reward.delay == 1.0 and c.reward.goal == 1000
    # training's collision weight is the SPEC's allowed deviation (README); the evaluation's
    # returns keep the SPEC's 0.3
    assert c.reward.collision_scale == 300.0
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        assert compose("evaluate").reward.collision_scale == 0.3
    env = GiveWayEnv.from_config(c.env, c.reward, num_envs=2)
    assert env.cfg.noise.dropout == 0.05 and env.reward_cfg.goal == 1000.0
    env.close()


def test_groups_and_field_overrides_compose():
    c = cfg(
        "env=road",
        "env/noise=noisy",
        "env.gap_width=1.0",
        "env.noise.dropout=0.2",
        "env.heading_noise=0.3",
    )
    env = GiveWayEnv.from_config(c.env, c.reward, num_envs=2)
    env.reset()
    assert env.scenes[0].layout == "road" and env.scenes[0].gap_width == 1.0
    assert env.cfg.noise.dropout == 0.2 and env.cfg.noise.latency_steps == 1
    assert env.cfg.noise.pose_std == [0.03, 0.02] and env.cfg.heading_noise == 0.3
    env.close()


def test_misspelt_or_ill_typed_fields_fail_at_start_up():
    with pytest.raises(ValueError, match=r"env\.gap_widht"):
        GiveWayEnv.from_config(cfg("+env.gap_widht=1.0").env)
    with pytest.raises(ValueError, match=r"env\.noise\.dropout"):
        GiveWayEnv.from_config(cfg("env.noise.dropout=lots").env)


def test_launchers_compose_for_local_and_slurm_sweeps():
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        local = compose("config", overrides=["hydra/launcher=local"], return_hydra_config=True)
        slurm = compose("config", overrides=["hydra/launcher=slurm"], return_hydra_config=True)
    assert "joblib" in local.hydra.launcher._target_.lower() and local.hydra.launcher.n_jobs == 2
    assert "SlurmLauncher" in slurm.hydra.launcher._target_
    assert slurm.hydra.launcher.cpus_per_task == 2
    assert local.hydra.job.chdir is False


def test_train_config_schema_accepts_every_curriculum_preset():
    from giveway.config import TrainConfig, structured

    for name in ("bootstrap_gap", "gap_only", "bootstrap_only", "end_to_end"):
        c = structured(TrainConfig, cfg(f"curriculum={name}"), "config")
        assert c.curriculum.name == name and c.run_dir == f"runs/{name}/seed0"
    c = structured(TrainConfig, cfg("curriculum=bootstrap_only"), "config")
    assert c.curriculum.bootstrap.enabled and not c.curriculum.gap.enabled
