import csv
import json
import os
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

from giveway.cli import CONFIG_ERRORS
from giveway.curricula.episodes import Episode
from giveway.env import GiveWayEnv
from giveway.policies.learned import load_policy
from giveway.training.averaging import live_actor
from giveway.training.checkpoint import CheckpointError, load_checkpoint
from giveway.training.loop import _batch_metrics, train

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TINY = [
    "env.num_envs=4",
    "algo.frames_per_batch=64",
    "algo.total_frames=256",
    "algo.minibatch_size=64",
    "eval.every_batches=2",
    "eval.episodes=2",
    "eval.num_envs=2",
    "env.episode_seconds=3.0",
    "checkpoint_every=1",
    "progress=false",
    "algo.torch_threads=1",
]


def cfg(tmp_path, *overrides):
    with initialize_config_dir(config_dir=os.path.join(ROOT, "conf"), version_base="1.3"):
        return compose("config", overrides=[*TINY, f"run_dir={tmp_path}", *overrides])


def scalars(run_dir, name):
    with open(os.path.join(run_dir, "logs", "scalars", f"{name}.csv")) as f:
        return [(int(s), float(v)) for s, v in csv.reader(f)]


@pytest.mark.parametrize("name", ["bootstrap_gap", "gap_only", "bootstrap_only", "end_to_end"])
def test_each_curriculum_runs_end_to_end_and_writes_csv(tmp_path, name):
    run_dir = train(cfg(tmp_path, f"curriculum={name}"))
    frames = [s for s, _ in scalars(run_dir, "frames")]
    assert frames == [64, 128, 192, 256]
    for key in (
        "train/loss_objective",
        "train/loss_critic",
        "curriculum/k_mean",
        "curriculum/gap_mean",
        "time/fps",
        "eval/success",
        "time/eval_s",
    ):
        assert scalars(run_dir, key), key
    # the periodic evaluation's wall clock, logged where it ran (every 2nd batch here)
    assert [s for s, _ in scalars(run_dir, "time/eval_s")] == [
        s for s, _ in scalars(run_dir, "eval/success")
    ]
    k = scalars(run_dir, "curriculum/k_mean")[-1][1]
    gap = scalars(run_dir, "curriculum/gap_mean")[-1][1]
    assert (k > 0) == name.startswith("bootstrap")
    assert gap == (2.0 if name in ("bootstrap_gap", "gap_only") else 0.85)
    ckpt = load_checkpoint(run_dir / "checkpoint.pt")
    assert ckpt["counters"]["frames"] == 256 and ckpt["curriculum"]["name"] == name
    # 3 s episodes time out: 30 steps x 0.1 delay x 2 robots, plus collision_scale x that on
    # the steps touching a wall; logged in SPEC units, not the optimiser's scaled ones
    scale = ckpt["config"]["reward"]["collision_scale"]
    returns = [v for _, v in scalars(run_dir, "train/episode_return")]
    assert returns and all(-6.0 * (1 + scale) - 1e-3 <= r <= -6.0 + 1e-3 for r in returns)


# the paper's rule per slot, with a streak of one: the curriculum moves on every success
EVERY_SUCCESS = [
    "curriculum.scope=per_env",
    "curriculum.advance=consecutive",
    "curriculum.streak=1",
]


def test_resume_continues_counters_and_curriculum(tmp_path):
    train(cfg(tmp_path, *EVERY_SUCCESS, "algo.lr=1e-4"))
    first = load_checkpoint(tmp_path / "checkpoint.pt")
    c2 = cfg(
        tmp_path,
        *EVERY_SUCCESS,
        f"resume={tmp_path / 'checkpoint.pt'}",
        "algo.total_frames=512",
        "algo.lr=5e-5",  # a resumed run takes its step sizes from its config
        "algo.entropy_coeff=0.002",
        # the loss keeps these as buffers, so the checkpoint's would come back with its weights
        "algo.clip_epsilon=0.1",
        "algo.critic_coeff=0.5",
        "algo.gamma=0.98",
        "algo.lmbda=0.9",
    )
    train(c2)
    second = load_checkpoint(tmp_path / "checkpoint.pt")
    assert [g["lr"] for g in first["optimizer"]["param_groups"]] == [1e-4]
    assert [g["lr"] for g in second["optimizer"]["param_groups"]] == [5e-5]
    assert float(second["loss"]["entropy_coeff"]) == pytest.approx(0.002)
    assert float(first["loss"]["clip_epsilon"]) == pytest.approx(0.2)
    constants = ("clip_epsilon", "critic_coeff", "_value_estimator.gamma", "_value_estimator.lmbda")
    assert [float(second["loss"][k]) for k in constants] == pytest.approx([0.1, 0.5, 0.98, 0.9])
    assert first["counters"]["frames"] == 256 and second["counters"]["frames"] == 512
    assert second["counters"]["batches"] == 8
    k1, k2 = first["curriculum"]["bootstrap"]["k"], second["curriculum"]["bootstrap"]["k"]
    assert all(b <= a for a, b in zip(k1, k2, strict=True))  # never restarts at k0
    frames = [s for s, _ in scalars(tmp_path, "frames")]
    assert frames[-4:] == [320, 384, 448, 512]


