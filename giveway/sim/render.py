"""Top-down RGB rendering of one world (pure numpy; no display, no OpenGL)."""

from __future__ import annotations

import numpy as np

from giveway.sim.geometry import Scene
from giveway.sim.occupancy import OccupancyMapper

BACKGROUND = (255, 255, 255)
WALL = (90, 90, 90)
ROBOT_COLOURS = np.array(
    [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189)],
    dtype=np.uint8,
)


def robot_colour(i: int) -> np.ndarray:
    return ROBOT_COLOURS[i % len(ROBOT_COLOURS)]


def render_scene(
    scene: Scene,
    poses: np.ndarray,
    goals: np.ndarray,
    goal_radius: float,
    pixels_per_metre: int = 20,
    margin: float = 0.5,
) -> np.ndarray:
    """RGB image [H, W, 3] uint8: x to the right, y up; walls grey, robots and goal rings in
    the robot's colour (darker front half, so heading is visible)."""
    half = scene.half_width + 0.3 + margin
    bounds = (scene.x_min - 0.3 - margin, scene.x_max + 0.3 + margin, -half, half)
    mapper = OccupancyMapper(1, bounds, map_size=2, world_resolution=1.0 / pixels_per_metre)
    mapper.draw_scene(0, scene, road_outer=margin)
    x0, y0, res = mapper.x0, mapper.y0, mapper.res
    xs = x0 + (np.arange(mapper.nx) + 0.5) * res
    ys = y0 + (np.arange(mapper.ny) + 0.5) * res
    img = np.empty((mapper.ny, mapper.nx, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    img[mapper.bitmap[0].T.astype(bool)] = WALL
    gx, gy = np.meshgrid(xs, ys)  # [ny, nx]
    for i, (pose, goal) in enumerate(zip(poses, goals, strict=True)):
        col = robot_colour(i)
        ring = np.abs(np.hypot(gx - goal[0], gy - goal[1]) - goal_radius) <= res
        img[ring] = col
        c, s = np.cos(pose[2]), np.sin(pose[2])
        dx, dy = gx - pose[0], gy - pose[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        body = (np.abs(u) <= 0.7) & (np.abs(v) <= 0.39)
        img[body] = col
        img[body & (u > 0.35)] = (col * 0.6).astype(np.uint8)
    return img[::-1].copy()  # y up
