"""Scene changes as the randomised trainings pay for them: `BatchedWorld.set_scene` per second
and the memory it keeps.

Under any `env.*_spread` each episode draws a new scene, so every reset moves (or, before
session 17, rebuilt) a world's walls. One world, a new gap offset (uniform ±0.6 m) each call,
interleaved rounds, median kept. `--compare REV` also times the `giveway/sim/world.py` of a
git revision in the same process (e.g. `bee0dcc`, the rebuild-every-time version), so the
ratio is measured under the same load; with `--compare-geometry` its `geometry.py` too (the
wall boxes). `--thickness-spread S` draws the gap wall's thickness as well, as
`env.wall_thickness_spread` does: before session 45 (`3a3a3c9`) each drawn thickness made a new
shape and body. Prints one JSON object a line.

    python experiments/bench_scene.py [--changes 3000] [--rounds 3] [--compare REV]
        [--compare-geometry] [--thickness-spread 0.2]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import multiprocessing as mp
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from types import ModuleType
from typing import Any

import numpy as np
import pybullet

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from experiments.bench_env import machine  # noqa: E402
from giveway.sim import geometry as geometry_now  # noqa: E402
from giveway.sim import world as current  # noqa: E402


def source_at(rev: str, module: str = "world") -> str:
    """A file holding `giveway/sim/<module>.py` as it was at git revision `rev`."""
    src = subprocess.run(
        ["git", "-C", ROOT, "show", f"{rev}:giveway/sim/{module}.py"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    path = os.path.join(tempfile.mkdtemp(), f"{module}_{rev}.py")
    with open(path, "w") as f:
        f.write(src)
    return path


def load(path: str | None, today: ModuleType = current) -> ModuleType:
    """Today's module, or the one in `path` (importable beside today's)."""
    if path is None:
        return today
    name = os.path.basename(path)[:-3]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def rss_mb() -> float:
    """Resident memory now (Linux `/proc`), else the peak so far."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def measure(
    path: str | None, geometry: str | None, seed: int, changes: int, thickness_spread: float
) -> tuple[float, float, float, float, float]:
    """(scene changes per second, MB the world holds more after them than before, PyBullet
    bodies added a change, ms a physics step before and after them). Run in a fresh process:
    a closed client's memory is reused by the next one and would hide it. `thickness_spread`:
    the gap wall's thickness drawn too, as `env.wall_thickness_spread` does (0.3 +- it, at
    least 0.05 m)."""
    rng = np.random.default_rng(seed)
    make = load(geometry, geometry_now).Scene
    scenes = []
    for _ in range(changes):
        offset = float(rng.uniform(-0.6, 0.6))
        thick = max(0.05, 0.3 + float(rng.uniform(-1, 1)) * thickness_spread)
        scenes.append(make("tunnel", 4.5, 0.85, offset, thick, -7.0, 7.0))
    w = load(path).BatchedWorld(1, 2)
    w.set_scene(0, scenes[0])
    step_before = step_ms(w)
    before, bodies = rss_mb(), pybullet.getNumBodies(physicsClientId=w._cid)
    t = time.perf_counter()
    for s in scenes:
        w.set_scene(0, s)
    rate = len(scenes) / (time.perf_counter() - t)
    grown = rss_mb() - before
    added = (pybullet.getNumBodies(physicsClientId=w._cid) - bodies) / changes
    step_after = step_ms(w)
    w.close()
    return rate, grown, added, step_before, step_after


def step_ms(w: Any, steps: int = 200) -> float:
    """Milliseconds a control step of world `w` (robots parked at the start, at rest)."""
    w.place_robots(0, np.array([[-5.0, 1.0, 0.0], [-5.0, -1.0, 0.0]]))
    zero = np.zeros((1, 2))
    t = time.perf_counter()
    for _ in range(steps):
        w.step(zero, zero)
    return 1000 * (time.perf_counter() - t) / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--changes", type=int, default=3000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--compare", default=None, help="a git revision's world.py to time beside")
    ap.add_argument(
        "--compare-geometry",
        action="store_true",
        help="take the revision's geometry.py (its Scene and wall boxes) too",
    )
    ap.add_argument(
        "--thickness-spread", type=float, default=0.0, help="draw the gap wall's thickness too"
    )
    args = ap.parse_args()
    impls: list[tuple[str, str | None, str | None]] = [("current", None, None)]
    if args.compare:
        geometry = source_at(args.compare, "geometry") if args.compare_geometry else None
        impls.append((args.compare, source_at(args.compare), geometry))
    runs: dict[str, list[tuple[float, ...]]] = {name: [] for name, *_ in impls}
    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"), max_tasks_per_child=1) as ex:
        for r in range(args.rounds):
            for name, path, geo in impls:  # interleaved, so load changes hit both alike
                job = ex.submit(measure, path, geo, r, args.changes, args.thickness_spread)
                runs[name].append(job.result())
    where = machine()
    for name, got in runs.items():
        row = {
            "world": name,
            "scene_changes_per_s": round(statistics.median(g[0] for g in got), 1),
            "kb_kept_per_change": round(
                1024 * statistics.median(g[1] for g in got) / args.changes, 2
            ),
            "bodies_added_per_change": round(statistics.median(g[2] for g in got), 4),
            "step_ms_before": round(statistics.median(g[3] for g in got), 3),
            "step_ms_after": round(statistics.median(g[4] for g in got), 3),
            "geometry": args.compare if name != "current" and args.compare_geometry else "current",
            "thickness_spread": args.thickness_spread,
            "rounds": [round(g[0], 1) for g in got],
            "changes": args.changes,
            "machine": where,
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
