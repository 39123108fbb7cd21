"""notebooks/analysis.ipynb runs top to bottom: on the committed results, on a results folder
with every input it reads (synthetic, so each figure's code runs before the real runs exist),
and on an empty one (each section says its input is missing instead of failing)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest
from jupyter_client.kernelspec import KernelSpec
from jupyter_client.manager import AsyncKernelManager
from nbclient import NotebookClient

from giveway.analysis.runs import export_run

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "notebooks" / "analysis.ipynb"
CHECK = "import sys\nprint(sys.executable)"


class ThisPythonKernel(AsyncKernelManager):
    """ipykernel on the interpreter running the tests, whatever kernelspecs are installed: a
    user-level "python3" spec pointing at another environment cannot pick the kernel, and a
    fresh `pip install -e .[dev]` venv needs no `ipykernel install` step."""

    @property
    def kernel_spec(self) -> KernelSpec:
        return KernelSpec(
            argv=[sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
            display_name="Python 3 (tests)",
            language="python",
        )


def run_notebook(cwd: Path) -> tuple[list[dict], str]:
    """Execute an in-memory copy with the kernel's working directory at `cwd`; returns every
    output and the kernel's sys.executable. A failing cell raises CellExecutionError."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(CHECK))
    # giveway importable from any cwd, as conftest.py makes it for the tests, installed or not
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    env = {**os.environ, "PYTHONPATH": path}
    NotebookClient(
        nb,
        timeout=120,
        kernel_name="python3",
        kernel_manager_class=ThisPythonKernel,
        resources={"metadata": {"path": str(cwd)}},
    ).execute(env=env)
    *cells, check = [c for c in nb.cells if c.cell_type == "code"]
    return [o for c in cells for o in c.outputs], check.outputs[0]["text"].strip()


def images(outputs: list[dict]) -> int:
    return sum("image/png" in o.get("data", {}) for o in outputs)


def markdown(outputs: list[dict]) -> list[str]:
    return [o["data"]["text/markdown"] for o in outputs if "text/markdown" in o.get("data", {})]


def text(outputs: list[dict]) -> str:
    return "".join(o.get("text", "") for o in outputs if o["output_type"] == "stream")


def test_notebook_is_committed_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)


def test_notebook_runs_on_the_committed_results():
    outputs, python = run_notebook(ROOT)
    assert Path(python) == Path(sys.executable)  # the kernel is this venv's interpreter
    results = ROOT / "results"
    runs = list((results / "probes").glob("*.csv")) + list(results.glob("*/*.csv"))
    if runs:
        assert images(outputs) >= 1
    if (results / "table1.json").is_file():
        assert any("Table I" in m for m in markdown(outputs))
        assert images(outputs) >= 1


def _run_dir(root: Path, seed: int, batches: int = 30) -> Path:
    """A run's CSV logs: k decays to 0 (bootstrap over), then the gap steps 2.0 -> 0.85 m;
    eval every 5 batches; some batches end no episode (training scalars missing)."""
    rng = np.random.default_rng(seed)
    k = np.maximum(400 * 0.8 ** np.arange(batches) - 50, 0)
    gap = np.where(k > 0, 2.0, np.maximum(2.0 - 0.25 * np.cumsum(k == 0), 0.85))
    series = {
        "train/goal_success": rng.uniform(0, 100, batches),
        "train/episode_return": rng.normal(500, 100, batches),
        "curriculum/k_mean": k,
        "curriculum/k_min": k * 0.8,
        "curriculum/gap_mean": gap,
        "curriculum/phase_mean": np.where(k > 0, 0.0, np.where(gap > 0.85, 1.0, 2.0)),
        "eval/success": rng.uniform(0, 100, batches),
    }
    for name, values in series.items():
        path = root / "logs" / "scalars" / f"{name}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        rows = [
            f"{4096 * (i + 1)},{v}\n"
            for i, v in enumerate(values)
            if (not name.startswith("eval/") or i % 5 == 4)
            and (not name.startswith("train/") or i % 7)
        ]
        path.write_text("".join(rows))
    return root


