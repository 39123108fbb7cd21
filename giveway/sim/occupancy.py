"""Robot-centred occupancy maps for every robot of every world at once.

Each world's static scene is rasterised once per episode into a fine world bitmap (bit 1).
Each step the robots' footprints are stamped into it (bit 2), every robot's 80 x 80 map is
read off by nearest-neighbour lookup on its rotated grid, and the stamps are cleared again.
The grid rotation is separable (world index = a[row] + b[col]), so the lookup is a handful of
numpy operations over all N x 80 x 80 cells, not a loop over cells. A robot's own footprint
always covers the same map cells, so it is masked out with a constant mask.
"""

from __future__ import annotations

import numpy as np

from giveway.sim.geometry import ROBOT_HALF, Scene

STATIC, ROBOT = np.uint8(1), np.uint8(2)


class OccupancyMapper:
    """Holds [W, H, X] world bitmaps and reads robot-centred maps off them.

    `bounds` = (x_min, x_max, y_min, y_max) of the area any world's scene and robots can
    occupy, in world-local metres; the bitmap adds a margin of half a map so lookups near the
    edge stay in range (cells beyond are free).
    """

    def __init__(
        self,
        num_worlds: int,
        bounds: tuple[float, float, float, float],
        map_size: int = 80,
        map_resolution: float = 0.1,
        world_resolution: float = 0.05,
    ) -> None:
        self.map_size, self.map_res, self.res = map_size, map_resolution, world_resolution
        margin = map_size * map_resolution * 0.75  # > half-diagonal 0.707
        x0, x1, y0, y1 = bounds
        self.x0, self.y0 = x0 - margin, y0 - margin
        self.nx = int(np.ceil((x1 - x0 + 2 * margin) / world_resolution))
        self.ny = int(np.ceil((y1 - y0 + 2 * margin) / world_resolution))
        self.bitmap = np.zeros((num_worlds, self.nx, self.ny), dtype=np.uint8)
        self._flat = self.bitmap.reshape(-1)
        # cell centres in the robot frame: row 0 is the front, column 0 the left
        half = (map_size - 1) / 2
        self.u = ((half - np.arange(map_size)) * map_resolution).astype(np.float64)
        self.v = self.u.copy()
        uu, vv = np.meshgrid(self.u, self.v, indexing="ij")
        self.own_mask = (np.abs(uu) <= ROBOT_HALF[0]) & (np.abs(vv) <= ROBOT_HALF[1])
        # stamp window: bitmap offsets covering a footprint at any heading
        reach = int(np.ceil(np.hypot(*ROBOT_HALF) / world_resolution)) + 1
        off = np.arange(-reach, reach + 1)
        di, dj = np.meshgrid(off, off, indexing="ij")
        self._ddx = (di.ravel() * world_resolution).astype(np.float32)
        self._ddy = (dj.ravel() * world_resolution).astype(np.float32)
        self._dflat = (di.ravel() * self.ny + dj.ravel()).astype(np.int64)
        self._hx, self._hy = np.float32(ROBOT_HALF[0]), np.float32(ROBOT_HALF[1])
        self._world_base = (np.arange(num_worlds) * self.nx * self.ny)[:, None]
        self._idx = self._iy = np.empty(0, np.int64)
        reach = map_size * map_resolution / np.sqrt(2) + world_resolution
        self._safe_x = (self.x0 + reach, self.x0 + self.nx * world_resolution - reach)
        self._safe_y = (self.y0 + reach, self.y0 + self.ny * world_resolution - reach)
        self._keep = (~self.own_mask).astype(np.uint8)

    def draw_scene(self, world: int, scene: Scene, road_outer: float = 2.0) -> None:
        """Rasterise `scene`'s static obstacles (cell centres inside a shape are occupied)."""
        bm = self.bitmap[world]
        bm[:] = 0
        xs = self.x0 + (np.arange(self.nx) + 0.5) * self.res
        ys = self.y0 + (np.arange(self.ny) + 0.5) * self.res
        outer = road_outer if scene.layout == "road" else 0.0
        for r in scene.rects(outer=outer):
            ix = (xs >= r.cx - r.hx) & (xs <= r.cx + r.hx)
            iy = (ys >= r.cy - r.hy) & (ys <= r.cy + r.hy)
            bm[np.ix_(ix, iy)] = STATIC
        for ci in scene.circles():
            inside = (xs[:, None] - ci.cx) ** 2 + (ys[None, :] - ci.cy) ** 2 <= ci.r**2
            bm[inside] = STATIC

    def _stamp_indices(self, pose: np.ndarray, base: np.ndarray) -> np.ndarray:
        """Flat bitmap indices covered by each robot's footprint; pose [W, R, 3].

        Cell offsets around each robot's centre cell are fixed, so every per-cell quantity is a
        per-offset vector plus a per-robot constant.
        """
        fx = (pose[..., 0] - self.x0) / self.res
        fy = (pose[..., 1] - self.y0) / self.res
        ci, cj = np.floor(fx), np.floor(fy)
        # centre-cell offset of the robot's position, in metres
        ex = ((ci + 0.5 - fx) * self.res).reshape(-1, 1).astype(np.float32)
        ey = ((cj + 0.5 - fy) * self.res).reshape(-1, 1).astype(np.float32)
        yaw = pose[..., 2].reshape(-1, 1).astype(np.float32)
        c, s = np.cos(yaw), np.sin(yaw)
        u = c * self._ddx + (s * self._ddy + (c * ex + s * ey))
        v = c * self._ddy - (s * self._ddx + (s * ex - c * ey))
        inside = np.abs(u) <= self._hx
        inside &= np.abs(v) <= self._hy
        centre = (base.repeat(pose.shape[1], 1).reshape(-1, 1)
                  + ci.reshape(-1, 1).astype(np.int64) * self.ny
                  + cj.reshape(-1, 1).astype(np.int64))
        flat = centre + self._dflat
        np.clip(flat, 0, self._flat.size - 1, out=flat)
        return flat[inside]

    def maps(
        self,
        pose: np.ndarray,
        view_pose: np.ndarray | None = None,
        worlds: np.ndarray | None = None,
    ) -> np.ndarray:
        """Occupancy maps uint8 [w, R, M, M] of every robot of `worlds` (default all), the
        other robots' footprints included.

        `pose` [w, R, 3] places the footprints; `view_pose` (default `pose`) is where each robot
        believes it is, which lets the noise model jitter the map without moving anything.
        """
        view = pose if view_pose is None else view_pose
        base = self._world_base if worlds is None else self._world_base[worlds]
        idx = self._stamp_indices(pose, base)
        self._flat[idx] |= ROBOT
        try:
            out = self._lookup(view, base)
        finally:
            self._flat[idx] &= ~ROBOT
        return out

    def _lookup(self, view: np.ndarray, base: np.ndarray) -> np.ndarray:
        # The world cell of map cell (row, col) is a[row] + b[col], in x and in y. Both are
        # fixed-point integers (8 fractional bits) packed into one int64 (x << 32 | y), so one
        # broadcast add serves both axes; the sums are exact and the y sum is in [0, 2^32).
        # The view position is clamped to the scene bounds, and the bitmap margin exceeds the
        # map's half-diagonal, so every index stays inside its own world's bitmap.
        one = 256.0 / self.res
        yaw = view[..., 2:3]
        c, s = np.cos(yaw) * one, np.sin(yaw) * one
        px = (np.clip(view[..., 0:1], *self._safe_x) - self.x0) * one
        py = (np.clip(view[..., 1:2], *self._safe_y) - self.y0) * one
        a = (np.rint(px + c * self.u).astype(np.int64) << 32) + np.rint(py + s * self.u).astype(
            np.int64
        )
        b = (np.rint(-s * self.v).astype(np.int64) << 32) + np.rint(c * self.v).astype(np.int64)
        shape = (*view.shape[:2], self.map_size, self.map_size)
        if self._idx.shape != shape:  # persistent buffers: fresh MB-sized arrays page-fault
            self._idx, self._iy = np.empty(shape, np.int64), np.empty(shape, np.int64)
        packed, idx = self._iy, self._idx
        np.add(a[..., :, None], b[..., None, :], out=packed)
        np.right_shift(packed, 40, out=idx)
        idx *= self.ny
        packed &= 0xFFFFFFFF
        packed >>= 8
        idx += packed
        idx += base[:, :, None, None]
        occ = self._flat.take(idx)
        return np.minimum(occ, self._keep, out=occ)  # 0/1, own footprint cleared
