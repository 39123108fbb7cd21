import numpy as np
import pytest

from giveway.sim.episode import sample_episode, separation_bounds
from giveway.sim.geometry import footprint_gap

KW = dict(
    corridor_width=4.5,
    start_distance=4.0,
    separation=(1.0, 3.0),
    heading_noise=0.0,
    goal_distance=4.0,
    goal_min_separation=1.5,
)


def test_starts_side_by_side_and_goals_cross():
    rng = np.random.default_rng(0)
    for _ in range(200):
        poses, goals = sample_episode(rng, num_robots=2, **KW)
        assert np.allclose(poses[:, 0], -4.0) and np.allclose(goals[:, 0], 4.0)
        sep = abs(poses[0, 1] - poses[1, 1])
        assert 1.0 - 1e-9 <= sep <= 3.0 + 1e-9
        left = int(np.argmax(poses[:, 1]))
        assert goals[left, 1] < goals[1 - left, 1]  # the left start gets the right goal
        assert np.all(np.abs(poses[:, 1]) + 0.39 <= 2.25 - 0.1 + 1e-9)
        assert np.all(np.abs(goals[:, 1]) <= 2.25 - 0.6 + 1e-9)
        assert abs(goals[0, 1] - goals[1, 1]) >= 1.5 - 1e-9


def test_separation_upper_bound_is_clamped_lower_bound_checked():
    lo, hi = separation_bounds((1.0, 3.0), 3.0, 2, 0.0)
    assert lo == 1.0 and hi == pytest.approx(3.0 - 2 * (0.39 + 0.1))
    with pytest.raises(ValueError, match="env.start_separation"):
        separation_bounds((2.5, 3.0), 3.0, 2, 0.0)
    with pytest.raises(ValueError, match="env.start_separation"):
        separation_bounds((1.8, 3.0), 4.5, 3, 0.0)  # 3 robots: 2 x 1.8 + 0.98 > 4.5


def test_three_robots_and_heading_noise_never_overlap():
    rng = np.random.default_rng(1)
    for _ in range(100):
        poses, goals = sample_episode(rng, num_robots=3, **(KW | {"heading_noise": 0.5}))
        for i in range(3):
            for j in range(i + 1, 3):
                assert footprint_gap(poses[i], poses[j]) >= 0.1
        order = np.argsort(-poses[:, 1])
        assert np.all(np.diff(goals[order, 1]) > 0)  # left-to-right starts, right-to-left goals


def test_same_generator_seed_same_draws():
    a = sample_episode(np.random.default_rng(5), num_robots=2, **KW)
    b = sample_episode(np.random.default_rng(5), num_robots=2, **KW)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_wall_side_pushes_the_row_of_starts_against_one_wall():
    """wall_side +1 / -1: the outer start sits WALL_SPARE from the left / right wall, the row's
    spacing and the goals are those of the uniform draw (the same numbers drawn)."""
    for seed in range(20):
        free, goals_free = sample_episode(np.random.default_rng(seed), num_robots=2, **KW)
        for side in (1, -1):
            poses, goals = sample_episode(
                np.random.default_rng(seed), num_robots=2, wall_side=side, **KW
            )
            outer = poses[:, 1].max() if side > 0 else -poses[:, 1].min()
            assert outer + 0.39 == pytest.approx(2.25 - 0.1)
            assert np.diff(poses[:, 1]) == pytest.approx(np.diff(free[:, 1]))
            assert np.array_equal(goals, goals_free)
    with pytest.raises(ValueError, match="wall_side"):
        sample_episode(np.random.default_rng(0), num_robots=2, wall_side=2, **KW)
