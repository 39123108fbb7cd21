"""The entropy weight and learning rate of each batch's update.

Entropy: `algo.entropy_coeff` by default; `algo.entropy_coeff_stalled` while most recent
training episodes time out; `algo.entropy_coeff_at_target`, when set, once every slot's
curricula are done, stalled or not. The stall rule is ours, for the one failure behind every
stalled run (README, "Training status"): the robots (usually the follower, once the leader is
through) learn to stop before the wall, and a stopped policy's actions narrow until no
attempt reaches the gap; a wider policy keeps trying. At the target gap it did the opposite
(session 23, branched from one run's arrival at 0.85 m): with the weight the robots stayed
stopped (timeouts 82-93 %, evaluation 0-3 %); without it the stop ended within 0.2 M env-steps
and the evaluation rose to 50 %. Hence the target weight, when set, wins there.

Learning rate (constant schedule; `kl_adaptive` sets its own): `algo.lr`, or
`algo.lr_at_target` once every slot's curricula are done, or `algo.lr_at_target_after`
env-steps later. At 0.85 m the per-batch KL is near 0.006, far below the `algo.target_kl`
stop, so the rate there was worth its own knob; measured from a run's arrival at 0.85 m
(session 22), 3e-4 made the robots stop and 5e-5 left the contacts where they were, so it is
off by default. On a plateau after the rise, 3e-5 (with `algo.actor_ema=0.99`) lifted one
run from 64 to 86 % at 0.85 m in 0.43 M env-steps (session 27), hence the delay; switched
0.8 M env-steps after another seed's arrival it brought no earlier target (session 27), so
the delay is off by default too.

`apply` sets both on the learner before each update, the one place that does.
"""

from __future__ import annotations

from collections.abc import Sequence

from giveway.config import AlgoConfig
from giveway.training.mappo import Learner


def stalled(algo: AlgoConfig, timeouts: Sequence[float]) -> bool:
    """Whether the last `algo.stall_batches` batches (with episodes ending) averaged at least
    `algo.stall_timeout` % of their training episodes timed out."""
    if len(timeouts) < algo.stall_batches:
        return False
    recent = timeouts[-algo.stall_batches :]
    return sum(recent) / len(recent) >= algo.stall_timeout


def entropy_coeff(algo: AlgoConfig, curricula_done: bool, timeouts: Sequence[float]) -> float:
    """The weight for this batch; `timeouts` are the batches' time-out shares (%), oldest first."""
    if algo.entropy_coeff_at_target is not None and curricula_done:
        return algo.entropy_coeff_at_target  # at the target it wins over the stall rule
    if algo.entropy_coeff_stalled is not None and stalled(algo, timeouts):
        return algo.entropy_coeff_stalled
    return algo.entropy_coeff


def learning_rate(algo: AlgoConfig, curricula_done: bool, frames_at_target: int = 0) -> float:
    """The constant schedule's rate for this batch (`algo.lr_schedule=constant` only);
    `frames_at_target`: env-steps since the curricula were first done."""
    late = frames_at_target >= algo.lr_at_target_after
    if algo.lr_at_target is not None and curricula_done and late:
        return algo.lr_at_target
    return algo.lr


def apply(
    learner: Learner,
    algo: AlgoConfig,
    curricula_done: bool,
    timeouts: Sequence[float],
    frames_at_target: int = 0,
) -> dict[str, float]:
    """Set this batch's entropy weight and (constant schedule) learning rate; their metrics."""
    coeff = entropy_coeff(algo, curricula_done, timeouts)
    learner.loss.entropy_coeff.fill_(coeff)
    if algo.lr_schedule == "constant":
        for group in learner.optimizer.param_groups:
            group["lr"] = learning_rate(algo, curricula_done, frames_at_target)
    return {"train/entropy_coeff": coeff}
