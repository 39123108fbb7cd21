"""Odometry-aligned fusion of successive maps (`model.map_fusion`): the robot's own filter.

The `noisy` profile draws each map from a pose 3 cm / 0.02 rad off, afresh every step, and
emits it one step late, against 3.5 cm of clearance a side at the 0.85 m gap: a memoryless
policy steers after every jittered frame (session 8: latency alone 94 -> 40 %, jitter alone
-> 25 %). A real robot fuses its scans in a frame its odometry keeps; so does this filter,
from the robot's own observation only (decentralised): the state's linear and angular
velocity give the motion over the last step, the running map is moved by it (bilinear
resampling), and the newest map, first moved forward over the sensor's known latency, is
averaged in with weight `alpha`. The policy sees the average thresholded back to {0, 1}, so
the networks and their input stay as they are (a policy trained without the filter runs
with it); with `soft` it sees the average itself (float32), where a wall's edge between two
cell centres reads as a fraction: the sub-cell position the jittered maps carry between
them, which the threshold throws away.

`MapFusion` holds the per-robot state; `MapFusionTransform` runs it on a training env
(before `CatFrames`, so a map history stacks fused maps); `FusedPolicy` runs it inside a
policy for the evaluation envs, which give one raw map a step (as `WindowedPolicy` does).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.data import Bounded, Composite
from torchrl.envs import Transform
from torchrl.envs.transforms.utils import _get_reset

from giveway.config import MapFusionConfig
from giveway.policies.history import OCCUPANCY, act_on_maps, episode_starts

STATE = ("agents", "observation", "state")  # [angular velocity, linear velocity, ...]
LATENCY = ("info", "map_latency")  # [E, 1] control steps this episode's maps are late


def check_fusion(cfg: MapFusionConfig) -> None:
    """Refuse settings the filter cannot mean, naming the field."""
    if not 0.0 < cfg.alpha <= 1.0:
        raise ValueError(f"model.map_fusion.alpha must be in (0, 1], got {cfg.alpha}")
    if not 0.0 < cfg.threshold <= 1.0:
        raise ValueError(f"model.map_fusion.threshold must be in (0, 1], got {cfg.threshold}")
    if cfg.latency_steps is not None and cfg.latency_steps < 0:
        raise ValueError(
            f"model.map_fusion.latency_steps must be >= 0 or null, got {cfg.latency_steps}"
        )


class MapFusion:
    """Running fused map per (slot, robot). Maps: [E, R, M, M] uint8, row 0 the robot's
    front, column 0 its left, cells `resolution` metres (the env's convention)."""

    def __init__(
        self,
        alpha: float,
        latency_steps: int,
        threshold: float,
        dt: float,
        map_size: int = 80,
        resolution: float = 0.1,
        per_slot: bool = False,
        soft: bool = False,
    ) -> None:
        if latency_steps < 0:
            raise ValueError(f"latency_steps must be >= 0, got {latency_steps}")
        self.alpha, self.latency, self.threshold, self.dt = alpha, latency_steps, threshold, dt
        self.size, self.res = map_size, resolution
        self.fused: torch.Tensor | None = None  # [E, R, M, M] float
        self.per_slot = per_slot  # each slot's latency from the env, at most latency_steps
        self.soft = soft  # output the average (float32), not it thresholded
        self.motions: list[torch.Tensor] = []  # the last steps' motions [E, R, 3], newest last

    def _motion(self, state: torch.Tensor) -> torch.Tensor:
        """This step's motion (dx, dy, dyaw) [E, R, 3] in the previous step's robot frame,
        from the measured velocities (an arc: the chord along the mid-step heading)."""
        w, v = state[..., 0].float(), state[..., 1].float()
        dyaw, d = w * self.dt, v * self.dt
        return torch.stack([d * torch.cos(dyaw / 2), d * torch.sin(dyaw / 2), dyaw], -1)

    def _resample(self, maps: torch.Tensor, motions: list[torch.Tensor]) -> torch.Tensor:
        """`maps` [E, R, C, M, M] float drawn in the frame the robot had before `motions`
        (oldest first), seen from the frame after them: one bilinear lookup. In grid_sample's
        coordinates (column, row in [-1, 1]) a cell at (fwd, left) metres is
        (-left, -fwd) / S, S the half-width, so each motion is one 2-D affine map."""
        e, r, c, m = maps.shape[0], maps.shape[1], maps.shape[2], self.size
        half = self.res * (m - 1) / 2
        total = torch.eye(3).expand(e, r, 3, 3)
        for mo in motions:  # frame k -> k - 1 composed oldest first: A_1 @ ... @ A_n
            cos, sin = torch.cos(mo[..., 2]), torch.sin(mo[..., 2])
            a = torch.zeros(e, r, 3, 3)
            a[..., 0, 0], a[..., 0, 1], a[..., 0, 2] = cos, sin, -mo[..., 1] / half
            a[..., 1, 0], a[..., 1, 1], a[..., 1, 2] = -sin, cos, -mo[..., 0] / half
            a[..., 2, 2] = 1.0
            total = total @ a
        grid = F.affine_grid(total[..., :2, :].reshape(e * r, 2, 3), [e * r, c, m, m], True)
        out = F.grid_sample(maps.reshape(e * r, c, m, m), grid, mode="bilinear", align_corners=True)
        return out.reshape(e, r, c, m, m)

    def _output(self, dtype: torch.dtype) -> torch.Tensor:
        assert self.fused is not None
        if self.soft:
            return self.fused.clamp(0.0, 1.0)
        return (self.fused >= self.threshold).to(dtype)

    def restart(self, occupancy: torch.Tensor, fresh: torch.Tensor) -> torch.Tensor:
        """Slots `fresh` [E] begin an episode: their running map is this map and their past
        motions are forgotten; the others keep theirs. Returns every slot's fused map."""
        maps = occupancy.float()
        if self.fused is None or self.fused.shape != maps.shape:
            self.fused = maps.clone()
            self.motions = [maps.new_zeros((*maps.shape[:2], 3)) for _ in range(self.latency)]
        else:
            self.fused[fresh] = maps[fresh]
            for mo in self.motions:
                mo[fresh] = 0.0
        return self._output(occupancy.dtype)

    def step(
        self, occupancy: torch.Tensor, state: torch.Tensor, late: torch.Tensor | None = None
    ) -> torch.Tensor:
        """One control step on: the running map moved by the step's motion, the newest map
        (moved over the latency) averaged in. `late` [E]: each slot's own latency in steps
        (at most `latency_steps`; the env's ``("info", "map_latency")``), else every slot's
        is `latency_steps`. Returns the fused maps."""
        if self.fused is None or self.fused.shape != occupancy.shape:
            return self.restart(occupancy, torch.ones(occupancy.shape[0], dtype=torch.bool))
        motion = self._motion(state)
        raw = occupancy.float().unsqueeze(2)
        fused = self.fused.unsqueeze(2)
        if late is not None:
            late = late.reshape(-1)
            if int(late.max()) > self.latency:
                raise ValueError(
                    f"a map {int(late.max())} steps late; this filter keeps {self.latency} "
                    "(model.map_fusion.latency_steps)"
                )
        if self.latency == 1:  # both moved by this step's motion: one lookup for the two
            self.motions = [motion]
            both = self._resample(torch.cat([raw, fused], 2), self.motions)
            maps, moved = both[:, :, :1], both[:, :, 1:]
            if late is not None:
                maps = torch.where(late[:, None, None, None, None] >= 1, maps, raw)
        else:
            maps = raw
            if self.latency:
                self.motions = [*self.motions[1:], motion]
                used = self.motions
                if late is not None:  # a slot k steps late moves by its last k motions
                    n = self.latency
                    used = [mo * (late >= n - i)[:, None, None] for i, mo in enumerate(used)]
                maps = self._resample(raw, used)
            moved = self._resample(fused, [motion])
        self.fused = (self.alpha * maps + (1.0 - self.alpha) * moved).squeeze(2)
        return self._output(occupancy.dtype)


def make_fusion(cfg: MapFusionConfig, dt: float, env_latency_steps: int) -> MapFusion:
    """The filter of `cfg`; `latency_steps: null` compensates the latency each episode's maps
    have (the env's ``("info", "map_latency")``: a robot knows its own sensor's delay; with
    `env.noise.episode_fraction` < 1 the noise-free episodes have none), at most
    `env_latency_steps`."""
    check_fusion(cfg)
    latency = env_latency_steps if cfg.latency_steps is None else cfg.latency_steps
    return MapFusion(
        cfg.alpha,
        latency,
        cfg.threshold,
        dt,
        per_slot=cfg.latency_steps is None,
        soft=cfg.soft,
    )


def _late(fusion: MapFusion, td: TensorDictBase) -> torch.Tensor | None:
    """Each slot's map latency [E] when the filter follows the env's, else None."""
    if not fusion.per_slot:
        return None
    late = td.get(LATENCY, None)
    if late is None:
        raise KeyError(
            "model.map_fusion.latency_steps=null follows each episode's ('info', "
            "'map_latency'), which this tensordict lacks (a GiveWayEnv gives it); set it"
        )
    return late.reshape(-1)


class MapFusionTransform(Transform):
    """`MapFusion` on a training env's ``("agents", "observation", "occupancy")``; a slot's
    running map restarts when the env resets it (the root ``"_reset"``)."""

    def __init__(self, fusion: MapFusion) -> None:
        super().__init__(in_keys=[OCCUPANCY], out_keys=[OCCUPANCY])
        self.fusion = fusion

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        occ, state = next_tensordict.get(OCCUPANCY), next_tensordict.get(STATE)
        next_tensordict.set(
            OCCUPANCY, self.fusion.step(occ, state, _late(self.fusion, next_tensordict))
        )
        return next_tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        """Only the slots being reset restart; the others' maps are the ones of their last
        step (the env hands back their current raw map, which was fused then)."""
        if tensordict is None:
            fresh = torch.ones(tensordict_reset.batch_size, dtype=torch.bool)
        else:
            fresh = _get_reset("_reset", tensordict)
        occ = tensordict_reset.get(OCCUPANCY)
        tensordict_reset.set(OCCUPANCY, self.fusion.restart(occ, fresh.reshape(-1)))
        return tensordict_reset

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        """Soft maps are float32 in [0, 1]: the spec says so, or the collector's buffers
        (built from it) would cast the averages back to uint8 zeros."""
        if self.fusion.soft:
            old = observation_spec[OCCUPANCY]
            observation_spec[OCCUPANCY] = Bounded(
                0.0, 1.0, old.shape, dtype=torch.float32, device=old.device
            )
        return observation_spec


class FusedPolicy(TensorDictModuleBase):
    """`policy` fed fused maps, for envs that give one raw map a step (evaluation). A slot
    whose ``("info", "time")`` is 0 has just started an episode (the episode clock, which
    only this bookkeeping reads)."""

    def __init__(self, policy: TensorDictModuleBase, fusion: MapFusion) -> None:
        super().__init__()
        self.policy, self.fusion = policy, fusion
        keys = [*policy.in_keys, OCCUPANCY, STATE, ("info", "time")]
        self.in_keys = list(dict.fromkeys(keys + ([LATENCY] if fusion.per_slot else [])))
        self.out_keys = list(policy.out_keys)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        fresh = episode_starts(td, "a policy with map fusion")
        occ = td.get(OCCUPANCY)
        self.fusion.step(occ, td.get(STATE), _late(self.fusion, td))
        return act_on_maps(self.policy, td, self.fusion.restart(occ, fresh))
