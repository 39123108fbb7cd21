"""The training loop, top to bottom: collect a batch, let the hooks (curricula) read it,
compute GAE, run PPO epochs over minibatches, log, evaluate, checkpoint.

`train(cfg)` is what `experiments/train.py` calls with the composed Hydra config.
"""

from __future__ import annotations

import json
import random
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf
from torchrl._utils import logger as torchrl_logger
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import Compose, RewardScaling, RewardSum, TransformedEnv, UnaryTransform
from torchrl.record.loggers import Logger, get_logger
from tqdm import tqdm

from giveway.config import (
    TARGET_SUCCESS,
    EnvConfig,
    EvalConfig,
    NoiseConfig,
    TrainConfig,
    replace,
    structured,
)
from giveway.curricula import Curriculum, Hook, Slots, gap_schedule, make_curriculum
from giveway.env import GiveWayEnv, make_slot_params
from giveway.evaluation.rollouts import run_episodes
from giveway.policies.history import map_history_transform, widen_history
from giveway.policies.learned import evaluated_actor
from giveway.policies.map_fusion import MapFusionTransform, check_fusion, make_fusion
from giveway.training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from giveway.training.mappo import Learner, make_learner
from giveway.training.provenance import provenance

LR_SCHEDULES = ("constant", "kl_adaptive")
_STOP = threading.Event()  # set by `request_stop` (e.g. from a signal handler)


def _stage(metrics: dict[str, float]) -> tuple[float, float, float]:
    """Where the curricula stand (the slowest unit's k and gap, the mean randomisation share):
    a milestone checkpoint is kept each time it changes."""
    return (
        metrics["curriculum/k_max"],
        metrics["curriculum/gap_max"],
        metrics["curriculum/randomisation_mean"],
    )


def _resume_path(cfg: TrainConfig, run_dir: Path) -> str | None:
    """The checkpoint to continue: `resume`, or with `resume=auto` run_dir's own if it has
    one. A run_dir that already holds a run takes no new one: its logs would mix."""
    ckpt = run_dir / "checkpoint.pt"
    if cfg.resume == "auto" and cfg.resume_curriculum is False:
        raise ValueError("resume=auto with resume_curriculum=false would restart the curriculum")
    if cfg.resume == "auto" and ckpt.is_file():
        return str(ckpt)
    if cfg.resume in (None, "auto") and (run_dir / "run.json").is_file():
        if ckpt.is_file():
            why = "resume=auto continues it, or choose another run_dir"
        else:
            why = "it stopped before its first checkpoint: remove it or choose another run_dir"
        raise ValueError(f"run_dir {run_dir} already holds a run: {why}")
    return None if cfg.resume == "auto" else cfg.resume


# what a sweep's run_dir must agree on with the run it continues (not the step sizes, budget
# or time limit, which a continued run may change)
_SAME_RUN = ("seed", "curriculum.name", "env.layout", "env.num_envs", "env.gap_width", "model")


def _check_same_run(cfg: TrainConfig, saved: dict[str, Any], run_dir: Path) -> None:
    now = OmegaConf.to_container(OmegaConf.structured(cfg))
    for key in _SAME_RUN:
        a, b = now, saved
        for part in key.split("."):
            a, b = a.get(part), (b or {}).get(part)
        if a != b:
            raise ValueError(
                f"resume=auto: {run_dir} holds a run with {key}={b}, this one has {a}; "
                "give each sweep job its own run_dir"
            )


def _finished(cfg: TrainConfig, counters: dict[str, Any]) -> str | None:
    if counters["frames"] >= cfg.algo.total_frames:
        return f"complete ({counters['frames']} of algo.total_frames={cfg.algo.total_frames})"
    if cfg.max_minutes is not None and counters["seconds"] >= 60 * cfg.max_minutes:
        return f"at max_minutes={cfg.max_minutes} ({counters['seconds'] / 60:.1f} minutes)"
    return None


def _final_checkpoint(
    save: Callable[..., None],
    learner: Learner,
    whole: bool,
    run_dir: Path,
    counters: dict[str, Any],
) -> None:
    """The checkpoint at the end of `train`, however it ended. A state caught mid-batch (an
    exception or a second Ctrl-C inside an update) or with non-finite weights would make
    checkpoint.pt unresumable, so it goes to crash.pt (for inspection) and checkpoint.pt keeps
    the last whole state, at most `checkpoint_every` batches back."""
    finite = all(bool(torch.isfinite(p).all()) for p in learner.loss.parameters())
    if whole and finite:
        save()
        return
    save(run_dir / "crash.pt")
    why = "non-finite weights" if not finite else "stopped inside a batch"
    torchrl_logger.warning(
        f"{why} after {counters['batches']} batches: that state is in {run_dir / 'crash.pt'}; "
        f"{run_dir / 'checkpoint.pt'} keeps the last whole one (resume from it)"
    )


