"""The give-way task as a batched multi-agent TorchRL environment.

`sim/` is the physical world; this module adds what makes it a task: specs and keys, the
SPEC's reward and termination rules, episode draws, noise and resets. Keys follow TorchRL's
multi-agent convention: per-robot entries live in the ``"agents"`` group of shape
``[num_envs, num_robots]``; ``"info"`` entries (root and per robot) are privileged ground
truth for the prior, the baselines and the metrics, never read by the learned actor.

Per-slot episode parameters (gap width, gap offset, noise rates) live in a memory-mapped
TensorDict, `slot_params`: writing into it, from this process or from the process that owns
a collector whose workers hold the env, takes effect at each slot's next reset. That is how
the curricula change the gap while a collector runs.
"""

from __future__ import annotations

import atexit
import dataclasses
import os
import shutil
import tempfile
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import EnvBase

from giveway.config import SPREAD_FIELDS, EnvConfig, RewardConfig, replace, structured
from giveway.policies.prior import PRIORITIES, PriorController, swing_clearance
from giveway.sim.episode import sample_episode as draw_episode
from giveway.sim.episode import separation_bounds
from giveway.sim.geometry import LAYOUTS, ROBOT_HALF, Scene
from giveway.sim.noise import corrupt_maps
from giveway.sim.occupancy import OccupancyMapper
from giveway.sim.render import render_scene
from giveway.sim.world import BatchedWorld

V_MAX = 0.75  # m/s
W_MAX = 0.75  # rad/s
MAP_SIZE = 80
MAP_RESOLUTION = 0.1
STATE_DIM = 6  # [angular velocity, linear velocity, roll, pitch, goal x, goal y]
_SHM = "/dev/shm"
MIN_WALL = 0.05  # m: the thinnest gap wall (`env.wall_thickness` and its spread's draws)
END_WALLS = ("fixed", "follow")
WALL_DRAWS = ("both", "thicker")  # `env.wall_thickness_draw`: +-spread, or + only

# the slot parameter of each layout's randomised-episode bootstrap weight
# (`curriculum.randomised_bootstrap`)
RANDOMISED_BOOTSTRAP = {layout: f"randomised_bootstrap_{layout}" for layout in LAYOUTS}


def _spread(rng: np.random.Generator, centre: float, spread: float) -> float:
    """centre + uniform(-spread, spread); a zero spread draws nothing, so seeds keep their
    episodes."""
    return centre + rng.uniform(-spread, spread) if spread > 0 else centre


def make_slot_params(num_envs: int, cfg: EnvConfig) -> TensorDict:
    """Per-slot episode parameters, initialised from `cfg`, in memory-mapped files.

    Memory-mapped (not merely shared-memory) tensors pickle by file name, so an env rebuilt
    in a collector worker from a pickled constructor reads the very same numbers; plain
    shared-memory tensors are copied by the cloudpickle that collectors use.
    """
    params = TensorDict(
        {
            "gap_width": torch.full((num_envs,), cfg.gap_width, dtype=torch.float64),
            "gap_offset": torch.full((num_envs,), cfg.gap_offset, dtype=torch.float64),
            "dropout": torch.full((num_envs,), cfg.noise.dropout, dtype=torch.float64),
            "false_positive": torch.full(
                (num_envs,), cfg.noise.false_positive, dtype=torch.float64
            ),
            # MA_bootstrap mixing weight k / k0: executed = clip(a_policy + weight * a_prior)
            "bootstrap_weight": torch.zeros(num_envs, dtype=torch.float64),
            # the share of the training randomisation's spreads an episode draws (1: all of
            # them); the randomisation curriculum raises it from 0
            "randomisation": torch.ones(num_envs, dtype=torch.float64),
            # the prior's weight in a randomised episode of each layout (ours, the randomised
            # episodes' bootstrap; 0: off): max(this, bootstrap_weight) applies there
            **{
                name: torch.zeros(num_envs, dtype=torch.float64)
                for name in RANDOMISED_BOOTSTRAP.values()
            },
        },
        batch_size=[num_envs],
    )
    where = tempfile.mkdtemp(prefix="giveway-slots-", dir=_SHM if os.path.isdir(_SHM) else None)
    atexit.register(shutil.rmtree, where, ignore_errors=True)
    return params.memmap_(prefix=where)


