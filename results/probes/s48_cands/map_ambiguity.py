"""How precisely can a robot's own 0.1 m binary map place the gap, and the side walls?

For random robot poses in front of a 0.85 m gap (noise-free maps, the env's mapper, a fine
world raster so edges sit where the geometry puts them), the gap is moved laterally in
`STEP` increments (side walls fixed) and the robot's map compared: every offset whose map is
identical to the true one is one the map cannot tell apart, so their span is the map's
lateral ambiguity of the gap. The same for the whole scene moved under the robot (the robot's
lateral position against all walls, side walls included). Along a short approach (the robot
driving forward, its yaw drifting), an offset stays possible only if every map of the approach
matches: the span that leaves is what perfect odometry-aligned fusion could reach.

python results/probes/s48_cands/map_ambiguity.py [poses=400] > map_ambiguity.txt
"""

from __future__ import annotations

import sys

import numpy as np

from giveway.sim.geometry import Scene
from giveway.sim.occupancy import OccupancyMapper

GAP = 0.85
TUNNEL = 4.5
STEP = 0.005  # m between tested offsets
SPAN = 0.10  # offsets tested: +-SPAN
RASTER = 0.005  # world bitmap (the env: 0.025; finer here so an edge is not snapped)


def mapper_for(scene: Scene) -> OccupancyMapper:
    m = OccupancyMapper(1, (-6.0, 4.0, -2.6, 2.6), world_resolution=RASTER)
    m.draw_scene(0, scene)
    return m


def scene(gap_offset: float, width: float = TUNNEL) -> Scene:
    return Scene("tunnel", width, GAP, gap_offset, 0.3, -5.5, 3.5)


def maps_at(m: OccupancyMapper, poses: np.ndarray) -> np.ndarray:
    """[P, 80, 80] maps of one robot at each pose (each pose its own one-robot lookup)."""
    return np.stack([m.maps(p[None, None, :])[0, 0] for p in poses])


def span(ok: np.ndarray, offsets: np.ndarray) -> float:
    """The width of the set of offsets still possible (a step's worth for a unique one)."""
    return float(offsets[ok].max() - offsets[ok].min() + STEP)


def main(n_poses: int = 400) -> None:
    rng = np.random.default_rng(0)
    offsets = np.round(np.arange(-SPAN, SPAN + STEP / 2, STEP), 6)
    gap_mappers = [mapper_for(scene(o)) for o in offsets]
    ref = gap_mappers[len(offsets) // 2]
    # one approach = 8 poses 0.05 m apart along x, yaw drifting by up to 0.02 rad a step
    res = {"gap, one map": [], "gap, 8-map approach": [], "scene, one map": []}
    res_by_dist: dict[str, list[float]] = {}
    for _ in range(n_poses):
        x0 = rng.uniform(-3.0, -1.0)
        y0 = rng.uniform(-0.3, 0.3)
        yaw0 = rng.uniform(-0.15, 0.15)
        dyaw = rng.uniform(-0.02, 0.02)
        k = np.arange(8)
        poses = np.stack([x0 + 0.05 * k, y0 + 0.05 * k * np.sin(yaw0), yaw0 + dyaw * k], 1)
        truth = maps_at(ref, poses)
        same = np.array([(maps_at(gm, poses) == truth).all(axis=(1, 2)) for gm in gap_mappers])
        res["gap, one map"].append(span(same[:, 0], offsets))
        res["gap, 8-map approach"].append(span(same.all(axis=1), offsets))
        # the robot moved instead, every wall fixed: its lateral position against the scene
        shifted = np.stack([poses[:1] + np.array([0.0, o, 0.0]) for o in offsets])[:, 0]
        same_pose = (maps_at(ref, shifted) == truth[0]).all(axis=(1, 2))
        res["scene, one map"].append(span(same_pose, offsets))
        key = f"x {np.floor(x0):+.0f}..{np.floor(x0) + 1:+.0f} m"
        res_by_dist.setdefault(key, []).append(res["gap, one map"][-1])
    print(
        f"{n_poses} robot poses in front of a {GAP} m gap (clearance {(GAP - 0.78) / 2:.3f} m a"
        f" side), offsets tested +-{SPAN} m in {STEP} m steps, world raster {RASTER} m"
    )
    print("lateral span of the positions the map cannot tell apart (cm): median / 90th pct / max")
    for name, v in res.items():
        a = np.array(v) * 100
        print(f"  {name:22s} {np.median(a):5.1f} / {np.percentile(a, 90):5.1f} / {a.max():5.1f}")
    print("gap, one map, by the robot centre's distance to the wall:")
    for key in sorted(res_by_dist):
        a = np.array(res_by_dist[key]) * 100
        print(f"  {key}: median {np.median(a):5.1f} cm ({len(a)} poses)")


if __name__ == "__main__":
    main(int(sys.argv[1].split("=")[-1]) if len(sys.argv) > 1 else 400)
