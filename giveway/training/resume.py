"""Continuing a run: which checkpoint a run_dir continues, what it must agree on with it, and
restoring its state (networks, optimiser, curricula, hooks, random streams, counters)."""

from __future__ import annotations

import random
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf
from torchrl._utils import logger as torchrl_logger

from giveway.config import TrainConfig
from giveway.curricula import Curriculum, Hook
from giveway.env import GiveWayEnv
from giveway.policies.history import widen_history
from giveway.policies.learned import raster_mismatch
from giveway.training.checkpoint import CheckpointError
from giveway.training.mappo import Learner, set_constants


def resume_path(cfg: TrainConfig, run_dir: Path) -> str | None:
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
SAME_RUN = ("seed", "curriculum.name", "env.layout", "env.num_envs", "env.gap_width", "model")


def check_same_run(cfg: TrainConfig, saved: dict[str, Any], run_dir: Path) -> None:
    now = OmegaConf.to_container(OmegaConf.structured(cfg))
    for key in SAME_RUN:
        a, b = now, saved
        for part in key.split("."):
            a, b = a.get(part), (b or {}).get(part)
        if a != b:
            raise ValueError(
                f"resume=auto: {run_dir} holds a run with {key}={b}, this one has {a}; "
                "give each sweep job its own run_dir"
            )


def check_same_raster(cfg: TrainConfig, resume: dict[str, Any], path: str | Path) -> None:
    """The maps a run learned from are the world rasterised at its `env.raster_resolution`
    (the default was 0.05 before session 19, 0.025 since). `resume=auto` continues the same run,
    so another raster is refused; a fine-tune from a checkpoint (`resume=PATH`) may change it,
    and is told."""
    why = raster_mismatch(resume, cfg.env.raster_resolution, path, "this run")
    if why is None:
        return
    if cfg.resume == "auto":
        raise ValueError(f"resume=auto: {why}")
    warnings.warn(why, UserWarning, stacklevel=2)


def rng_state(envs: list[GiveWayEnv]) -> dict[str, Any]:
    return {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),
        "python": random.getstate(),
        "envs": [[g.bit_generator.state for g in e._episode_rng + e._noise_rng] for e in envs],
    }


def set_rng_state(state: dict[str, Any], envs: list[GiveWayEnv]) -> None:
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


def restore(
    cfg: TrainConfig,
    resume: dict[str, Any],
    path: str,
    learner: Learner,
    curriculum: Curriculum,
    hooks: Sequence[Hook],
    env: GiveWayEnv,
    counters: dict[str, Any],
) -> None:
    """Continue from checkpoint `resume` (read from `path`): networks and optimiser, the
    curricula and hooks (unless `resume_curriculum=false`), the random streams and counters.
    The step sizes are this config's (`schedule.apply` sets both before every
    update), so a long run may go on with a smaller learning rate or
    entropy weight (`resume=... algo.lr=5e-5`); an adaptive schedule goes on where it was.
    The PPO and GAE constants (clip, critic weight, gamma, lambda) are this config's too
    (`set_constants`; before session 42 they silently stayed the checkpoint's)."""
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
        set_constants(learner.loss, cfg.algo)  # the state dict carried the checkpoint's
        if learner.aux is not None and resume.get("aux_gap") is not None:
            learner.aux.load_checkpoint_state(resume["aux_gap"])  # else a fresh head
        if cfg.resume_curriculum:
            curriculum.load_state_dict(resume["curriculum"])
        for i, hook in enumerate(hooks):
            hook.load_state_dict(resume.get("hooks", [{}] * len(hooks))[i])
        set_rng_state(resume["rng"], [env])
    except (RuntimeError, ValueError, KeyError, IndexError) as err:
        raise CheckpointError(
            f"checkpoint {path} does not fit this config: {str(err).splitlines()[0]}"
        ) from None
    counters.update(resume["counters"])
    if Path(path).resolve().parent != Path(cfg.run_dir).resolve():
        counters["best_eval"] = None  # a new run_dir keeps its own best.pt from the start
