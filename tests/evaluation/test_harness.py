"""The one evaluation: same seed same table, the same draws for every method, trial counts,
learned checkpoints, bad input."""

import functools
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from giveway.config import EnvConfig, EvaluationConfig, NoiseConfig, PolicyConfig
from giveway.evaluation.harness import evaluate, quotas, run_trials
from giveway.policies.base import ControllerPolicy
from giveway.policies.gap_follow import GapFollow
from giveway.policies.rules import RR

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
QUIET = EnvConfig(noise=NoiseConfig(name="none", dropout=0.0), episode_seconds=20.0)


def small(**kw):
    kw.setdefault("trials", 6)
    kw.setdefault("num_envs", 3)
    kw.setdefault("progress", False)
    kw.setdefault("gaps", [1.5, 0.85])
    return EvaluationConfig(**kw)


def test_quotas_sum_to_the_trials():
    assert quotas(10, 4).tolist() == [3, 3, 2, 2]
    assert quotas(2, 4).tolist() == [1, 1, 0, 0]


def test_same_seed_same_table_other_seed_other_draws():
    a = evaluate(PolicyConfig(name="rr"), QUIET, small())
    b = evaluate(PolicyConfig(name="rr"), QUIET, small())
    c = evaluate(PolicyConfig(name="rr"), QUIET, small(seed=1))
    assert a["rows"] == b["rows"]
    assert [r["trials"] for r in a["rows"]] == [6, 6]
    ttg = lambda r: [[None if np.isnan(x) else x for x in t.ttg] for t in r["trials"][1.5]]  # noqa: E731
    assert ttg(a) == ttg(b)
    assert ttg(a) != ttg(c)  # another seed, other starts


def test_every_method_meets_the_same_starts(quiet_env):
    starts = {}
    for name in ("rr", "gap_follow"):
        env = quiet_env(num_envs=2, num_robots=2, gap_width=1.5, seed=3)
        from giveway.policies.registry import make_policy

        trials = run_trials(env, make_policy(PolicyConfig(name=name), env), 4, record=True)
        starts[name] = [(t.trajectory["pose"][0], t.trajectory["goal"][0]) for t in trials]
    for (pa, ga), (pb, gb) in zip(starts["rr"], starts["gap_follow"], strict=True):
        np.testing.assert_allclose(pa, pb)
        np.testing.assert_allclose(ga, gb)


def test_recorded_trajectory_is_consistent(quiet_env):
    env = quiet_env(num_envs=1, num_robots=2, gap_width=1.5, seed=0)
    (t,) = run_trials(env, ControllerPolicy(RR(1, 2)), 1, record=True)
    traj = t.trajectory
    n = len(traj["time"])
    assert traj["pose"].shape == (n, 2, 3) and traj["action"].shape == (n, 2, 2)
    assert traj["time"][0] == 0.0 and np.allclose(np.diff(traj["time"]), 0.1, atol=1e-5)
    if t.success:
        assert traj["reached"][-1].all()
    # action[t] is what was executed from frame t: the next measured v follows it
    moving = ~traj["reached"][1:] & ~traj["contact"][1:]
    err = np.abs(traj["action"][:-1, :, 0] - traj["velocity"][1:, :, 0])[moving]
    assert np.median(err) < 1e-3


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="eval.gaps"):
        evaluate(PolicyConfig(name="rr"), QUIET, small(gaps=[]))
    with pytest.raises(ValueError, match="eval.trials"):
        evaluate(PolicyConfig(name="rr"), QUIET, small(trials=0))
    with pytest.raises(ValueError, match="known"):
        evaluate(PolicyConfig(name="nope"), QUIET, small())
    shipped = str(Path(__file__).parents[2] / "checkpoints" / "giveway_mappo.pt")
    with pytest.raises(ValueError, match="policy.params for mappo"):
        evaluate(
            PolicyConfig(name="mappo", checkpoint=shipped, params={"alpha": 1}), QUIET, small()
        )
    with pytest.raises(ValueError, match="model.map_fusion.alpha"):
        bad = {"map_fusion": {"enabled": True, "alpha": 2.0}}
        evaluate(PolicyConfig(name="mappo", checkpoint=shipped, params=bad), QUIET, small())