def request_stop() -> bool:
    """Ask a running `train` to stop after the batch in progress, with a checkpoint (so the
    checkpoint never holds a half-counted batch). True if a stop was already requested."""
    was = _STOP.is_set()
    _STOP.set()
    return was


def stopped() -> bool:
    """Whether the last `train` was asked to stop before it finished."""
    return _STOP.is_set()


LOSS_KEYS = (
    "loss_objective",
    "loss_critic",
    "loss_entropy",
    "entropy",
    "kl_approx",
    "clip_fraction",
)


def check(cfg: TrainConfig) -> None:
    """Refuse configs that cannot train, with one clear line each."""
    a, e = cfg.algo, cfg.env
    if a.frames_per_batch % e.num_envs:
        raise ValueError(
            f"algo.frames_per_batch={a.frames_per_batch} is not a multiple of "
            f"env.num_envs={e.num_envs}"
        )
    samples = a.frames_per_batch * e.num_robots
    if a.minibatch_size > samples:
        raise ValueError(
            f"algo.minibatch_size={a.minibatch_size} is larger than a batch "
            f"({a.frames_per_batch} frames x {e.num_robots} robots = {samples})"
        )
    if a.minibatch_size % e.num_robots:
        raise ValueError(
            f"algo.minibatch_size={a.minibatch_size} is not a multiple of "
            f"env.num_robots={e.num_robots}"
        )
    if a.epochs < 1 or a.lr <= 0 or a.total_frames < a.frames_per_batch:
        raise ValueError(
            "algo.epochs >= 1, algo.lr > 0 and algo.total_frames >= "
            "algo.frames_per_batch are required"
        )
    if a.entropy_coeff < 0 or (a.entropy_coeff_at_target or 0.0) < 0:
        raise ValueError("algo.entropy_coeff and algo.entropy_coeff_at_target must be >= 0")
    if a.lr_schedule not in LR_SCHEDULES:
        raise ValueError(
            f"algo.lr_schedule: unknown schedule {a.lr_schedule!r}; known: {list(LR_SCHEDULES)}"
        )
    if a.lr_schedule == "kl_adaptive" and not (
        0 < a.lr_min <= a.lr <= a.lr_max and a.desired_kl > 0
    ):
        raise ValueError(
            "algo.lr_schedule=kl_adaptive needs 0 < algo.lr_min <= algo.lr <= algo.lr_max and "
            "algo.desired_kl > 0"
        )
    if a.collector not in ("single", "multi_sync"):
        raise ValueError(
            f"algo.collector: unknown collector {a.collector!r}; known: ['single', 'multi_sync']"
        )
    if a.collector == "multi_sync" and a.workers < 1:
        raise ValueError(f"algo.workers={a.workers}: multi_sync needs at least 1 worker")
    for name in ("eval.every_batches", "checkpoint_every"):
        value = cfg.eval.every_batches if name.startswith("eval") else cfg.checkpoint_every
        if value < 1:
            raise ValueError(f"{name}={value}: must be >= 1 (batches)")
    gaps = gap_schedule(cfg.curriculum.gap) if cfg.curriculum.gap.enabled else []
    for width in gaps:  # the env checks env.gap_width; the curriculum visits these too
        try:
            GiveWayEnv.check_gap(cfg.env, width, cfg.env.gap_offset)
        except ValueError as err:
            raise ValueError(
                f"curriculum.gap visits {width} m, which does not fit: {err}"
            ) from None
    if cfg.logger.backend not in ("csv", "wandb"):
        raise ValueError(
            f"logger.backend: unknown logger {cfg.logger.backend!r}; known: ['csv', 'wandb']"
        )
    check_fusion(cfg.model.map_fusion)


