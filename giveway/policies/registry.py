"""Every evaluated method by name: `make_policy(cfg, env)` gives a TensorDict policy."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from tensordict.nn import TensorDictModuleBase

from giveway.config import PolicyConfig
from giveway.env import GiveWayEnv
from giveway.policies.base import Controller, ControllerPolicy


def _controller(name: str) -> Callable[..., Controller]:
    # imported on demand: the planners pull in rsplan / pyrvo
    if name == "prior":
        from giveway.policies.prior import Prior

        return Prior
    if name == "gap_follow":
        from giveway.policies.gap_follow import GapFollow

        return GapFollow
    if name in ("brw", "rr"):
        from giveway.policies.rules import BRW, RR

        return BRW if name == "brw" else RR
    if name == "hybrid_astar":
        from giveway.policies.hybrid_astar import HybridAStar

        return HybridAStar
    if name == "orca":
        from giveway.policies.orca import ORCA

        return ORCA
    raise KeyError(name)


CONTROLLERS = ("prior", "gap_follow", "brw", "rr", "hybrid_astar", "orca")
METHODS = (*CONTROLLERS, "mappo")


def make_policy(cfg: PolicyConfig, env: GiveWayEnv, seed: int = 0) -> TensorDictModuleBase:
    """The method `cfg.name` for `env` (a learned actor reads `cfg.checkpoint`)."""
    if cfg.name == "mappo":
        from giveway.policies.learned import load_policy

        if not cfg.checkpoint:
            raise ValueError("policy=mappo needs policy.checkpoint=PATH")
        unknown = set(cfg.params) - {"map_fusion"}
        if unknown:
            raise ValueError(
                f"policy.params for mappo: unknown {sorted(unknown)}; known: ['map_fusion']"
            )
        return load_policy(cfg.checkpoint, env, map_fusion=cfg.params.get("map_fusion"))
    if cfg.name not in CONTROLLERS:
        raise ValueError(f"policy: unknown method {cfg.name!r}; known: {list(METHODS)}")
    kwargs: dict[str, Any] = dict(cfg.params)
    if cfg.name == "prior":  # the teacher the env was configured with
        kwargs.setdefault("priority", env.cfg.prior_priority)
    if cfg.name == "orca":  # ORCA's obstacles are the known scene, not the map
        kwargs.setdefault("layout", env.cfg.layout)
        kwargs.setdefault("corridor_width", env.cfg.corridor_width)
        kwargs.setdefault("wall_thickness", env.cfg.wall_thickness)
    try:
        ctrl = _controller(cfg.name)(env.num_envs, env.num_robots, env.dt, **kwargs)
    except TypeError as err:  # an unknown or ill-typed policy.params entry
        raise ValueError(f"policy.params for {cfg.name}: {err}") from None
    return ControllerPolicy(ctrl, seed=seed)