def test_learned_policy_from_a_checkpoint_and_a_wrong_shape(tmp_path, quiet_env):
    import torch

    from giveway.config import ModelConfig
    from giveway.policies.learned import export_policy, load_policy
    from giveway.policies.models import make_actor
    from giveway.training.checkpoint import CheckpointError

    env = quiet_env(num_envs=2, num_robots=2, gap_width=1.5)
    actor = make_actor(ModelConfig(), env.full_action_spec, 2)
    with torch.no_grad():
        actor(env.fake_tensordict()[..., 0].clone())
    ckpt = tmp_path / "policy.pt"
    torch.save(
        {
            "format": "giveway-policy-1",
            "actor": actor.state_dict(),
            "model": {"encoder": "patch"},
            "observation": {"state": [6], "occupancy": [80, 80]},
            "env": {"raster_resolution": env.cfg.raster_resolution},
        },
        ckpt,
    )
    shipped = export_policy(ckpt, tmp_path / "again.pt", command="test")
    assert torch.load(shipped, weights_only=False)["meta"] == {"command": "test"}
    policy = load_policy(shipped, env)
    trials = run_trials(env, policy, 2)  # runs deterministic, whatever it does
    assert len(trials) == 2
    three = quiet_env(num_envs=1, num_robots=3, gap_width=1.5)  # shared params: any count
    assert load_policy(shipped, three)(three.reset())["agents", "action"].shape == (1, 3, 2)
    bad = torch.load(ckpt, weights_only=False)
    bad["observation"] = {"state": [6], "occupancy": [64, 64]}
    torch.save(bad, tmp_path / "bad.pt")
    with pytest.raises(CheckpointError, match="64, 64"):
        load_policy(tmp_path / "bad.pt", env)
    with pytest.raises(CheckpointError, match="not found"):
        load_policy(tmp_path / "missing.pt", env)


def test_a_conv_policy_saved_with_the_old_patch_width_loads(tmp_path, quiet_env):
    """Before session 46 every config carried `patch_channels: 32`, also under `conv`, which
    has no patch width; such a file loads and acts, though the field is now an error to set."""
    import torch

    from giveway.config import ModelConfig
    from giveway.policies.learned import load_policy
    from giveway.policies.models import make_actor

    env = quiet_env(num_envs=1, num_robots=2, gap_width=1.5)
    actor = make_actor(ModelConfig(encoder="conv"), env.full_action_spec, 2)
    with torch.no_grad():
        actor(env.fake_tensordict()[..., 0].clone())
    old = tmp_path / "conv.pt"
    state = {"format": "giveway-policy-1", "actor": actor.state_dict()}
    state |= {"model": {"encoder": "conv", "patch_channels": 32}}
    state |= {"env": {"raster_resolution": env.cfg.raster_resolution}}
    torch.save(state, old)
    td = env.reset()
    assert load_policy(old, env)(td)["agents", "action"].shape == (1, 2, 2)


def test_a_policy_evaluated_on_another_raster_than_its_own_says_so(tmp_path, quiet_env):
    """A policy trained at env.raster_resolution=0.025 passes 0.85 m in 100 % on its raster and
    51 % on 0.05 (results/probes/README.md, session 18): the file keeps its raster and a
    mismatch warns, naming the override; files from before the record count as 0.05."""
    import warnings

    import torch

    from giveway.config import ModelConfig
    from giveway.policies.learned import export_policy, load_policy, trained_raster
    from giveway.policies.models import make_actor

    env = quiet_env(num_envs=1, num_robots=2, gap_width=1.5, raster_resolution=0.05)
    actor = make_actor(ModelConfig(), env.full_action_spec, 2)
    with torch.no_grad():
        actor(env.fake_tensordict()[..., 0].clone())
    old = tmp_path / "old.pt"  # a policy file as every committed one: no record
    torch.save({"format": "giveway-policy-1", "actor": actor.state_dict(), "model": {}}, old)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_policy(old, env)  # 0.05 on 0.05: silent
    fine = export_policy(old, tmp_path / "fine.pt")
    state = torch.load(fine, weights_only=False)
    assert trained_raster(state) == 0.05 and state["env"] == {"raster_resolution": 0.05}
    state["env"]["raster_resolution"] = 0.025
    torch.save(state, fine)
    assert torch.load(export_policy(fine, tmp_path / "again.pt"), weights_only=False)["env"] == {
        "raster_resolution": 0.025
    }
    with pytest.warns(UserWarning, match=r"trained on env.raster_resolution=0.025.*add "):
        load_policy(fine, env)
    assert trained_raster({"format": "giveway-checkpoint-1", "config": {"env": {}}}) == 0.05


