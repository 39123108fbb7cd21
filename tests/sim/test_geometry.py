import numpy as np
import pytest

from giveway.sim.geometry import SIDE_THICKNESS, Scene, footprint_corners, footprint_gap


def test_tunnel_has_side_walls_end_walls_and_two_gap_blocks():
    s = Scene("tunnel", 4.5, 0.85, 0.2, 0.3, -7.0, 7.0)
    rects = s.rects()
    assert len(rects) == 6 and s.circles() == []
    left, right = rects[4], rects[5]
    # inner edges of the blocks are the gap edges, blocks reach the side walls
    assert left.cy - left.hy == pytest.approx(0.2 + 0.425)
    assert right.cy + right.hy == pytest.approx(0.2 - 0.425)
    assert left.cy + left.hy == pytest.approx(2.25)
    assert left.hx == pytest.approx(0.15)


def test_road_bollards_leave_the_gap_between_their_surfaces():
    s = Scene("road", 3.0, 0.85, 0.0, 0.3, -7.0, 7.0)
    a, b = s.circles()
    assert (a.cy - a.r) - (b.cy + b.r) == pytest.approx(0.85)
    assert len(s.rects()) == 4


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"gap_width": 0.0}, "env.gap_width"),
        ({"gap_width": -1.0}, "env.gap_width"),
        ({"gap_width": 4.6}, "env.gap_width"),
        ({"gap_width": 1.0, "gap_offset": 2.0}, "env.gap_offset"),
        ({"layout": "maze"}, "env.layout"),
    ],
)
def test_bad_scenes_name_the_field(kw, field):
    args = {
        "layout": "tunnel",
        "corridor_width": 4.5,
        "gap_width": 0.85,
        "gap_offset": 0.0,
        "wall_thickness": 0.3,
        "x_min": -7.0,
        "x_max": 7.0,
    } | kw
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        Scene(**args)


def test_footprint_corners_and_gap():
    c = footprint_corners(np.array([0.0, 0.0, 0.0]))
    assert np.allclose(np.sort(c[:, 0]), [-0.7, -0.7, 0.7, 0.7])
    assert np.allclose(np.sort(c[:, 1]), [-0.39, -0.39, 0.39, 0.39])
    a, b = np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    assert footprint_gap(a, b) == pytest.approx(1.0 - 0.78)
    assert footprint_gap(a, np.array([0.5, 0.3, 0.4])) < 0  # overlapping


@pytest.mark.parametrize(
    "scene",
    [
        Scene("tunnel", 4.5, 0.85, 0.0, 0.3, -7.0, 7.0),
        Scene("tunnel", 4.37, 0.9, -1.685, 0.3, -8.13, 6.9),  # 5 cm of wall right of it
        Scene("tunnel", 4.5, 0.85, 1.61, 0.3, -7.0, 7.0),
        Scene("road", 3.1, 1.0, 0.3, 0.3, -7.4, 7.0),
        Scene("tunnel", 4.5, 0.85, 0.4, 0.37, -7.0, 7.0),  # drawn thicknesses: two boxes
        Scene("tunnel", 4.5, 0.85, -0.2, 0.071, -7.3, 7.0),
    ],
)
def test_collision_boxes_keep_every_reachable_face_and_grow_only_outside(scene):
    """The physics boxes come in few sizes, but a robot inside the arena meets the same faces."""
    grid = 0.25
    w = scene.half_width
    walls = scene.rects()
    groups = scene.collision_boxes(grid)
    assert len(groups) == len(walls) and sum(map(len, groups)) == len(scene.collision_rects(grid))
    for r, boxes in zip(walls, groups, strict=True):
        xs = np.linspace(r.cx - r.hx - 0.3, r.cx + r.hx + 0.3, 121)
        ys = np.linspace(r.cy - r.hy - 1.2, r.cy + r.hy + 1.2, 121)
        x, y = np.meshgrid(xs, ys)
        covered = np.zeros_like(x, dtype=bool)
        for c in boxes:
            for h in (c.hx, c.hy):  # a grid multiple, a ladder size, or the wall's own
                ladder = np.log2(h / (SIDE_THICKNESS / 2))
                assert (
                    np.isclose(h / grid, round(h / grid))
                    or np.isclose(ladder, round(ladder))
                    or h in (r.hx, r.hy)
                )
            covered |= (np.abs(x - c.cx) <= c.hx + 1e-9) & (np.abs(y - c.cy) <= c.hy + 1e-9)
        wall = (np.abs(x - r.cx) <= r.hx - 1e-9) & (np.abs(y - r.cy) <= r.hy - 1e-9)
        assert covered[wall].all()  # the boxes cover their wall
        # and add nothing inside the arena
        extra = covered & ~((np.abs(x - r.cx) <= r.hx + 1e-9) & (np.abs(y - r.cy) <= r.hy + 1e-9))
        inside = (x > scene.x_min) & (x < scene.x_max) & (np.abs(y) < w)
        assert not (extra & inside).any()


def test_collision_boxes_need_few_sizes_however_the_gap_moves_and_thickens():
    rng = np.random.default_rng(0)
    sizes = set()
    for _ in range(500):
        thick = float(rng.uniform(0.05, 0.5))  # env.wall_thickness_spread draws it too
        s = Scene("tunnel", 4.5, 0.85, float(rng.uniform(-0.6, 0.6)), thick, -7.0, 7.0)
        sizes |= {(round(c.hx, 6), round(c.hy, 6)) for c in s.collision_rects()}
    assert len(sizes) <= 40


def test_opening_clearance_carries_position_and_heading():
    from giveway.sim.geometry import ROBOT_HALF, opening_clearance

    def clear(x, y, yaw):
        r, left = opening_clearance(np.array([x, y, yaw]), -0.425, 0.425, 0.15)
        return float(r), float(left)

    assert clear(0.0, 0.0, 0.0) == pytest.approx((0.035, 0.035))
    assert clear(-0.8, 0.02, 0.0) == pytest.approx((0.055, 0.015))  # front 5 cm into the wall
    assert clear(-0.86, 0.0, 0.0) == (np.inf, np.inf)  # not in the wall yet
    yawed = 0.035 - (ROBOT_HALF[1] / np.cos(0.05) - ROBOT_HALF[1] + 0.15 * np.tan(0.05))
    assert clear(0.0, 0.0, 0.05) == pytest.approx((yawed, yawed))
    # exact against a dense sample of the footprint, on poses in and around the wall
    rng = np.random.default_rng(0)
    poses = np.stack(
        [rng.uniform(-1.0, 1.0, 300), rng.uniform(-0.1, 0.1, 300), rng.uniform(-0.3, 0.3, 300)], 1
    )
    right, left = opening_clearance(poses, np.full(300, -0.425), np.full(300, 0.425), 0.15)
    c = footprint_corners(poses)
    f = np.linspace(0, 1, 4001)[:, None]
    for k in range(300):
        pts = np.concatenate([c[k, i] + f * (c[k, (i + 1) % 4] - c[k, i]) for i in range(4)])
        ys = pts[np.abs(pts[:, 0]) <= 0.15, 1]
        if ys.size == 0:
            assert right[k] == np.inf and left[k] == np.inf
        else:
            assert right[k] == pytest.approx(ys.min() + 0.425, abs=1e-3)
            assert left[k] == pytest.approx(0.425 - ys.max(), abs=1e-3)
