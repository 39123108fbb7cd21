"""The robustness matrix: success per held-out variation, method and gap, as Markdown and
as a heatmap (`experiments/robustness.py` writes both from its JSON)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from giveway.evaluation.tables import cell


def _columns(results: list[dict[str, Any]]) -> list[tuple[str, float]]:
    """(method, gap) in the order they first appear."""
    cols: dict[tuple[str, float], None] = {}
    for r in results:
        for row in r["rows"]:
            cols[(r["method"], float(row["gap"]))] = None
    return list(cols)


def _grid(results: list[dict[str, Any]]) -> tuple[list[str], list[tuple[str, float]], dict]:
    variations = list(dict.fromkeys(r["variation"] for r in results))
    cells = {
        (r["variation"], r["method"], float(row["gap"])): row for r in results for row in r["rows"]
    }
    return variations, _columns(results), cells


def robustness_markdown(results: list[dict[str, Any]]) -> str:
    """One line per variation (with its env overrides), one column per method and gap."""
    variations, cols, cells = _grid(results)
    overrides = {r["variation"]: r["overrides"] for r in results}
    head = "| variation | overrides | " + " | ".join(f"{m} @ {g:g} m" for m, g in cols) + " |"
    lines = [head, "|" + "---|" * (len(cols) + 2)]
    for v in variations:
        over = ", ".join(f"`{k}={val}`" for k, val in overrides[v].items()) or "–"
        row = [cell(cells[(v, m, g)]) if (v, m, g) in cells else "–" for m, g in cols]
        lines.append(f"| {v} | {over} | " + " | ".join(row) + " |")
    means = []
    for m, g in cols:
        vals = [cells[(v, m, g)]["success"] for v in variations if (v, m, g) in cells]
        means.append(f"**{np.mean(vals):.0f}**" if vals else "–")
    lines.append("| **mean** | | " + " | ".join(means) + " |")
    return "\n".join(lines)


def plot_robustness(results: list[dict[str, Any]], path: str | Path) -> Path:
    """`robustness_figure` saved to `path`."""
    path = Path(path)
    robustness_figure(results).savefig(path, dpi=120)
    return path


def robustness_figure(results: list[dict[str, Any]]) -> Figure:
    """Heatmap of success % (rows: variations; columns: method and gap), each cell labelled."""
    variations, cols, cells = _grid(results)
    grid = np.full((len(variations), len(cols)), np.nan)
    for i, v in enumerate(variations):
        for j, (m, g) in enumerate(cols):
            if (v, m, g) in cells:
                grid[i, j] = cells[(v, m, g)]["success"]
    fig = Figure(figsize=(1.1 * len(cols) + 3.0, 0.38 * len(variations) + 1.4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    im = ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(cols)), [f"{m}\n{g:g} m" for m, g in cols], fontsize=8)
    ax.set_yticks(range(len(variations)), variations, fontsize=8)
    ax.set_title("Success % on held-out variations (noise-free sensors)", fontsize=9)
    ax.grid(False)  # a style's axes grid would cross every cell
    fig.colorbar(im, ax=ax, fraction=0.03, pad=0.02)
    fig.tight_layout()
    return fig