def _cli(*args, script="experiments/evaluate.py"):
    return subprocess.run(
        [sys.executable, script, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _in_process(script, *overrides):
    """`experiments/<script>.py`'s own `run` on its composed config, without the subprocess
    (one costs CI ~10 s); for steps after a test's first run through the CLI."""
    run = importlib.import_module(f"experiments.{script}").run
    with initialize_config_dir(config_dir=os.path.join(ROOT, "conf"), version_base="1.3"):
        run(compose(script, overrides=list(overrides)))


def test_cli_writes_the_json_schema_and_prints_table1(tmp_path):
    out = tmp_path / "rr.json"
    p = _cli(
        "policy=rr",
        "eval.gaps=[1.5]",
        "eval.trials=2",
        "eval.num_envs=2",
        "eval.progress=false",
        "env.episode_seconds=15",
        f"eval.out={out}",
    )
    assert p.returncode == 0, p.stderr
    assert "| rr |" in p.stdout and "*paper: rr*" in p.stdout
    res = json.loads(out.read_text())
    assert res["method"] == "rr" and res["config"]["env"]["episode_seconds"] == 15
    assert set(res["rows"][0]) >= {
        "gap",
        "trials",
        "success",
        "robot_collisions",
        "obstacle_collisions",
        "timeouts",
        "ttg_leader_mean",
        "ttg_leader_std",
        "ttg_follower_mean",
        "ttg_follower_std",
        "follower_delay_mean",
        "min_separation_mean",
    }
    assert res["config"]["env"]["noise"]["name"] == "none"


def test_cli_errors_are_one_line():
    p = _cli("policy=mappo", "policy.checkpoint=/nonexistent.pt", "eval.trials=1")
    assert p.returncode == 2 and p.stderr.strip().splitlines()[-1].startswith("error: ")
    p = _cli("policy=nope")
    assert p.returncode != 0 and "brw" in p.stderr  # Hydra lists the known policies


def test_benchmark_writes_both_tables_and_the_summary(tmp_path):
    small = ["gaps=[1.5]", "env.episode_seconds=15", "progress=false", f"out_dir={tmp_path}"]
    bench = "experiments/benchmark.py"
    p = _cli("methods=[rr,gap_follow,mappo]", "trials=2", "num_envs=2", *small,
             f"checkpoint={tmp_path}/none.pt", script=bench)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "skipping mappo" in p.stderr
    for name in ("table1", "table2"):
        res = json.loads((tmp_path / f"{name}.json").read_text())
        assert [r["method"] for r in res] == ["rr", "gap_follow"]
        assert res[0]["rows"][0]["trials"] == 2 and res[0]["trials_per_minute"] > 0
    assert (
        json.loads((tmp_path / "table2.json").read_text())[0]["config"]["env"]["noise"]["name"]
        == "noisy"
    )
    md = (tmp_path / "tables.md").read_text()
    assert "Table I" in md and "Table II" in md and "*paper: rr*" in md
    # merge: a second run of one method replaces its rows and keeps the others
    _in_process("benchmark", "methods=[rr]", "trials=3", "num_envs=3", "noisy=false",
                "merge=true", *small)  # fmt: skip
    res = json.loads((tmp_path / "table1.json").read_text())
    assert [(r["method"], r["rows"][0]["trials"]) for r in res] == [("gap_follow", 2), ("rr", 3)]
    assert "Rows: gap_follow." in (tmp_path / "tables.md").read_text()


def test_robustness_matrix_over_variations_with_merge(tmp_path):
    out = tmp_path / "rob_1.5"  # a dot in the name: the files are rob_1.5.json, .md, .png

    def at(ext):
        return tmp_path / f"rob_1.5{ext}"

    chosen = ["only=[nominal,road,offset]", "+variations.offset={gap_offset:0.3}"]
    small = ["gaps=[1.5]", "env.episode_seconds=15", "progress=false", f"out={out}", *chosen]
    script = "experiments/robustness.py"
    p = _cli("methods=[rr,gap_follow]", "trials=2", "num_envs=2", *small, script=script)
    assert p.returncode == 0, p.stderr
    res = json.loads(at(".json").read_text())
    assert [(r["variation"], r["method"]) for r in res] == [
        (v, m) for v in ("nominal", "road", "offset") for m in ("rr", "gap_follow")
    ]
    road = res[2]
    assert road["overrides"] == {"layout": "road"} and road["config"]["env"]["layout"] == "road"
    assert res[4]["config"]["env"]["gap_offset"] == 0.3 and res[0]["rows"][0]["trials"] == 2
    md = at(".md").read_text()
    assert "| road | `layout=road` |" in md and "rr @ 1.5 m" in md
    assert at(".png").stat().st_size > 10_000
    robustness = functools.partial(_in_process, "robustness")  # the rest in-process
    # merge: re-measure one method, keep the other's rows (order: variation, then method)
    one = [*small[:-2], "only=[road]"]  # one variation re-measured: the others keep their place
    robustness("methods=[gap_follow]", "trials=3", "num_envs=3", "merge=true", *one)
    res = json.loads(at(".json").read_text())
    assert [(r["variation"], r["method"], r["rows"][0]["trials"]) for r in res[:4]] == [
        ("nominal", "gap_follow", 2),  # merged rows: the registry's method order
        ("nominal", "rr", 2),
        ("road", "gap_follow", 3),
        ("road", "rr", 2),
    ]
    assert [r["variation"] for r in res[4:]] == ["offset", "offset"]  # no longer configured
    robustness("methods=[gap_follow]", "trials=3", "num_envs=3", "merge=true", *small)
    res = json.loads(at(".json").read_text())
    assert [(r["method"], r["rows"][0]["trials"]) for r in res[:2]] == [
        ("gap_follow", 3),
        ("rr", 2),
    ]
    # a misspelt field in a variation is named before anything runs
    bad = ["only=[bad]", "+variations.bad={gap_widht:1.0}"]
    with pytest.raises(ValueError, match="variations.bad") as err:
        robustness("methods=[rr]", *small[:-2], *bad)
    assert "gap_widht" in str(err.value).splitlines()[0]  # the line the CLI prints


def test_opening_clearance_is_the_tightest_in_the_trajectory(quiet_env):
    from giveway.sim.geometry import opening_clearance

    env = quiet_env(num_envs=2, num_robots=1, gap_width=0.85, seed=0)
    trials = run_trials(env, ControllerPolicy(GapFollow(2, 1)), 2, record=True)
    assert any(t.success for t in trials)  # a lone tracker passes the 0.85 m gap
    for t in trials:
        pose = t.trajectory["pose"][:, 0]
        right, left = opening_clearance(pose, -0.425, 0.425, 0.15)
        assert t.opening_clearance == pytest.approx(min(right.min(), left.min()), abs=1e-6)
        if t.success:  # a clean pass has room left, never more than the 3.5 cm a side
            assert 0.0 < t.opening_clearance <= 0.035 + 1e-6
    road = run_trials(
        quiet_env(num_envs=1, num_robots=1, layout="road", gap_width=1.0),
        ControllerPolicy(GapFollow(1, 1)),
        1,
    )
    assert road[0].opening_clearance == float("inf")  # no gap wall on the road


def test_one_robot_results_are_written(tmp_path):
    from giveway.evaluation.harness import result_json
    from giveway.evaluation.tables import write_json

    env = replace_env(num_robots=1)
    res = evaluate(PolicyConfig(name="gap_follow"), env, small(gaps=[1.5], trials=2))
    assert res["rows"][0]["min_separation_mean"] is None
    write_json(tmp_path / "one.json", result_json(res, {}))  # no inf in JSON
    assert json.loads((tmp_path / "one.json").read_text())["rows"][0]["success"] == 100.0


def replace_env(**kw):
    from giveway.config import replace

    return replace(QUIET, **kw)


def test_controller_randomness_is_its_own_stream(quiet_env):
    """BRW's waits must not reuse the numbers that drew the env's starts."""
    from giveway.policies.rules import BRW

    env = quiet_env(num_envs=1, num_robots=2, gap_width=1.5, seed=4)
    pol = ControllerPolicy(BRW(1, 2), seed=4)
    pol(env.reset())
    start_rng = np.random.default_rng([4, 0, 0])
    assert pol.controller.rngs[0].random() != start_rng.random()


def test_parallel_workers_give_the_same_trials():
    """eval.workers=2 spreads the slots over a TorchRL ParallelEnv; each worker draws as its
    slots would in one env, so the table and every trial's start are the same."""
    kw = dict(gaps=[1.5], num_envs=4, trials=6)
    one = evaluate(PolicyConfig(name="rr"), QUIET, small(workers=1, **kw), record=True)
    two = evaluate(PolicyConfig(name="rr"), QUIET, small(workers=2, **kw), record=True)
    assert one["rows"] == two["rows"]
    for a, b in zip(one["trials"][1.5], two["trials"][1.5], strict=True):
        assert (a.slot, a.index) == (b.slot, b.index)
        np.testing.assert_allclose(a.trajectory["pose"], b.trajectory["pose"])
