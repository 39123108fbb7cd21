"""Start and goal draws of SPEC section 2, for one world at a time (pure numpy)."""

from __future__ import annotations

import numpy as np

from giveway.sim.geometry import ROBOT_HALF, footprint_gap

WALL_SPARE = 0.1  # starts keep this much clearance to the walls
GOAL_WALL_MARGIN = 0.6
MIN_FOOTPRINT_GAP = 0.1


def separation_bounds(
    separation: tuple[float, float], corridor_width: float, num_robots: int, heading_noise: float
) -> tuple[float, float]:
    """The start-separation range clamped to what fits; an impossible lower bound is an error."""
    lo, hi = separation
    if lo > hi or lo < 0:
        raise ValueError(
            f"env.start_separation must be [low, high] with 0 <= low <= high, got "
            f"{list(separation)}"
        )
    if num_robots < 2:
        return lo, hi
    half = ROBOT_HALF[1] * np.cos(heading_noise) + ROBOT_HALF[0] * np.sin(min(heading_noise, 1.57))
    room = corridor_width - 2 * (half + WALL_SPARE)
    fit = room / (num_robots - 1)
    if lo > fit + 1e-9:
        raise ValueError(
            f"env.start_separation lower bound {lo} m cannot fit {num_robots} robots side by side "
            f"in a {corridor_width} m corridor (at most {fit:.3f} m with {WALL_SPARE} m to spare "
            "at the walls)"
        )
    return lo, min(hi, fit)


def sample_episode(
    rng: np.random.Generator,
    *,
    num_robots: int,
    corridor_width: float,
    start_distance: float,
    separation: tuple[float, float],
    heading_noise: float,
    goal_distance: float,
    goal_min_separation: float,
    wall_side: int = 0,
    max_tries: int = 100,
) -> tuple[np.ndarray, np.ndarray]:
    """(start poses [R, 3], goals [R, 2]); goals cross the starts' lateral order.

    wall_side +1 / -1 pushes the row of starts against the left / right wall (WALL_SPARE
    clearance), the rarest starts of the uniform draw; the same numbers are drawn either way.
    """
    if wall_side not in (-1, 0, 1):
        raise ValueError(f"wall_side must be -1, 0 or 1, got {wall_side}")
    lo, hi = separation_bounds(separation, corridor_width, num_robots, heading_noise)
    half_w = corridor_width / 2
    half = ROBOT_HALF[1] * np.cos(heading_noise) + ROBOT_HALF[0] * np.sin(min(heading_noise, 1.57))
    for _ in range(max_tries):
        gaps = rng.uniform(lo, hi, size=num_robots - 1)
        span = gaps.sum()
        free = 2 * (half_w - half - WALL_SPARE) - span
        slack = rng.uniform(0.0, max(free, 0.0))
        if wall_side:
            slack = 0.0 if wall_side > 0 else max(free, 0.0)
        left = half_w - half - WALL_SPARE - slack
        ys = left - np.concatenate([[0.0], np.cumsum(gaps)])  # left to right
        yaws = rng.uniform(-heading_noise, heading_noise, size=num_robots)
        poses = np.stack([np.full(num_robots, -start_distance), ys, yaws], axis=1)
        if all(
            footprint_gap(poses[i], poses[j]) >= MIN_FOOTPRINT_GAP
            for i in range(num_robots)
            for j in range(i + 1, num_robots)
        ):
            break
    else:
        raise RuntimeError("could not draw non-overlapping starts; loosen env.start_separation")
    goals_y = _goal_lateral(rng, num_robots, half_w - GOAL_WALL_MARGIN, goal_min_separation)
    # reverse lateral order: the leftmost start gets the rightmost goal
    order = np.argsort(-ys)  # left to right
    goals = np.zeros((num_robots, 2))
    goals[:, 0] = goal_distance
    goals[order, 1] = np.sort(goals_y)  # ascending y = right to left
    return poses, goals


def _goal_lateral(rng: np.random.Generator, n: int, reach: float, min_sep: float) -> np.ndarray:
    """n lateral goal positions uniform in [-reach, reach], at least min_sep apart (clamped)."""
    if n == 1:
        return rng.uniform(-reach, reach, size=1)
    sep = min(min_sep, 2 * reach / (n - 1))
    # uniform over configurations with spacing >= sep: shrink, sort, re-expand
    u = np.sort(rng.uniform(0.0, 2 * reach - sep * (n - 1), size=n))
    return -reach + u + sep * np.arange(n)
