"""The `hybrid_astar` baseline of SPEC section 7: Hybrid A* on each robot's own local map.

Every `act` call (10 Hz) each robot plans afresh from its pose, (0, 0, 0) in its own frame,
over its own 80 x 80 occupancy map only (decentralised; other robots are in that map, so they
are static obstacles), then tracks the plan's first stretch with pure pursuit. Choices, and why:

- Targets. The goal lies 4 m past the wall, usually outside the 8 m map, so the robot aims at
  a subgoal on the gap's centre line `subgoal_past` m past the wall, heading +x (the known gap
  geometry), until its centre is `ROBOT_LENGTH / 2` past the wall (rear clear), then at the
  goal (any heading, `goal_tol`). A target outside `target_box` m of the robot (in its frame)
  slides back along its reference line (the centre line; then subgoal -> goal) to the last
  point inside the box, and is reached within `clip_tol` m / `clip_yaw_tol` rad: a carrot that
  moves with the robot, so the plan always stays inside the map it was made on.
- Search. Six primitives: arcs of `step` m at v = +-V_MAX with w in {-W_MAX, 0, W_MAX} (the
  robot's 1 m turning radius), sampled every 0.1 m for collision checks and for the path.
  Cost = length, x `reverse_cost` when reversing, + `switch_cost` per change of direction
  (the start carries the last command's direction, so replans do not dither between forward
  and reverse), + `turn_cost` per metre of turning. States are binned at `xy_res` m and
  2 pi / `heading_bins`; unknown cells (outside the map, or free in it) count as free.
- Collisions. The footprint, grown by `margin` m, is sampled along its outline every <= 0.1 m
  plus a sparse interior grid, and looked up in the map, vectorised over every sub-pose of all
  six children at once. So gaps under the robot's width + 2 `margin` (0.88 m) are impassable
  to this planner by design: it waits rather than scrape. Isolated occupied cells (no occupied
  neighbour) are dropped first (`despeckle`): walls and robots are many cells thick, while
  the noisy profile's false positives would otherwise block nearly every path. Cells the robot
  already overlaps (a scrape) are ignored for that plan, or it could never start.
- Heuristic: max(Reeds-Shepp length without obstacles (`rsplan`), 2-D shortest-path distance
  from the target for the robot's centre). The 2-D field is a numpy 8-neighbour wavefront on
  0.2 m cells, once per plan, over the map with obstacles grown by a radius no collision-free
  pose's centre can come within; so it never overestimates the centre's path, and where it is
  infinite (e.g. another robot in the gap) no path exists: the search is skipped, and such
  nodes are pruned. The Reeds-Shepp term (~0.2 ms a call in pure Python) is evaluated lazily,
  when a node is first popped (re-queued if its f rises), and cached on the relative pose
  quantised to 0.1 m / 5 degrees. f = g + `heuristic_weight` x h: a little greedy, for speed.
- Analytic expansion: a collision-free Reeds-Shepp path from the popped node to the target
  ends the search; it is tried at the start and then more often as the target nears.
- Budget: `max_expansions` (1,500). Plans take a few ms in open space, up to ~1 s when the
  cap is hit. A failed request is not searched again while its map and inputs are unchanged
  (a robot waiting in a static scene).
- Commitment. The previous plan (held in the world frame) is kept while it is collision-free
  in the new map, unless the new plan is cheaper than its remainder plus the distance from its
  end to the new target by `commit_margin` m: replanning from scratch every step otherwise
  flips between near-equal manoeuvres (forward / reverse dithering in tight spots). With no
  new plan and no valid previous plan the robot stops (v = w = 0).
- Tracking: pure pursuit (`lookahead` m) on the plan's first stretch up to its first cusp,
  forward or reverse as that stretch goes; beyond a cusp the aim point runs on along the cusp's
  heading, and the speed eases near a cusp. Curvature is kept when w saturates.
"""

from __future__ import annotations

import heapq
import math
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import rsplan