def _make_env(cfg: TrainConfig, params: Any, seed: int, slot_offset: int = 0) -> TransformedEnv:
    """The training env: episode returns summed in SPEC units (for the logs), then rewards
    scaled for the optimiser (with a +1000 goal, raw values are too large for Adam's steps);
    with `model.map_fusion`, the robot's own fused maps; with `model.map_history`, the
    last maps stacked."""
    env = GiveWayEnv(
        config=cfg.env,
        reward=cfg.reward,
        seed=seed,
        slot_params=params,
        device=None,
        slot_offset=slot_offset,
    )
    key = ("agents", "reward")
    transforms = [
        RewardSum(in_keys=[key], out_keys=[("agents", "episode_reward")]),
        RewardScaling(loc=0.0, scale=cfg.algo.reward_scale, in_keys=[key]),
    ]
    if cfg.algo.team_reward:
        transforms.append(UnaryTransform(in_keys=[key], out_keys=[key], fn=team_mean))
    if cfg.model.map_fusion.enabled:  # before the history: it stacks fused maps
        fusion = make_fusion(cfg.model.map_fusion, env.dt, cfg.env.noise.latency_steps)
        transforms.append(MapFusionTransform(fusion))
    if cfg.model.map_history > 1:
        transforms.append(map_history_transform(cfg.model.map_history))
    return TransformedEnv(env, Compose(*transforms))


def team_mean(reward: torch.Tensor) -> torch.Tensor:
    """[..., robots, 1] -> every robot gets the robots' mean reward (`algo.team_reward`)."""
    return reward.mean(dim=-2, keepdim=True).expand_as(reward).clone()


class _EnvFactory:
    """Picklable env constructor for collector workers. Worker i holds the global slots
    i * num_envs ...: its streams are those slots' (disjoint from the other workers')."""

    def __init__(self, cfg: TrainConfig, params: Any, seed: int, slot_offset: int) -> None:
        self.cfg, self.params, self.seed, self.slot_offset = cfg, params, seed, slot_offset

    def __call__(self) -> TransformedEnv:
        return _make_env(self.cfg, self.params, self.seed, self.slot_offset)


def _worker_seed(cfg: TrainConfig, batches: int) -> int:
    """The workers' env seed. Their streams live in other processes and are not
    checkpointed, so a resumed multi_sync run draws fresh ones, seeded from (seed, batches
    done): reproducible, and not a replay of the episodes its first part already drew."""
    if batches == 0:
        return cfg.seed
    return int(np.random.SeedSequence([cfg.seed, batches]).generate_state(1)[0])


def _make_logger(cfg: TrainConfig, run_dir: Path) -> Logger:
    lc = cfg.logger
    if lc.backend == "wandb":
        from torchrl.record.loggers.wandb import WandbLogger

        return WandbLogger(
            exp_name=run_dir.name,
            offline=lc.mode != "online",
            save_dir=str(run_dir),
            project=lc.project,
            config=OmegaConf.to_container(OmegaConf.structured(cfg)),
        )
    return get_logger(lc.backend, logger_name=str(run_dir), experiment_name="logs")


def _rng_state(envs: list[GiveWayEnv]) -> dict[str, Any]:
    return {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),
        "python": random.getstate(),
        "envs": [[g.bit_generator.state for g in e._episode_rng + e._noise_rng] for e in envs],
    }


def _set_rng_state(state: dict[str, Any], envs: list[GiveWayEnv]) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])
    for env, gens in zip(envs, state["envs"], strict=False):
        mine = env._episode_rng + env._noise_rng
        if len(gens) != len(mine):
            raise ValueError(
                f"it has {len(gens) // 2} env slots' random streams, this run {len(mine) // 2} "
                "(env.num_envs differs)"
            )
        for g, s in zip(mine, gens, strict=True):
            g.bit_generator.state = s


def _adapt_lr(optimizer: torch.optim.Optimizer, kl: float, cfg: TrainConfig) -> None:
    """KL-adaptive step size: shrink it when a minibatch moved the policy too far, grow it
    when the policy hardly moved."""
    a = cfg.algo
    for group in optimizer.param_groups:
        if kl > 2.0 * a.desired_kl:
            group["lr"] = max(group["lr"] / 1.5, a.lr_min)
        elif kl < a.desired_kl / 2.0:
            group["lr"] = min(group["lr"] * 1.5, a.lr_max)


