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


def free_width_at_gap(w, e=0):
    """The free width PyBullet has along the gap's line in world `e` (robots moved aside)."""
    w.place_robots(e, np.array([[-4.0, 1.0, 0.0], [-4.0, -1.0, 0.0]]))
    ys = np.arange(-2.5, 2.5, 0.005)
    oy = w.origin_y[e]
    rays = p.rayTestBatch(
        [[0.0, y + oy, 2.0] for y in ys],
        [[0.0, y + oy, 0.01] for y in ys],
        physicsClientId=w._cid,
    )
    free = ys[np.array([r[0] < 0 for r in rays])]
    inner = free[np.abs(free) < 2.25]  # inside the side walls
    return inner.min(), inner.max()


def test_scenes_changing_every_episode_keep_pybullet_bounded_and_walls_exact(monkeypatch):
    """Spreads draw a new scene each episode. PyBullet never frees what a removed body used,
    so the bodies are reused (a few box sizes) and their count stops growing, while the
    opening and the walls stay exactly where each scene puts them. The gap wall's thickness
    is drawn too (`env.wall_thickness_spread`): until session 45 each draw made a new shape
    and body, and a randomised training slowed as it ran (collection 0.9 -> 4.6 s a batch)."""
    w = world(2)
    rng = np.random.default_rng(0)

    def churn(n):
        for i in range(n):
            offset = float(rng.uniform(-0.6, 0.6))
            layout = "road" if i % 7 == 0 else "tunnel"
            width = 3.0 if layout == "road" else float(rng.uniform(4.2, 4.8))
            x_min = -7.0 - float(rng.uniform(0, 1.5))
            thick = float(rng.uniform(0.05, 0.5))
            w.set_scene(i % 2, Scene(layout, width, 0.85, offset, thick, x_min, 7.0))

    def refuse(*args, **kwargs):
        raise AssertionError("PyBullet keeps the memory of what is removed")

    monkeypatch.setattr(p, "removeBody", refuse)
    monkeypatch.setattr(p, "removeCollisionShape", refuse)
    churn(600)
    bodies, shapes = p.getNumBodies(physicsClientId=w._cid), len(w._static_shapes)
    churn(600)  # a new body or shape a draw would add 600 here
    assert p.getNumBodies(physicsClientId=w._cid) <= bodies + 8
    assert len(w._static_shapes) <= shapes + 2
    scene = Scene("tunnel", 4.5, 0.85, -0.37, 0.3, -7.0, 7.0)
    w.set_scene(0, scene)
    lo, hi = free_width_at_gap(w)
    assert np.isclose(lo, -0.37 - 0.425, atol=0.006) and np.isclose(hi, -0.37 + 0.425, atol=0.006)
    w.place_robots(0, np.array([[-4.0, 1.5, 0.4], [-4.0, -1.0, 0.0]]))
    _, ro = run(w, [[0.75, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], 40)
    assert ro[:, 0, 0].any() and w.pose[0, 0, 1] < 2.25  # the side wall is still there
    for thick in (0.37, 0.12):  # the gap wall's faces where the drawn thickness puts them
        w.set_scene(0, Scene("tunnel", 4.5, 0.85, 0.0, thick, -7.0, 7.0))
        w.place_robots(0, np.array([[-5.0, 1.0, 0.0], [-5.0, -1.0, 0.0]]))
        xs = np.arange(-0.4, 0.4, 0.002)
        oy = w.origin_y[0]
        rays = p.rayTestBatch(
            [[x, 1.5 + oy, 2.0] for x in xs],
            [[x, 1.5 + oy, 0.01] for x in xs],
            physicsClientId=w._cid,
        )
        solid = xs[np.array([r[0] >= 0 for r in rays])]
        assert np.isclose(solid.min(), -thick / 2, atol=0.003)
        assert np.isclose(solid.max(), thick / 2, atol=0.003)
    w.close()


def test_close_releases_the_client():
    w = world()
    cid = w._cid
    w.close()
    assert not p.isConnected(cid) and not w.connected
