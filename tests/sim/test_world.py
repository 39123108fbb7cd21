import numpy as np
import pybullet as p

from giveway.sim.geometry import Scene
from giveway.sim.world import BatchedWorld

SCENE = Scene("tunnel", 4.5, 0.85, 0.0, 0.3, -7.0, 7.0)


def world(n=1, robots=2):
    w = BatchedWorld(n, robots)
    for e in range(n):
        w.set_scene(e, SCENE)
    return w


def run(w, v, om, steps):
    hits_rr, hits_ro = [], []
    for _ in range(steps):
        rr, ro = w.step(np.asarray(v, float), np.asarray(om, float))
        hits_rr.append(rr.copy())
        hits_ro.append(ro.copy())
    return np.array(hits_rr), np.array(hits_ro)


def test_free_driving_follows_the_unicycle_model():
    w = world()
    w.place_robots(0, np.array([[-4.0, 1.0, 0.0], [-4.0, -1.0, 0.0]]))
    run(w, [[0.5, 0.75]], [[0.0, 0.0]], 10)
    assert np.allclose(w.pose[0, 0], [-3.5, 1.0, 0.0], atol=1e-3)
    assert np.allclose(w.pose[0, 1], [-3.25, -1.0, 0.0], atol=1e-3)
    run(w, [[0.0, 0.0]], [[0.5, 0.0]], 10)
    assert np.isclose(w.pose[0, 0, 2], 0.5, atol=1e-3)
    assert np.allclose(w.roll_pitch, 0.0, atol=1e-6)
    w.close()


def test_robot_slides_along_a_wall_instead_of_freezing():
    w = world()
    w.place_robots(0, np.array([[-4.0, 1.5, 0.4], [-4.0, -1.0, 0.0]]))
    _, ro = run(w, [[0.75, 0.0]], [[0.0, 0.0]], 40)
    assert ro[:, 0, 0].any() and not ro[:, 0, 1].any()
    assert w.pose[0, 0, 0] > -4.0 + 1.0  # kept moving along x while in contact
    assert w.pose[0, 0, 1] < 2.25  # never through the wall
    w.close()


def test_robot_robot_contact_is_reported_per_world():
    w = world(2)
    w.place_robots(0, np.array([[-4.0, 0.5, -np.pi / 2], [-4.0, -0.5, np.pi / 2]]))
    w.place_robots(1, np.array([[-4.0, 1.5, 0.0], [-4.0, -1.5, 0.0]]))
    rr, _ = run(w, [[0.5, 0.5], [0.5, 0.5]], [[0, 0], [0, 0]], 5)
    assert rr[:, 0, 0, 1].any() and rr[:, 0, 1, 0].any()
    assert not rr[:, 1].any()
    w.close()


def test_passes_a_085_gap_centred_without_contact():
    w = world()
    w.place_robots(0, np.array([[-2.0, 0.0, 0.0], [-4.0, -1.5, 0.0]]))
    _, ro = run(w, [[0.75, 0.0]], [[0.0, 0.0]], 50)
    assert w.pose[0, 0, 0] > 1.5 and not ro[:, 0, 0].any()
    w.close()


def test_scenes_changing_every_episode_free_the_shapes_they_no_longer_use():
    """Spreads draw a new scene each episode; the collision shapes only those scenes used are
    freed, so the cache stays as small as the worlds' current scenes need, and walls still
    stop robots."""
    w = world(2)
    for i in range(50):
        offset = 0.01 * (i % 25)
        w.set_scene(i % 2, Scene("tunnel", 4.5, 0.85, offset, 0.3, -7.0 - 0.01 * i, 7.0))
    assert len(w._static_shapes) <= 2 * len(SCENE.rects()) + 2 * len(SCENE.circles())
    assert all(n > 0 for n in w._shape_refs.values())
    w.set_scene(0, SCENE)
    w.place_robots(0, np.array([[-4.0, 1.5, 0.4], [-4.0, -1.0, 0.0]]))
    _, ro = run(w, [[0.75, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], 40)
    assert ro[:, 0, 0].any() and w.pose[0, 0, 1] < 2.25  # the side wall is still there
    w.close()


def test_close_releases_the_client():
    w = world()
    cid = w._cid
    w.close()
    assert not p.isConnected(cid) and not w.connected