def _update(learner: Learner, batch: Any, cfg: TrainConfig) -> dict[str, float]:
    """GAE, then PPO epochs over minibatches sampled without replacement."""
    with torch.no_grad():
        learner.loss.value_estimator(batch)
    learner.buffer.empty()
    learner.buffer.extend(batch.reshape(-1))
    n_mb = max(1, batch.numel() // learner.buffer.batch_size)
    sums = dict.fromkeys(LOSS_KEYS, 0.0)
    steps, kl = 0, 0.0
    for _ in range(cfg.algo.epochs):
        for _ in range(n_mb):
            out = learner.loss(learner.buffer.sample())
            total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
            learner.optimizer.zero_grad(set_to_none=True)
            total.backward()
            torch.nn.utils.clip_grad_norm_(learner.loss.parameters(), cfg.algo.max_grad_norm)
            learner.optimizer.step()
            steps += 1
            for k in LOSS_KEYS:
                sums[k] += float(out[k].detach().mean()) if k in out.keys() else 0.0
            kl = float(out["kl_approx"].detach().mean())
            if cfg.algo.lr_schedule == "kl_adaptive":
                _adapt_lr(learner.optimizer, kl, cfg)
            if cfg.algo.target_kl is not None and kl > cfg.algo.target_kl:
                break  # the policy moved far enough from the one that collected the batch
        else:
            continue
        break
    out_metrics = {f"train/{k}": v / steps for k, v in sums.items()}
    out_metrics["train/epochs_run"] = steps / n_mb
    out_metrics["train/lr"] = learner.optimizer.param_groups[0]["lr"]
    return out_metrics


def periodic_eval_env(env: EnvConfig, ev: EvalConfig) -> EnvConfig:
    """The training env's layout at the target gap, as the nominal task: no sensor noise and
    none of the training's randomisation (spreads, layout mix, heading noise), so curves from
    runs with and without it stay comparable."""
    return replace(
        env,
        num_envs=ev.num_envs,
        gap_width=ev.gap_width,
        gap_offset_spread=0.0,
        start_distance_spread=0.0,
        goal_distance_spread=0.0,
        heading_noise=0.0,
        layout_mix=[],
        corridor_width_spread=0.0,
        privileged_info=True,  # the outcome counting reads it; the actor never does
        noise=NoiseConfig(name="none", dropout=0.0),
    )


def _batch_metrics(batch: Any, curriculum: Curriculum) -> dict[str, float]:
    eps = curriculum.episodes
    out: dict[str, float] = {"train/episodes": float(len(eps))}
    if eps:
        out["train/goal_success"] = 100.0 * np.mean([e.curriculum_success for e in eps])
        out["train/success"] = 100.0 * np.mean([e.success for e in eps])
        out["train/robot_collision"] = 100.0 * np.mean([e.robot_collision for e in eps])
        out["train/obstacle_contact"] = 100.0 * np.mean([e.obstacle_contact for e in eps])
        out["train/timeout"] = 100.0 * np.mean([e.timeout for e in eps])
        # ended by the "every robot still driving touches an obstacle" rule
        out["train/stuck"] = 100.0 * np.mean(
            [not (e.curriculum_success or e.robot_collision or e.timeout) for e in eps]
        )
        ttg = [e.seconds for e in eps if e.curriculum_success]
        if ttg:
            out["train/ttg"] = float(np.mean(ttg))
        done = batch["next", "done"].squeeze(-1)
        ret = batch["next", "agents", "episode_reward"].sum(-2).squeeze(-1)[done]
        out["train/episode_return"] = float(ret.mean())  # SPEC units, summed over robots
    return out


def train(config: Any, hooks: Sequence[Hook] = (), command: str | None = None) -> Path:
    """Train from a (Hydra or dataclass) config; returns the run directory.

    `hooks` are called after the curriculum (itself a hook) at every batch, evaluation and at
    the end; their `log()` scalars are logged and their state is checkpointed. `command` (the
    command line) is kept with the commit in `run.json` and in every checkpoint."""
    cfg = structured(TrainConfig, config, "config")
    check(cfg)
    cfg.env = replace(  # the prior runs inside the env; the critic may read its weight
        cfg.env, privileged_info=False, prior_weight_obs=cfg.model.critic_prior_weight
    )
    _STOP.clear()
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    random.seed(cfg.seed)
    torch.set_num_threads(cfg.algo.torch_threads)
    run_dir = Path(cfg.run_dir)
    ckpt_path = run_dir / "checkpoint.pt"
    resume_path = _resume_path(cfg, run_dir)
    resume = load_checkpoint(resume_path) if resume_path else None
    if cfg.resume == "auto" and resume is not None:
        _check_same_run(cfg, resume["config"], run_dir)
        done = _finished(cfg, resume["counters"])
        if done:
            torchrl_logger.info(f"{run_dir}: {done}; nothing to do")
            return run_dir

    workers = cfg.algo.workers if cfg.algo.collector == "multi_sync" else 1
    params = [make_slot_params(cfg.env.num_envs, cfg.env) for _ in range(workers)]
    slots = Slots(params)
    curriculum = make_curriculum(cfg.curriculum, slots)
    all_hooks: list[Hook] = [curriculum, *hooks]
    local_env = _make_env(cfg, params[0], cfg.seed)
    learner = make_learner(cfg.model, cfg.algo, local_env)
    counters = {
        "frames": 0,
        "batches": 0,
        "seconds": 0.0,
        "target_frames": None,
        "best_eval": None,  # the best periodic evaluation success so far (best.pt)
    }
    if resume is not None:
        try:
            was = resume["config"]["model"].get("map_history", 1)
            now = cfg.model.map_history
            if was == now:
                learner.loss.load_state_dict(resume["loss"])
                learner.optimizer.load_state_dict(resume["optimizer"])
            elif was == 1:  # a one-map run continued with a history: Adam starts afresh
                like = learner.loss.state_dict()
                learner.loss.load_state_dict(widen_history(resume["loss"], like, now))
                torchrl_logger.info(
                    f"resume: widened the one-map networks to {now} maps; new optimizer"
                )
            else:
                raise ValueError(f"model.map_history {was} -> {now}: only 1 -> N widens")
            if cfg.resume_curriculum:
                curriculum.load_state_dict(resume["curriculum"])
            for i, hook in enumerate(hooks):
                hook.load_state_dict(resume.get("hooks", [{}] * len(hooks))[i])
            _set_rng_state(resume["rng"], [local_env.base_env])
        except (RuntimeError, ValueError, KeyError, IndexError) as err:
            raise CheckpointError(
                f"checkpoint {resume_path} does not fit this config: {str(err).splitlines()[0]}"
            ) from None
        # the step sizes are the config's, not the checkpoint's: a long run may be continued
        # with a smaller learning rate or entropy weight (`resume=... algo.lr=5e-5`); an
        # adaptive schedule goes on from where it was
        if cfg.algo.lr_schedule == "constant":
            for group in learner.optimizer.param_groups:
                group["lr"] = cfg.algo.lr
        learner.loss.entropy_coeff = cfg.algo.entropy_coeff
        counters.update(resume["counters"])
        if Path(resume_path).resolve().parent != run_dir.resolve():
            counters["best_eval"] = None  # a new run_dir keeps its own best.pt from the start

    kw = dict(
        frames_per_batch=cfg.algo.frames_per_batch * workers,
        total_frames=-1,
        compact_obs=False,  # it would drop ("next", "info"): the episode facts at the end
        auto_register_policy_transforms=False,
    )
    if workers == 1:
        collector = Collector(local_env, learner.actor, **kw)
    else:
        local_env.close()
        collector = MultiSyncCollector(
            [
                _EnvFactory(cfg, p, _worker_seed(cfg, counters["batches"]), i * cfg.env.num_envs)
                for i, p in enumerate(params)
            ],
            learner.actor,
            **kw,
        )
    eval_env = GiveWayEnv(
        config=periodic_eval_env(cfg.env, cfg.eval),
        reward=cfg.reward,
        seed=10_000 + cfg.seed,
        device=None,
    )
    noisy_env = None  # the same episodes with the training's noise profile in every one
    if cfg.eval.noisy:
        noise = replace(cfg.env.noise, episode_fraction=1.0)
        noisy_cfg = replace(periodic_eval_env(cfg.env, cfg.eval), noise=noise)
        noisy_env = GiveWayEnv(config=noisy_cfg, reward=cfg.reward, seed=10_000 + cfg.seed)
    logger = _make_logger(cfg, run_dir)
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(OmegaConf.structured(cfg)))
    runs = resume.get("provenance", []) if resume is not None else []
    runs = [*runs, provenance(command)]  # one entry per start: the first run, then resumes
    (run_dir / "run.json").write_text(json.dumps(runs, indent=1) + "\n")

    def checkpoint(path: Path = ckpt_path) -> None:
        save_checkpoint(
            path,
            {
                "loss": learner.loss.state_dict(),
                "optimizer": learner.optimizer.state_dict(),
                "actor": learner.actor.state_dict(),
                "curriculum": curriculum.state_dict(),
                "hooks": [hook.state_dict() for hook in hooks],
                "counters": counters,
                "rng": _rng_state([local_env.base_env]),
                "config": OmegaConf.to_container(OmegaConf.structured(cfg)),
                "provenance": runs,
            },
        )

    def evaluated(env: GiveWayEnv) -> Any:
        """The actor as the evaluation runs it (one raw map a step; its own filter, window)."""
        return evaluated_actor(learner.actor, cfg.model, env.dt, env.cfg.noise.latency_steps)

    bar = tqdm(
        total=cfg.algo.total_frames,
        initial=counters["frames"],
        unit="f",
        disable=not cfg.progress,
        dynamic_ncols=True,
    )
    start, t_collect = time.perf_counter(), time.perf_counter()
    seconds0 = counters["seconds"]
    now = curriculum.log()
    last_stage = _stage(now)
    whole = True  # between batches: curriculum, counters and weights agree (a resumable state)
    try:
        for batch in collector:
            whole = False
            t_update = time.perf_counter()
            for hook in all_hooks:
                hook.on_batch_collected(batch)
            metrics = _batch_metrics(batch, curriculum)
            if cfg.algo.entropy_coeff_at_target is not None and curriculum.done:
                learner.loss.entropy_coeff = cfg.algo.entropy_coeff_at_target
            metrics["train/entropy_coeff"] = float(learner.loss.entropy_coeff)
            metrics |= _update(learner, batch, cfg)
            if workers > 1:
                collector.update_policy_weights_()
            t_end = time.perf_counter()
            counters["frames"] += batch.numel()
            counters["batches"] += 1
            counters["seconds"] = seconds0 + t_end - start
            for hook in all_hooks:
                metrics |= hook.log()
            metrics |= {
                "time/collect_s": t_update - t_collect,
                "time/update_s": t_end - t_update,
                "time/fps": batch.numel() / (t_end - t_collect),
                "time/minutes": counters["seconds"] / 60,
                "frames": counters["frames"],
            }
            if counters["batches"] % cfg.eval.every_batches == 0:
                # the same episodes at every evaluation (and after a resume): best.pt and the
                # curves compare policies, not draws
                eval_env.set_seed(10_000 + cfg.seed)
                if noisy_env is not None:
                    noisy_env.set_seed(10_000 + cfg.seed)
                res = run_episodes(eval_env, evaluated(eval_env), cfg.eval.episodes).as_dict(
                    "eval/"
                )
                if noisy_env is not None:
                    noisy = run_episodes(noisy_env, evaluated(noisy_env), cfg.eval.episodes)
                    metrics |= noisy.as_dict("eval_noisy/")
                metrics |= res
                for hook in all_hooks:
                    hook.on_evaluation_end(res)
                if counters["target_frames"] is None and res["eval/success"] >= TARGET_SUCCESS:
                    counters["target_frames"] = counters["frames"]
                    metrics["eval/target_reached_minutes"] = counters["seconds"] / 60
                best = counters["best_eval"]
                if cfg.keep_best and (best is None or res["eval/success"] >= best):
                    # ties keep the later, longer-trained policy; 32 episodes are a noisy
                    # measure, so re-evaluate best.pt before shipping it
                    counters["best_eval"] = res["eval/success"]
                    checkpoint(run_dir / "best.pt")
            for name, value in metrics.items():
                logger.log_scalar(name, value, step=counters["frames"])
            bar.update(batch.numel())
            bar.set_postfix(
                gap=f"{metrics['curriculum/gap_mean']:.2f}",
                phase=f"{metrics['curriculum/phase_mean']:.1f}",
                k=f"{metrics['curriculum/k_mean']:.1f}",
                succ=f"{metrics.get('train/goal_success', float('nan')):.0f}%",
            )
            if counters["batches"] % cfg.checkpoint_every == 0:
                checkpoint()
            stage = _stage(metrics)
            if cfg.keep_milestones and stage != last_stage:
                # a policy that just met the curriculum's rule: worth going back to
                name = f"k{stage[0]:.2f}_gap{stage[1]:.2f}"
                if cfg.curriculum.randomisation.enabled:
                    name += f"_rand{stage[2]:.2f}"
                checkpoint(run_dir / "milestones" / f"{name}.pt")
                last_stage = stage
            whole = True
            if _finished(cfg, counters) or _STOP.is_set():  # the rule resume=auto checks too
                break
            t_collect = time.perf_counter()
    finally:
        _final_checkpoint(checkpoint, learner, whole, run_dir, counters)
        for hook in all_hooks:
            hook.on_train_end()
        bar.close()
        collector.shutdown()
        eval_env.close()
        if noisy_env is not None:
            noisy_env.close()
    return run_dir
