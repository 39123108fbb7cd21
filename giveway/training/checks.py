"""The training configs `train` refuses before it builds anything, one clear line each: a
run that would fail an hour in (or loop forever) fails at once instead."""

from __future__ import annotations

from giveway.config import TrainConfig
from giveway.curricula import gap_schedule
from giveway.env import GiveWayEnv
from giveway.policies.map_fusion import check_fusion

LR_SCHEDULES = ("constant", "kl_adaptive")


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
    if min(a.entropy_coeff, a.entropy_coeff_at_target or 0.0, a.entropy_coeff_stalled or 0.0) < 0:
        raise ValueError(
            "algo.entropy_coeff, algo.entropy_coeff_at_target and algo.entropy_coeff_stalled "
            "must be >= 0"
        )
    if a.stall_batches < 1 or not 0.0 <= a.stall_timeout <= 100.0:
        raise ValueError(
            f"algo.stall_batches={a.stall_batches} must be >= 1 and "
            f"algo.stall_timeout={a.stall_timeout} a share in [0, 100] %"
        )
    if a.lr_schedule not in LR_SCHEDULES:
        raise ValueError(
            f"algo.lr_schedule: unknown schedule {a.lr_schedule!r}; known: {list(LR_SCHEDULES)}"
        )
    if a.lr_at_target is not None and (a.lr_at_target <= 0 or a.lr_schedule != "constant"):
        raise ValueError(
            f"algo.lr_at_target={a.lr_at_target}: must be > 0, with algo.lr_schedule=constant "
            "(an adaptive schedule sets its own rate)"
        )
    if a.aux_gap_coeff < 0:
        raise ValueError(f"algo.aux_gap_coeff={a.aux_gap_coeff}: must be >= 0 (0: off)")
    if a.lr_at_target_after < 0:
        raise ValueError(f"algo.lr_at_target_after={a.lr_at_target_after}: must be >= 0")
    if a.lr_schedule == "kl_adaptive" and not (
        0 < a.lr_min <= a.lr <= a.lr_max and a.desired_kl > 0
    ):
        raise ValueError(
            "algo.lr_schedule=kl_adaptive needs 0 < algo.lr_min <= algo.lr <= algo.lr_max and "
            "algo.desired_kl > 0"
        )
    if a.actor_ema is not None and not 0.0 < a.actor_ema < 1.0:
        raise ValueError(f"algo.actor_ema={a.actor_ema}: a decay in (0, 1) a batch, or null (off)")
    if cfg.eval.live and a.actor_ema is None:
        raise ValueError("eval.live=true compares the live actor with algo.actor_ema's: set both")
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
    if cfg.curriculum.count_episodes == "nominal" and not e.randomised_fraction < 1.0:
        raise ValueError(
            "curriculum.count_episodes=nominal counts only the episodes env.randomised_fraction "
            f"keeps nominal: it needs env.randomised_fraction < 1 (is {e.randomised_fraction})"
        )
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
