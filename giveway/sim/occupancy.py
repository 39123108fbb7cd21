"""Robot-centred occupancy maps for every robot of every world at once.

Each world's static scene is rasterised once per episode into a fine world bitmap. Each
step every robot's 80 x 80 map is read off it by nearest-neighbour lookup on the robot's
rotated grid; the grid rotation is separable (world cell = a[row] + b[col]), so the lookup
is a handful of numpy operations over all N x 80 x 80 cells, not a loop over cells. The
other robots' footprints are then drawn exactly in map space, testing only the small window
of cells each one can cover. A robot's own footprint always covers the same map cells, so
it is cleared with a constant mask. (The per-cell integer work runs in torch: faster.)
"""

from __future__ import annotations

import numpy as np
import torch

from giveway.sim.geometry import ROBOT_HALF, Scene

STATIC = np.uint8(1)


class OccupancyMapper:
    """Holds [W, X, Y] world bitmaps and reads robot-centred maps off them.

    `bounds` = (x_min, x_max, y_min, y_max) of the area any world's scene and robots can
    occupy, in world-local metres; the bitmap adds a margin larger than the map's
    half-diagonal, so lookups from inside the bounds never leave it (cells beyond are free).
    Map convention: row 0 is the robot's front, column 0 its left; 1 = occupied.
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
        margin = map_size * map_resolution * 0.75  # > half-diagonal (0.707 of the side)
        x0, x1, y0, y1 = bounds
        self.x0, self.y0 = x0 - margin, y0 - margin
        self.nx = int(np.ceil((x1 - x0 + 2 * margin) / world_resolution))
        self.ny = int(np.ceil((y1 - y0 + 2 * margin) / world_resolution))
        cells = num_worlds * self.nx * self.ny
        if cells >= 2**31:  # the lookup's flat indices are int32: past this they wrap silently
            raise ValueError(
                f"world_resolution (env.raster_resolution) {world_resolution} m gives "
                f"{num_worlds} bitmaps of {self.nx} x {self.ny} cells, past int32 indexing: "
                "use a coarser raster or fewer worlds"
            )
        self.bitmap = np.zeros((num_worlds, self.nx, self.ny), dtype=np.uint8)
        self._flat_t = torch.from_numpy(self.bitmap.reshape(-1))  # shares memory
        half = (map_size - 1) / 2
        self.u = (half - np.arange(map_size)) * map_resolution  # cell centres, robot frame
        self.v = self.u.copy()
        uu, vv = np.meshgrid(self.u, self.v, indexing="ij")
        self.own_mask = (np.abs(uu) <= ROBOT_HALF[0]) & (np.abs(vv) <= ROBOT_HALF[1])
        self._keep = (~self.own_mask).astype(np.uint8)
        self._world_base = (np.arange(num_worlds) * self.nx * self.ny)[:, None]
        reach = map_size * map_resolution / np.sqrt(2) + world_resolution
        self._safe_x = (self.x0 + reach, self.x0 + self.nx * world_resolution - reach)
        self._safe_y = (self.y0 + reach, self.y0 + self.ny * world_resolution - reach)
        self._idx = self._iy = torch.empty(0, dtype=torch.int32)
        # window of map cells that can hold another robot's footprint, around its centre cell
        w = int(np.ceil(np.hypot(*ROBOT_HALF) / map_resolution)) + 1
        self._win = np.arange(-w, w + 1)
        self._pair_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def draw_scene(self, world: int, scene: Scene, road_outer: float = 2.0) -> None:
        """Rasterise `scene`'s static obstacles (cell centres inside a shape are occupied);
        on the road layout the edges extend `road_outer` metres outwards (mapped grass)."""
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
        occ = self._lookup(view, base)
        if pose.shape[1] > 1:
            self._draw_robots(occ, pose, view)
        return occ

    def _draw_robots(self, occ: np.ndarray, pose: np.ndarray, view: np.ndarray) -> None:
        """Set the cells of each other robot's footprint in each observer's map: an exact test
        of cell centres in the other robot's frame, over the window of cells around its centre
        cell. That frame's coordinates are separable in the window's row and column offsets
        (u' = alpha[row] + beta[col]), so the test is a few broadcast operations."""
        obs, oth = self._pairs(pose.shape[1])
        po, pk = view[:, obs], pose[:, oth]  # [w, P, 3]
        c, s = np.cos(po[..., 2]), np.sin(po[..., 2])
        dx, dy = pk[..., 0] - po[..., 0], pk[..., 1] - po[..., 1]
        du, dv = c * dx + s * dy, -s * dx + c * dy  # other's centre in the observer's frame
        h, res, m = (self.map_size - 1) / 2, self.map_res, self.map_size
        row_c = np.rint(h - du / res).astype(np.int64)
        col_c = np.rint(h - dv / res).astype(np.int64)
        # window cell (i, j) centre, relative to the other's centre, in the observer's frame
        eu = ((h - row_c) * res - du)[..., None] - self._win * res  # [w, P, K] along rows
        ev = ((h - col_c) * res - dv)[..., None] - self._win * res  # along columns
        phi = pk[..., 2] - po[..., 2]
        cp, sp = np.cos(phi)[..., None], np.sin(phi)[..., None]
        # other's frame: x' = cp*eu + sp*ev, y' = cp*ev - sp*eu, each a row term + a column term
        x_r, x_c = (cp * eu)[..., :, None], (sp * ev)[..., None, :]
        y_r, y_c = (-sp * eu)[..., :, None], (cp * ev)[..., None, :]
        inside = np.abs(x_r + x_c) <= ROBOT_HALF[0]
        inside &= np.abs(y_r + y_c) <= ROBOT_HALF[1]
        rows = row_c[..., None] + self._win  # [w, P, K]
        cols = col_c[..., None] + self._win
        row_ok, col_ok = (rows >= 0) & (rows < m), (cols >= 0) & (cols < m)
        inside &= row_ok[..., :, None] & col_ok[..., None, :]
        wi, pi, ri, ci = np.nonzero(inside)
        occ[wi, obs[pi], rows[wi, pi, ri], cols[wi, pi, ci]] = 1

    def _pairs(self, nr: int) -> tuple[np.ndarray, np.ndarray]:
        """(observer, other) robot index pairs, all ordered pairs of distinct robots."""
        if nr not in self._pair_cache:
            o, k = np.meshgrid(np.arange(nr), np.arange(nr), indexing="ij")
            self._pair_cache[nr] = (o[o != k], k[o != k])
        return self._pair_cache[nr]

    def _lookup(self, view: np.ndarray, base: np.ndarray) -> np.ndarray:
        # The world cell of map cell (row, col) is a[row] + b[col], in x and in y, in int32
        # fixed point (8 fractional bits) floored by a shift. The view position is clamped to
        # the scene bounds and the bitmap margin exceeds the map's half-diagonal, so every index
        # stays inside its own world's bitmap. The integer passes and the gather run in torch:
        # measured 1.5x faster than numpy here (numpy's take converts int32 indices to int64).
        one = 256.0 / self.res
        yaw = view[..., 2:3]
        c, s = np.cos(yaw) * one, np.sin(yaw) * one
        px = (np.clip(view[..., 0:1], *self._safe_x) - self.x0) * one
        py = (np.clip(view[..., 1:2], *self._safe_y) - self.y0) * one
        ax = np.rint(px + c * self.u).astype(np.int32)
        bx = np.rint(-s * self.v).astype(np.int32)
        ay = np.rint(py + s * self.u).astype(np.int32)
        by = np.rint(c * self.v).astype(np.int32)
        shape = (*view.shape[:2], self.map_size, self.map_size)
        if tuple(self._idx.shape) != shape:  # persistent buffers: fresh MB arrays page-fault
            self._idx = torch.empty(shape, dtype=torch.int32)
            self._iy = torch.empty(shape, dtype=torch.int32)
        idx, iy = self._idx, self._iy
        t = torch.from_numpy
        torch.add(t(ax)[..., :, None], t(bx)[..., None, :], out=idx)
        idx.bitwise_right_shift_(8).mul_(self.ny)
        torch.add(t(ay)[..., :, None], t(by)[..., None, :], out=iy)
        idx.add_(iy.bitwise_right_shift_(8)).add_(t(base.astype(np.int32))[:, :, None, None])
        occ = self._flat_t.index_select(0, idx.view(-1)).numpy().reshape(shape)
        return np.minimum(occ, self._keep, out=occ)  # 0/1, own footprint cleared
