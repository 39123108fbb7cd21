import numpy as np
import pytest

from giveway.sim.geometry import ROBOT_HALF, Scene
from giveway.sim.occupancy import OccupancyMapper

SCENE = Scene("tunnel", 4.5, 0.85, 0.0, 0.3, -7.0, 7.0)


def mapper(num_worlds=1, scene=SCENE):
    m = OccupancyMapper(num_worlds, (-7.3, 7.3, -2.55, 2.55))
    for w in range(num_worlds):
        m.draw_scene(w, scene)
    return m


def exact_maps(scene: Scene, pose: np.ndarray) -> np.ndarray:
    """Reference: every map cell centre tested against the exact shapes, one robot at a time."""
    n = pose.shape[0]
    out = np.zeros((n, 80, 80), dtype=np.uint8)
    half = 39.5
    for i in range(n):
        x, y, yaw = pose[i]
        for r in range(80):
            for c in range(80):
                u, v = (half - r) * 0.1, (half - c) * 0.1
                wx = x + np.cos(yaw) * u - np.sin(yaw) * v
                wy = y + np.sin(yaw) * u + np.cos(yaw) * v
                occ = any(abs(wx - b.cx) <= b.hx and abs(wy - b.cy) <= b.hy for b in scene.rects())
                for j in range(n):
                    if j == i:
                        continue
                    ox, oy, oyaw = pose[j]
                    du = np.cos(oyaw) * (wx - ox) + np.sin(oyaw) * (wy - oy)
                    dv = -np.sin(oyaw) * (wx - ox) + np.cos(oyaw) * (wy - oy)
                    occ |= abs(du) <= ROBOT_HALF[0] and abs(dv) <= ROBOT_HALF[1]
                if abs(u) <= ROBOT_HALF[0] and abs(v) <= ROBOT_HALF[1]:
                    occ = False
                out[i, r, c] = occ
    return out


def test_map_is_robot_centred_front_up_left_left():
    m = mapper()
    pose = np.array([[[-1.0, 1.0, 0.0]]])
    occ = m.maps(pose)[0, 0]
    # the gap wall is 1 m ahead (x in [-0.15, 0.15]): rows 40 - 8.5 .. 40 - 11.5
    assert occ[29, 35] == 1 and occ[36, 35] == 0 and occ[26, 35] == 0
    # the left side wall at y = 2.25 is 1.25 m to the left: column ~ 27
    assert occ[60, 26] == 1 and occ[60, 30] == 0
    # the gap (|y| < 0.425, i.e. 0.575 .. 1.425 m to the right) is free in the wall row
    assert occ[29, 50] == 0


def test_matches_exact_reference_except_at_edges():
    rng = np.random.default_rng(0)
    m = mapper()
    for _ in range(3):
        pose = np.stack(
            [
                [rng.uniform(-4, -1), rng.uniform(-1.2, -0.5), rng.uniform(-1, 1)],
                [rng.uniform(-4, -1), rng.uniform(0.5, 1.2), rng.uniform(-1, 1)],
            ]
        )
        fast = m.maps(pose[None])[0]
        ref = exact_maps(SCENE, pose)
        mismatch = (fast != ref).mean()
        assert mismatch < 0.01, mismatch  # only cells whose centre lies within ~5 cm of an edge


def test_other_robot_footprint_drawn_and_own_masked():
    m = mapper()
    pose = np.array([[[-4.0, 1.0, 0.0], [-4.0, -1.0, np.pi / 2]]])
    occ = m.maps(pose)[0]
    assert occ[0][m.own_mask].sum() == 0
    # robot 1 is 2 m to the right of robot 0, rotated 90 deg: 1.4 m wide in the map
    cols = np.flatnonzero(occ[0, 40])
    body = cols[(cols > 50) & (cols < 70)]  # the right wall is at column 72
    assert body.min() == pytest.approx(40 + 20 - 7, abs=1) and body.max() == pytest.approx(
        40 + 20 + 6, abs=1
    )
    # 0.39 m half-width along x: rows 36..43 (u = 0.35 .. -0.35), not 35 or 44
    assert occ[0, 36, 60] == occ[0, 43, 60] == 1 and occ[0, 35, 60] == occ[0, 44, 60] == 0


def test_subset_of_worlds_reads_its_own_bitmap():
    m = OccupancyMapper(3, (-7.3, 7.3, -2.55, 2.55))
    m.draw_scene(0, SCENE)
    m.draw_scene(2, Scene("tunnel", 4.5, 2.0, 0.0, 0.3, -7.0, 7.0))
    pose = np.array([[[-1.0, 0.0, 0.0]]])
    wide = m.maps(pose, worlds=np.array([2]))[0, 0]
    narrow = m.maps(pose, worlds=np.array([0]))[0, 0]
    assert narrow[30, 40 - 6] == 1 and wide[30, 40 - 6] == 0  # 0.6 m left: wall / opening


def _mapped_gap_centre(m: OccupancyMapper, offset: float) -> float:
    """The centre of the opening as the world bitmap holds it, along the wall's row."""
    m.draw_scene(0, Scene("tunnel", 4.5, 0.85, offset, 0.3, -7.0, 7.0))
    row = m.bitmap[0, int((0.0 - m.x0) / m.res)]
    ys = m.y0 + (np.arange(m.ny) + 0.5) * m.res
    free = ys[(row == 0) & (np.abs(ys - offset) < 1.0)]
    return (free.min() + free.max()) / 2


@pytest.mark.parametrize("res", [0.05, 0.025])
def test_moved_gap_is_mapped_within_half_a_raster_cell(res):
    """A gap moved off the raster's grid snaps to it: its mapped centre is off by up to res / 2,
    which at 0.05 m is most of the 0.035 m a side a 0.85 m gap leaves (README)."""
    m = OccupancyMapper(1, (-7.3, 7.3, -2.55, 2.55), world_resolution=res)
    errors = [_mapped_gap_centre(m, o) - o for o in np.linspace(-0.5, 0.5, 101)]
    assert max(abs(e) for e in errors) <= res / 2 + 1e-9
    assert max(abs(e) for e in errors) > res / 4  # the snap is real, not an artefact of the test


def test_bitmap_past_int32_indexing_is_refused():
    with pytest.raises(ValueError, match="raster_resolution"):
        OccupancyMapper(64, (-11.3, 7.3, -2.65, 2.65), world_resolution=0.003)
