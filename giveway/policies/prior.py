"""The scripted prior of SPEC section 5: the bootstrap teacher, and a baseline on its own.

Each robot tracks waypoint 1 (on the gap's centre line 1.5 m before the wall), waypoint 2
(1.5 m after it), then its goal. It sees other robots within 2 m. When two robots approach
the wall side by side, the one of lower priority (priorities are drawn at random each
episode) reverses, then waits, and follows once the other has passed the gap.

Vectorised numpy over [envs, robots]; it reads only privileged ground truth (poses, goals,
gap geometry), never the learned observations.
"""

from __future__ import annotations

import numpy as np

from giveway.policies.base import ROBOT_LENGTH, ROBOT_WIDTH, Controller, RobotView
from giveway.sim.geometry import footprint_corners

V_MAX = 0.75
W_MAX = 0.75
WAYPOINT_OFFSET = 1.5
SENSE_RANGE = 2.0
REVERSE_SPEED = 0.5
REVERSE_SECONDS = 1.5
LOOKAHEAD = 1.0  # m; 1.2 left a robot 5-15 cm off the line at the wall: 70 % through 0.85 m
# Who gives way: `random` (SPEC section 5: one robot chosen at random each episode), or
# `right_first` (the robot further right goes first, the others yield in order): a rule a
# robot can see from its own map and goal, where the random choice is invisible to it.
PRIORITIES = ("random", "right_first")
MIN_RADIUS = 1.5  # m, the tightest arc while x < ARC_UNTIL (a start with room to swing)
MAX_RADIUS = 5.0  # m, the widest: a start with (almost) no room beside it
SWING_MARGIN = 0.02  # m of the measured clearance the arc keeps in hand
ARC_UNTIL = -3.0  # m
GO, YIELD, WAIT = 0, 1, 2


def swing_clearance(pose: np.ndarray, gap_offset: float, corridor_width: float) -> np.ndarray:
    """Room [R] between each robot's body and the side wall its tail swings towards, from
    start poses [R, 3]: it turns towards the gap's centre line, so the tail swings away
    from it (a robot on the line does not turn: either side will do)."""
    side = np.where(pose[:, 1] >= gap_offset, 1.0, -1.0)
    reach = (side[:, None] * footprint_corners(pose)[..., 1]).max(-1)  # furthest corner
    return corridor_width / 2 - reach


def arc_radius(clearance: np.ndarray) -> np.ndarray:
    """The tightest first-arc radius [R] whose tail swing stays inside `clearance` [R] less
    SWING_MARGIN, within [MIN_RADIUS, MAX_RADIUS].

    Turning at radius r about a point level with its centre, the outer rear corner moves out
    to sqrt((r + W/2)^2 + (L/2)^2), sqrt(...) - (r + W/2) past the robot's side: 0.13 m at
    1.5 m, more than the 0.1 m a start against a side wall has. Solving for a swing c gives
    r = ((L/2)^2 - c^2) / (2c) - W/2."""
    c = np.maximum(np.asarray(clearance, dtype=np.float64) - SWING_MARGIN, 1e-6)  # no room: widest
    r = ((ROBOT_LENGTH / 2) ** 2 - c**2) / (2 * c) - ROBOT_WIDTH / 2
    return np.clip(r, MIN_RADIUS, MAX_RADIUS)


