"""Many give-way worlds as spatially separated copies inside one PyBullet client.

One client for all worlds was measured faster than one client per world (see the README's
benchmark section): one `stepSimulation` advances every world, and one `getContactPoints`
reports every contact. Worlds sit `spacing` metres apart along y, so they never touch.

The robots are free boxes with gravity off and no ground: each physics sub-step their
velocity is set from (v, w) and PyBullet resolves contacts, so a robot driven into a wall
slides along it instead of being frozen. A huge roll/pitch inertia keeps them planar.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from giveway.sim.geometry import ROBOT_HALF, Scene

ROBOT_HEIGHT = 0.5
WALL_HEIGHT = 1.0
PARKED = [0.0, -1000.0, -100.0]  # where bodies no scene uses wait: far below every world
ROBOT_MASS = 300.0


class BatchedWorld:
    """`num_worlds` worlds of `num_robots` robots each, stepped together.

    Arrays are indexed [world, robot]. Poses are in each world's own frame (gap at x = 0).
    Static bodies are moved, never removed, when a world's scene changes between episodes.
    """

    def __init__(
        self,
        num_worlds: int,
        num_robots: int,
        control_dt: float = 0.1,
        substeps: int = 2,
        friction: float = 0.1,
        spacing: float = 100.0,
        contact_tolerance: float = 1e-3,
    ) -> None:
        if substeps < 1:
            raise ValueError(f"env.physics_substeps must be >= 1, got {substeps}")
        self.num_worlds, self.num_robots = num_worlds, num_robots
        self.control_dt, self.substeps = control_dt, substeps
        self.contact_tolerance = contact_tolerance
        self.origin_y = np.arange(num_worlds) * spacing
        self._cid = p.connect(p.DIRECT)
        c = self._cid
        p.setGravity(0, 0, 0, physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=control_dt / substeps, numSubSteps=1, physicsClientId=c
        )
        robot_shape = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=[*ROBOT_HALF, ROBOT_HEIGHT / 2], physicsClientId=c
        )
        izz = ROBOT_MASS * (4 * ROBOT_HALF**2).sum() / 12
        self.robot_ids = np.zeros((num_worlds, num_robots), dtype=np.int64)
        for e in range(num_worlds):
            for r in range(num_robots):
                b = p.createMultiBody(
                    ROBOT_MASS,
                    robot_shape,
                    basePosition=[0.0, self.origin_y[e] + 5.0 * r, ROBOT_HEIGHT / 2],
                    physicsClientId=c,
                )
                p.changeDynamics(
                    b,
                    -1,
                    lateralFriction=friction,
                    linearDamping=0.0,
                    angularDamping=0.0,
                    localInertiaDiagonal=[1e9, 1e9, izz],
                    physicsClientId=c,
                )
                self.robot_ids[e, r] = b
        self._friction = friction
        self._id_list = self.robot_ids.ravel().tolist()
        # each world's static bodies by shape key; the shapes, made once; bodies out of use
        self._static: list[list[tuple[tuple, int]]] = [[] for _ in range(num_worlds)]
        self._static_shapes: dict[tuple, int] = {}
        self._parked: dict[tuple, list[int]] = {}
        self._scenes: list[Scene | None] = [None] * num_worlds
        # body id -> flat robot index (world * R + robot), or -1 for static bodies
        self._owner = np.full(int(self.robot_ids.max()) + 1, -1, dtype=np.int64)
        self._owner[self.robot_ids.ravel()] = np.arange(self.robot_ids.size)
        self.pose = np.zeros((num_worlds, num_robots, 3))
        self.roll_pitch = np.zeros((num_worlds, num_robots, 2))

    # --- scene -----------------------------------------------------------------------------
    # PyBullet keeps what `removeBody` / `removeCollisionShape` should free (measured: about
    # 1 KB a removed body, 3.5 KB a shape a body used, and it refuses to remove such a shape),
    # so a run whose scenes change every episode would grow without bound. Instead, wall boxes
    # come in a few sizes (`Scene.collision_rects`), each shape is made once, and a body a
    # scene no longer needs is parked out of reach for the next scene that needs its size.
    def _shape(self, key: tuple) -> int:
        if key not in self._static_shapes:
            kind, *dims = key
            if kind == "box":
                sid = p.createCollisionShape(
                    p.GEOM_BOX, halfExtents=[*dims, WALL_HEIGHT / 2], physicsClientId=self._cid
                )
            else:
                sid = p.createCollisionShape(
                    p.GEOM_CYLINDER, radius=dims[0], height=WALL_HEIGHT, physicsClientId=self._cid
                )
            self._static_shapes[key] = sid
        return self._static_shapes[key]

    def _body(self, key: tuple) -> int:
        """A parked static body of shape `key`, or a new one."""
        if self._parked.get(key):
            return self._parked[key].pop()
        c = self._cid
        b = p.createMultiBody(0, self._shape(key), basePosition=PARKED, physicsClientId=c)
        p.changeDynamics(b, -1, lateralFriction=self._friction, physicsClientId=c)
        if b + 1 > self._owner.size:
            self._owner = np.concatenate(
                [self._owner, np.full(b + 1 - self._owner.size, -1, dtype=np.int64)]
            )
        return b

    def set_scene(self, world: int, scene: Scene) -> None:
        """Place `scene`'s obstacles in `world`, reusing bodies of the sizes it needs."""
        if self._scenes[world] == scene:
            return
        c = self._cid
        items = [(("box", *np.round((r.hx, r.hy), 6)), r.cx, r.cy) for r in scene.collision_rects()]
        items += [(("cyl", round(ci.r, 6)), ci.cx, ci.cy) for ci in scene.circles()]
        free: dict[tuple, list[int]] = {}
        for key, b in self._static[world]:
            free.setdefault(key, []).append(b)
        placed = []
        for key, x, y in items:
            b = free[key].pop() if free.get(key) else self._body(key)
            p.resetBasePositionAndOrientation(
                b, [x, y + self.origin_y[world], WALL_HEIGHT / 2], [0, 0, 0, 1], physicsClientId=c
            )
            placed.append((key, b))
        for key, bodies in free.items():
            for b in bodies:
                p.resetBasePositionAndOrientation(b, PARKED, [0, 0, 0, 1], physicsClientId=c)
                self._parked.setdefault(key, []).append(b)
        self._static[world] = placed
        self._scenes[world] = scene

    # --- robots ----------------------------------------------------------------------------
    def place_robots(self, world: int, poses: np.ndarray) -> None:
        """Put world `world`'s robots at `poses` [R, 3], at rest."""
        c = self._cid
        for r in range(self.num_robots):
            x, y, yaw = poses[r]
            b = int(self.robot_ids[world, r])
            p.resetBasePositionAndOrientation(
                b,
                [x, y + self.origin_y[world], ROBOT_HEIGHT / 2],
                p.getQuaternionFromEuler([0, 0, yaw]),
                physicsClientId=c,
            )
            p.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        self.pose[world] = poses
        self.roll_pitch[world] = 0.0

    def step(self, v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance every world one control step with body-frame commands v, w [W, R].

        Returns (robot_contact [W, R, R] bool, obstacle_contact [W, R] bool): whether each pair
        of robots, and each robot with a static obstacle, touched during any sub-step.
        """
        c = self._cid
        n = self.robot_ids.size
        rr = np.zeros((n, n), dtype=bool)
        ro = np.zeros(n, dtype=bool)
        ids = self._id_list
        vf, wf = v.ravel(), w.ravel()
        yaw0 = self.pose[..., 2].ravel()
        sub_dt = self.control_dt / self.substeps
        tol = self.contact_tolerance
        owner = self._owner
        for k in range(self.substeps):
            yaw = yaw0 + wf * sub_dt * (k + 0.5)  # mid-sub-step heading, as if unobstructed
            vx, vy = (vf * np.cos(yaw)).tolist(), (vf * np.sin(yaw)).tolist()
            wl = wf.tolist()
            for i, b in enumerate(ids):
                p.resetBaseVelocity(b, [vx[i], vy[i], 0.0], [0.0, 0.0, wl[i]], physicsClientId=c)
            p.stepSimulation(physicsClientId=c)
            for pt in p.getContactPoints(physicsClientId=c):
                if pt[8] > tol:
                    continue
                a, b = owner[pt[1]], owner[pt[2]]
                if a >= 0 and b >= 0:
                    rr[a, b] = rr[b, a] = True
                elif a >= 0:
                    ro[a] = True
                elif b >= 0:
                    ro[b] = True
        self._read_poses()
        wn, rn = self.num_worlds, self.num_robots
        rr4 = rr.reshape(wn, rn, wn, rn)
        same = rr4[np.arange(wn), :, np.arange(wn), :]  # [W, R, R]
        return same, ro.reshape(wn, rn)

    def _read_poses(self) -> None:
        c = self._cid
        states = [p.getBasePositionAndOrientation(b, physicsClientId=c) for b in self._id_list]
        pos = np.array([st[0] for st in states]).reshape(self.num_worlds, self.num_robots, 3)
        qx, qy, qz, qw = np.array([st[1] for st in states]).T.reshape(
            4, self.num_worlds, self.num_robots
        )
        self.pose[..., 0] = pos[..., 0]
        self.pose[..., 1] = pos[..., 1] - self.origin_y[:, None]
        self.pose[..., 2] = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        self.roll_pitch[..., 0] = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
        self.roll_pitch[..., 1] = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1.0, 1.0))

    def close(self) -> None:
        if self._cid is not None and p.isConnected(self._cid):
            p.disconnect(self._cid)
        self._cid = None

    @property
    def connected(self) -> bool:
        return self._cid is not None and bool(p.isConnected(self._cid))

    def __del__(self) -> None:  # a forgotten env must not leak its client
        try:
            self.close()
        except Exception:
            pass