def test_resume_auto_continues_its_own_run_and_a_new_run_cannot_overwrite_it(tmp_path):
    """`resume=auto`: a fresh run_dir starts; one holding a stopped run continues it; a
    complete one does nothing (so a multirun sweep can simply be started again). Without it,
    a run_dir that holds a run is refused rather than mixed into."""
    train(cfg(tmp_path, "resume=auto", "algo.total_frames=128"))
    assert load_checkpoint(tmp_path / "checkpoint.pt")["counters"]["frames"] == 128
    with pytest.raises(ValueError, match="add env.raster_resolution=0.025 to go on"):
        train(cfg(tmp_path, "resume=auto", "env.raster_resolution=0.05"))
    train(cfg(tmp_path, "resume=auto"))  # 128 -> 256
    assert [s for s, _ in scalars(tmp_path, "frames")] == [64, 128, 192, 256]
    before = (tmp_path / "checkpoint.pt").stat().st_mtime_ns
    train(cfg(tmp_path, "resume=auto"))  # complete: untouched
    assert (tmp_path / "checkpoint.pt").stat().st_mtime_ns == before
    assert len(json.loads((tmp_path / "run.json").read_text())) == 2
    with pytest.raises(ValueError, match="already holds a run: resume=auto"):
        train(cfg(tmp_path))
    with pytest.raises(ValueError, match="curriculum.name=bootstrap_gap, this one has gap_only"):
        train(cfg(tmp_path, "resume=auto", "curriculum=gap_only", "algo.total_frames=512"))
    with pytest.raises(ValueError, match="resume_curriculum=false"):
        train(cfg(tmp_path, "resume=auto", "resume_curriculum=false"))
    (tmp_path / "checkpoint.pt").unlink()  # as if killed before its first checkpoint
    with pytest.raises(ValueError, match="before its first checkpoint"):
        train(cfg(tmp_path, "resume=auto"))


def test_a_run_continued_on_another_raster_is_refused_and_a_fine_tune_is_told(tmp_path):
    """The default raster went 0.05 -> 0.025 in session 19: re-running an older sweep's command
    must not continue its runs on other maps than they learned from."""
    import warnings

    from giveway.training.resume import check_same_raster

    old = {"format": "giveway-checkpoint-1", "config": {"env": {}}}  # before the record: 0.05
    with pytest.raises(ValueError, match=r"0.05, this run rasterises at 0.025: add env.raster"):
        check_same_raster(cfg(tmp_path, "resume=auto"), old, "ckpt.pt")
    with pytest.warns(UserWarning, match="ckpt.pt was trained on env.raster_resolution=0.05"):
        check_same_raster(cfg(tmp_path, "resume=ckpt.pt"), old, "ckpt.pt")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_same_raster(cfg(tmp_path, "resume=auto", "env.raster_resolution=0.05"), old, "x")


def test_resume_auto_leaves_a_run_stopped_at_max_minutes(tmp_path):
    train(cfg(tmp_path, "max_minutes=0.0001"))  # stops after its first batch
    before = load_checkpoint(tmp_path / "checkpoint.pt")["counters"]
    assert before["frames"] == 64
    train(cfg(tmp_path, "resume=auto", "max_minutes=0.0001"))
    assert load_checkpoint(tmp_path / "checkpoint.pt")["counters"] == before


def test_entropy_weight_and_lr_switch_once_every_slot_is_at_the_target(tmp_path):
    # end_to_end is at the target from the first batch; bootstrap_gap is not for 4 batches
    at_target = ["algo.entropy_coeff_at_target=0.0", "algo.lr=1e-4", "algo.lr_at_target=3e-4"]
    train(cfg(tmp_path / "e2e", "curriculum=end_to_end", *at_target))
    assert [v for _, v in scalars(tmp_path / "e2e", "train/entropy_coeff")] == [0.0] * 4
    assert [v for _, v in scalars(tmp_path / "e2e", "train/lr")] == pytest.approx([3e-4] * 4)
    state = load_checkpoint(tmp_path / "e2e" / "checkpoint.pt")
    assert float(state["loss"]["entropy_coeff"]) == 0
    assert state["optimizer"]["param_groups"][0]["lr"] == pytest.approx(3e-4)
    train(cfg(tmp_path / "bg", "algo.entropy_coeff=0.003", *at_target))
    assert [v for _, v in scalars(tmp_path / "bg", "train/entropy_coeff")] == pytest.approx(
        [0.003] * 4
    )
    assert [v for _, v in scalars(tmp_path / "bg", "train/lr")] == pytest.approx([1e-4] * 4)
    with pytest.raises(ValueError, match="entropy_coeff_at_target"):
        train(cfg(tmp_path / "bad", "algo.entropy_coeff_at_target=-0.1"))
    with pytest.raises(ValueError, match="lr_at_target"):
        train(cfg(tmp_path / "bad2", "algo.lr_at_target=3e-4", "algo.lr_schedule=kl_adaptive"))


def test_the_target_rate_can_wait_env_steps_after_the_arrival_and_resumes_waiting(tmp_path):
    # end_to_end is done from its first batch (0 env-steps): the rate switches once 128 have
    # passed, i.e. for the third batch; a resume keeps the arrival, not its own start
    late = ["curriculum=end_to_end", "algo.lr=1e-4", "algo.lr_at_target=3e-4"]
    late.append("algo.lr_at_target_after=128")
    train(cfg(tmp_path, *late, "algo.total_frames=128"))
    assert load_checkpoint(tmp_path / "checkpoint.pt")["counters"]["done_frames"] == 0
    train(cfg(tmp_path, *late, "resume=auto"))
    lrs = [v for _, v in scalars(tmp_path, "train/lr")]
    assert lrs == pytest.approx([1e-4, 1e-4, 3e-4, 3e-4])
    with pytest.raises(ValueError, match="lr_at_target_after"):
        train(cfg(tmp_path / "bad", "algo.lr_at_target_after=-1"))