class PriorController:
    """Stateful waypoint follower with a random give-way rule, for `num_envs` x `num_robots`."""

    def __init__(
        self,
        num_envs: int,
        num_robots: int,
        dt: float = 0.1,
        give_way: bool = True,
        priority: str = "random",
    ) -> None:
        if priority not in PRIORITIES:
            raise ValueError(f"prior priority: unknown rule {priority!r}; known: {PRIORITIES}")
        self.num_envs, self.num_robots, self.dt = num_envs, num_robots, dt
        self.give_way = give_way  # False: the `gap_follow` baseline, a tracker with no rule
        self.priority_rule = priority
        self.stage = np.zeros((num_envs, num_robots), dtype=np.int64)  # 0 wp1, 1 wp2, 2 goal
        self.mode = np.zeros((num_envs, num_robots), dtype=np.int64)
        self.timer = np.zeros((num_envs, num_robots))
        self.priority = np.zeros((num_envs, num_robots))
        self.radius = np.full((num_envs, num_robots), MIN_RADIUS)  # each robot's first arc

    def reset(
        self,
        env: int,
        rng: np.random.Generator,
        start_y: np.ndarray | None = None,
        clearance: np.ndarray | None = None,
    ) -> None:
        """Start env `env`'s episode: fresh stages and a give-way priority, random or (rule
        `right_first`) from the robots' lateral starts `start_y` [R]; with `clearance` [R]
        (`swing_clearance` of the starts), first arcs wide enough to keep the tail off the
        side wall, else MIN_RADIUS."""
        self.radius[env] = MIN_RADIUS if clearance is None else arc_radius(clearance)
        self.stage[env] = 0
        self.mode[env] = GO
        self.timer[env] = 0.0
        self.priority[env] = rng.permutation(self.num_robots)  # drawn either way: same draws
        if self.priority_rule == "right_first":
            if start_y is None:
                raise ValueError("the right_first priority needs the robots' start positions")
            self.priority[env] = np.argsort(np.argsort(-np.asarray(start_y)))

    def act(
        self, pose: np.ndarray, goal: np.ndarray, gap: np.ndarray, reached: np.ndarray
    ) -> np.ndarray:
        """Actions [E, R, 2] (v, w) from poses [E, R, 3], goals [E, R, 2], gap [E, 2]
        (width, offset) and reached [E, R]."""
        x, y, yaw = pose[..., 0], pose[..., 1], pose[..., 2]
        off = gap[:, 1:2]
        self.stage[(self.stage == 0) & (x > -WAYPOINT_OFFSET - 0.3)] = 1
        self.stage[(self.stage == 1) & (x > WAYPOINT_OFFSET - 0.3)] = 2
        # stages 0-1: pure pursuit (1.0 m lookahead) of the gap's centre line through waypoints
        # 1 and 2, joining it well before waypoint 1 so the robot is aligned at the wall;
        # stage 2: the goal
        ahead = np.maximum(LOOKAHEAD, 1.3 * np.abs(y - off))  # gentle turns far off the line
        line_x = np.maximum(x + ahead, -WAYPOINT_OFFSET)
        line = np.stack([line_x, np.broadcast_to(off, x.shape)], axis=-1)
        target = np.where((self.stage == 2)[..., None], goal, line)
        self._give_way(x, y, reached)
        dx, dy = target[..., 0] - x, target[..., 1] - y
        err = (np.arctan2(dy, dx) - yaw + np.pi) % (2 * np.pi) - np.pi
        w = np.clip(1.5 * err, -W_MAX, W_MAX)
        v = V_MAX * np.clip(np.cos(err), 0.0, 1.0) ** 2
        v = np.where(np.abs(err) > 1.2, 0.0, v)  # turn on the spot only when far off heading
        # leaving the start, arcs of radius >= MIN_RADIUS: a sharper turn from beside a side
        # wall swings the tail into it, and from side by side into the other robot (limited
        # to the first metre or so: later, it would leave the robot misaligned at the gap);
        # wider where the start leaves less room beside it (`arc_radius`)
        arc = (self.stage == 0) & (v > 0) & (x < ARC_UNTIL)
        w = np.where(arc, np.clip(w, -v / self.radius, v / self.radius), w)
        near_goal = (self.stage == 2) & (np.hypot(dx, dy) < 1.0)
        near_wall = np.abs(x) < WAYPOINT_OFFSET  # slow through the gap
        v = np.where(near_goal | near_wall, np.minimum(v, 0.4), v)
        v = np.where(self.mode == YIELD, -REVERSE_SPEED, v)  # back off, straightening up
        w = np.where(self.mode == YIELD, np.clip(-1.5 * yaw, -W_MAX, W_MAX), w)
        v = np.where(self.mode == WAIT, 0.0, v)  # wait still: turning in place sweeps corners
        w = np.where(self.mode == WAIT, 0.0, w)
        v = np.where(reached, 0.0, v)
        w = np.where(reached, 0.0, w)
        return np.stack([v, w], axis=-1)

    def _give_way(self, x: np.ndarray, y: np.ndarray, reached: np.ndarray) -> None:
        """Update YIELD / WAIT modes from which robots are near and who has priority."""
        r = self.num_robots
        if r < 2 or not self.give_way:
            return
        d = np.hypot(x[:, :, None] - x[:, None, :], y[:, :, None] - y[:, None, :])
        before = (x < 0.0) & ~reached  # not yet through the gap
        eye = np.eye(r, dtype=bool)[None]
        # robot i must give way to j: j near, j before the gap too, j has higher priority
        rival = (d < SENSE_RANGE) & ~eye & before[:, None, :] & before[:, :, None]
        rival &= self.priority[:, None, :] > self.priority[:, :, None]
        rival &= self.stage[:, :, None] == 0
        side = np.abs(x[:, :, None] - x[:, None, :]) < 1.5  # side by side, not in a queue
        start = (self.mode == GO) & (rival & side).any(-1)
        self.mode[start] = YIELD
        self.timer[start] = 0.0
        self.timer[self.mode != GO] += self.dt
        done_reversing = (self.mode == YIELD) & (self.timer >= REVERSE_SECONDS)
        self.mode[done_reversing] = WAIT
        # wait until every higher-priority robot has passed the gap (or reached its goal)
        ahead = (self.priority[:, None, :] > self.priority[:, :, None]) & ~eye & before[:, None, :]
        clear = ~ahead.any(-1)
        self.mode[(self.mode != GO) & clear] = GO


class Prior(Controller):
    """The prior as an evaluated method (`policy=prior`), from the robots' privileged view."""

    name = "prior"

    def __init__(
        self,
        num_envs: int,
        num_robots: int,
        dt: float = 0.1,
        give_way: bool = True,
        priority: str = "random",
    ) -> None:
        super().__init__(num_envs, num_robots, dt)
        self.inner = PriorController(num_envs, num_robots, dt, give_way, priority)
        self._starting: dict[int, np.random.Generator] = {}

    def reset(self, env: int, rng: np.random.Generator) -> None:
        self._starting[env] = rng  # finished in `act`, which sees the starts

    def act(self, view: RobotView) -> np.ndarray:
        for e, rng in self._starting.items():
            clearance = None
            if view.corridor_width is not None:
                clearance = swing_clearance(view.pose[e], view.gap[e, 1], view.corridor_width[e])
            self.inner.reset(e, rng, view.pose[e, :, 1], clearance)
        self._starting.clear()
        return self.inner.act(view.pose, view.goal, view.gap, view.reached)