from giveway.policies.base import (
    MAP_RESOLUTION,
    ROBOT_LENGTH,
    ROBOT_WIDTH,
    V_MAX,
    W_MAX,
    Controller,
    RobotView,
)

MAP_CELLS = 80
HALF_MAP = MAP_CELLS * MAP_RESOLUTION / 2  # 4 m
WALL_HALF = 0.15  # the gap wall spans x in [-0.15, 0.15]
TURN_RADIUS = V_MAX / W_MAX  # 1 m
SAMPLE = 0.1  # m between path / collision sub-poses
_PAD = 12  # cells of free padding around the map for footprint lookups
_TWO_PI = 2 * math.pi


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


@dataclass
class Path:
    """A plan in the frame it was made in: poses [N, 3] (x, y, yaw) every ~0.1 m and, per pose,
    the direction driven to arrive there (+1 forward, -1 reverse; entry 0 copies entry 1)."""

    poses: np.ndarray
    dirs: np.ndarray
    expansions: int = 0


def cell_of(x: np.ndarray | float, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Map cell (row, col) holding robot-frame point(s) (x, y); may fall outside [0, 80)."""
    i = np.floor(MAP_CELLS / 2 - np.asarray(x) / MAP_RESOLUTION).astype(np.int64)
    j = np.floor(MAP_CELLS / 2 - np.asarray(y) / MAP_RESOLUTION).astype(np.int64)
    return i, j


class HybridAStarPlanner:
    """Hybrid A* over one robot-centred occupancy map (see the module docstring)."""

    def __init__(
        self,
        step: float = 0.6,
        xy_res: float = 0.2,
        heading_bins: int = 72,
        max_expansions: int = 1500,
        reverse_cost: float = 2.0,
        switch_cost: float = 2.0,
        turn_cost: float = 0.1,
        margin: float = 0.05,
        heuristic_weight: float = 1.2,
        rs_cache_size: int = 200_000,
        despeckle: bool = True,
    ) -> None:
        self.step, self.xy_res, self.heading_bins = step, xy_res, heading_bins
        self.max_expansions = max_expansions
        self.reverse_cost, self.switch_cost, self.turn_cost = reverse_cost, switch_cost, turn_cost
        self.margin, self.weight = margin, heuristic_weight
        self.rs_cache_size, self.despeckle = rs_cache_size, despeckle
        self._rs_cache: dict[tuple[int, int, int], float] = {}
        self.xy_cells = int(round(2 * HALF_MAP / xy_res))
        # footprint samples (grown by the margin): its outline every <= 0.1 m, plus an interior
        # grid every <= 0.3 m (sub-poses are 0.1 m apart, so a cell cannot slip inside unseen)
        hl, hw = ROBOT_LENGTH / 2 + margin, ROBOT_WIDTH / 2 + margin
        u = np.linspace(-hl, hl, int(math.ceil(2 * hl / SAMPLE)) + 1)
        v = np.linspace(-hw, hw, int(math.ceil(2 * hw / SAMPLE)) + 1)
        ring_u = np.concatenate([u, u, np.full(len(v) - 2, -hl), np.full(len(v) - 2, hl)])
        ring_v = np.concatenate([np.full(len(u), -hw), np.full(len(u), hw), v[1:-1], v[1:-1]])
        iu = np.linspace(-hl, hl, int(math.ceil(2 * hl / 0.3)) + 1)[1:-1]
        iv = np.linspace(-hw, hw, int(math.ceil(2 * hw / 0.3)) + 1)[1:-1]
        gu, gv = (a.reshape(-1) for a in np.meshgrid(iu, iv, indexing="ij"))
        self._fu, self._fv = np.concatenate([ring_u, gu]), np.concatenate([ring_v, gv])
        # primitives: (direction, curvature) and their sub-poses from (0, 0, 0)
        self.prims = [(d, k) for d in (1, -1) for k in (-1.0, 0.0, 1.0)]
        n_sub = max(1, int(round(step / SAMPLE)))
        s = np.arange(1, n_sub + 1) * (step / n_sub)
        rel = []
        for d, k in self.prims:
            if k == 0.0:
                rel.append(np.stack([d * s, 0 * s, 0 * s], -1))
            else:
                th = k * d * s / TURN_RADIUS
                r = TURN_RADIUS / k
                rel.append(np.stack([r * np.sin(th), r * (1 - np.cos(th)), th], -1))
        self._rel = np.stack(rel)  # [6, n_sub, 3]
        self._prim_cost = np.array(
            [
                step * (1.0 if d > 0 else reverse_cost) + turn_cost * step * abs(k)
                for d, k in self.prims
            ]
        )
        # no collision-free pose has an occupied cell centre nearer its centre than half the
        # grown width, less a cell's half-diagonal and a sampling slack of half a cell
        rad = ROBOT_WIDTH / 2 + margin - 0.7071 * MAP_RESOLUTION - MAP_RESOLUTION / 2
        rad /= MAP_RESOLUTION
        n = int(math.floor(rad))
        self._grow = [
            (di, dj)
            for di in range(-n, n + 1)
            for dj in range(-n, n + 1)
            if di * di + dj * dj <= rad * rad
        ]
        self._grow_r = n

    # --- maps ----------------------------------------------------------------------------
    def _padded(self, occ: np.ndarray) -> np.ndarray:
        """The map as bool, padded with free cells; isolated occupied cells (no occupied
        8-neighbour) dropped when `despeckle` is on."""
        p = np.zeros((MAP_CELLS + 2 * _PAD,) * 2, dtype=bool)
        inner = p[_PAD:-_PAD, _PAD:-_PAD]
        inner[:] = occ != 0
        if self.despeckle and inner.any():
            m = MAP_CELLS
            n = np.zeros((m, m), dtype=np.int8)
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    if di or dj:
                        n += p[_PAD + di : _PAD + di + m, _PAD + dj : _PAD + dj + m]
            inner &= n > 0
        return p

    def collides(self, poses: np.ndarray, occ_padded: np.ndarray) -> np.ndarray:
        """Which robot-frame poses [P, 3] put the grown footprint on an occupied cell: [P]."""
        c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        px = poses[:, 0:1] + c * self._fu - s * self._fv
        py = poses[:, 1:2] + s * self._fu + c * self._fv
        i, j = cell_of(px, py)
        size = MAP_CELLS + 2 * _PAD
        i = np.clip(i + _PAD, 0, size - 1)
        j = np.clip(j + _PAD, 0, size - 1)
        return occ_padded[i, j].any(axis=1)

    def prepare(self, occ: np.ndarray) -> np.ndarray:
        """The padded map a plan checks against: despeckled, and with the cells under the
        start footprint cleared when the start collides (see the module docstring)."""
        occ_p = self._padded(occ)
        start = np.zeros((1, 3))
        if self.collides(start, occ_p)[0]:
            px = start[:, 0:1] + self._fu
            py = start[:, 1:2] + self._fv
            i, j = cell_of(px, py)
            occ_p[i + _PAD, j + _PAD] = False
        return occ_p

    def grid_distance(self, occ: np.ndarray, target_xy: tuple[float, float]) -> np.ndarray:
        """Shortest 8-neighbour path length (m) from the target to every map cell [80, 80],
        inf where the robot's centre cannot go.

        Obstacles are grown at the map's 0.1 m by a radius no collision-free pose's centre
        comes within (see `__init__`), then the field is solved on 0.2 m cells (4x fewer,
        half the wavefront sweeps), a coarse cell free when any of its four fine cells is. So
        this free space over-approximates the centre's: inf means unreachable, and the field
        is a lower bound on the centre's path length."""
        r = self._grow_r
        m = MAP_CELLS
        p = np.zeros((m + 2 * r,) * 2, dtype=bool)
        p[r : r + m, r : r + m] = occ != 0
        grown = np.zeros((m, m), dtype=bool)
        for di, dj in self._grow:
            grown |= p[r + di : r + di + m, r + dj : r + dj + m]
        h = m // 2
        coarse = grown.reshape(h, 2, h, 2).all(axis=(1, 3))
        res = 2 * MAP_RESOLUTION
        c_orth = np.where(coarse, np.inf, res)
        c_diag = np.where(coarse, np.inf, res * math.sqrt(2))
        d = np.full((h + 2, h + 2), np.inf)
        ti, tj = cell_of(*target_xy)
        ti, tj = int(np.clip(ti, 0, m - 1)) // 2, int(np.clip(tj, 0, m - 1)) // 2
        d[ti + 1, tj + 1] = 0.0  # the target's own cell is a source even when grown
        inner = d[1:-1, 1:-1]
        for it in range(4 * h):
            if it % 4 == 0:
                old = inner.copy()
            orth = np.minimum(
                np.minimum(d[:-2, 1:-1], d[2:, 1:-1]), np.minimum(d[1:-1, :-2], d[1:-1, 2:])
            )
            diag = np.minimum(
                np.minimum(d[:-2, :-2], d[2:, 2:]), np.minimum(d[:-2, 2:], d[2:, :-2])
            )
            np.minimum(inner, orth + c_orth, out=inner)
            np.minimum(inner, diag + c_diag, out=inner)
            if it % 4 == 3 and np.array_equal(old, inner):
                break
        return np.repeat(np.repeat(inner, 2, axis=0), 2, axis=1)

    # --- Reeds-Shepp ---------------------------------------------------------------------
    def rs_length(
        self, pose: tuple[float, float, float], target: tuple[float, float, float]
    ) -> float:
        """Reeds-Shepp length from pose to target without obstacles, cached on the relative
        pose quantised to 0.1 m and 5 degrees (it is invariant to rigid motions)."""
        dx, dy = target[0] - pose[0], target[1] - pose[1]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        key = (
            round((c * dx + s * dy) / 0.1),
            round((-s * dx + c * dy) / 0.1),
            round(_wrap(target[2] - pose[2]) / math.radians(5)) % 72,
        )
        hit = self._rs_cache.get(key)
        if hit is not None:
            return hit
        rel = (key[0] * 0.1, key[1] * 0.1, key[2] * math.radians(5))
        try:
            length = float(rsplan.path((0.0, 0.0, 0.0), rel, TURN_RADIUS, 0.0, 1.0).total_length)
        except (IndexError, ValueError, ZeroDivisionError):
            length = math.hypot(dx, dy)
        if len(self._rs_cache) >= self.rs_cache_size:
            self._rs_cache.clear()
        self._rs_cache[key] = length
        return length

    def _rs_path(
        self, pose: tuple[float, float, float], target: tuple[float, float, float]
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """A Reeds-Shepp path's poses [N, 3] and directions [N], excluding `pose` itself."""
        try:
            path = rsplan.path(pose, target, TURN_RADIUS, 0.0, SAMPLE)
            wps = path.waypoints()
        except (IndexError, ValueError, ZeroDivisionError):
            return None
        if len(wps) < 2:
            return None
        arr = np.array([(w.x, w.y, w.yaw, w.driving_direction) for w in wps[1:]], dtype=float)
        return arr[:, :3], arr[:, 3]

    # --- search --------------------------------------------------------------------------
    def plan(
        self,
        occupancy: np.ndarray,
        target: tuple[float, float, float],
        xy_tol: float,
        yaw_tol: float | None = None,
        start_dir: int = 0,
    ) -> Path | None:
        """A collision-free path from (0, 0, 0) to within `xy_tol` m (and `yaw_tol` rad, if
        given) of `target` (robot frame) over `occupancy` [80, 80], or None within budget.
        `start_dir` (+1 / -1 / 0) is the direction the robot last drove: a switch costs."""
        occ_p = self.prepare(occupancy)
        h2d = self.grid_distance(occ_p[_PAD:-_PAD, _PAD:-_PAD], (target[0], target[1]))
        tx, ty, tyaw = target
        nx = self.xy_cells
        nb = self.heading_bins
        best_g = np.full((nx, nx, nb), np.inf)
        closed = np.zeros((nx, nx, nb), dtype=bool)
        lim = HALF_MAP - MAP_RESOLUTION

        # node storage: pose, g, parent, primitive index, arrive direction, rs-evaluated flag
        xs, ys, ths, gs = [0.0], [0.0], [0.0], [0.0]
        parent, prim, dirs, rs_done = [-1], [-1], [start_dir], [False]

        def key(x: float, y: float, th: float) -> tuple[int, int, int]:
            ix = min(nx - 1, max(0, int((x + HALF_MAP) / self.xy_res)))
            iy = min(nx - 1, max(0, int((y + HALF_MAP) / self.xy_res)))
            it = int((th % _TWO_PI) / (_TWO_PI / nb)) % nb
            return ix, iy, it

        def h2(x: float, y: float) -> float:
            i = math.floor(MAP_CELLS / 2 - x / MAP_RESOLUTION)
            j = math.floor(MAP_CELLS / 2 - y / MAP_RESOLUTION)
            return float(h2d[min(max(i, 0), MAP_CELLS - 1), min(max(j, 0), MAP_CELLS - 1)])

        def reached(n: int) -> bool:
            if math.hypot(xs[n] - tx, ys[n] - ty) > xy_tol:
                return False
            return yaw_tol is None or abs(_wrap(ths[n] - tyaw)) <= yaw_tol

        if not math.isfinite(h2(0.0, 0.0)):  # no way round in 2-D: none in 3-D either
            return None
        heap: list[tuple[float, int, int]] = [(self.weight * h2(0.0, 0.0), 0, 0)]
        best_g[key(0.0, 0.0, 0.0)] = 0.0
        count, expansions, next_try = 1, 0, 0
        while heap and expansions < self.max_expansions:
            f, _, n = heapq.heappop(heap)
            k = key(xs[n], ys[n], ths[n])
            if closed[k]:
                continue
            pose = (xs[n], ys[n], ths[n])
            h_grid = h2(xs[n], ys[n])
            if not rs_done[n]:  # lazy Reeds-Shepp term: re-queue if it raises f
                rs_done[n] = True
                h = max(h_grid, self.rs_length(pose, target))
                f_new = gs[n] + self.weight * h
                if f_new > f + 1e-9:
                    heapq.heappush(heap, (f_new, count, n))
                    count += 1
                    continue
            closed[k] = True
            expansions += 1
            if reached(n):
                return self._extract(n, xs, ys, ths, parent, prim, dirs, None, expansions)
            if expansions >= next_try:  # analytic expansion, more often as the target nears
                next_try = expansions + int(np.clip(h_grid / 0.5, 1, 10))
                rs = self._rs_path(pose, target)
                if rs is not None and not self.collides(rs[0], occ_p).any():
                    return self._extract(n, xs, ys, ths, parent, prim, dirs, rs, expansions)
            # children: all sub-poses of the six primitives in one collision check
            c, s = math.cos(pose[2]), math.sin(pose[2])
            rel = self._rel
            sub = np.empty_like(rel)
            sub[..., 0] = pose[0] + c * rel[..., 0] - s * rel[..., 1]
            sub[..., 1] = pose[1] + s * rel[..., 0] + c * rel[..., 1]
            sub[..., 2] = pose[2] + rel[..., 2]
            hit = self.collides(sub.reshape(-1, 3), occ_p).reshape(rel.shape[:2]).any(axis=1)
            for p_i in range(len(self.prims)):
                if hit[p_i]:
                    continue
                cx, cy, cth = sub[p_i, -1]
                if abs(cx) > lim or abs(cy) > lim:
                    continue
                ck = key(cx, cy, cth)
                if closed[ck]:
                    continue
                d = self.prims[p_i][0]
                g = gs[n] + self._prim_cost[p_i]
                if dirs[n] != 0 and d != dirs[n]:
                    g += self.switch_cost
                if g >= best_g[ck]:
                    continue
                h_child = h2(cx, cy)
                if not math.isfinite(h_child):
                    continue
                best_g[ck] = g
                xs.append(float(cx))
                ys.append(float(cy))
                ths.append(float(cth))
                gs.append(g)
                parent.append(n)
                prim.append(p_i)
                dirs.append(d)
                rs_done.append(False)
                heapq.heappush(heap, (g + self.weight * h_child, count, len(xs) - 1))
                count += 1
        return None

    def _extract(
        self,
        n: int,
        xs: list[float],
        ys: list[float],
        ths: list[float],
        parent: list[int],
        prim: list[int],
        dirs: list[int],
        rs: tuple[np.ndarray, np.ndarray] | None,
        expansions: int,
    ) -> Path:
        chain = []
        while n >= 0:
            chain.append(n)
            n = parent[n]
        chain.reverse()
        poses, ds = [np.zeros((1, 3))], [np.zeros(1)]
        for a in chain[1:]:
            b = parent[a]
            rel = self._rel[prim[a]]
            c, s = math.cos(ths[b]), math.sin(ths[b])
            sub = np.stack(
                [
                    xs[b] + c * rel[:, 0] - s * rel[:, 1],
                    ys[b] + s * rel[:, 0] + c * rel[:, 1],
                    ths[b] + rel[:, 2],
                ],
                -1,
            )
            poses.append(sub)
            ds.append(np.full(len(sub), float(dirs[a])))
        if rs is not None:
            poses.append(rs[0])
            ds.append(rs[1])
        p = np.concatenate(poses)
        d = np.concatenate(ds)
        if len(d) > 1:
            d[0] = d[1]
        else:
            d[0] = 1.0
        return Path(p, d, expansions)


def pure_pursuit(path: Path, lookahead: float = 0.6, ease: float = 0.6) -> tuple[float, float]:
    """(v, w) tracking the path's first stretch (up to its first cusp) from (0, 0, 0)."""
    p, d = path.poses, path.dirs
    if len(p) < 2:
        return 0.0, 0.0
    seg = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    start = int(np.argmin(np.hypot(p[:, 0], p[:, 1])[: _first_cusp(d, 0) + 1]))
    end = _first_cusp(d, start)
    if cum[end] - cum[start] < 0.05 and end < len(p) - 1:  # at a cusp: take the next stretch
        start = end
        end = _first_cusp(d, start)
    direction = float(d[min(start + 1, len(d) - 1)])
    remaining = cum[end] - cum[start]
    ahead = np.flatnonzero(cum[start : end + 1] - cum[start] >= lookahead)
    if ahead.size:
        lx, ly = p[start + ahead[0], :2]
    else:  # aim past the stretch's end along its heading
        extra = lookahead - remaining
        ex, ey, eth = p[end]
        lx = ex + direction * extra * math.cos(eth)
        ly = ey + direction * extra * math.sin(eth)
    kappa = 2.0 * ly / max(lx * lx + ly * ly, 1e-6)
    cusp = end < len(p) - 1
    speed = V_MAX * (float(np.clip(remaining / ease, 0.3, 1.0)) if cusp else 1.0)
    v = direction * speed
    w = v * kappa
    if abs(w) > W_MAX:
        w = math.copysign(W_MAX, w)
        v = w / kappa
    return float(v), float(w)


def _first_cusp(d: np.ndarray, start: int) -> int:
    """Index of the last pose of the stretch that begins at `start` (its direction d[start+1])."""
    if start >= len(d) - 1:
        return len(d) - 1
    change = np.flatnonzero(d[start + 1 :] != d[start + 1])
    return start + int(change[0]) if change.size else len(d) - 1


class HybridAStar(Controller):
    """Hybrid A* replanned every step on each robot's own map, tracked by pure pursuit."""

    name = "hybrid_astar"

    def __init__(
        self,
        num_envs: int,
        num_robots: int,
        dt: float = 0.1,
        subgoal_past: float = 1.5,
        target_box: float = 3.5,
        goal_tol: float = 0.3,
        clip_tol: float = 0.25,
        clip_yaw_tol: float = 0.35,
        lookahead: float = 0.6,
        commit_margin: float = 0.5,
        **planner: Any,
    ) -> None:
        super().__init__(num_envs, num_robots, dt)
        self.subgoal_past, self.target_box = subgoal_past, target_box
        self.goal_tol, self.clip_tol, self.clip_yaw_tol = goal_tol, clip_tol, clip_yaw_tol
        self.lookahead, self.commit_margin = lookahead, commit_margin
        self.planner = HybridAStarPlanner(**planner)
        # previous plans, world frame; None where there is none
        self.plans: list[list[Path | None]] = [[None] * num_robots for _ in range(num_envs)]
        self.last_dir = np.zeros((num_envs, num_robots), dtype=np.int64)
        # the last failed request (inputs, map) per robot: not searched again while unchanged
        self._failed: list[list[tuple | None]] = [[None] * num_robots for _ in range(num_envs)]
        self.plan_seconds: deque[float] = deque(maxlen=100_000)  # wall time per search

    def reset(self, env: int, rng: np.random.Generator) -> None:
        """Slot `env` starts an episode: forget its plans."""
        self.plans[env] = [None] * self.num_robots
        self._failed[env] = [None] * self.num_robots
        self.last_dir[env] = 0

    def target(
        self, pose: np.ndarray, goal: np.ndarray, gap: np.ndarray
    ) -> tuple[tuple[float, float, float], float, float | None]:
        """(target (x, y, yaw) in the robot frame, xy tolerance, yaw tolerance or None)."""
        x, y, yaw = (float(a) for a in pose)
        off = float(gap[1])
        sub = (WALL_HALF + self.subgoal_past, off)
        c, s = math.cos(yaw), math.sin(yaw)

        def local(px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            dx, dy = px - x, py - y
            return c * dx + s * dy, -s * dx + c * dy

        if x <= WALL_HALF + ROBOT_LENGTH / 2:  # before (or in) the gap: the centre line
            line = np.stack([np.linspace(x - 2 * HALF_MAP, sub[0], 200), np.full(200, off)], -1)
            heading, full, tol, ytol = 0.0, sub, self.clip_tol, self.clip_yaw_tol
        else:  # through: the goal
            t = np.linspace(0.0, 1.0, 200)[:, None]
            line = np.asarray(sub) * (1 - t) + np.asarray(goal, dtype=float) * t
            heading = math.atan2(goal[1] - y, goal[0] - x)
            full, tol, ytol = (float(goal[0]), float(goal[1])), self.goal_tol, None
        lx, ly = local(np.array(full[0]), np.array(full[1]))
        if max(abs(lx), abs(ly)) <= self.target_box:
            return (float(lx), float(ly), _wrap(heading - yaw)), tol, ytol
        # slide back along the reference line to its last point inside the box
        lxs, lys = local(line[:, 0], line[:, 1])
        inside = np.flatnonzero((np.abs(lxs) <= self.target_box) & (np.abs(lys) <= self.target_box))
        if inside.size:
            i = inside[-1]
            tx, ty = float(lxs[i]), float(lys[i])
            if full is not sub:  # along subgoal -> goal the heading follows the line
                heading = math.atan2(goal[1] - sub[1], goal[0] - sub[0])
        else:
            scale = self.target_box / max(abs(lx), abs(ly))
            tx, ty = float(lx * scale), float(ly * scale)
        return (tx, ty, _wrap(heading - yaw)), self.clip_tol, self.clip_yaw_tol

    def act(self, view: RobotView) -> np.ndarray:
        """(v, w) [E, R, 2]: plan, keep the previous plan unless the new one is better, then
        pure pursuit; stop where neither exists."""
        out = np.zeros((view.num_envs, view.num_robots, 2))
        for e in range(view.num_envs):
            for r in range(view.num_robots):
                if view.reached[e, r]:
                    self.plans[e][r] = None
                    self.last_dir[e, r] = 0
                    continue
                pose = view.pose[e, r]
                occ = view.occupancy[e, r]
                tgt, tol, ytol = self.target(pose, view.goal[e, r], view.gap[e])
                start_dir = int(self.last_dir[e, r])
                inputs = (tgt, tol, ytol, start_dir)
                failed = self._failed[e][r]
                if failed is not None and failed[0] == inputs and np.array_equal(failed[1], occ):
                    path = None  # same map, same request: the same failure, no need to search
                else:
                    t0 = time.perf_counter()
                    path = self.planner.plan(occ, tgt, tol, ytol, start_dir)
                    self.plan_seconds.append(time.perf_counter() - t0)
                    self._failed[e][r] = None if path is not None else (inputs, occ.copy())
                old = self._previous(e, r, pose, occ)
                if old is not None and (
                    path is None
                    or self.path_cost(path, start_dir)
                    > self.path_cost(old, start_dir)
                    + math.hypot(old.poses[-1, 0] - tgt[0], old.poses[-1, 1] - tgt[1])
                    - self.commit_margin
                ):
                    path = old
                if path is None or len(path.poses) < 2:
                    self.plans[e][r] = None
                    self.last_dir[e, r] = 0
                    continue
                self.plans[e][r] = _to_world(path, pose)
                v, w = pure_pursuit(path, self.lookahead)
                out[e, r] = (v, w)
                self.last_dir[e, r] = int(np.sign(v))
        return out

    def path_cost(self, path: Path, start_dir: int) -> float:
        """The planner's cost of a path (turning aside): length, reversing and switches."""
        p, d = path.poses, path.dirs
        seg = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
        pl = self.planner
        cost = float(np.sum(seg * np.where(d[1:] < 0, pl.reverse_cost, 1.0)))
        switches = np.count_nonzero(d[1:] != d[:-1]) + int(start_dir != 0 and d[0] != start_dir)
        return cost + pl.switch_cost * switches

    def _previous(self, e: int, r: int, pose: np.ndarray, occ: np.ndarray) -> Path | None:
        """The previous plan from the robot's nearest pose on its first stretch, in the robot's
        frame, if it is still collision-free in the current map."""
        old = self.plans[e][r]
        if old is None:
            return None
        local = _to_local(old, pose)
        first = _first_cusp(local.dirs, 0) + 1
        near = int(np.argmin(np.hypot(local.poses[:first, 0], local.poses[:first, 1])))
        rest = Path(local.poses[near:], local.dirs[near:].copy())
        if len(rest.poses) < 2:
            return None
        if self.planner.collides(rest.poses, self.planner.prepare(occ)).any():
            return None
        rest.dirs[0] = rest.dirs[1]
        return rest


def _to_world(path: Path, pose: np.ndarray) -> Path:
    x, y, yaw = (float(a) for a in pose)
    c, s = math.cos(yaw), math.sin(yaw)
    p = path.poses
    wp = np.stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1], p[:, 2] + yaw], -1)
    return Path(wp, path.dirs.copy(), path.expansions)


def _to_local(path: Path, pose: np.ndarray) -> Path:
    x, y, yaw = (float(a) for a in pose)
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = path.poses[:, 0] - x, path.poses[:, 1] - y
    lp = np.stack([c * dx + s * dy, -s * dx + c * dy, path.poses[:, 2] - yaw], -1)
    return Path(lp, path.dirs.copy(), path.expansions)
