"""One interface for every method the evaluation compares.

Every method is a TensorDict policy: it reads the env's output and writes
``("agents", "action")`` [E, R, 2] (v, w). The learned actor already is one; scripted
controllers implement `Controller` (numpy, batched over envs and robots) and are wrapped by
`ControllerPolicy`, which builds each robot's `RobotView` from the env's privileged keys and
restarts a slot's controller state whenever that slot starts an episode.

Decentralisation is a rule every controller keeps: the action of robot r depends only on
robot r's own pose, velocity, goal and map, the known gap geometry, and, within
`SENSE_RANGE`, which occupied cells are other robots (the paper lets its rule-based
baselines know robot IDs). `RobotView.others` gives exactly that: the other robots' poses
and velocities in robot r's frame, masked beyond the sensing range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

V_MAX = 0.75  # m/s
W_MAX = 0.75  # rad/s
SENSE_RANGE = 2.0  # m, centre to centre: how far a robot tells robots apart from walls
ROBOT_LENGTH, ROBOT_WIDTH = 1.4, 0.78
MAP_RESOLUTION = 0.1  # m per occupancy cell; the map is centred on the robot


@dataclass
class RobotView:
    """What each robot may know, batched over envs E and robots R (world frame unless said).

    `occupancy` is the robot's own map: [E, R, 80, 80] uint8, robot-centred and rotated with
    its yaw, row 0 the far front, column 0 the far left (cell (i, j) centre at x = (39.5 - i)
    * 0.1 ahead, y = (39.5 - j) * 0.1 to the left)."""

    pose: np.ndarray  # [E, R, 3] x, y, yaw
    velocity: np.ndarray  # [E, R, 2] measured v, w
    goal: np.ndarray  # [E, R, 2]
    reached: np.ndarray  # [E, R] bool
    occupancy: np.ndarray  # [E, R, 80, 80] uint8
    gap: np.ndarray  # [E, 2] width, lateral offset of the gap (at x = 0)
    time: np.ndarray  # [E] seconds since each episode began
    dt: float
    corridor_width: np.ndarray | None = None  # [E] between the side walls (y = +-width / 2)

    @property
    def num_envs(self) -> int:
        return self.pose.shape[0]

    @property
    def num_robots(self) -> int:
        return self.pose.shape[1]

    def others(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Other robots as robot i sees them: (rel_pose [E, R, R, 3] of robot j in robot i's
        frame (x forward, y left, relative yaw), rel_velocity [E, R, R, 2] of j's (v, w),
        visible [E, R, R] bool: j != i and within `SENSE_RANGE`)."""
        x, y, yaw = self.pose[..., 0], self.pose[..., 1], self.pose[..., 2]
        dx = x[:, None, :] - x[:, :, None]
        dy = y[:, None, :] - y[:, :, None]
        c, s = np.cos(yaw)[:, :, None], np.sin(yaw)[:, :, None]
        fx, fy = c * dx + s * dy, -s * dx + c * dy
        dyaw = (yaw[:, None, :] - yaw[:, :, None] + np.pi) % (2 * np.pi) - np.pi
        rel = np.stack([fx, fy, dyaw], axis=-1)
        vel = np.broadcast_to(self.velocity[:, None, :, :], (*dx.shape, 2))
        eye = np.eye(self.num_robots, dtype=bool)[None]
        visible = (np.hypot(dx, dy) <= SENSE_RANGE) & ~eye
        return rel, vel, visible


def footprint_points(rel_pose: np.ndarray, n: int = 5) -> np.ndarray:
    """Sample points over robot footprints given by poses [..., 3] (x, y, yaw), in the same
    frame: [..., n * n, 2]. What a rule sees of another robot's labelled cells."""
    u = np.linspace(-ROBOT_LENGTH / 2, ROBOT_LENGTH / 2, n)
    v = np.linspace(-ROBOT_WIDTH / 2, ROBOT_WIDTH / 2, n)
    gu, gv = (a.reshape(-1) for a in np.meshgrid(u, v, indexing="ij"))
    c, s = np.cos(rel_pose[..., 2:3]), np.sin(rel_pose[..., 2:3])
    px = rel_pose[..., 0:1] + c * gu - s * gv
    py = rel_pose[..., 1:2] + s * gu + c * gv
    return np.stack([px, py], axis=-1)


class Controller:
    """A scripted method, batched over [E, R]. Subclasses override `act` and, if they keep
    per-episode state, `reset`."""

    name = "controller"

    def __init__(self, num_envs: int, num_robots: int, dt: float = 0.1) -> None:
        self.num_envs, self.num_robots, self.dt = num_envs, num_robots, dt

    def reset(self, env: int, rng: np.random.Generator) -> None:
        """Slot `env` starts an episode: forget its state; draw any randomness from `rng`."""

    def act(self, view: RobotView) -> np.ndarray:
        """Actions [E, R, 2] (v, w), within +-V_MAX / +-W_MAX."""
        raise NotImplementedError


def view_from(td: TensorDictBase, dt: float) -> RobotView:
    """A `RobotView` of an env output (needs `env.privileged_info`)."""
    if ("agents", "info") not in td.keys(include_nested=True):
        raise KeyError(
            "scripted controllers read ('agents', 'info'): build the env with privileged_info=true"
        )
    info = td["agents", "info"]
    return RobotView(
        pose=info["pose"].numpy().astype(np.float64),
        velocity=info["velocity"].numpy().astype(np.float64),
        goal=info["goal"].numpy().astype(np.float64),
        reached=info["reached_goal"].numpy()[..., 0],
        occupancy=td["agents", "observation", "occupancy"].numpy(),
        gap=torch.cat([td["info", "gap_width"], td["info", "gap_offset"]], -1).numpy(),
        time=td["info", "time"].numpy()[:, 0].astype(np.float64),
        dt=dt,
        corridor_width=td["info", "corridor_width"].numpy()[:, 0].astype(np.float64),
    )


class ControllerPolicy(TensorDictModuleBase):
    """A `Controller` as a TensorDict policy for a batched `GiveWayEnv`.

    A slot whose episode time is 0 has just started an episode: its controller state is reset
    with a generator seeded by (seed, slot, 2, episode number), so a method's random choices
    (BRW's waits, the prior's priorities) repeat for the same seed."""

    def __init__(self, controller: Controller, seed: int = 0) -> None:
        super().__init__()
        self.controller, self.seed = controller, seed
        self.in_keys = [("agents", "info"), ("agents", "observation"), "info"]
        self.out_keys = [("agents", "action")]
        self.episodes = np.zeros(controller.num_envs, dtype=np.int64)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        view = view_from(td, self.controller.dt)
        for e in np.flatnonzero(view.time <= 1e-6):
            # stream tag 2: the env's start draws use (seed, slot, 0) and its noise (.., 1)
            rng = np.random.default_rng([self.seed, e, 2, self.episodes[e]])
            self.controller.reset(int(e), rng)
            self.episodes[e] += 1
        action = self.controller.act(view)
        lim = np.array([V_MAX, W_MAX])
        td.set(
            ("agents", "action"), torch.as_tensor(np.clip(action, -lim, lim), dtype=torch.float32)
        )
        return td
