"""Scene geometry of one world: the corridor, the gap and the robot footprint.

Pure numpy. The same description feeds the PyBullet bodies (`world.py`) and the occupancy
rasteriser (`occupancy.py`), so what the robot sees is what it can hit. Frame: x along the
corridor towards the gap, y to the left, the gap wall centred on x = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ROBOT_LENGTH = 1.4
ROBOT_WIDTH = 0.78
ROBOT_HALF = np.array([ROBOT_LENGTH / 2, ROBOT_WIDTH / 2])
BOLLARD_RADIUS = 0.15
SIDE_THICKNESS = 0.3  # the side and end walls (the gap wall's is `Scene.wall_thickness`)
LAYOUTS = ("tunnel", "road")


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle by centre and half extents."""

    cx: float
    cy: float
    hx: float
    hy: float


@dataclass(frozen=True)
class Circle:
    cx: float
    cy: float
    r: float


@dataclass(frozen=True)
class Scene:
    """The static obstacles of one world, for one episode.

    `x_min`/`x_max` are the inner faces of the end walls that close the corridor behind the
    starts and past the goals (so a reversing robot cannot leave the mapped area).
    """

    layout: str
    corridor_width: float
    gap_width: float
    gap_offset: float
    wall_thickness: float
    x_min: float
    x_max: float

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise ValueError(f"env.layout: unknown layout {self.layout!r}; known: {LAYOUTS}")
        if not np.isfinite(self.gap_width) or self.gap_width <= 0:
            raise ValueError(f"env.gap_width must be > 0, got {self.gap_width}")
        lo, hi = self.gap_edges
        half = self.corridor_width / 2
        if lo <= -half or hi >= half:
            name = "env.tunnel_width" if self.layout == "tunnel" else "env.road_width"
            raise ValueError(
                f"env.gap_width={self.gap_width} at env.gap_offset={self.gap_offset} does not fit "
                f"inside the corridor ({name}={self.corridor_width}): the opening must lie "
                "strictly between the side walls"
            )

    @property
    def gap_edges(self) -> tuple[float, float]:
        """Lateral (y) limits of the free opening."""
        return (self.gap_offset - self.gap_width / 2, self.gap_offset + self.gap_width / 2)

    @property
    def half_width(self) -> float:
        return self.corridor_width / 2

    def _walls(self, side_thickness: float, outer: float) -> list[tuple[Rect, str]]:
        """Each static box with the side it may grow to without changing the arena: 'x' / 'y'
        (both ends lie outside it), '+y' / '-y' (from its face towards the opening)."""
        w = self.half_width
        t = side_thickness + outer
        length = self.x_max - self.x_min + 2 * t
        xc = (self.x_min + self.x_max) / 2
        out = [
            (Rect(xc, w + t / 2, length / 2, t / 2), "x"),  # left side wall / road edge
            (Rect(xc, -w - t / 2, length / 2, t / 2), "x"),  # right side wall / road edge
            (Rect(self.x_min - t / 2, 0.0, t / 2, w + t), "y"),  # back wall
            (Rect(self.x_max + t / 2, 0.0, t / 2, w + t), "y"),  # front wall
        ]
        if self.layout == "tunnel":
            lo, hi = self.gap_edges
            h = self.wall_thickness / 2
            out.append((Rect(0.0, (hi + w) / 2, h, (w - hi) / 2), "+y"))  # left of the opening
            out.append((Rect(0.0, (lo - w) / 2, h, (lo + w) / 2), "-y"))  # right of the opening
        return out

    def rects(self, side_thickness: float = SIDE_THICKNESS, outer: float = 0.0) -> list[Rect]:
        """Static boxes. `outer` thickens side walls and end walls outwards (the road's grass)."""
        return [r for r, _ in self._walls(side_thickness, outer)]

    def collision_rects(self, grid: float = 0.25) -> list[Rect]:
        """`rects()` as PyBullet boxes of few sizes (it never frees a collision shape once a body
        has used it, so scenes that vary every episode must reuse shapes): each length a wall
        may grow is rounded up to a multiple of `grid`, the extra laid outside the arena (past
        the end walls, through the side walls); the other, a wall's thickness, is covered
        exactly by boxes of a half-size from `_ladder`: one for SIDE_THICKNESS and the nominal
        gap wall, two overlapping for a thickness drawn under `env.wall_thickness_spread`.
        Every face a robot can reach stays where `rects()` puts it."""
        return [box for boxes in self.collision_boxes(grid) for box in boxes]

    def collision_boxes(self, grid: float = 0.25) -> list[list[Rect]]:
        """`collision_rects()` grouped by the wall of `rects()` each covers, in its order."""
        out = []
        for r, grow in self._walls(SIDE_THICKNESS, 0.0):
            if grow == "x":
                out.append([Rect(r.cx, r.cy, _round_up(r.hx, grid), r.hy)])  # hy: SIDE_THICKNESS
                continue
            hy = _round_up(r.hy, grid)
            away = {"+y": 1.0, "-y": -1.0, "y": 0.0}[grow]  # the face towards the opening stays
            out.append(_cover_x(Rect(r.cx, r.cy + away * (hy - r.hy), r.hx, hy)))
        return out

    def circles(self) -> list[Circle]:
        if self.layout != "road":
            return []
        lo, hi = self.gap_edges
        r = BOLLARD_RADIUS
        return [Circle(0.0, hi + r, r), Circle(0.0, lo - r, r)]


