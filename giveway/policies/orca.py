"""`orca`: ORCA velocity obstacles (RVO2, through `pyrvo`), mapped to this robot's (v, w).

Not in the paper: the classical multi-robot baseline (van den Berg et al., "Reciprocal n-body
collision avoidance", 2011) a roboticist would ask for. No give-way rule: what ORCA does at
the gap is the result. Each control step, per robot:

1. Preferred velocity: the prior's waypoints without its give-way rule (pure pursuit of the
   gap's centre line through waypoint 1, 1.5 m before the wall, and waypoint 2, 1.5 m after
   it, then the goal), at `V_MAX`, 0.4 m/s within 1.5 m of the wall.
2. ORCA, decentralised: each robot has its own `RVOSimulator` (its own solve, agent 0) with
   the map as polygons and the other robots still driving as agents, as it observes them:
   position and velocity v (cos yaw, sin yaw). ORCA assumes each robot knows its neighbours'
   velocities (here measured from consecutive poses), and counts only those within
   `SENSE_RANGE` (RVO2's neighbour distance, centre to centre). Reached robots are stopped
   for good: they leave as agents (ORCA would expect them to take half of each avoidance) and
   join the map as their footprints. Simulators are rebuilt at reset, when the gap changes
   and when a robot reaches its goal.
3. Mapping of the ORCA velocity u: heading error e = angle(u) - yaw, w = clip(1.5 e),
   v = |u| cos e, 0 for |e| > 1 rad (turn on the spot rather than arc wide). For |e| > 2 rad
   the robot reverses along u at up to 0.5 m/s, steering its rear onto u (how ORCA backs off;
   it is not told to turn round); |u| < 0.05 m/s stops it.
4. Swing guard (not ORCA): w is scaled back while a 1 s look-ahead of the box's corners at
   constant (v, w) would come within 5 cm of the map. Starts lie 0.1 m from the side wall,
   and the first turn towards the gap swung the rear into it in a quarter of the 2-robot
   episodes at 1.5 m.

Discs. ORCA knows only discs; the robot is a 1.4 x 0.78 m box. One disc cannot both pass a
0.85 m gap and keep boxes apart, so each robot's simulator uses two sizes (RVO2 has
per-agent radii): against the map, its own disc of `radius` 0.35 m on a map grown by `nose`
0.45 m along x (near the wall the robot heads along x, so this stands for its length);
against other robots, centres 2 x `agent_radius` = 1.6 m apart, two circumscribed discs (each
neighbour gets a disc of 1.6 - 0.35 m). Measured with 2 robots at 1.5 m: a single 0.4 m disc,
or any robot disc below 0.8 m (0.5-0.7 tried), collided in every episode: robots converging
at an angle onto the gap line touch at about 1.2 m centre distance. A 0.4 m map disc leaves
its centre a +-2.5 cm band in a 0.85 m gap, and ORCA sliding within it fights the alignment
the box needs (one robot at 0.85 m: 65 % success, against 90-95 % at 0.35 m).

Consequences, part of this baseline's result: the map disc under-covers the width by 4 cm
and a turned box's corners, so wall contacts remain possible. 1.6 m is conservative side by
side, so starts 1.0-1.6 m apart begin overlapping; `recover_time` parts them over 1 s
instead of RVO2's one step, whose sideways demand turned the boxes on the spot into each
other (3 of 20 episodes; 1.5 s let overlaps linger instead). Robots still touch when one
does not follow ORCA's velocity (ORCA assumes holonomic agents: a box turns first, or a wall
contact stops it). And two reciprocal agents at a narrow gap wait for each other for good:
deadlock, ORCA's classical failure.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyrvo

from giveway.policies.base import SENSE_RANGE, V_MAX, W_MAX, Controller, RobotView
from giveway.sim.geometry import BOLLARD_RADIUS, ROBOT_HALF, Scene, footprint_corners

WAYPOINT_OFFSET = 1.5  # m, waypoints before / after the wall (as the prior)
LOOKAHEAD = 1.2  # m, pure pursuit of the gap's centre line (as the prior)
FAR = 50.0  # m, half length of the side walls given to ORCA (beyond any corridor)

DEFAULTS: dict[str, float] = {
    "radius": 0.35,  # m, the robot's own disc against the map (see the module docstring)
    "nose": 0.45,  # m, the map grows by this along x: the robot's length beyond its disc
    "agent_radius": 0.8,  # m, robot vs robot: centres kept 2 x this apart (covers the box)
    "time_horizon": 3.0,  # s, against other robots
    "time_horizon_obst": 1.0,  # s, against the map: walls matter only when close
    "recover_time": 1.0,  # s, overlapping robot discs are to part within this time
    "wall_speed": 0.4,  # m/s, preferred speed within WAYPOINT_OFFSET of the wall
    "k_heading": 1.5,  # w per rad of heading error
    "turn_in_place": 1.0,  # rad, larger heading errors turn on the spot
    "reverse_above": 2.0,  # rad, larger heading errors reverse along -u
    "reverse_speed": 0.5,  # m/s, at most, when reversing
    "min_speed": 0.05,  # m/s, slower ORCA velocities stop the robot
    "guard_horizon": 1.0,  # s, how far ahead the swing guard follows the box's corners
    "guard_margin": 0.05,  # m, the corner clearance to the map that the guard keeps
}
GUARD_SCALES = (1.0, 0.5, 0.25, 0.12, 0.06, 0.0)  # tried in turn on w

Polygon = list[tuple[float, float]]


def _wrap(a: np.ndarray | float) -> np.ndarray | float:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _hull(points: np.ndarray) -> Polygon:
    """Convex hull [N, 2] -> counterclockwise vertices (RVO2's polygon order)."""
    pts = sorted({(float(x), float(y)) for x, y in points})

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for q in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (q[1] - ay) - (by - ay) * (q[0] - ax) > 1e-12:
                    break
                out.pop()
            out.append(q)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return lower[:-1] + upper[:-1]


def _grown(corners: np.ndarray, nose: float) -> Polygon:
    """A convex obstacle [N, 2] swept +-`nose` along x (its Minkowski sum with that segment)."""
    shift = np.array([nose, 0.0])
    return _hull(np.concatenate([corners - shift, corners + shift]))


def _box(cx: float, cy: float, hx: float, hy: float, yaw: float = 0.0) -> np.ndarray:
    """Corners [4, 2] of a box by centre, half extents and yaw."""
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([cx, cy]) + local @ np.array([[c, s], [-s, c]])


def map_obstacles(
    layout: str,
    corridor_width: float,
    wall_thickness: float,
    gap_width: float,
    gap_offset: float,
    nose: float = 0.0,
) -> list[Polygon]:
    """The static map as RVO2 polygons, each grown by `nose` along x: the side walls (road
    edges), then the gap wall's two halves (tunnel) or the two bollards (road, as
    circumscribed 16-gons, never smaller than the bollard)."""
    scene = Scene(layout, corridor_width, gap_width, gap_offset, wall_thickness, -FAR, FAR)
    w, t = scene.half_width, 1.0
    boxes = [_box(0.0, side * (w + t / 2), FAR, t / 2) for side in (1, -1)]
    lo, hi = scene.gap_edges
    if layout == "tunnel":
        h = wall_thickness / 2
        boxes.append(_box(0.0, (hi + w) / 2, h, (w - hi) / 2))
        boxes.append(_box(0.0, (lo - w) / 2, h, (w + lo) / 2))
    n = 16
    ang = 2 * np.pi * np.arange(n) / n
    for c in scene.circles():
        rr = c.r / np.cos(np.pi / n)
        boxes.append(np.stack([c.cx + rr * np.cos(ang), c.cy + rr * np.sin(ang)], -1))
    return [_grown(b, nose) for b in boxes]


def map_clearance(
    points: np.ndarray,
    gap: np.ndarray,
    layout: str,
    corridor_width: float,
    wall_thickness: float,
) -> np.ndarray:
    """Signed distance [...] from points [..., 2] (world frame) to the true static map (< 0
    inside); `gap` [..., 2] (width, offset) broadcasts against the points' leading dims."""
    x, y = points[..., 0], points[..., 1]
    width, off = gap[..., 0], gap[..., 1]
    clear = corridor_width / 2 - np.abs(y)
    if layout == "tunnel":
        dx = np.abs(x) - wall_thickness / 2
        for dy in (off + width / 2 - y, y - (off - width / 2)):  # upper, lower half of the wall
            out = np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
            clear = np.minimum(clear, out + np.minimum(np.maximum(dx, dy), 0.0))
    else:
        for side in (1.0, -1.0):
            cy = off + side * (width / 2 + BOLLARD_RADIUS)
            clear = np.minimum(clear, np.hypot(x, y - cy) - BOLLARD_RADIUS)
    return clear


class ORCA(Controller):
    """ORCA per robot with the static map as obstacles, for `num_envs` x `num_robots`.

    `layout`, `corridor_width` and `wall_thickness` describe the map (the env's; the gap comes
    from each view); `tunables` override `DEFAULTS`."""

    name = "orca"

    def __init__(
        self,
        num_envs: int,
        num_robots: int,
        dt: float = 0.1,
        *,
        layout: str = "tunnel",
        corridor_width: float = 4.5,
        wall_thickness: float = 0.3,
        **tunables: Any,
    ) -> None:
        super().__init__(num_envs, num_robots, dt)
        unknown = set(tunables) - set(DEFAULTS)
        if unknown:
            raise TypeError(f"ORCA: unknown tunable(s) {sorted(unknown)}; known: {list(DEFAULTS)}")
        self.params = {**DEFAULTS, **{k: float(v) for k, v in tunables.items()}}
        p = self.params
        if not 0 < p["radius"] <= p["agent_radius"]:
            raise ValueError(f"ORCA: need 0 < radius <= agent_radius, got {p}")
        self.layout, self.corridor_width = layout, corridor_width
        self.wall_thickness = wall_thickness
        map_obstacles(layout, corridor_width, wall_thickness, 1.0, 0.0)  # fail early on layout
        self.stage = np.zeros((num_envs, num_robots), dtype=np.int64)  # 0 wp1, 1 wp2, 2 goal
        # per slot, per robot: that robot's own simulator (None once it has reached its goal)
        # and the agent ids in it of the robots still driving (its own: 0)
        self.sims: list[list[tuple[pyrvo.RVOSimulator, dict[int, int]] | None] | None] = [
            None
        ] * num_envs
        self.built_gap = np.full((num_envs, 2), np.nan)
        self.built_reached = np.zeros((num_envs, num_robots), dtype=bool)

    def reset(self, env: int, rng: np.random.Generator) -> None:
        """Slot `env` starts an episode: first waypoint, and fresh simulators at the next act."""
        self.stage[env] = 0
        self.sims[env] = None

    def _build(self, e: int, view: RobotView) -> None:
        """Fresh simulators for slot `e`, one per robot still driving: the map and the reached
        robots' footprints as obstacles, the robot itself as agent 0, the others after it."""
        p = self.params
        width, offset = (float(g) for g in view.gap[e])
        polys = map_obstacles(
            self.layout, self.corridor_width, self.wall_thickness, width, offset, p["nose"]
        )
        reached = view.reached[e].astype(bool)
        for r in np.flatnonzero(reached):
            x, y, yaw = view.pose[e, r]
            polys.append(_grown(_box(x, y, *ROBOT_HALF, yaw), p["nose"]))
        driving = [int(r) for r in np.flatnonzero(~reached)]
        other_radius = 2 * p["agent_radius"] - p["radius"]  # so a pair keeps 2 x agent_radius
        sims: list[tuple[pyrvo.RVOSimulator, dict[int, int]] | None] = []
        for i in range(self.num_robots):
            if reached[i]:
                sims.append(None)
                continue
            sim = pyrvo.RVOSimulator()
            sim.set_time_step(p["recover_time"])  # positions are set anew each step
            for poly in polys:
                sim.add_obstacle(poly)
            sim.process_obstacles()
            ids = {}
            for j in [i] + [j for j in driving if j != i]:
                own = j == i
                ids[j] = sim.add_agent(
                    tuple(float(q) for q in view.pose[e, j, :2]),
                    SENSE_RANGE if own else 0.0,  # only robot i's own solve matters
                    max(self.num_robots - 1, 1) if own else 0,
                    p["time_horizon"],
                    p["time_horizon_obst"],
                    p["radius"] if own else other_radius,
                    V_MAX,
                    (0.0, 0.0),
                )
            sims.append((sim, ids))
        self.sims[e] = sims
        self.built_gap[e] = (width, offset)
        self.built_reached[e] = reached

    def preferred_velocity(self, view: RobotView) -> np.ndarray:
        """[E, R, 2] towards each robot's waypoint (advancing the stages), as the prior."""
        x, y = view.pose[..., 0], view.pose[..., 1]
        off = view.gap[:, 1:2]
        self.stage[(self.stage == 0) & (x > -WAYPOINT_OFFSET - 0.3)] = 1
        self.stage[(self.stage == 1) & (x > WAYPOINT_OFFSET - 0.3)] = 2
        ahead = np.maximum(LOOKAHEAD, 1.3 * np.abs(y - off))  # gentle turns far off the line
        line_x = np.maximum(x + ahead, -WAYPOINT_OFFSET)
        line = np.stack([line_x, np.broadcast_to(off, x.shape)], axis=-1)
        target = np.where((self.stage == 2)[..., None], view.goal, line)
        d = target - view.pose[..., :2]
        dist = np.linalg.norm(d, axis=-1, keepdims=True)
        speed = np.where(np.abs(x) < WAYPOINT_OFFSET, self.params["wall_speed"], V_MAX)
        return d / np.maximum(dist, 1e-9) * speed[..., None]

    def orca_velocity(self, view: RobotView, pref: np.ndarray) -> np.ndarray:
        """[E, R, 2] ORCA's new velocities (0 for reached robots): each robot's own solve."""
        out = np.zeros((view.num_envs, view.num_robots, 2))
        reached = view.reached.astype(bool)
        yaw = view.pose[..., 2]
        vel = view.velocity[..., 0:1] * np.stack([np.cos(yaw), np.sin(yaw)], -1)
        for e in range(view.num_envs):
            if (
                self.sims[e] is None
                or not np.allclose(view.gap[e], self.built_gap[e])
                or (reached[e] != self.built_reached[e]).any()
            ):
                self._build(e, view)
            for i, entry in enumerate(self.sims[e]):
                if entry is None:
                    continue
                sim, ids = entry
                for j, a in ids.items():  # what robot i observes of robot j
                    sim.set_agent_position(
                        a, (float(view.pose[e, j, 0]), float(view.pose[e, j, 1]))
                    )
                    sim.set_agent_velocity(a, (float(vel[e, j, 0]), float(vel[e, j, 1])))
                sim.set_agent_pref_velocity(ids[i], (float(pref[e, i, 0]), float(pref[e, i, 1])))
                sim.do_step()
                u = sim.get_agent_velocity(ids[i])
                out[e, i] = (u.x, u.y)
        return out

    def to_unicycle(self, u: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Map holonomic velocities u [..., 2] to (v, w) [..., 2] for headings `yaw`."""
        p = self.params
        speed = np.linalg.norm(u, axis=-1)
        err = _wrap(np.arctan2(u[..., 1], u[..., 0]) - yaw)
        back = np.abs(err) > p["reverse_above"]
        steer = np.where(back, _wrap(err - np.pi), err)  # reversing: bring the rear onto u
        w = np.clip(p["k_heading"] * steer, -W_MAX, W_MAX)
        v = np.where(np.abs(err) > p["turn_in_place"], 0.0, speed * np.cos(err))
        v = np.where(back, np.maximum(speed * np.cos(err), -p["reverse_speed"]), v)
        still = speed < p["min_speed"]
        v = np.where(still, 0.0, np.clip(v, -V_MAX, V_MAX))
        w = np.where(still, 0.0, w)
        return np.stack([v, w], axis=-1)

    def swing_guard(self, view: RobotView, action: np.ndarray) -> np.ndarray:
        """Scale w back (by `GUARD_SCALES`) until the box's corners, followed for
        `guard_horizon` at constant (v, w), keep `guard_margin` from the map (or, where they
        are closer already, get no closer; failing both, the safest scale). ORCA's disc cannot
        see a turn swing the corners."""
        p = self.params
        steps = max(int(round(p["guard_horizon"] / self.dt)), 1)
        scales = np.array(GUARD_SCALES)[:, None, None]  # [S, 1, 1] against [E, R]
        t = self.dt * np.arange(steps + 1)[:, None, None, None]  # [T, 1, 1, 1]
        v, w = action[..., 0], action[..., 1] * scales  # [E, R], [S, E, R]
        x0, y0, yaw0 = (view.pose[..., k] for k in range(3))
        yaw = yaw0 + w * t  # [T, S, E, R]: the unicycle's arcs, in closed form
        turning = np.abs(w) > 1e-9
        safe_w = np.where(turning, w, 1.0)
        along = np.where(turning, (np.sin(yaw) - np.sin(yaw0)) / safe_w, np.cos(yaw0) * t)
        across = np.where(turning, (np.cos(yaw0) - np.cos(yaw)) / safe_w, np.sin(yaw0) * t)
        pose = np.stack([x0 + v * along, y0 + v * across, yaw], -1)
        corners = footprint_corners(pose)  # [T, S, E, R, 4, 2]
        gap = view.gap[:, None, None, :]
        clear = map_clearance(corners, gap, self.layout, self.corridor_width, self.wall_thickness)
        worst = clear.min(-1).min(0)  # [S, E, R]
        need = np.minimum(clear[0, 0].min(-1), p["guard_margin"]) - 1e-6  # now, [E, R]
        ok = worst >= need
        # the largest scale that keeps the need, else the one with the most clearance
        pick = np.where(ok.any(0), ok.argmax(0), worst.argmax(0))
        out = action.copy()
        out[..., 1] = action[..., 1] * np.array(GUARD_SCALES)[pick]
        return out

    def act(self, view: RobotView) -> np.ndarray:
        pref = self.preferred_velocity(view)
        u = self.orca_velocity(view, pref)
        action = self.swing_guard(view, self.to_unicycle(u, view.pose[..., 2]))
        action[view.reached.astype(bool)] = 0.0
        return action
