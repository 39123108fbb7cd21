"""Typed configuration schemas, shared by Python construction and Hydra composition.

Field names are the ones of `../shared/SPEC.md` (`env.gap_width`, `env.noise.dropout`,
`reward.delay`, ...). `structured()` checks a Hydra/OmegaConf node against a schema, so a
misspelt or ill-typed field fails at start-up with the field's name.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

T = TypeVar("T")


@dataclass
class NoiseConfig:
    """Sensor and actuation noise (SPEC section 3). `train`, `none` and `noisy` presets."""

    name: str = "train"
    dropout: float = 0.05  # each occupied cell drops out with this probability each step
    false_positive: float = 0.0  # each free cell turns occupied with this probability
    pose_std: list[float] = field(default_factory=lambda: [0.0, 0.0])  # map jitter [m, rad]
    action_scale: list[float] = field(default_factory=lambda: [1.0, 1.0])  # per episode, uniform
    latency_steps: int = 0  # the map the robot sees is this many control steps old


@dataclass
class EnvConfig:
    """The give-way world (SPEC sections 1-3). Lengths in metres, angles in radians."""

    layout: str = "tunnel"
    num_envs: int = 16
    num_robots: int = 2
    tunnel_width: float = 4.5
    road_width: float = 3.0
    wall_thickness: float = 0.3
    gap_width: float = 0.85
    gap_offset: float = 0.0
    start_distance: float = 4.0
    start_separation: list[float] = field(default_factory=lambda: [1.0, 3.0])
    heading_noise: float = 0.0
    goal_distance: float = 4.0
    goal_radius: float = 0.5
    goal_min_separation: float = 1.5  # our choice: goals this far apart laterally (clamped)
    corridor_margin: float = 3.0  # end walls this far behind the starts and past the goals
    episode_seconds: float = 40.0
    control_hz: float = 10.0
    physics_substeps: int = 2
    friction: float = 0.1
    privileged_info: bool = True  # per-robot ground truth under ("agents", "info")
    noise: NoiseConfig = field(default_factory=NoiseConfig)

    @property
    def corridor_width(self) -> float:
        return self.tunnel_width if self.layout == "tunnel" else self.road_width


@dataclass
class RewardConfig:
    """Per-robot reward (SPEC section 4), in the SPEC's units."""

    delay: float = 1.0  # per second while driving
    collision_scale: float = 0.3  # extra delay fraction per step touching an obstacle
    goal: float = 1000.0  # once, on arrival


def structured(schema: type[T], node: Any, where: str) -> T:
    """Validate `node` (dict / DictConfig / dataclass / None) against `schema` and build it.

    Errors name the offending field as `where.field`, e.g. `env.gap_widht`.
    """
    if node is None:
        return schema()
    if isinstance(node, schema):
        return node
    base = OmegaConf.structured(schema)
    try:
        merged = OmegaConf.merge(base, node if isinstance(node, DictConfig) else dict(node))
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or getattr(err, "key", "")
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ValueError(f"{where}.{key}: {first}") from None
    return OmegaConf.to_object(merged)  # type: ignore[return-value]


def replace(cfg: T, **changes: Any) -> T:
    """A copy of a dataclass config with some fields changed; unknown names are refused."""
    names = {f.name for f in fields(cfg)}  # type: ignore[arg-type]
    unknown = set(changes) - names
    if unknown:
        raise ValueError(f"unknown config field(s) {sorted(unknown)}; known: {sorted(names)}")
    from dataclasses import replace as _replace

    return _replace(cfg, **changes)  # type: ignore[type-var]
