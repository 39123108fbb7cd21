"""A trained actor as an evaluated method (`policy=mappo policy.checkpoint=PATH`).

Reads either a training checkpoint (`runs/.../checkpoint.pt`, everything needed to resume)
or a shipped policy file (`export_policy`: the actor's weights, its model config and the
observation shapes it was trained on; a few hundred kB). The actor is decentralised and its
parameters are shared across robots, so it runs for any number of robots.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from tensordict.nn import TensorDictModuleBase

from giveway.config import ModelConfig, structured
from giveway.env import MAP_SIZE, STATE_DIM, GiveWayEnv
from giveway.policies.history import OCCUPANCY, WindowedPolicy
from giveway.policies.map_fusion import FusedPolicy, make_fusion
from giveway.policies.models import make_actor
from giveway.training.checkpoint import FORMAT as TRAIN_FORMAT
from giveway.training.checkpoint import CheckpointError, load_checkpoint

POLICY_FORMAT = "giveway-policy-1"
OBSERVATION = {"state": [STATE_DIM], "occupancy": [MAP_SIZE, MAP_SIZE]}
# What a file without its own record was trained on: every policy before the field existed.
RASTER_BEFORE_RECORD = 0.05


def _read(path: str | Path) -> dict[str, Any]:
    return load_checkpoint(
        path,
        formats=(POLICY_FORMAT, TRAIN_FORMAT),
        kind="policy checkpoint",
        what="neither a giveway policy nor a training checkpoint",
    )


def _trained(state: Mapping[str, Any], section: str) -> dict[str, Any]:
    """The config `section` ("model", "env") a file was trained with: a policy file keeps it
    at its top level, a training checkpoint in its run config."""
    held = state if state["format"] == POLICY_FORMAT else state["config"]
    return held.get(section, {})


def trained_raster(state: Mapping[str, Any]) -> float:
    """The `env.raster_resolution` a policy or training checkpoint was trained on: a policy
    passing a 0.85 m gap reads its edges to the raster's cell, so another raster can fail it."""
    return float(_trained(state, "env").get("raster_resolution", RASTER_BEFORE_RECORD))


def raster_mismatch(
    state: Mapping[str, Any], raster: float, path: str | Path, here: str = "this env"
) -> str | None:
    """Why the file at `path` would see other maps at `raster` than it learned from, naming the
    override that keeps its own; None when the rasters agree. Loading a policy warns with it,
    and so does a fine-tune; continuing the same run (`resume=auto`) refuses."""
    was = trained_raster(state)
    if math.isclose(was, raster):
        return None
    return (
        f"{path} was trained on env.raster_resolution={was:g}, {here} rasterises at "
        f"{raster:g}: add env.raster_resolution={was:g} to go on with the maps it learned from"
    )


def export_policy(checkpoint: str | Path, out: str | Path, **meta: Any) -> Path:
    """Write the actor of a training checkpoint as a small policy file, with `meta`
    (command, commit, frames, minutes...) kept beside the weights."""
    state = _read(checkpoint)
    model = _trained(state, "model")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    policy = {
        "format": POLICY_FORMAT,
        "actor": state["actor"],
        "model": model,
        "observation": state.get("observation", OBSERVATION),
        "env": {"raster_resolution": trained_raster(state)},
        "meta": {**state.get("meta", {}), **meta},
    }
    tmp = out.with_name(out.name + ".tmp")
    torch.save(policy, tmp)
    tmp.replace(out)
    return out


def load_policy(
    path: str | Path, env: GiveWayEnv, map_fusion: Mapping[str, Any] | None = None
) -> TensorDictModuleBase:
    """The actor of `path`, built for `env`'s robots (wrapped as `evaluated_actor` says for
    its `model.map_history` and `model.map_fusion`, the latter's fields overridden by
    `map_fusion`, e.g. {"enabled": True} for a policy trained without it); refuses a
    policy trained on other observation shapes, naming both."""
    state = _read(path)
    model = _trained(state, "model")
    if model.get("encoder") == "conv" and model.get("patch_channels") is not None:
        # files saved before session 46 recorded the patch width under `conv` too, where the
        # encoder never read it; the width is an error only where someone sets it
        model = {**model, "patch_channels": None}
    obs = state.get("observation", OBSERVATION)
    spec = env.observation_spec["agents", "observation"]
    here = {
        "state": list(spec["state"].shape[-1:]),
        "occupancy": list(spec["occupancy"].shape[-2:]),
    }
    if {k: list(v) for k, v in obs.items()} != here:
        raise CheckpointError(
            f"policy checkpoint {path} was trained on observations {obs}, this env gives {here}"
        )
    if why := raster_mismatch(state, env.cfg.raster_resolution, f"policy checkpoint {path}"):
        warnings.warn(why, UserWarning, stacklevel=2)
    if map_fusion:  # run the actor with another filter than it was trained with
        model = {**model, "map_fusion": {**model.get("map_fusion", {}), **map_fusion}}
    mcfg = structured(ModelConfig, model, "model")
    actor = make_actor(mcfg, env.full_action_spec, env.num_robots)
    with torch.no_grad():  # materialise lazy shapes before loading
        fake = env.fake_tensordict()[..., 0].clone() if env.batch_size else env.fake_tensordict()
        if mcfg.map_history > 1:
            occ = fake.get(OCCUPANCY).unsqueeze(-3)
            fake.set(OCCUPANCY, occ.repeat_interleave(mcfg.map_history, dim=-3))
        actor(fake)
    try:
        actor.load_state_dict(state["actor"])
    except RuntimeError as err:
        raise CheckpointError(
            f"policy checkpoint {path} does not fit its model config: {str(err).splitlines()[0]}"
        ) from None
    actor.eval()
    return evaluated_actor(actor, mcfg, env.dt, env.cfg.noise.latency_steps)


def evaluated_actor(
    actor: TensorDictModuleBase, cfg: ModelConfig, dt: float, env_latency_steps: int
) -> TensorDictModuleBase:
    """`actor` as it runs on an env that gives one raw map a step: fed fused maps with
    `model.map_fusion`, keeping its own window of them with `model.map_history`."""
    policy = actor if cfg.map_history == 1 else WindowedPolicy(actor, cfg.map_history)
    if cfg.map_fusion.enabled:
        policy = FusedPolicy(policy, make_fusion(cfg.map_fusion, dt, env_latency_steps))
    return policy
