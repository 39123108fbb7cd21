"""The training loop, top to bottom: collect a batch, let the hooks (curricula) read it,
compute GAE, run PPO epochs over minibatches, log, evaluate, checkpoint.

`train(cfg)` is what `experiments/train.py` calls with the composed Hydra config. The parts
live beside it: `checks` (configs refused), `envs` (the transformed training env),
`mappo` (the learner and its update), `periodic_eval`, `resume`, `checkpoint`.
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
from torchrl.record.loggers import Logger, get_logger
from tqdm import tqdm

from giveway.config import TARGET_SUCCESS, TrainConfig, replace, structured
from giveway.curricula import Curriculum, Hook, Slots, make_curriculum
from giveway.curricula.episodes import SPLIT_METRICS
from giveway.env import make_slot_params
from giveway.training import schedule
from giveway.training.averaging import make_average
from giveway.training.checkpoint import load_checkpoint, save_checkpoint
from giveway.training.checks import check
from giveway.training.envs import EnvFactory, make_env, worker_seed
from giveway.training.malloc import reuse_freed_memory
from giveway.training.mappo import Learner, make_learner, update
from giveway.training.periodic_eval import PeriodicEvaluation
from giveway.training.provenance import provenance
from giveway.training.resume import (
    check_same_raster,
    check_same_run,
    restore,
    resume_path,
    rng_state,
)

_STOP = threading.Event()  # set by `request_stop` (e.g. from a signal handler)


def _stage(metrics: dict[str, float]) -> tuple[float, float, float]:
    """Where the curricula stand (the slowest unit's k and gap, the mean randomisation share):
    a milestone checkpoint is kept each time it changes."""
    return (
        metrics["curriculum/k_max"],
        metrics["curriculum/gap_max"],
        metrics["curriculum/randomisation_mean"],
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
        # with `env.randomised_fraction` < 1 or `env.layout_mix` several kinds of episode run
        # side by side: split, so a run learning new geometry shows what it has learned and
        # whether the nominal task holds
        by_draw, by_layout = (
            (lambda e: "randomised" if e.randomised else "nominal"),
            (lambda e: e.layout or "unknown"),
        )
        for kind_of in (by_draw, by_layout):
            kinds = [kind_of(e) for e in eps]
            if len(set(kinds)) < 2:
                continue
            for kind in sorted(set(kinds)):
                part = [e for e, k in zip(eps, kinds, strict=True) if k == kind]
                for name, field in SPLIT_METRICS.items():
                    out[f"{name}_{kind}"] = 100.0 * np.mean([getattr(e, field) for e in part])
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
    cfg.env = replace(  # the prior runs inside the env; the critic may read its weight; the
        # gap-position loss reads the robots' true poses (the actor never does)
        cfg.env,
        privileged_info=cfg.algo.aux_gap_coeff > 0,
        prior_weight_obs=cfg.model.critic_prior_weight,
    )
    _STOP.clear()
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    random.seed(cfg.seed)
    torch.set_num_threads(cfg.algo.torch_threads)
    if cfg.algo.reuse_freed_memory and not reuse_freed_memory():
        torchrl_logger.info("algo.reuse_freed_memory: no glibc mallopt here; allocator as is")
    run_dir = Path(cfg.run_dir)
    ckpt_path = run_dir / "checkpoint.pt"
    resume_from = resume_path(cfg, run_dir)
    resume = load_checkpoint(resume_from) if resume_from else None
    if cfg.resume == "auto" and resume is not None:
        check_same_run(cfg, resume["config"], run_dir)
        done = _finished(cfg, resume["counters"])
        if done:
            torchrl_logger.info(f"{run_dir}: {done}; nothing to do")
            return run_dir
    if resume is not None:
        check_same_raster(cfg, resume, resume_from)

    workers = cfg.algo.workers if cfg.algo.collector == "multi_sync" else 1
    params = [make_slot_params(cfg.env.num_envs, cfg.env) for _ in range(workers)]
    slots = Slots(params)
    curriculum = make_curriculum(cfg.curriculum, slots)
    all_hooks: list[Hook] = [curriculum, *hooks]
    local_env = make_env(cfg, params[0], cfg.seed)
    learner = make_learner(cfg.model, cfg.algo, local_env)
    ema = cfg.algo.actor_ema
    average = make_average(learner.actor, ema) if ema is not None else None
    policy = learner.actor if average is None else average.module  # evaluated and saved
    counters = {
        "frames": 0,
        "batches": 0,
        "seconds": 0.0,
        "target_frames": None,
        "best_eval": None,  # the best periodic evaluation success so far (best.pt)
        "timeouts": [],  # the last batches' training time-out shares (algo.entropy_coeff_stalled)
        # env-steps when the curricula were first done (algo.lr_at_target_after); a checkpoint
        # from before this counter starts it at its resume
        "done_frames": None,
    }
    if resume is not None:
        restore(cfg, resume, resume_from, learner, curriculum, hooks, local_env.base_env, counters)
        if average is not None and resume.get("actor_ema") is not None:
            average.load_state_dict(resume["actor_ema"])  # else it starts from the live actor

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
                EnvFactory(cfg, p, worker_seed(cfg, counters["batches"]), i * cfg.env.num_envs)
                for i, p in enumerate(params)
            ],
            learner.actor,
            **kw,
        )
    evaluate = PeriodicEvaluation(cfg)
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
                "actor": policy.state_dict(),  # what evaluation and ship read
                "actor_ema": average.state_dict() if average is not None else None,
                "aux_gap": learner.aux.checkpoint_state() if learner.aux is not None else None,
                "curriculum": curriculum.state_dict(),
                "hooks": [hook.state_dict() for hook in hooks],
                "counters": counters,
                "rng": rng_state([local_env.base_env]),
                "config": OmegaConf.to_container(OmegaConf.structured(cfg)),
                "provenance": runs,
            },
        )

    bar = tqdm(
        total=cfg.algo.total_frames,
        initial=counters["frames"],
        unit="f",
        disable=not cfg.progress,
        dynamic_ncols=True,
    )
    start, t_collect = time.perf_counter(), time.perf_counter()
    seconds0 = counters["seconds"]
    last_stage = _stage(curriculum.log())
    whole = True  # between batches: curriculum, counters and weights agree (a resumable state)
    try:
        for batch in collector:
            whole = False
            t_update = time.perf_counter()
            for hook in all_hooks:
                hook.on_batch_collected(batch)
            metrics = _batch_metrics(batch, curriculum)
            if "train/timeout" in metrics:  # a batch in which episodes ended
                recent = [*counters["timeouts"], metrics["train/timeout"]]
                counters["timeouts"] = recent[-cfg.algo.stall_batches :]
            if curriculum.done and counters["done_frames"] is None:
                counters["done_frames"] = counters["frames"]
            done_at = counters["done_frames"]
            at_target = 0 if done_at is None else counters["frames"] - done_at
            metrics |= schedule.apply(
                learner, cfg.algo, curriculum.done, counters["timeouts"], at_target
            )
            metrics |= update(learner, batch, cfg.algo)
            if average is not None:
                average.update_parameters(learner.actor)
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
                t_eval = time.perf_counter()
                res = evaluate(policy)
                if cfg.eval.live:  # the live actor beside the average (checks: both set)
                    live = evaluate(learner.actor)
                    res |= {k.replace("eval", "eval_live", 1): v for k, v in live.items()}
                # its wall clock shows in the next batch's time/minutes, not in collect_s
                metrics |= res | {"time/eval_s": time.perf_counter() - t_eval}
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
        evaluate.close()
    return run_dir
