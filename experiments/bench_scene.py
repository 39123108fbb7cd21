"""Scene changes as the randomised trainings pay for them: `BatchedWorld.set_scene` per second
and the memory it keeps.

Under any `env.*_spread` each episode draws a new scene, so every reset moves (or, before
session 17, rebuilt) a world's walls. One world, a new gap offset (uniform ±0.6 m) each call,
interleaved rounds, median kept. `--compare REV` also times the `giveway/sim/world.py` of a
git revision in the same process (e.g. `bee0dcc`, the rebuild-every-time version), so the
ratio is measured under the same load. Prints one JSON object a line.

    python experiments/bench_scene.py [--changes 3000] [--rounds 3] [--compare REV]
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

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from experiments.bench_env import machine  # noqa: E402
from giveway.sim import world as current  # noqa: E402
from giveway.sim.geometry import Scene  # noqa: E402


def world_source(rev: str) -> str:
    """A file holding `giveway/sim/world.py` as it was at git revision `rev`."""
    src = subprocess.run(
        ["git", "-C", ROOT, "show", f"{rev}:giveway/sim/world.py"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    path = os.path.join(tempfile.mkdtemp(), f"world_{rev}.py")
    with open(path, "w") as f:
        f.write(src)
    return path


def load(path: str | None) -> ModuleType:
    """Today's world module, or the one in `path` (importable beside today's)."""
    if path is None:
        return current
    spec = importlib.util.spec_from_file_location("world_then", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rss_mb() -> float:
    """Resident memory now (Linux `/proc`), else the peak so far."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def measure(path: str | None, seed: int, changes: int) -> tuple[float, float]:
    """(scene changes per second, MB the world holds more after them than before). Run in a
    fresh process: a closed client's memory is reused by the next one and would hide it."""
    rng = np.random.default_rng(seed)
    scenes = [
        Scene("tunnel", 4.5, 0.85, float(rng.uniform(-0.6, 0.6)), 0.3, -7.0, 7.0)
        for _ in range(changes)
    ]
    w = load(path).BatchedWorld(1, 2)
    w.set_scene(0, scenes[0])
    before = rss_mb()
    t = time.perf_counter()
    for s in scenes:
        w.set_scene(0, s)
    rate = len(scenes) / (time.perf_counter() - t)
    grown = rss_mb() - before
    w.close()
    return rate, grown


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--changes", type=int, default=3000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--compare", default=None, help="a git revision's world.py to time beside")
    args = ap.parse_args()
    impls: list[tuple[str, str | None]] = [("current", None)]
    if args.compare:
        impls.append((args.compare, world_source(args.compare)))
    runs: dict[str, list[tuple[float, float]]] = {name: [] for name, _ in impls}
    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"), max_tasks_per_child=1) as ex:
        for r in range(args.rounds):
            for name, path in impls:  # interleaved, so load changes hit both alike
                runs[name].append(ex.submit(measure, path, r, args.changes).result())
    where = machine()
    for name, got in runs.items():
        row = {
            "world": name,
            "scene_changes_per_s": round(statistics.median(g[0] for g in got), 1),
            "kb_kept_per_change": round(
                1024 * statistics.median(g[1] for g in got) / args.changes, 2
            ),
            "rounds": [round(g[0], 1) for g in got],
            "changes": args.changes,
            "machine": where,
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