def test_entropy_weight_rises_while_the_training_episodes_time_out(tmp_path):
    # 1 s episodes: every slot times out inside each 16-step batch
    stall = ["env.episode_seconds=1.0", "algo.entropy_coeff_stalled=0.05"]
    train(cfg(tmp_path, *stall, "algo.stall_batches=2", "algo.stall_timeout=50"))
    timeouts = [v for _, v in scalars(tmp_path, "train/timeout")]
    assert min(timeouts) >= 50.0
    assert [v for _, v in scalars(tmp_path, "train/entropy_coeff")] == pytest.approx(
        [0.005, 0.05, 0.05, 0.05]  # the first batch alone is too few to judge
    )
    state = load_checkpoint(tmp_path / "checkpoint.pt")
    assert float(state["loss"]["entropy_coeff"]) == pytest.approx(0.05)
    assert state["counters"]["timeouts"] == timeouts[-2:]
    with pytest.raises(ValueError, match="stall_timeout"):
        train(cfg(tmp_path / "bad", "algo.stall_timeout=150"))


def test_resume_can_restart_the_curriculum_under_new_randomisation(tmp_path):
    # a policy past its gap curriculum, re-run through it on randomised layouts
    train(cfg(tmp_path, *EVERY_SUCCESS, "curriculum=end_to_end"))
    train(
        cfg(
            tmp_path,
            *EVERY_SUCCESS,
            f"resume={tmp_path / 'checkpoint.pt'}",
            "resume_curriculum=false",
            "curriculum=gap_only",
            "env.gap_offset_spread=0.5",
            "env.layout_mix=[tunnel,road]",
            "algo.total_frames=512",
        )
    )
    second = load_checkpoint(tmp_path / "checkpoint.pt")
    assert second["counters"]["frames"] == 512 and second["curriculum"]["name"] == "gap_only"
    assert second["config"]["env"]["layout_mix"] == ["tunnel", "road"]
    gaps = [g for _, g in scalars(tmp_path, "curriculum/gap_mean")]
    assert gaps[:4] == [0.85] * 4 and gaps[4] > 0.85  # restarted from curriculum.gap.start


def test_training_success_is_split_by_kind_and_layout_of_episode():
    """With `env.randomised_fraction` < 1 (or `env.layout_mix`) the log says how each kind
    (layout) of episode does, so a run learning new geometry shows whether it learns it and
    whether the nominal task holds."""

    def metrics(shares, layouts=None):
        layouts = layouts or ["tunnel"] * len(shares)
        eps = [
            Episode(i, 0, ok, ok, not ok, False, False, 10.0, 0.85, share, layout)
            for i, ((ok, share), layout) in enumerate(zip(shares, layouts, strict=True))
        ]
        n = len(eps)
        batch = TensorDict(
            {
                "next": {
                    "done": torch.ones(n, 1, dtype=torch.bool),
                    "agents": {"episode_reward": torch.zeros(n, 2, 1)},
                }
            },
            batch_size=[n],
        )
        return _batch_metrics(batch, SimpleNamespace(episodes=eps))

    # three randomised (two reached), one kept nominal (-1, a collision)
    out = metrics([(True, 1.0), (True, 0.5), (False, 1.0), (False, -1.0)])
    assert out["train/goal_success_randomised"] == pytest.approx(200 / 3)
    assert out["train/goal_success_nominal"] == 0.0
    assert out["train/robot_collision_nominal"] == 100.0
    assert out["train/success_randomised"] == pytest.approx(200 / 3)
    assert out["train/goal_success"] == 50.0
    # one kind only (every episode randomised, the default, or none known): no split
    for shares in ([(True, 1.0), (False, 1.0)], [(True, float("nan"))]):
        assert not any(k.endswith("_nominal") for k in metrics(shares))
    # `env.layout_mix`: also split by layout (the road reached once in two, the tunnel never)
    out = metrics([(True, 1.0), (False, 1.0), (False, -1.0)], ["road", "road", "tunnel"])
    assert out["train/goal_success_road"] == 50.0 and out["train/goal_success_tunnel"] == 0.0
    assert out["train/robot_collision_road"] == 50.0
    assert not any(k.endswith("_tunnel") for k in metrics([(True, 1.0)] * 2))


def test_the_periodic_evaluation_is_the_nominal_task():
    from giveway.config import EnvConfig, EvalConfig, NoiseConfig
    from giveway.training.periodic_eval import periodic_eval_env

    noisy = NoiseConfig(name="noisy", dropout=0.15, pose_std=[0.03, 0.02], latency_steps=1)
    train_env = EnvConfig(
        num_envs=64,
        gap_offset_spread=0.5,
        start_distance_spread=1.0,
        goal_distance_spread=1.0,
        heading_noise=0.25,
        start_wall_fraction=0.2,
        layout_mix=["tunnel", "road"],
        corridor_width_spread=0.5,
        wall_thickness_spread=0.2,
        randomised_gap_width=[1.0, 1.6],
        noise=noisy,
    )
    ev = periodic_eval_env(train_env, EvalConfig(gap_width=0.85, num_envs=4))
    assert ev == EnvConfig(num_envs=4, gap_width=0.85, noise=NoiseConfig(name="none", dropout=0.0))
    env = GiveWayEnv(config=ev, seed=0)  # every episode the same scene: the nominal one
    for _ in range(3):
        env.reset()
        assert {(s.layout, s.corridor_width, s.gap_offset) for s in env.scenes} == {
            ("tunnel", 4.5, 0.0)
        }
    env.close()