class GiveWayEnv(EnvBase):
    """`num_envs` independent give-way worlds stepped together (see the module docstring).

    Construct with keywords (``GiveWayEnv(num_envs=4, num_robots=2, gap_width=0.85,
    seed=0)``), from a config (``config=EnvConfig(...)`` or a Hydra ``cfg.env`` node), or
    both: keywords override the config's fields.
    """

    batch_locked = True

    def __init__(
        self,
        num_envs: int | None = None,
        num_robots: int | None = None,
        gap_width: float | None = None,
        seed: int = 0,
        *,
        config: EnvConfig | dict | Any | None = None,
        reward: RewardConfig | dict | Any | None = None,
        slot_params: TensorDictBase | None = None,
        device: str | torch.device = "cpu",
        slot_offset: int = 0,
        **overrides: Any,
    ) -> None:
        cfg = structured(EnvConfig, config, "env")
        for name, val in (
            ("num_envs", num_envs),
            ("num_robots", num_robots),
            ("gap_width", gap_width),
        ):
            if val is not None:
                overrides[name] = val
        cfg = replace(cfg, **overrides) if overrides else cfg
        self.cfg = cfg
        self.reward_cfg = structured(RewardConfig, reward, "reward")
        if self.reward_cfg.robot_collision < 0:
            raise ValueError(
                f"reward.robot_collision={self.reward_cfg.robot_collision}: a penalty, >= 0"
            )
        self._validate(cfg)
        n, r = cfg.num_envs, cfg.num_robots
        super().__init__(device=device, batch_size=torch.Size([n]))
        self.num_envs, self.num_robots = n, r
        self.dt = 1.0 / cfg.control_hz
        self.max_steps = int(round(cfg.episode_seconds * cfg.control_hz))
        if slot_params is None:
            slot_params = make_slot_params(n, cfg)
        elif tuple(slot_params.batch_size) != (n,):
            raise ValueError(f"slot_params batch size {list(slot_params.batch_size)} != [{n}]")
        self.slot_params = slot_params

        # the world's extent: behind the farthest start and past the farthest goal drawn (the
        # end walls stay there with env.end_walls=fixed; `follow` moves them with each episode)
        self.x_min = -(cfg.start_distance + cfg.start_distance_spread + cfg.corridor_margin)
        self.x_max = cfg.goal_distance + cfg.goal_distance_spread + cfg.corridor_margin
        # the widest corridor drawn, + 0.1 for the "gap + 0.2 m" floor of a narrowed one
        half = max(self._widths(cfg)) / 2 + cfg.corridor_width_spread + 0.1 + 0.3
        self.world = BatchedWorld(n, r, self.dt, cfg.physics_substeps, cfg.friction)
        self.mapper = OccupancyMapper(
            n,
            (self.x_min - 0.3, self.x_max + 0.3, -half, half),
            MAP_SIZE,
            MAP_RESOLUTION,
            world_resolution=cfg.raster_resolution,
        )
        self.scenes: list[Scene | None] = [None] * n
        self.prior = PriorController(n, r, self.dt, priority=cfg.prior_priority)
        self._alloc_state()
        self._make_specs()
        self.slot_offset = slot_offset  # slot e draws as slot slot_offset + e would
        self.set_seed(seed)

    # --- construction --------------------------------------------------------------------
    @classmethod
    def from_config(cls, env_cfg: Any, reward_cfg: Any = None, **kwargs: Any) -> GiveWayEnv:
        """Build from Hydra's ``cfg.env`` (and ``cfg.reward``)."""
        return cls(config=env_cfg, reward=reward_cfg, **kwargs)

    @staticmethod
    def _validate(cfg: EnvConfig) -> None:
        if cfg.layout not in LAYOUTS:
            raise ValueError(f"env.layout: unknown layout {cfg.layout!r}; known: {list(LAYOUTS)}")
        if cfg.prior_priority not in PRIORITIES:
            raise ValueError(
                f"env.prior_priority: unknown rule {cfg.prior_priority!r}; known: {PRIORITIES}"
            )
        if cfg.num_envs < 1:
            raise ValueError(f"env.num_envs must be >= 1, got {cfg.num_envs}")
        if cfg.num_robots < 1:
            raise ValueError(f"env.num_robots must be >= 1, got {cfg.num_robots}")
        if cfg.control_hz <= 0 or cfg.episode_seconds <= 0:
            raise ValueError("env.control_hz and env.episode_seconds must be > 0")
        if cfg.corridor_width <= 1.0:
            raise ValueError(f"corridor width {cfg.corridor_width} m is narrower than a robot")
        n = cfg.noise
        for name in ("dropout", "false_positive"):
            val = getattr(n, name)
            if not 0.0 <= val <= 1.0:
                raise ValueError(f"env.noise.{name} must be in [0, 1], got {val}")
        if len(n.action_scale) != 2 or not 0 < n.action_scale[0] <= n.action_scale[1]:
            raise ValueError(
                f"env.noise.action_scale must be [low, high] > 0, got {list(n.action_scale)}"
            )
        if len(n.pose_std) != 2 or min(n.pose_std) < 0:
            raise ValueError(
                f"env.noise.pose_std must be [metres, radians] >= 0, got {list(n.pose_std)}"
            )
        if not 0.0 < cfg.raster_resolution <= MAP_RESOLUTION:
            raise ValueError(
                f"env.raster_resolution must be in (0, {MAP_RESOLUTION}] m (the map's cell), "
                f"got {cfg.raster_resolution}"
            )
        if cfg.end_walls not in END_WALLS:
            raise ValueError(f"env.end_walls: {cfg.end_walls!r}; known: {list(END_WALLS)}")
        if not 0.0 <= cfg.randomised_fraction <= 1.0:
            raise ValueError(
                f"env.randomised_fraction must be in [0, 1], got {cfg.randomised_fraction}"
            )
        if not 0.0 <= cfg.start_wall_fraction <= 1.0:
            raise ValueError(
                f"env.start_wall_fraction must be in [0, 1], got {cfg.start_wall_fraction}"
            )
        if not 0.0 <= n.episode_fraction <= 1.0:
            raise ValueError(
                f"env.noise.episode_fraction must be in [0, 1], got {n.episode_fraction}"
            )
        if n.latency_steps < 0:
            raise ValueError(f"env.noise.latency_steps must be >= 0, got {n.latency_steps}")
        for name in SPREAD_FIELDS:
            val = getattr(cfg, name)
            if not np.isfinite(val) or val < 0:
                raise ValueError(f"env.{name} must be >= 0, got {val}")
        wide = list(cfg.randomised_gap_width)
        if wide and (len(wide) != 2 or not 0.0 < wide[0] <= wide[1]):
            raise ValueError(
                "env.randomised_gap_width must be [] or [low, high] with 0 < low <= high, "
                f"got {wide}"
            )
        if cfg.wall_thickness_draw not in WALL_DRAWS:
            raise ValueError(
                f"env.wall_thickness_draw: {cfg.wall_thickness_draw!r}; known: {list(WALL_DRAWS)}"
            )
        if cfg.wall_thickness < MIN_WALL - 1e-9:
            raise ValueError(
                f"env.wall_thickness must be >= {MIN_WALL} m, got {cfg.wall_thickness}"
            )
        # the nearest start keeps the whole footprint (any heading) clear of the thickest gap
        # wall drawn; the nearest goal circle lies past it
        thickest = cfg.wall_thickness + cfg.wall_thickness_spread
        near_start = thickest / 2 + float(np.hypot(*ROBOT_HALF)) + 0.1
        if cfg.start_distance - cfg.start_distance_spread < near_start:
            raise ValueError(
                f"env.start_distance - env.start_distance_spread must be >= {near_start:.2f} m "
                f"(a robot clear of the wall), got {cfg.start_distance} - "
                f"{cfg.start_distance_spread}"
            )
        near_goal = thickest / 2 + cfg.goal_radius
        if cfg.goal_distance - cfg.goal_distance_spread < near_goal:
            raise ValueError(
                f"env.goal_distance - env.goal_distance_spread must be >= {near_goal:.2f} m "
                f"(the goal circle past the wall), got {cfg.goal_distance} - "
                f"{cfg.goal_distance_spread}"
            )
        if len(cfg.start_separation) != 2:
            raise ValueError("env.start_separation must be [low, high]")
        for name in cfg.layout_mix:
            if name not in LAYOUTS:
                raise ValueError(f"env.layout_mix: unknown layout {name!r}; known: {list(LAYOUTS)}")
        narrowest = min(GiveWayEnv._widths(cfg)) - cfg.corridor_width_spread
        randomised = bool(cfg.layout_mix) or cfg.corridor_width_spread > 0
        if narrowest <= 1.0:
            raise ValueError(
                f"env.corridor_width_spread={cfg.corridor_width_spread} leaves a {narrowest:.2f} m "
                "corridor, narrower than a robot"
            )
        sep = tuple(cfg.start_separation)
        try:
            separation_bounds(sep, narrowest, cfg.num_robots, cfg.heading_noise)
        except ValueError as err:
            if not randomised:
                raise
            raise ValueError(
                f"env.layout_mix / env.corridor_width_spread: the narrowest corridor drawn "
                f"({narrowest:.2f} m) cannot fit the start separation: {err}"
            ) from None
        GiveWayEnv.check_gap(cfg, cfg.gap_width, cfg.gap_offset)
        if wide:
            GiveWayEnv.check_gap(cfg, wide[1], cfg.gap_offset)

    @staticmethod
    def check_gap(cfg: EnvConfig, width: float, offset: float) -> None:
        """The gap must fit inside the corridor of every layout an episode may draw (at its
        nominal width: a width spread never narrows it below the gap + 0.2 m)."""
        for layout in cfg.layout_mix or [cfg.layout]:
            Scene(layout, cfg.width_of(layout), width, offset, cfg.wall_thickness, -1.0, 1.0)

    def _alloc_state(self) -> None:
        n, r = self.num_envs, self.num_robots
        self.goal = np.zeros((n, r, 2))
        self.prev_pose = np.zeros((n, r, 3))
        self.velocity = np.zeros((n, r, 2))  # measured (v, w)
        self.reached = np.zeros((n, r), dtype=bool)
        self.touching = np.zeros((n, r), dtype=bool)
        self.contacted = np.zeros((n, r), dtype=bool)
        self.time_to_goal = np.full((n, r), np.nan)
        self.robot_collision = np.zeros(n, dtype=bool)
        self.steps = np.zeros(n, dtype=np.int64)
        self.action_scale = np.ones((n, r))
        self.dropout = np.zeros(n)
        self.noisy = np.ones(n, dtype=bool)  # this episode has the profile's noise
        self.false_positive = np.zeros(n)
        self.gap = np.zeros((n, 2), dtype=np.float32)  # width, offset of each slot's scene
        self.wall = np.zeros(n, dtype=np.float32)  # the gap wall's thickness, each slot's scene
        self.corridor = np.zeros(n, dtype=np.float32)  # side wall to side wall, each slot's
        self.layout_index = np.zeros(n, dtype=np.int64)  # LAYOUTS index of each slot's scene
        # the randomisation share each slot's episode was drawn at: the `randomisation` slot
        # parameter at reset, or -1 where `env.randomised_fraction` kept it nominal
        self.share = np.ones(n, dtype=np.float32)
        self.obs_state = np.zeros((n, r, STATE_DIM), dtype=np.float32)
        self.obs_map = np.zeros((n, r, MAP_SIZE, MAP_SIZE), dtype=np.uint8)
        self._map_history: list[np.ndarray] = []

    def _make_specs(self) -> None:
        n, r = self.num_envs, self.num_robots
        ar = (n, r)
        lim = torch.tensor([V_MAX, W_MAX])
        agent_info = Composite(
            pose=Unbounded((*ar, 3)),  # x, y, yaw in the world's frame (gap at x = 0)
            velocity=Unbounded((*ar, 2)),  # measured v, w
            goal=Unbounded((*ar, 2)),
            reached_goal=Unbounded((*ar, 1), dtype=torch.bool),
            obstacle_contact=Unbounded((*ar, 1), dtype=torch.bool),  # during this step
            time_to_goal=Unbounded((*ar, 1)),  # NaN until reached
            shape=ar,
        )
        info = Composite(
            gap_width=Unbounded((n, 1)),
            gap_offset=Unbounded((n, 1)),
            corridor_width=Unbounded((n, 1)),  # between the side walls, y = +-width / 2
            wall_thickness=Unbounded((n, 1)),  # the gap wall's (x = +-thickness / 2)
            # the `randomisation` slot parameter this episode was drawn at (an episode outside
            # env.randomised_fraction drew none of it): the randomisation curriculum's record
            randomisation=Unbounded((n, 1)),
            # the episode's layout, an index into LAYOUTS (0 tunnel, 1 road): with
            # env.layout_mix, the training log splits its outcomes by layout
            layout=Unbounded((n, 1), dtype=torch.int64),
            time=Unbounded((n, 1)),  # seconds since the episode began
            # control steps this episode's maps are late (the sensor's known delay: a robot's
            # map filter may compensate it, `model.map_fusion`)
            map_latency=Unbounded((n, 1), dtype=torch.int64),
            robot_collision=Unbounded((n, 1), dtype=torch.bool),  # so far this episode
            obstacle_contact=Unbounded((n, 1), dtype=torch.bool),  # any robot, so far
            all_reached=Unbounded((n, 1), dtype=torch.bool),  # every robot at its goal
            success=Unbounded((n, 1), dtype=torch.bool),  # all reached, no contact of any kind
            shape=(n,),
        )
        agents = {
            "observation": Composite(
                state=Unbounded((*ar, STATE_DIM)),
                occupancy=Bounded(0, 1, (*ar, MAP_SIZE, MAP_SIZE), dtype=torch.uint8),
                shape=ar,
            )
        }
        if self.cfg.privileged_info:
            agents["info"] = agent_info
        if self.cfg.prior_weight_obs:  # for a critic that knows the prior's share
            agents["prior_weight"] = Unbounded((*ar, 1))
        self.observation_spec = Composite(agents=Composite(agents, shape=ar), info=info, shape=(n,))
        self.action_spec = Composite(
            agents=Composite(
                action=Bounded(-lim.expand(*ar, 2), lim.expand(*ar, 2), (*ar, 2)), shape=ar
            ),
            shape=(n,),
        )
        self.reward_spec = Composite(
            agents=Composite(reward=Unbounded((*ar, 1)), shape=ar), shape=(n,)
        )
        flag = {"dtype": torch.bool}
        self.done_spec = Composite(
            done=Unbounded((n, 1), **flag),
            terminated=Unbounded((n, 1), **flag),
            truncated=Unbounded((n, 1), **flag),
            agents=Composite(
                done=Unbounded((*ar, 1), **flag),
                terminated=Unbounded((*ar, 1), **flag),
                shape=ar,
            ),
            shape=(n,),
        )

    def _set_seed(self, seed: int | None) -> None:
        seed = 0 if seed is None else int(seed)
        self.seed = seed
        # separate streams per slot: episode draws never depend on how long episodes ran
        # (slot_offset: an env holding slots k..k+n of a larger batch draws as those slots)
        slots = range(self.slot_offset, self.slot_offset + self.num_envs)
        self._episode_rng = [np.random.default_rng([seed, e, 0]) for e in slots]
        self._noise_rng = [np.random.default_rng([seed, e, 1]) for e in slots]

    # --- episodes ------------------------------------------------------------------------
    @staticmethod
    def _widths(cfg: EnvConfig) -> list[float]:
        """The corridor widths (before any spread) of every layout an episode may draw."""
        return [cfg.width_of(name) for name in cfg.layout_mix or [cfg.layout]]

    def _scene_for(
        self, e: int, rng: np.random.Generator | None = None, scale: float = 1.0
    ) -> Scene:
        """Slot e's scene. With an `rng`, the training randomisation: the layout from
        `env.layout_mix`, the gap width from `env.randomised_gap_width`, the corridor width
        +-`env.corridor_width_spread` (never narrower than the gap + 0.2 m), the gap centre
        +-`env.gap_offset_spread` around the slot's offset, clamped to leave 0.05 m of wall at
        each side, the gap wall's thickness +-`env.wall_thickness_spread` (never under
        MIN_WALL; only + with `env.wall_thickness_draw=thicker`). Each is drawn only when it is
        on, so the episodes of a seed do not change when it is off. `scale` < 1 (the slot's
        `randomisation`) shrinks the spreads and keeps `env.layout` with probability 1 - scale,
        drawn on the noise stream."""
        p = self.slot_params
        cfg = self.cfg
        width, offset = float(p["gap_width"][e]), float(p["gap_offset"][e])
        layout, corridor = cfg.layout, cfg.corridor_width
        if rng is not None and cfg.layout_mix:
            drawn = cfg.layout_mix[int(rng.integers(len(cfg.layout_mix)))]
            if scale >= 1.0 or self._noise_rng[e].random() < scale:
                layout, corridor = drawn, cfg.width_of(drawn)
        if rng is not None and cfg.randomised_gap_width:
            low, high = cfg.randomised_gap_width
            low = max(low, width)  # never narrower than the slot's (the curriculum's) gap
            width += (rng.uniform(low, max(low, high)) - width) * scale
        if rng is not None and cfg.corridor_width_spread > 0:
            corridor += rng.uniform(-1, 1) * cfg.corridor_width_spread * scale
            corridor = max(corridor, width + 0.2 + 2 * abs(offset))
        if cfg.gap_offset_spread > 0 and rng is not None:
            reach = max(corridor / 2 - width / 2 - 0.05, 0.0)
            shift = rng.uniform(-1, 1) * cfg.gap_offset_spread * scale
            offset = float(np.clip(offset + shift, -reach, reach))
        thickness = cfg.wall_thickness
        if cfg.wall_thickness_spread > 0 and rng is not None:
            # uniform on +-spread cut at MIN_WALL, so a draw may reach past twice the nominal
            # wall; one number from the stream as before, so the same draws (to rounding)
            # wherever the range stays above MIN_WALL
            reach = cfg.wall_thickness_spread * scale
            thinnest = thickness if cfg.wall_thickness_draw == "thicker" else thickness - reach
            thickness = rng.uniform(max(thinnest, MIN_WALL), thickness + reach)
        return Scene(
            layout,
            corridor,
            width,
            offset,
            thickness,
            self.x_min,
            self.x_max,
        )

    def _reset_world(self, e: int) -> None:
        cfg = self.cfg
        rng = self._episode_rng[e]
        randomised = True
        if cfg.randomised_fraction < 1.0:  # the noise stream, as for `noise.episode_fraction`
            randomised = bool(self._noise_rng[e].random() < cfg.randomised_fraction)
        share = float(self.slot_params["randomisation"][e])
        self.share[e] = share if randomised else -1.0
        scale = share * randomised
        scene = self._scene_for(e, rng if randomised else None, scale)
        start = _spread(rng, cfg.start_distance, cfg.start_distance_spread * scale)
        goal = _spread(rng, cfg.goal_distance, cfg.goal_distance_spread * scale)
        if cfg.end_walls == "follow":  # the end walls as far from this episode's starts and
            # goals as the nominal ones are, so only the draws differ from the nominal world
            scene = dataclasses.replace(
                scene, x_min=-(start + cfg.corridor_margin), x_max=goal + cfg.corridor_margin
            )
        if scene != self.scenes[e]:
            self.world.set_scene(e, scene)
            self.mapper.draw_scene(e, scene, road_outer=8.0)
            self.scenes[e] = scene
            self.gap[e] = (scene.gap_width, scene.gap_offset)
            self.wall[e] = scene.wall_thickness
            self.corridor[e] = scene.corridor_width
            self.layout_index[e] = LAYOUTS.index(scene.layout)
        wall_side = 0
        if cfg.start_wall_fraction > 0.0:  # the noise stream, so starts stay those of the seed
            u = self._noise_rng[e].random()
            if u < cfg.start_wall_fraction:
                wall_side = 1 if u < cfg.start_wall_fraction / 2 else -1
        poses, goals = draw_episode(
            rng,
            num_robots=self.num_robots,
            corridor_width=scene.corridor_width,
            start_distance=start,
            separation=tuple(cfg.start_separation),
            heading_noise=cfg.heading_noise * scale,
            goal_distance=goal,
            goal_min_separation=cfg.goal_min_separation,
            wall_side=wall_side,
        )
        clearance = swing_clearance(poses, scene.gap_offset, scene.corridor_width)
        self.prior.reset(e, rng, poses[:, 1], clearance)
        self.world.place_robots(e, poses)
        self.goal[e] = goals
        self.prev_pose[e] = poses
        self.velocity[e] = 0.0
        self.action_scale[e] = rng.uniform(*cfg.noise.action_scale, size=self.num_robots)
        self.reached[e] = self.touching[e] = self.contacted[e] = False
        self.time_to_goal[e] = np.nan
        self.robot_collision[e] = False
        self.steps[e] = 0
        noisy = True
        if cfg.noise.episode_fraction < 1.0:  # drawn only when on: the noise stream, not the
            # episode's, so starts and goals stay those of the seed
            noisy = bool(self._noise_rng[e].random() < cfg.noise.episode_fraction)
        # noise.on_randomised false: an episode with a randomised geometry or start is clean,
        # so the noisy precision is trained on the nominal geometry only
        self.noisy[e] = noisy and (cfg.noise.on_randomised or scale == 0.0)
        on = float(self.noisy[e])
        if not self.noisy[e]:
            self.action_scale[e] = 1.0
        self.dropout[e] = on * float(self.slot_params["dropout"][e])
        self.false_positive[e] = on * float(self.slot_params["false_positive"][e])

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None:
            worlds = np.arange(self.num_envs)
        else:
            worlds = np.flatnonzero(mask.reshape(self.num_envs).cpu().numpy())
        for e in worlds:
            self._reset_world(int(e))
        self._observe(worlds, reset=True)
        no = np.zeros(self.num_envs, dtype=bool)
        return self._output(no, no, rewards=None)

    # --- stepping ------------------------------------------------------------------------
    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get(("agents", "action")).detach().cpu().numpy().astype(np.float64)
        if not np.isfinite(action).all():
            raise ValueError("('agents', 'action') holds non-finite values (NaN or inf)")
        mix = self._prior_weight()
        if (mix > 0).any():  # MA_bootstrap: the prior's share is part of the dynamics
            prior = self.prior.act(self.world.pose, self.goal, self.gap, self.reached)
            action = action + mix[:, None, None] * prior
        v = np.clip(action[..., 0], -V_MAX, V_MAX) * self.action_scale
        w = np.clip(action[..., 1], -W_MAX, W_MAX) * self.action_scale
        driving = ~self.reached
        v[~driving] = 0.0
        w[~driving] = 0.0
        shaping = self.reward_cfg.progress
        before = self._path_length(self.world.pose) if shaping else None
        rr, touching = self.world.step(v, w)
        pose = self.world.pose
        self._measure_velocity(pose)
        self.steps += 1
        time = self.steps * self.dt

        dist = np.linalg.norm(pose[..., :2] - self.goal, axis=-1)
        arrived = driving & (dist < self.cfg.goal_radius)
        rc = self.reward_cfg
        step_delay = rc.delay * self.dt
        reward = -step_delay * driving - rc.collision_scale * step_delay * (touching & driving)
        reward = reward + rc.goal * arrived
        collided = rr.any(axis=(1, 2))
        if rc.robot_collision:  # optional (an ablation, not the SPEC's main result)
            reward = reward - rc.robot_collision * (collided[:, None] & driving)
        if shaping:  # optional, an ablation of its own (SPEC section 4): path progress
            reward = reward + shaping * (before - self._path_length(pose)) * driving
        self.time_to_goal[arrived] = np.broadcast_to(time[:, None], arrived.shape)[arrived]
        self.reached |= arrived
        self.touching = touching
        self.contacted |= touching
        self.robot_collision |= collided

        still = ~self.reached
        all_stuck = still.any(axis=1) & (touching | ~still).all(axis=1)
        terminated = collided | ~still.any(axis=1) | all_stuck
        truncated = (self.steps >= self.max_steps) & ~terminated
        self._observe(np.arange(self.num_envs), reset=False)
        return self._output(terminated, truncated, rewards=reward)

    def _prior_weight(self) -> np.ndarray:
        """Per slot, the prior's weight in the executed action: the SPEC's bootstrap weight,
        or in an episode drawn randomised its layout's randomised-bootstrap weight if that is
        larger."""
        mix = self.slot_params["bootstrap_weight"].numpy()
        per_layout = np.stack(
            [self.slot_params[RANDOMISED_BOOTSTRAP[name]].numpy() for name in LAYOUTS], axis=1
        )
        if not per_layout.any():
            return mix
        extra = per_layout[np.arange(self.num_envs), self.layout_index] * (self.share >= 0)
        return np.maximum(mix, extra)

    def _path_length(self, pose: np.ndarray) -> np.ndarray:
        """Length [E, R] of the path to the goal via the gap's centre while before the wall:
        the potential of `reward.progress`, whose per-step differences telescope to the
        progress an episode made (so ending an episode early earns nothing extra)."""
        xy = pose[..., :2]
        gap = np.stack([np.zeros(self.num_envs), self.gap[:, 1]], -1)[:, None, :]
        via = np.linalg.norm(xy - gap, axis=-1) + np.linalg.norm(self.goal - gap, axis=-1)
        return np.where(xy[..., 0] < 0.0, via, np.linalg.norm(self.goal - xy, axis=-1))

    def _measure_velocity(self, pose: np.ndarray) -> None:
        d = pose - self.prev_pose
        dyaw = (d[..., 2] + np.pi) % (2 * np.pi) - np.pi
        mid = self.prev_pose[..., 2] + dyaw / 2
        self.velocity[..., 0] = (d[..., 0] * np.cos(mid) + d[..., 1] * np.sin(mid)) / self.dt
        self.velocity[..., 1] = dyaw / self.dt
        self.prev_pose = pose.copy()

    # --- observation ---------------------------------------------------------------------
    def _observe(self, worlds: np.ndarray, reset: bool) -> None:
        """Compute the observation of `worlds` into `obs_state` / `obs_map` (fresh arrays)."""
        if worlds.size == 0:
            return
        pose = self.world.pose[worlds]
        cfg = self.cfg.noise
        view = pose
        if cfg.pose_std[0] > 0 or cfg.pose_std[1] > 0:
            jitter = np.stack(
                [
                    g.normal(0.0, 1.0, size=(self.num_robots, 3))
                    for g in (self._noise_rng[e] for e in worlds)
                ]
            )
            jitter *= self.noisy[worlds, None, None]
            view = pose + jitter * np.array([cfg.pose_std[0], cfg.pose_std[0], cfg.pose_std[1]])
        maps = self.mapper.maps(pose, view, worlds=worlds)
        corrupt_maps(
            maps,
            [self._noise_rng[e] for e in worlds],
            self.dropout[worlds],
            self.false_positive[worlds],
        )
        maps = self._delay(maps, worlds, reset)
        full = worlds.size == self.num_envs
        if full:
            self.obs_map = maps
        else:
            self.obs_map = self.obs_map.copy()
            self.obs_map[worlds] = maps
        state = self.obs_state.copy()
        yaw = pose[..., 2]
        rel = self.goal[worlds] - pose[..., :2]
        c, s = np.cos(yaw), np.sin(yaw)
        state[worlds, :, 0] = self.velocity[worlds, :, 1]
        state[worlds, :, 1] = self.velocity[worlds, :, 0]
        state[worlds, :, 2:4] = self.world.roll_pitch[worlds]
        state[worlds, :, 4] = c * rel[..., 0] + s * rel[..., 1]
        state[worlds, :, 5] = -s * rel[..., 0] + c * rel[..., 1]
        self.obs_state = state

    def _delay(self, maps: np.ndarray, worlds: np.ndarray, reset: bool) -> np.ndarray:
        """Sensor latency: emit the map from `latency_steps` control steps ago."""
        lag = self.cfg.noise.latency_steps
        if lag == 0:
            return maps
        if not self._map_history:
            self._map_history = [np.zeros_like(self.obs_map) for _ in range(lag)]
        if reset:  # a fresh episode has no past: its first maps are the current one
            for h in self._map_history:
                h[worlds] = maps
            return maps
        oldest = self._map_history.pop(0)
        out = oldest[worlds].copy()
        clean = ~self.noisy[worlds]
        out[clean] = maps[clean]  # a noise-free episode sees the current map
        newest = oldest  # recycle the buffer
        newest[worlds] = maps
        self._map_history.append(newest)
        return out

    def _output(
        self, terminated: np.ndarray, truncated: np.ndarray, rewards: np.ndarray | None
    ) -> TensorDictBase:
        # TensorDict._new_unsafe: the shapes are ours and right by construction, and the
        # checked constructor costs more than the rest of this method.
        n, r = self.num_envs, self.num_robots
        t = torch.from_numpy
        term = t(terminated.reshape(n, 1))
        trunc = t(truncated.reshape(n, 1))
        done = term | trunc
        expand = (n, r, 1)
        agents = {
            "observation": {"state": t(self.obs_state), "occupancy": t(self.obs_map)},
            "done": done.unsqueeze(1).expand(expand).clone(),
            "terminated": term.unsqueeze(1).expand(expand).clone(),
        }
        if rewards is not None:
            agents["reward"] = t(rewards[..., None].astype(np.float32))
        if self.cfg.prior_weight_obs:
            weight = torch.from_numpy(self._prior_weight().astype(np.float32))
            agents["prior_weight"] = weight[:, None, None].expand(n, r, 1).clone()
        if self.cfg.privileged_info:
            agents["info"] = {
                "pose": t(self.world.pose.astype(np.float32)),
                "velocity": t(self.velocity.astype(np.float32)),
                "goal": t(self.goal.astype(np.float32)),
                "reached_goal": t(self.reached[..., None].copy()),
                "obstacle_contact": t(self.touching[..., None].copy()),
                "time_to_goal": t(self.time_to_goal[..., None].astype(np.float32)),
            }
        contact = self.contacted.any(1, keepdims=True)
        all_reached = self.reached.all(1, keepdims=True)
        success = all_reached & ~self.robot_collision[:, None] & ~contact
        out = {
            "agents": TensorDict._new_unsafe(agents, batch_size=(n, r), device=self.device),
            "info": {
                "gap_width": t(self.gap[:, 0:1].copy()),
                "gap_offset": t(self.gap[:, 1:2].copy()),
                "corridor_width": t(self.corridor[:, None].copy()),
                "wall_thickness": t(self.wall[:, None].copy()),
                "randomisation": t(self.share[:, None].copy()),
                "layout": t(self.layout_index[:, None].copy()),
                "time": t((self.steps * self.dt)[:, None].astype(np.float32)),
                "map_latency": t(self.noisy[:, None] * np.int64(self.cfg.noise.latency_steps)),
                "robot_collision": t(self.robot_collision[:, None].copy()),
                "obstacle_contact": t(contact),
                "all_reached": t(all_reached),
                "success": t(success),
            },
            "done": done,
            "terminated": term,
            "truncated": trunc,
        }
        return TensorDict._new_unsafe(out, batch_size=self.batch_size, device=self.device)

    # --- parameters, rendering, lifecycle ------------------------------------------------
    def set_slot_params(self, slots: Any = slice(None), **values: float) -> None:
        """Write per-slot parameters: ``gap_width``, ``gap_offset``, ``dropout``,
        ``false_positive`` and ``randomisation`` (in [0, 1]) apply at each slot's next reset,
        ``bootstrap_weight`` and ``randomised_bootstrap_<layout>`` from the next step."""
        unknown = set(values) - set(self.slot_params.keys())
        if unknown:
            raise KeyError(
                f"unknown slot parameter {sorted(unknown)[0]!r}; "
                f"known: {sorted(self.slot_params.keys())}"
            )
        new = self.slot_params.clone()
        for name, val in values.items():
            new[name][slots] = torch.as_tensor(val, dtype=torch.float64)
        if "gap_width" in values or "gap_offset" in values:  # the Scene's own check, per slot
            for width, offset in zip(
                new["gap_width"].tolist(), new["gap_offset"].tolist(), strict=True
            ):
                self.check_gap(self.cfg, width, offset)
        scale = new["randomisation"]
        if "randomisation" in values and not bool(((scale >= 0) & (scale <= 1)).all()):
            raise ValueError(
                f"slot parameter randomisation must be in [0, 1], got {values['randomisation']}"
            )
        for name in values:
            self.slot_params[name].copy_(new[name])

    def place(self, slot: int, poses: Any, goals: Any | None = None) -> None:
        """Start slot `slot`'s episode over from given poses [R, 3] (x, y, yaw) and, optionally,
        goals [R, 2], instead of drawn ones: for scripted scenarios and tests. The observation
        is refreshed; call before the next `step`. Poses are not checked for overlap."""
        poses = np.asarray(poses, dtype=np.float64).reshape(self.num_robots, 3)
        if not np.isfinite(poses).all():
            raise ValueError("place(): poses must be finite")
        self._reset_world(slot)
        self.world.place_robots(slot, poses)
        self.prev_pose[slot] = poses
        scene = self.scenes[slot]  # the prior's priority and first arcs: these starts
        clearance = swing_clearance(poses, scene.gap_offset, scene.corridor_width)
        self.prior.reset(slot, self._episode_rng[slot], poses[:, 1], clearance)
        if goals is not None:
            self.goal[slot] = np.asarray(goals, dtype=np.float64).reshape(self.num_robots, 2)
        self._observe(np.array([slot]), reset=True)

    def observation(self) -> TensorDictBase:
        """The current observation (as `reset` returns it), e.g. after `place`."""
        no = np.zeros(self.num_envs, dtype=bool)
        return self._output(no, no, rewards=None)

    def render(self, index: int = 0, pixels_per_metre: int = 20) -> np.ndarray:
        """Top-down RGB image [H, W, 3] of slot `index`: walls grey, robots coloured, goals
        as rings in their robot's colour; x to the right, y up."""
        scene = self.scenes[index]
        if scene is None:
            raise RuntimeError("render() before reset(): nothing to draw yet")
        return render_scene(
            scene, self.world.pose[index], self.goal[index], self.cfg.goal_radius, pixels_per_metre
        )

    def close(self, *, raise_if_closed: bool = True) -> None:
        if getattr(self, "world", None) is not None:
            self.world.close()
        try:
            super().close(raise_if_closed=raise_if_closed)
        except TypeError:  # older signature
            super().close()