def _round_up(half: float, grid: float) -> float:
    """`half` rounded up to a multiple of `grid` (a hair's float excess does not add a step)."""
    return float(np.ceil(half / grid - 1e-9) * grid)


def _ladder(half: float) -> float:
    """The largest SIDE_THICKNESS / 2 * 2**j (j any integer) not above `half`: in (half / 2,
    half], so two boxes of it overlap to span `half` exactly, and the nominal 0.3 m wall is
    one box of its own size (the physics of the default scene does not change)."""
    ref = SIDE_THICKNESS / 2
    return float(ref * 2.0 ** np.floor(np.log2(half / ref) + 1e-9))


def _cover_x(r: Rect) -> list[Rect]:
    """`r` as one or two overlapping boxes whose x half-extent is `_ladder(r.hx)`."""
    a = _ladder(r.hx)
    if np.isclose(a, r.hx, rtol=0.0, atol=1e-9):
        return [Rect(r.cx, r.cy, a, r.hy)]
    d = r.hx - a
    return [Rect(r.cx - d, r.cy, a, r.hy), Rect(r.cx + d, r.cy, a, r.hy)]


def footprint_corners(pose: np.ndarray) -> np.ndarray:
    """Corners [..., 4, 2] of robot footprints from poses [..., 3] (x, y, yaw)."""
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    local = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * ROBOT_HALF
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # [..., 2, 2]
    return pose[..., None, :2] + np.einsum("...ij,kj->...ki", rot, local)


def footprint_gap(pose_a: np.ndarray, pose_b: np.ndarray) -> float:
    """Separating distance between two footprints (<= 0 when they overlap), by SAT."""
    ca, cb = footprint_corners(pose_a), footprint_corners(pose_b)
    best = -np.inf
    for yaw in (pose_a[2], pose_b[2]):
        for axis in (np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])):
            pa, pb = ca @ axis, cb @ axis
            best = max(best, pb.min() - pa.max(), pa.min() - pb.max())
    return float(best)


def footprint_clearance(pose_a: np.ndarray, pose_b: np.ndarray) -> np.ndarray:
    """`footprint_gap` over batches of poses [..., 3]: the SAT separating distance of each
    pair (a lower bound on their Euclidean gap; <= 0 when they overlap)."""
    ca, cb = footprint_corners(pose_a), footprint_corners(pose_b)  # [..., 4, 2]
    best = np.full(np.broadcast_shapes(pose_a.shape[:-1], pose_b.shape[:-1]), -np.inf)
    for yaw in (pose_a[..., 2], pose_b[..., 2]):
        c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
        for ax, ay in ((c, s), (-s, c)):
            pa = ca[..., 0] * ax + ca[..., 1] * ay
            pb = cb[..., 0] * ax + cb[..., 1] * ay
            sep = np.maximum(pb.min(-1) - pa.max(-1), pa.min(-1) - pb.max(-1))
            best = np.maximum(best, sep)
    return best


def opening_clearance(
    pose: np.ndarray, lo: np.ndarray, hi: np.ndarray, half_thickness: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """How close each footprint [..., 3] comes to the opening's right (`lo`) and left (`hi`)
    edges [...] where it lies inside the gap wall's slab |x| <= `half_thickness` [...]:
    (min y - lo, hi - max y) of the footprint clipped to the slab, exact (a convex polygon's
    extremes there are its corners inside or its edges' crossings of x = +-half_thickness).
    +inf where no part of the footprint is in the slab; <= 0 at contact. A centred, straight
    1.4 x 0.78 m robot in a 0.85 m gap has 0.035 m a side; a yaw inside the slab costs it
    `half_thickness * tan(yaw)` a side and widens it by `1 / cos(yaw)`, so this one number
    carries position and heading."""
    c = footprint_corners(pose)  # [..., 4, 2]
    h = np.asarray(half_thickness, dtype=float)[..., None]
    inside = np.abs(c[..., 0]) <= h
    ys = [np.where(inside, c[..., 1], np.nan)]
    a, b = c, np.roll(c, -1, axis=-2)  # each edge a -> b
    dx = b[..., 0] - a[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        for xb in (-h, h):
            t = (xb - a[..., 0]) / dx
            hit = (t >= 0) & (t <= 1) & (dx != 0)
            ys.append(np.where(hit, a[..., 1] + t * (b[..., 1] - a[..., 1]), np.nan))
    y = np.concatenate(ys, axis=-1)  # [..., 12]; NaN: not a point of the clipped footprint
    missing = np.isnan(y)  # none in the slab: min +inf and max -inf, so both clearances +inf
    right = np.where(missing, np.inf, y).min(-1) - np.asarray(lo, dtype=float)
    left = np.asarray(hi, dtype=float) - np.where(missing, -np.inf, y).max(-1)
    return right, left