def test_executed_action_is_mixed_but_ppo_stores_the_policys(tmp_path):
    from giveway.env import GiveWayEnv

    env = GiveWayEnv(num_envs=1, num_robots=1, seed=0, gap_width=2.0)
    env.reset()
    env.place(0, [[-4.0, 0.0, 0.0]], goals=[[4.0, 0.0]])
    env.set_slot_params(bootstrap_weight=0.5)
    td = env.observation().set(("agents", "action"), torch.zeros(1, 1, 2))
    out = env.step(td)
    assert torch.equal(out["agents", "action"], torch.zeros(1, 1, 2))  # what PPO learns from
    v = out["next", "agents", "info", "velocity"][0, 0, 0].item()
    assert v == pytest.approx(0.5 * 0.75, abs=0.01)  # what ran: 0 + 0.5 x prior (full speed)


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["algo.minibatch_size=100000"], "algo.minibatch_size=100000 is larger than a batch"),
        (["algo.frames_per_batch=66"], "not a multiple of env.num_envs=4"),
        (["resume=/nonexistent/checkpoint.pt"], "checkpoint /nonexistent/checkpoint.pt not found"),
        (["curriculum.scope=galaxy"], "curriculum.scope"),
        (["curriculum.count_episodes=nominal"], "needs env.randomised_fraction < 1"),
        (["+algo.learning_rate=1"], "config.algo.learning_rate"),
        (["algo.lr_schedule=cosine"], "algo.lr_schedule: unknown schedule 'cosine'"),
        (["algo.lr_schedule=kl_adaptive", "algo.lr_min=1e-2"], "kl_adaptive needs"),
        (["eval.every_batches=0"], "eval.every_batches=0: must be >= 1"),
        (["algo.actor_ema=1.0"], "algo.actor_ema=1.0: a decay in (0, 1)"),
        (["algo.aux_gap_coeff=-1"], "algo.aux_gap_coeff=-1.0: must be >= 0"),
        (["eval.live=true"], "eval.live=true compares the live actor"),
        (["curriculum.gap.fine_step=0"], "curriculum.gap.coarse_step and .fine_step must be > 0"),
        (["env=road", "env.gap_offset=0.9"], "curriculum.gap visits 2.0 m, which does not fit"),
    ],
)
def test_bad_configs_are_refused_with_a_clear_first_line(tmp_path, overrides, message):
    # in-process (a subprocess each took 12 s of CI): the errors the CLI turns into one line
    with pytest.raises(CONFIG_ERRORS) as err:
        train(cfg(tmp_path, *overrides))
    assert message in str(err.value).splitlines()[0]


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["algo.frames_per_batch=66"], "not a multiple of env.num_envs=4"),
        (["resume=/nonexistent/checkpoint.pt"], "checkpoint /nonexistent/checkpoint.pt not found"),
    ],
)
def test_the_cli_prints_a_bad_config_as_one_error_line(tmp_path, overrides, message):
    r = subprocess.run(
        [sys.executable, "experiments/train.py", *TINY, f"run_dir={tmp_path}", *overrides],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2, r.stderr[-2000:]
    errors = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and message in errors[0], r.stderr[-2000:]
    assert "Traceback" not in r.stderr


def test_unknown_curriculum_lists_the_known_ones(tmp_path):
    r = subprocess.run(
        [sys.executable, "experiments/train.py", "curriculum=magic", f"run_dir={tmp_path}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode != 0 and "bootstrap_gap" in r.stderr and "Traceback" not in r.stderr


def test_incompatible_checkpoint_is_refused(tmp_path):
    train(cfg(tmp_path / "a"))
    with pytest.raises(CheckpointError, match="does not fit this config"):
        train(
            cfg(
                tmp_path / "b",
                f"resume={tmp_path / 'a' / 'checkpoint.pt'}",
                "model.map_features=32",
            )
        )


def test_a_checkpoint_of_another_curriculum_or_slot_count_is_refused_by_name(tmp_path):
    train(cfg(tmp_path / "a", "curriculum=bootstrap_only"))
    resume = f"resume={tmp_path / 'a' / 'checkpoint.pt'}"
    with pytest.raises(CheckpointError, match="its curriculum is 'bootstrap_only'"):
        train(cfg(tmp_path / "b", resume, "curriculum=bootstrap_gap"))
    with pytest.raises(CheckpointError, match="env.num_envs differs"):
        train(cfg(tmp_path / "c", resume, "curriculum=bootstrap_only", "env.num_envs=8"))
    # the weights alone carry over to another curriculum
    train(cfg(tmp_path / "d", resume, "curriculum=bootstrap_gap", "resume_curriculum=false"))


def test_sigkill_then_resume_loses_at_most_one_interval(tmp_path):
    run = [
        sys.executable,
        "experiments/train.py",
        *TINY,
        f"run_dir={tmp_path}",
        "algo.total_frames=100000",
    ]
    proc = subprocess.Popen(run, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = tmp_path / "checkpoint.pt"
    deadline = time.time() + 90
    while time.time() < deadline:
        if ckpt.exists() and load_checkpoint(ckpt)["counters"]["batches"] >= 3:
            break
        time.sleep(0.2)
    logged = max(s for s, _ in scalars(tmp_path, "frames"))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    saved = load_checkpoint(ckpt)  # never a torn file: written atomically
    assert logged - saved["counters"]["frames"] <= 2 * 64  # at most one interval (+ in flight)
    r = subprocess.run(
        [
            *run[:-1],
            "algo.total_frames=" + str(saved["counters"]["frames"] + 128),
            f"resume={ckpt}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    after = load_checkpoint(ckpt)
    assert after["counters"]["frames"] == saved["counters"]["frames"] + 128
    assert after["curriculum"]["total_episodes"] >= saved["curriculum"]["total_episodes"]


def test_sigterm_finishes_the_batch_then_checkpoints(tmp_path):
    run = [sys.executable, "experiments/train.py", *TINY, f"run_dir={tmp_path}"]
    proc = subprocess.Popen(
        [*run, "algo.total_frames=100000", "checkpoint_every=1000"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # like a job started in the background
    )
    frames = tmp_path / "logs" / "scalars" / "frames.csv"
    deadline = time.time() + 90
    while time.time() < deadline and not (frames.exists() and len(frames.read_text()) > 30):
        time.sleep(0.2)
    assert frames.exists(), "the run logged no batch within 90 s"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 130  # stopped, not finished
    saved = load_checkpoint(tmp_path / "checkpoint.pt")  # only the stop wrote one
    # the batch in progress was finished and counted: the checkpoint is the last logged batch
    assert saved["counters"]["frames"] == max(s for s, _ in scalars(tmp_path, "frames"))


def test_wandb_logger_offline(tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_SILENT", "true")
    run_dir = train(cfg(tmp_path, "logger=wandb", "algo.total_frames=128"))
    runs = list((run_dir / "wandb").glob("offline-run-*"))
    assert runs and any(p.suffix == ".wandb" for p in runs[0].iterdir())


def test_multirun_sweep_through_the_local_launcher(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "experiments/train.py",
            "-m",
            *TINY,
            "algo.total_frames=128",
            "curriculum=end_to_end,gap_only",
            "seed=0,1",
            "hydra/launcher=local",
            "hydra.launcher.n_jobs=1",
            f"run_dir={tmp_path}/" + "${curriculum.name}/s${seed}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    for name in ("end_to_end", "gap_only"):
        for seed in (0, 1):
            assert (tmp_path / name / f"s{seed}" / "checkpoint.pt").exists()


def test_multi_process_collector_feeds_every_workers_slots(tmp_path):
    run_dir = train(cfg(tmp_path, "algo.collector=multi_sync", "algo.workers=2", *EVERY_SUCCESS))
    state = load_checkpoint(run_dir / "checkpoint.pt")
    assert state["counters"]["frames"] == 256 and state["curriculum"]["units"] == 8
    assert [s for s, _ in scalars(run_dir, "frames")] == [128, 256]


def test_resumed_workers_draw_fresh_streams_not_a_replay():
    from giveway.config import TrainConfig
    from giveway.training.envs import worker_seed

    c = TrainConfig(seed=3)
    assert worker_seed(c, 0) == 3
    assert worker_seed(c, 40) == worker_seed(c, 40) != worker_seed(c, 41) != 3


def test_user_hooks_are_called_logged_and_checkpointed(tmp_path):
    from giveway.curricula import Hook

    class Counting(Hook):
        def __init__(self):
            self.batches = self.evals = self.ended = 0

        def on_batch_collected(self, batch):
            self.batches += 1

        def on_evaluation_end(self, metrics):
            self.evals += 1
            assert "eval/success" in metrics

        def on_train_end(self):
            self.ended += 1

        def state_dict(self):
            return {"batches": self.batches}

        def log(self):
            return {"custom/batches": float(self.batches)}

    hook = Counting()
    run_dir = train(cfg(tmp_path), hooks=[hook])
    assert (hook.batches, hook.evals, hook.ended) == (4, 2, 1)
    assert scalars(run_dir, "custom/batches")[-1] == (256, 4.0)
    assert load_checkpoint(run_dir / "checkpoint.pt")["hooks"] == [{"batches": 4}]


def test_a_crash_inside_a_batch_keeps_the_last_whole_checkpoint(tmp_path):
    from giveway.curricula import Hook

    class Crash(Hook):
        batches = 0

        def on_batch_collected(self, batch):
            self.batches += 1
            if self.batches == 3:  # the curriculum has counted this batch; the counters not
                raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        train(cfg(tmp_path), hooks=[Crash()])
    whole = load_checkpoint(tmp_path / "checkpoint.pt")
    assert whole["counters"]["batches"] == 2
    assert (tmp_path / "crash.pt").is_file()
    resumed = train(cfg(tmp_path, "resume=auto"))
    assert load_checkpoint(resumed / "checkpoint.pt")["counters"]["frames"] == 256


def test_non_finite_weights_never_overwrite_the_checkpoint(tmp_path):
    from types import SimpleNamespace

    from giveway.training.loop import _final_checkpoint

    saved = []
    weights = torch.nn.Linear(2, 2)
    learner = SimpleNamespace(loss=weights)
    _final_checkpoint(lambda path=None: saved.append(path), learner, True, tmp_path, {"batches": 1})
    assert saved == [None]  # the default path: checkpoint.pt
    with torch.no_grad():
        weights.weight[0, 0] = float("nan")
    _final_checkpoint(lambda path=None: saved.append(path), learner, True, tmp_path, {"batches": 2})
    assert saved[-1] == tmp_path / "crash.pt"


def test_every_periodic_evaluation_draws_the_same_episodes(tmp_path, monkeypatch):
    import giveway.training.periodic_eval as periodic

    states, run = [], periodic.run_episodes

    def recording(env, policy, episodes):
        states.append(repr([g.bit_generator.state for g in env._episode_rng]))
        return run(env, policy, episodes)

    monkeypatch.setattr(periodic, "run_episodes", recording)
    train(cfg(tmp_path, "eval.every_batches=1"))
    assert len(states) == 4 and len(set(states)) == 1


def test_training_env_scales_rewards_but_logs_spec_units():
    from giveway.config import TrainConfig
    from giveway.env import make_slot_params
    from giveway.training.envs import make_env

    c = TrainConfig()
    env = make_env(c, make_slot_params(c.env.num_envs, c.env), 0)
    td = env.rand_step(env.reset())
    assert torch.allclose(td["next", "agents", "reward"], torch.tensor(-0.1 * 0.001), atol=4e-5)
    assert torch.allclose(td["next", "agents", "episode_reward"], torch.tensor(-0.1), atol=0.04)


def test_team_reward_gives_each_robot_the_mean_but_logs_stay_per_robot():
    from tensordict import TensorDict

    from giveway.config import TrainConfig, replace
    from giveway.env import make_slot_params
    from giveway.training.envs import make_env

    c = TrainConfig()
    c.algo = replace(c.algo, team_reward=True)
    env = make_env(c, make_slot_params(c.env.num_envs, c.env), 0)
    # one robot on the goal step (+1000), the other scraping a wall (-0.1 - 0.03)
    reward = torch.tensor([[1000.0], [-0.13]]).expand(c.env.num_envs, 2, 1)
    td = TensorDict({("agents", "reward"): reward.clone()}, batch_size=[c.env.num_envs])
    out = env.transform[-1](td)
    assert torch.allclose(out["agents", "reward"], torch.tensor((1000.0 - 0.13) / 2))
    assert [type(t).__name__ for t in env.transform][:2] == ["RewardSum", "RewardScaling"]


def test_critic_can_read_the_bootstrap_weight(tmp_path):
    """model.critic_prior_weight: the env outputs ("agents", "prior_weight") = k/k0 and the
    critic reads it; the actor does not (its inputs stay the robot's own observation)."""
    from giveway.env import GiveWayEnv
    from giveway.training.mappo import make_learner

    run_dir = train(cfg(tmp_path, "model.critic_prior_weight=true"))
    state = load_checkpoint(run_dir / "checkpoint.pt")
    assert state["config"]["env"]["prior_weight_obs"] is True
    env = GiveWayEnv(num_envs=2, seed=0, prior_weight_obs=True)
    env.set_slot_params(bootstrap_weight=0.5)
    td = env.reset()
    assert torch.all(td["agents", "prior_weight"] == 0.5)
    from giveway.config import AlgoConfig, ModelConfig

    learner = make_learner(ModelConfig(critic_prior_weight=True), AlgoConfig(), env)
    assert ("agents", "prior_weight") not in learner.actor.in_keys
    a = learner.critic(td.clone())["agents", "state_value"]
    td["agents", "prior_weight"] = torch.zeros_like(td["agents", "prior_weight"])
    b = learner.critic(td)["agents", "state_value"]
    assert not torch.allclose(a, b)  # the weight reaches the value
    env.close()


def _two_trials(policy_file):
    """Two evaluation trials of a policy file at 1.5 m, through the one evaluation."""
    from giveway.config import EnvConfig, EvaluationConfig, PolicyConfig
    from giveway.evaluation.harness import evaluate

    return evaluate(
        PolicyConfig(name="mappo", checkpoint=str(policy_file)),
        EnvConfig(episode_seconds=3.0),
        EvaluationConfig(gaps=[1.5], trials=2, num_envs=2, progress=False),
    )


def test_map_history_trains_on_stacked_maps_and_evaluates_with_its_own_window(tmp_path):
    """model.map_history=3: the collected batch holds [.., R, 3, 80, 80] maps (CatFrames),
    the periodic evaluation runs, and the shipped actor keeps its own window on a plain env."""
    from giveway.curricula import Hook
    from giveway.policies.history import WindowedPolicy
    from giveway.policies.learned import export_policy

    seen = []

    class Shapes(Hook):
        def on_batch_collected(self, batch):
            seen.append(tuple(batch["agents", "observation", "occupancy"].shape[-3:]))

    run_dir = train(cfg(tmp_path, "model.map_history=3"), hooks=[Shapes()])
    assert seen and set(seen) == {(3, 80, 80)}
    assert scalars(run_dir, "eval/success")
    export_policy(run_dir / "checkpoint.pt", tmp_path / "p.pt")
    env = GiveWayEnv(num_envs=2, num_robots=2, privileged_info=True)
    assert isinstance(load_policy(tmp_path / "p.pt", env), WindowedPolicy)
    env.close()
    assert _two_trials(tmp_path / "p.pt")["rows"][0]["trials"] == 2


def test_map_fusion_trains_on_fused_maps_and_ships_with_its_filter(tmp_path):
    """model.map_fusion.enabled=true on the noisy profile: the training env fuses the maps
    (binary, as the env's), both periodic evaluations run (nominal and `eval.noisy`), and the
    shipped actor carries its filter into evaluation; a policy trained without one can be
    run with one."""
    from giveway.config import (
        NoiseConfig,
        TrainConfig,
        structured,
    )
    from giveway.curricula import Hook
    from giveway.env import make_slot_params
    from giveway.policies.learned import export_policy
    from giveway.policies.map_fusion import FusedPolicy, MapFusionTransform
    from giveway.training.envs import make_env

    c = structured(TrainConfig, cfg(tmp_path, "model.map_fusion.enabled=true"), "config")
    env = make_env(c, make_slot_params(c.env.num_envs, c.env), 0)
    assert any(isinstance(t, MapFusionTransform) for t in env.transform)
    env.close()
    seen = []

    class Maps(Hook):
        def on_batch_collected(self, batch):
            seen.append(batch["agents", "observation", "occupancy"])

    run_dir = train(
        cfg(tmp_path, "model.map_fusion.enabled=true", "env/noise=noisy", "eval.noisy=true"),
        hooks=[Maps()],
    )
    assert seen and all(m.dtype == torch.uint8 and m.max() <= 1 for m in seen)
    assert scalars(run_dir, "eval/success") and scalars(run_dir, "eval_noisy/success")
    export_policy(run_dir / "checkpoint.pt", tmp_path / "p.pt")
    env = GiveWayEnv(num_envs=2, num_robots=2, noise=NoiseConfig(latency_steps=1))
    fused = load_policy(tmp_path / "p.pt", env)
    assert isinstance(fused, FusedPolicy) and fused.fusion.latency == 1
    env.close()
    assert _two_trials(tmp_path / "p.pt")["rows"][0]["trials"] == 2
    plain = train(cfg(tmp_path / "plain"))
    export_policy(plain / "checkpoint.pt", tmp_path / "q.pt")
    env = GiveWayEnv(num_envs=2, num_robots=2)
    assert not isinstance(load_policy(tmp_path / "q.pt", env), FusedPolicy)
    assert isinstance(load_policy(tmp_path / "q.pt", env, {"enabled": True}), FusedPolicy)
    env.close()


def test_a_run_records_its_command_and_ships_as_policy_csv_and_record(tmp_path):
    run = tmp_path / "run"
    train(cfg(run), command="python experiments/train.py tiny")
    prov = json.loads((run / "run.json").read_text())
    assert prov[0]["command"] == "python experiments/train.py tiny"
    assert prov[0]["commit"] is None or len(prov[0]["commit"]) >= 40
    # continued in a new dir: shipped as one run (the chain's logs, the last checkpoint)
    later = tmp_path / "later"
    resumed = cfg(later, f"resume={run / 'checkpoint.pt'}", "algo.total_frames=512")
    train(resumed, command="python experiments/train.py tiny resumed")

    out = tmp_path / "ship"
    done = subprocess.run(
        [
            sys.executable,
            os.path.join(ROOT, "experiments", "ship.py"),
            str(run),
            str(later),
            "--policy",
            str(out / "p.pt"),
            "--results",
            str(out),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    record = json.loads((out / "bootstrap_gap.json").read_text())
    assert record["frames"] == 512 and record["target_reached"] is False
    commands = [r["command"] for r in record["provenance"]]
    assert commands == [
        "python experiments/train.py tiny",
        "python experiments/train.py tiny resumed",
    ]
    assert record["chain"] == [str(run), str(later)]
    lines = (out / "bootstrap_gap.csv").read_text().splitlines()
    assert lines[0].startswith("frames,") and "curriculum/k_mean" in lines[0]
    assert [int(row.split(",")[0]) for row in lines[1:]] == list(range(64, 513, 64))
    env = GiveWayEnv(num_envs=2, num_robots=2)
    actor = load_policy(out / "p.pt", env)  # the shipped file is what policy=mappo reads
    assert actor(env.reset())["agents", "action"].shape == (2, 2, 2)
    env.close()
    # the best periodic evaluation's policy instead of the last one
    best = load_checkpoint(later / "best.pt")
    argv = [str(run), str(later), "--checkpoint", "best.pt", "--results", str(out / "b")]
    done = subprocess.run(
        [sys.executable, os.path.join(ROOT, "experiments", "ship.py"), *argv]
        + ["--policy", str(out / "b.pt")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    record = json.loads((out / "b" / "bootstrap_gap.json").read_text())
    assert record["checkpoint"] == "best.pt" and record["frames"] == best["counters"]["frames"]
    assert record["best_eval"] == best["counters"]["best_eval"]
    assert (
        torch.load(out / "b.pt", weights_only=False)["meta"]["frames"] == best["counters"]["frames"]
    )


def test_shipping_a_run_without_checkpoint_is_one_error_line(tmp_path):
    done = subprocess.run(
        [sys.executable, os.path.join(ROOT, "experiments", "ship.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    last = done.stderr.strip().splitlines()[-1]  # (pybullet prints its build line first)
    assert done.returncode == 2 and last.startswith("error:") and "not found" in last


def test_kl_adaptive_lr_shrinks_on_large_kl_grows_on_small_within_bounds(tmp_path):
    from giveway.config import TrainConfig, structured
    from giveway.training.mappo import adapt_lr

    c = structured(TrainConfig, cfg(tmp_path, "algo.lr_schedule=kl_adaptive"), "config")
    opt = torch.optim.SGD([torch.nn.Parameter(torch.zeros(1))], lr=1e-4)
    adapt_lr(opt, kl=0.05, algo=c.algo)  # > 2 x desired 0.01
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-4 / 1.5)
    adapt_lr(opt, kl=0.01, algo=c.algo)  # within [desired / 2, 2 x desired]: unchanged
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-4 / 1.5)
    for _ in range(40):
        adapt_lr(opt, kl=0.0, algo=c.algo)
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-3)  # lr_max
    for _ in range(40):
        adapt_lr(opt, kl=1.0, algo=c.algo)
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-5)  # lr_min
    run = train(cfg(tmp_path, "algo.lr_schedule=kl_adaptive"))
    lrs = [v for _, v in scalars(run, "train/lr")]
    assert len(lrs) == 4 and all(1e-5 <= v <= 1e-3 for v in lrs)


def test_milestones_keep_a_resumable_checkpoint_per_curriculum_step(tmp_path):
    # one robot, short episodes the prior finishes, the rule fires on every success
    short = [
        "env.num_robots=1",
        "env.start_distance=1.5",
        "env.goal_distance=1.2",
        "env.episode_seconds=8.0",
        # the SPEC's collision weight: the training default's large contact penalty moves
        # the untrained policy off the prior's course within these few updates
        "reward.collision_scale=0.3",
    ]
    rule = ["curriculum.scope=global", "curriculum.advance=consecutive", "curriculum.streak=1"]
    run_dir = train(cfg(tmp_path, *rule, *short, "algo.total_frames=1024"))
    kept = sorted((run_dir / "milestones").glob("*.pt"))
    assert kept, "no curriculum step in the run"
    for path in kept:
        state = load_checkpoint(path)
        k = max(state["curriculum"]["bootstrap"]["k"])  # the slowest slot's, as named
        assert path.name.startswith(f"k{k:.2f}_gap2.00") and k < 400.0
    off = train(cfg(tmp_path / "off", *rule, *short, "keep_milestones=false"))
    assert not (off / "milestones").exists()


def test_best_checkpoint_follows_the_periodic_evaluation(tmp_path):
    # the prior finishes these short one-robot episodes, so evaluations differ from 0 %
    short = [
        "env.num_robots=1",
        "env.start_distance=1.5",
        "env.goal_distance=1.2",
        "env.episode_seconds=8.0",
        "eval.gap_width=2.0",
        "eval.every_batches=1",
    ]
    run_dir = train(cfg(tmp_path, *short))
    evals = [v for _, v in scalars(run_dir, "eval/success")]
    best = load_checkpoint(run_dir / "best.pt")
    assert best["counters"]["best_eval"] == max(evals)
    # the last evaluation that matched the best is the one kept (ties: the later policy)
    last_best = max(i for i, v in enumerate(evals) if v == max(evals))
    assert best["counters"]["batches"] == last_best + 1
    # continued in another run_dir: that run keeps its own best.pt from its first evaluation
    more = train(
        cfg(
            tmp_path / "more",
            *short,
            f"resume={run_dir / 'checkpoint.pt'}",
            "algo.total_frames=384",
        )
    )
    assert (more / "best.pt").is_file()
    off = train(cfg(tmp_path / "off", *short, "keep_best=false"))
    assert not (off / "best.pt").exists()


def test_a_one_map_run_resumes_with_a_map_history_and_not_back(tmp_path):
    """`resume=<one-map checkpoint> model.map_history=3` widens the networks and trains on;
    a history run cannot be continued with fewer maps."""
    one = train(cfg(tmp_path / "one"))
    more = cfg(
        tmp_path / "three",
        f"resume={one / 'checkpoint.pt'}",
        "model.map_history=3",
        "algo.total_frames=512",
    )
    three = train(more)
    ck = load_checkpoint(three / "checkpoint.pt")
    assert ck["config"]["model"]["map_history"] == 3 and ck["counters"]["frames"] == 512
    back = cfg(tmp_path / "back", f"resume={three / 'checkpoint.pt'}", "algo.total_frames=768")
    with pytest.raises(CheckpointError, match="only 1 -> N"):
        train(back)


def test_the_actor_average_is_evaluated_saved_and_resumed(tmp_path):
    """`algo.actor_ema`: the checkpoint's (and best.pt's) actor is the average, the loss keeps
    training the live one, `eval.live` logs both, and a resume continues the average."""
    plain = load_checkpoint(train(cfg(tmp_path / "plain")) / "checkpoint.pt")
    live = live_actor(plain)
    assert plain["actor_ema"] is None
    assert live.keys() == plain["actor"].keys()
    assert all(torch.equal(plain["actor"][k], live[k]) for k in live)  # one set of weights

    run_dir = train(cfg(tmp_path / "ema", "algo.actor_ema=0.5", "eval.live=true"))
    assert len(scalars(run_dir, "eval/success")) == len(scalars(run_dir, "eval_live/success")) == 2
    ckpt = load_checkpoint(run_dir / "checkpoint.pt")
    assert int(ckpt["actor_ema"]["n_averaged"]) == 4  # one update a batch
    mine = {k.removeprefix("module."): v for k, v in ckpt["actor_ema"].items() if k != "n_averaged"}
    assert all(torch.equal(ckpt["actor"][k], mine[k]) for k in ckpt["actor"])
    live = live_actor(ckpt)
    assert any(not torch.equal(ckpt["actor"][k], live[k]) for k in live)  # the average lags
    best = load_checkpoint(run_dir / "best.pt")
    assert best["actor_ema"] is not None
    env = GiveWayEnv(num_envs=1, gap_width=0.85)
    load_policy(run_dir / "checkpoint.pt", env)  # what evaluation and ship read
    env.close()

    more = train(
        cfg(
            tmp_path / "more",
            "algo.actor_ema=0.5",
            f"resume={run_dir / 'checkpoint.pt'}",
            "algo.total_frames=384",
        )
    )
    assert int(load_checkpoint(more / "checkpoint.pt")["actor_ema"]["n_averaged"]) == 6

    # the live actor as a policy file of its own, to evaluate the two on the same trials
    def live_actor_cli(src, dst):
        cmd = [sys.executable, "experiments/live_actor.py", str(src), str(dst)]
        return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)

    r = live_actor_cli(run_dir / "best.pt", tmp_path / "l.pt")
    assert r.returncode == 0, r.stderr[-2000:]
    copy = load_checkpoint(tmp_path / "l.pt")
    assert all(torch.equal(copy["actor"][k], v) for k, v in live_actor(best).items())
    again = live_actor_cli(tmp_path / "l.pt", tmp_path / "m.pt")
    assert again.returncode == 2 and "has no actor average" in again.stderr