def _table(method: str) -> dict:
    rows = [
        {
            "gap": gap,
            "trials": 10,
            "success": 90.0,
            "robot_collisions": 1,
            "obstacle_collisions": 0,
            "timeouts": 0,
            "ttg_leader_mean": 10.0,
            "ttg_leader_std": 1.0,
            "ttg_follower_mean": 12.0,
            "ttg_follower_std": 1.0,
            "follower_delay_mean": 2.0,
            "min_separation_mean": 0.5,
        }
        for gap in (1.5, 1.0, 0.85)
    ]
    return {
        "method": method,
        "config": {},
        "rows": rows,
        "trials_per_minute": 100.0,
        "machine": "test",
    }


def test_notebook_draws_every_figure_from_a_full_results_folder(tmp_path):
    (tmp_path / "pyproject.toml").write_text("")
    results = tmp_path / "results"
    for c, name in enumerate(("bootstrap_gap", "gap_only", "bootstrap_only", "end_to_end")):
        for seed in range(2):
            run = _run_dir(tmp_path / "runs" / f"{name}{seed}", 10 * c + seed)
            export_run(run, results / "ablations" / name / f"seed{seed}.csv")
    export_run(_run_dir(tmp_path / "runs" / "main", 99), results / "training" / "bootstrap_gap.csv")
    for name in ("table1", "table2"):
        (results / f"{name}.json").write_text(json.dumps([_table("brw"), _table("rr")]))
    behaviours = {"give_way": 40.0, "following": 75.0, "close_call": 5.0}
    freq = {
        "gap": 0.85,
        "trials": 10,
        "rows": {
            m: {"trials": behaviours, "scenarios": behaviours, "success": 90.0}
            for m in ("brw", "rr")
        },
    }
    (results / "behaviours").mkdir()
    (results / "behaviours" / "frequencies.json").write_text(json.dumps(freq))
    robustness = [
        {**_table(m), "variation": v, "overrides": o}
        for v, o in (("nominal", {}), ("road", {"layout": "road"}))
        for m in ("brw", "rr")
    ]
    (results / "robustness.json").write_text(json.dumps(robustness))

    outputs, _ = run_notebook(tmp_path)
    assert images(outputs) == 5  # Fig. 5A, 5B, 3B, behaviours, robustness
    summary, *tables = markdown(outputs)
    assert summary.count("| bootstrap_gap |") == 2 and "`end_to_end`: " in summary
    assert len(tables) == 3 and "*paper: brw*" in tables[0] and "mappo (field)" in tables[1]
    assert "| road | `layout=road` |" in tables[2]
    out = text(outputs)
    assert "results/training/bootstrap_gap.csv" in out
    assert "bootstrap_gap: 2 seed file(s)" in out
    assert "not written yet" not in out and "instead" not in out


@pytest.mark.parametrize("probe", [False, True])
def test_notebook_says_what_is_missing(tmp_path, probe):
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "results").mkdir()
    if probe:  # the older export: no episode return, no phase column
        (tmp_path / "results" / "probes").mkdir()
        (tmp_path / "results" / "probes" / "p.csv").write_text(
            "frames,train/goal_success,curriculum/k_mean,curriculum/k_min,curriculum/gap_mean\n"
            "4096,90,400,400,2\n8192,,380,300,2\n12288,50,0,0,1.8\n"
        )
    outputs, _ = run_notebook(tmp_path / "results")  # the root is found by walking up
    out = text(outputs)
    assert "Fig. 5A: no ablation runs yet" in out
    assert "Ablation summary: no runs" in out
    assert "table1: results/table1.json not written yet" in out
    assert "table2: results/table2.json not written yet" in out
    assert "frequencies.json not written yet" in out
    assert not markdown(outputs)
    if probe:
        assert "plotting training goal-success instead" in out
        assert images(outputs) == 2  # Fig. 5B (goal success in place of return) and 3B
    else:
        assert "Fig. 5B and 3B are not drawn" in out
        assert images(outputs) == 0
