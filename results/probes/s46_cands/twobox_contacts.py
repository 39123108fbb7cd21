"""Does a gap wall built of two overlapping boxes push a robot as one exact box does?

Since session 45 a drawn wall thickness is one or two overlapping boxes of a few sizes
(`Scene.collision_rects`); before, one box of the exact size (`Scene.rects`). Drives robot 0
into the gap wall in a few ways on both geometries and prints how far the trajectories part.
`python results/probes/s46_cands/twobox_contacts.py > results/probes/s46_cands/twobox_contacts.txt`
"""

import numpy as np

from giveway.sim.geometry import Scene
from giveway.sim.world import BatchedWorld

CASES = {  # robot 0's start (x, y, yaw) and its command (v, w), held 60 steps (6 s)
    "head-on at the corner": ([-1.5, 0.3, 0.0], 0.5, 0.0),
    "angled into the edge": ([-1.5, 0.6, -0.35], 0.5, 0.0),
    "turning in the gap": ([-0.2, 0.0, 0.2], 0.3, 0.6),
    "sliding along the gap face": ([-1.2, 0.06, 0.08], 0.5, 0.0),
}


def drive(exact: bool, thick: float, start, v: float, w: float, steps: int = 60):
    """Robot 0's poses [steps, 3], its obstacle-contact steps, and the world's static bodies."""
    scene = Scene("tunnel", 4.5, 0.85, 0.0, thick, -7.0, 7.0)
    original = Scene.collision_rects
    if exact:  # the geometry before session 45: each wall one box of its exact size
        Scene.collision_rects = lambda self, grid=0.25: self.rects()
    try:
        world = BatchedWorld(1, 2)
        world.set_scene(0, scene)
    finally:
        Scene.collision_rects = original
    world.place_robots(0, np.array([start, [-5.0, -1.5, 0.0]]))
    poses, contacts = [], 0
    for _ in range(steps):
        _, ro = world.step(np.array([[v, 0.0]]), np.array([[w, 0.0]]))
        poses.append(world.pose[0, 0].copy())
        contacts += int(ro[0, 0])
    bodies = len(world._static[0])
    world.close()
    return np.array(poses), contacts, bodies


def main() -> None:
    for thick in (0.45, 0.37, 0.2):
        for name, (start, v, w) in CASES.items():
            a, ca, na = drive(True, thick, start, v, w)
            b, cb, nb = drive(False, thick, start, v, w)
            d = np.abs(a - b)
            print(
                f"thickness {thick} m, {name}: static boxes {na} / {nb}, contact steps "
                f"{ca} / {cb}, max |dx, dy| {d[:, :2].max():.4f} m, |dyaw| {d[:, 2].max():.4f} rad"
            )
    print("for scale, the one exact box against itself with the start moved 1 mm in x:")
    start, v, w = CASES["turning in the gap"]
    for thick in (0.45, 0.37):
        a, *_ = drive(True, thick, start, v, w)
        b, *_ = drive(True, thick, [start[0] + 1e-3, start[1], start[2]], v, w)
        d = np.abs(a - b)
        print(
            f"thickness {thick} m, turning in the gap: max |dx, dy| {d[:, :2].max():.4f} m, "
            f"|dyaw| {d[:, 2].max():.4f} rad"
        )


if __name__ == "__main__":
    main()
