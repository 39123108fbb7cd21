"""The evaluation every `eval.every_batches`: the nominal task at the target gap and, with
`eval.noisy`, the same episodes under the training's noise profile. Every evaluation draws
the same episodes (the envs are reseeded), so `best.pt` and the curves compare policies, not
draws."""

from __future__ import annotations

import torch

from giveway.config import (
    RANDOMISATION_FIELDS,
    EnvConfig,
    EvalConfig,
    NoiseConfig,
    TrainConfig,
    replace,
)
from giveway.env import GiveWayEnv
from giveway.evaluation.rollouts import run_episodes
from giveway.policies.learned import evaluated_actor


def periodic_eval_env(env: EnvConfig, ev: EvalConfig) -> EnvConfig:
    """The training env's layout at the target gap, as the nominal task: no sensor noise and
    none of the training's randomisation (spreads, layout mix, heading noise, wall starts), so
    curves from runs with and without it stay comparable."""
    off = EnvConfig()
    return replace(
        env,
        num_envs=ev.num_envs,
        gap_width=ev.gap_width,
        **{name: getattr(off, name) for name in RANDOMISATION_FIELDS},
        privileged_info=True,  # the outcome counting reads it; the actor never does
        noise=NoiseConfig(name="none", dropout=0.0),
    )


class PeriodicEvaluation:
    def __init__(self, cfg: TrainConfig) -> None:
        self.cfg, self.seed = cfg, 10_000 + cfg.seed
        nominal = periodic_eval_env(cfg.env, cfg.eval)
        self.envs = {"eval/": GiveWayEnv(config=nominal, reward=cfg.reward, seed=self.seed)}
        if cfg.eval.noisy:  # the training's noise profile in every episode
            noise = replace(cfg.env.noise, episode_fraction=1.0, on_randomised=True)
            noisy = replace(nominal, noise=noise)
            self.envs["eval_noisy/"] = GiveWayEnv(config=noisy, reward=cfg.reward, seed=self.seed)

    def __call__(self, actor: torch.nn.Module) -> dict[str, float]:
        """`actor` as the evaluation runs it (one raw map a step; its own filter, window),
        over `eval.episodes`: the metrics, prefixed `eval/` (and `eval_noisy/`)."""
        out: dict[str, float] = {}
        for prefix, env in self.envs.items():
            env.set_seed(self.seed)
            policy = evaluated_actor(actor, self.cfg.model, env.dt, env.cfg.noise.latency_steps)
            out |= run_episodes(env, policy, self.cfg.eval.episodes).as_dict(prefix)
        return out

    def close(self) -> None:
        for env in self.envs.values():
            env.close()
