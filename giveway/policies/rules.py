"""The paper's rule-based baselines on top of `gap_follow` (SPEC section 7).

- `brw` (Backup and Random Wait): every 0.5 s, if another robot is seen at the side or in
  front, reverse for 0.5 s, then wait a random 0-6 s; else follow `gap_follow`.
- `rr` (Right-hand Road Rule): if another robot is seen in front, or at the side on the
  right, reverse 0.5 s; else follow `gap_follow`. So of two robots side by side only the one
  with the other on its right yields.

Regions, in the robot's frame (x forward, y left, origin at its centre): front = x in
[0.7, 2.7], |y| <= 1.0; side = x in [-0.7, 0.7], 0.39 < |y| <= 2.0; right = y < 0. A robot
is seen in a region when any of its labelled cells (its footprint, sampled on a 5 x 5 grid:
the rules know which occupied cells are robots, as in the paper) lies in it. Testing only its
centre leaves a blind spot ahead and aside (x > 0.7, |y| > 1) through which two robots
converging on the gap collide. The front region starts 5 cm past 0.7 m: the front edge of a
robot level with this one lies exactly at x = 0.7, and counting it made two robots side by
side both see each other "in front" and back off in step until they hit the end wall.

Two readings the SPEC leaves open, chosen so the rules do what their names say:
- The rules act only until the robot's centre has passed the gap wall (x > 0): after it,
  the bottleneck is behind and `gap_follow` drives to the goal. Without this, a robot past
  the gap that sees the parked leader ahead of it backs off forever.
- BRW's side region reacts only to robots that move (|v| or |w| > 0.05, as tracking the
  labelled cells shows): a robot waiting beside is not a conflict (one in front still is).
  Without this, two robots side by side never escape: the side region spans 1.4 m of the
  other robot's length, more than a robot drives
  between two 0.5 s checks, so whoever resumes first is sent back at once.
"""

from __future__ import annotations

import numpy as np

from giveway.policies.base import Controller, RobotView, footprint_points
from giveway.policies.gap_follow import GapFollow

CHECK_SECONDS = 0.5  # BRW looks every 0.5 s
REVERSE_SECONDS = 0.5
REVERSE_SPEED = 0.5  # m/s
MAX_WAIT_SECONDS = 6.0
FOLLOW, REVERSE, WAIT = 0, 1, 2


MOVING = 0.05  # m/s or rad/s: a robot slower than this in both is standing still
EDGE = 0.05  # m, see the module docstring


def seen_regions(
    view: RobotView, moving_only: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(front, side_left, side_right) [E, R] bool: another robot seen in each region."""
    x, y, yaw = view.pose[..., 0], view.pose[..., 1], view.pose[..., 2]
    dx = x[:, None, :] - x[:, :, None]
    dy = y[:, None, :] - y[:, :, None]
    c, s = np.cos(yaw)[:, :, None], np.sin(yaw)[:, :, None]
    rel = np.stack(
        [c * dx + s * dy, -s * dx + c * dy, yaw[:, None, :] - yaw[:, :, None]], axis=-1
    )  # robot j in robot i's frame, [E, R, R, 3]
    pts = footprint_points(rel)  # [E, R, R, P, 2]: robot j's labelled cells, i's frame
    px, py = pts[..., 0], pts[..., 1]
    other = ~np.eye(view.num_robots, dtype=bool)[None, :, :, None]
    beside = other
    if moving_only:  # a robot standing beside is no conflict; one standing in front is
        beside = other & (np.abs(view.velocity) > MOVING).any(-1)[:, None, :, None]
    front = (px > 0.7 + EDGE) & (px <= 2.7) & (np.abs(py) <= 1.0) & other
    side = (np.abs(px) <= 0.7) & (np.abs(py) > 0.39) & (np.abs(py) <= 2.0) & beside
    return front.any((-1, -2)), (side & (py > 0)).any((-1, -2)), (side & (py < 0)).any((-1, -2))


class _Rule(Controller):
    """`gap_follow` unless the robot's rule has it reversing or waiting."""

    def __init__(self, num_envs: int, num_robots: int, dt: float = 0.1) -> None:
        super().__init__(num_envs, num_robots, dt)
        self.follow = GapFollow(num_envs, num_robots, dt)
        self.mode = np.zeros((num_envs, num_robots), dtype=np.int64)
        self.timer = np.zeros((num_envs, num_robots))
        self.wait = np.zeros((num_envs, num_robots))
        self.rngs: list[np.random.Generator] = [np.random.default_rng(0)] * num_envs

    def reset(self, env: int, rng: np.random.Generator) -> None:
        self.follow.reset(env, rng)
        self.mode[env], self.timer[env], self.wait[env] = FOLLOW, 0.0, 0.0
        self.rngs[env] = rng

    def triggered(self, view: RobotView) -> np.ndarray:
        raise NotImplementedError

    def on_reversed(self, done: np.ndarray) -> None:
        """Robots [E, R] that finished their 0.5 s reverse."""
        self.mode[done] = FOLLOW

    def act(self, view: RobotView) -> np.ndarray:
        action = self.follow.act(view)
        self.timer[self.mode != FOLLOW] += self.dt
        done = (self.mode == REVERSE) & (self.timer >= REVERSE_SECONDS - 1e-9)
        self.on_reversed(done)
        waited = (self.mode == WAIT) & (self.timer >= self.wait - 1e-9)
        self.mode[waited] = FOLLOW
        before_gap = view.pose[..., 0] < 0.0
        start = (self.mode == FOLLOW) & self.triggered(view) & ~view.reached & before_gap
        self.mode[start], self.timer[start] = REVERSE, 0.0
        back = self.mode == REVERSE  # straight back, turning towards +x as the prior does:
        action[back, 0] = -REVERSE_SPEED  # reversing while turned drifts into a side wall
        action[back, 1] = np.clip(-1.5 * view.pose[..., 2], -0.75, 0.75)[back]
        action[self.mode == WAIT] = 0.0
        action[view.reached] = 0.0
        return action


class BRW(_Rule):
    name = "brw"

    def triggered(self, view: RobotView) -> np.ndarray:
        steps = np.rint(view.time / self.dt).astype(np.int64)
        tick = (steps % int(round(CHECK_SECONDS / self.dt)) == 0)[:, None]
        front, left, right = seen_regions(view, moving_only=True)
        return tick & (front | left | right)

    def on_reversed(self, done: np.ndarray) -> None:
        for e, r in zip(*np.nonzero(done), strict=True):
            self.wait[e, r] = self.rngs[e].uniform(0.0, MAX_WAIT_SECONDS)
        self.mode[done], self.timer[done] = WAIT, 0.0


class RR(_Rule):
    name = "rr"

    def triggered(self, view: RobotView) -> np.ndarray:
        front, _, right = seen_regions(view)
        return front | right
