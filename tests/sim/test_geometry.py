import numpy as np
import pytest

from giveway.sim.geometry import Scene, footprint_corners, footprint_gap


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
