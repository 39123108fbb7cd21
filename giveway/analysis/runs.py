"""A training run's scalar logs as one table, and the trimmed CSV of it that gets committed.

`giveway.training.loop` logs through TorchRL's CSVLogger: one headerless `frames,value` file
per scalar under `<run_dir>/logs/scalars/<group>/<name>.csv`, written while training runs and
appended to when a run resumes. Those files are too many and too large to commit, and the
notebook must not depend on a run directory, so `export_run` writes one small CSV with a
header (the same format as the hand-made files in `results/probes/`), and `read_csv` reads
either back. numpy and the csv module only: pandas is not a dependency.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from giveway.curricula.episodes import SPLIT_METRICS

# What the figures and the probes' READMEs use; every one is logged by the training loop
# (train/* by `_batch_metrics` and `_update`, curriculum/* by `Curriculum.log`, eval/* every
# `eval.every_batches` batches, time/* per batch).
COLUMNS: tuple[str, ...] = (
    "frames",
    "train/goal_success",
    "train/success",
    "train/robot_collision",
    "train/obstacle_contact",
    "train/timeout",
    "train/stuck",
    "train/episode_return",
    "curriculum/k_mean",
    "curriculum/k_min",
    "curriculum/gap_mean",
    "curriculum/phase_mean",
    "eval/success",
    "time/minutes",
    "time/fps",
    "time/eval_s",
    "train/entropy",
    "train/kl_approx",
)
# Logged only by runs that ask for them (`eval.noisy`, `eval.live`): exported when present, so
# a noise step's CSV keeps the evaluation it was run for and other CSVs gain no empty columns
# (short name in `evaluations` rows: column)
OPTIONAL_EVALS: dict[str, str] = {
    "eval_noisy": "eval_noisy/success",
    "eval_live": "eval_live/success",
}
# Logged only by runs with the option on (`algo.aux_gap_coeff`): exported when present
OPTIONAL_TRAIN: tuple[str, ...] = ("train/aux_gap_lat_cm", "train/aux_gap_mse")
DIGITS = 5  # significant digits in exported files: plenty for curves, keeps files small


def _scalars_dir(run_dir: Path) -> Path:
    """Accept the run directory itself, or its `logs/` or `logs/scalars/` below it."""
    for d in (run_dir / "logs" / "scalars", run_dir / "scalars", run_dir):
        if d.is_dir() and any(d.rglob("*.csv")):
            return d
    raise FileNotFoundError(
        f"no scalar logs under {run_dir} (expected logs/scalars/<group>/<name>.csv from "
        "the csv logger; a wandb run keeps its scalars in wandb)"
    )


def _read_scalar(path: Path) -> dict[int, float]:
    """frames -> value; a repeated frames value (a resumed run appends) keeps the last row.
    Malformed rows are skipped: the file may be read while its last line is being written."""
    out: dict[int, float] = {}
    with path.open(newline="") as f:
        for row in csv.reader(f):
            if len(row) != 2:
                continue
            try:
                out[int(float(row[0]))] = float(row[1])
            except ValueError:
                continue
    return out


RunDirs = str | Path | Sequence[str | Path]


def load_run(run_dir: RunDirs) -> dict[str, np.ndarray]:
    """Every scalar of a run on one frames axis: "frames" (int64, ascending, unique) plus
    one float column per "group/name", NaN where that scalar was not logged at that step.

    A sequence of run dirs is one run continued in new dirs (each resumed from the previous
    one's checkpoint), oldest first: each dir's rows from the next dir's first frame on are
    dropped (logged after the checkpoint the next dir resumed from, so not in its lineage).
    An element may be an exported CSV (`export_run`) instead of a dir: the earlier part of
    a chain whose dirs are gone, e.g. a committed run continued on another machine."""
    dirs = [run_dir] if isinstance(run_dir, str | Path) else list(run_dir)
    per_dir = []
    for one in dirs:
        if Path(one).suffix == ".csv" and Path(one).is_file():  # an exported run
            per_dir.append(_exported(Path(one)))
            continue
        root = _scalars_dir(Path(one))
        per_dir.append(
            {
                path.relative_to(root).with_suffix("").as_posix(): _read_scalar(path)
                for path in sorted(root.rglob("*.csv"))
            }
        )
    series: dict[str, dict[int, float]] = {}
    for i, logged in enumerate(per_dir):
        later = [f for s in per_dir[i + 1 :] for col in s.values() for f in col]
        cut = min(later) if later else None
        for name, values in logged.items():
            if name == "frames":  # the loop logs the step as a scalar too; it is the index
                continue
            kept = values if cut is None else {f: v for f, v in values.items() if f < cut}
            series.setdefault(name, {}).update(kept)
    frames = np.array(sorted({f for s in series.values() for f in s}), dtype=np.int64)
    index = {f: i for i, f in enumerate(frames.tolist())}
    table: dict[str, np.ndarray] = {"frames": frames}
    for name, values in series.items():
        col = np.full(len(frames), np.nan)
        for f, v in values.items():
            col[index[f]] = v
        table[name] = col
    return table


def _exported(path: Path) -> dict[str, dict[int, float]]:
    """An exported CSV as load_run's per-dir series (its empty cells were not logged)."""
    table = read_csv(path)
    frames = table["frames"].tolist()
    return {
        name: {f: float(v) for f, v in zip(frames, col.tolist(), strict=True) if math.isfinite(v)}
        for name, col in table.items()
        if name != "frames"
    }


def _fmt(value: float) -> str:
    return "" if not math.isfinite(value) else f"{value:.{DIGITS}g}"


def split_columns(table: Mapping[str, Any]) -> list[str]:
    """The per-kind columns (a `SPLIT_METRICS` name + "_nominal", "_road", ...) a run logged,
    sorted by name then kind; empty for a run of one kind of episode."""
    return [
        name
        for base in SPLIT_METRICS
        for name in sorted(table)
        if name.startswith(base + "_") and "_" not in name[len(base) + 1 :]
    ]


def export_run(
    run_dir: RunDirs, out_csv: str | Path, columns: Sequence[str] = COLUMNS, splits: bool = True
) -> Path:
    """Write `columns` of `load_run(run_dir)` (one dir or a chain) as one CSV with a header,
    followed by the OPTIONAL_EVALS and OPTIONAL_TRAIN columns the run logged and (`splits`)
    its per-kind columns (`split_columns`); a column the run did not log stays empty, values
    keep DIGITS significant digits (frames exact). Rows where none of the chosen columns was
    logged are dropped."""
    table = load_run(run_dir)
    columns = list(columns)
    columns += [c for c in OPTIONAL_EVALS.values() if c in table and c not in columns]
    columns += [c for c in OPTIONAL_TRAIN if c in table and c not in columns]
    if splits:
        columns += [c for c in split_columns(table) if c not in columns]
    if "frames" not in columns:
        columns.insert(0, "frames")
    n = len(table["frames"])
    data = {c: table.get(c, np.full(n, np.nan)) for c in columns if c != "frames"}
    out = Path(out_csv)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns)
        for i, frames in enumerate(table["frames"].tolist()):
            if data and all(not np.isfinite(col[i]) for col in data.values()):
                continue
            w.writerow(str(frames) if c == "frames" else _fmt(data[c][i]) for c in columns)
    return out


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """An exported (or probe) CSV as columns: float arrays, NaN for empty cells, "frames" as
    int64. Both formats share the header + one-row-per-batch layout and differ only in which
    columns they have, so callers check for a column rather than for a format."""
    with Path(path).open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file (expected a header row)")
    header, body = rows[0], [r for r in rows[1:] if r]
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        cells = [r[j] if j < len(r) else "" for r in body]
        col = np.array([float(c) if c.strip() else np.nan for c in cells], dtype=float)
        cols[name] = col.astype(np.int64) if name == "frames" else col
    return cols


# The per-stretch table the probes' READMEs show: shares of training episodes (batch means),
# the curriculum where the stretch ends, and the periodic evaluation inside it.
_SHARES = (
    "train/goal_success",
    "train/robot_collision",
    "train/obstacle_contact",
    "train/timeout",
    "train/stuck",
)


def _logged(table: dict[str, np.ndarray], key: str, inside: np.ndarray) -> np.ndarray:
    col = table.get(key, np.full(len(table["frames"]), np.nan))[inside]
    return col[np.isfinite(col)]


def _stat(values: np.ndarray, how: Callable[[np.ndarray], Any]) -> float:
    return float(how(values)) if values.size else math.nan


def stretches(table: dict[str, np.ndarray], every: int) -> list[dict[str, float]]:
    """`load_run`'s table cut into stretches of `every` env-steps: per stretch its last
    logged env-step ("upto"), the gap, k and minutes at its last logged batch, the mean of
    each training share (the per-kind ones too, `split_columns`), and the mean and best
    periodic evaluation (NaN where none fell inside)."""
    if every <= 0:
        raise ValueError(f"every must be a positive number of env-steps, not {every}")
    frames = table["frames"]
    shares = [*_SHARES, *split_columns(table)]
    rows = []
    for start in range(0, int(frames.max(initial=0)), every):
        inside = (frames > start) & (frames <= start + every)
        if not inside.any():
            continue
        ev = _logged(table, "eval/success", inside)
        rows.append(
            {
                "from": float(start),
                "upto": float(frames[inside][-1]),
                "gap": _stat(_logged(table, "curriculum/gap_mean", inside), lambda v: v[-1]),
                "k": _stat(_logged(table, "curriculum/k_mean", inside), lambda v: v[-1]),
                "minutes": _stat(_logged(table, "time/minutes", inside), lambda v: v[-1]),
                **{key: _stat(_logged(table, key, inside), np.mean) for key in shares},
                "eval_mean": _stat(ev, np.mean),
                "eval_best": _stat(ev, np.max),
            }
        )
    return rows


def evaluations(table: dict[str, np.ndarray], since: int = 0) -> list[dict[str, float]]:
    """One row per periodic evaluation after env-step `since`: its env-step, minutes and
    success (and, where logged, the noisy and live evaluations' as "eval_noisy", "eval_live"),
    and the mean of each training share (per kind too) over the batches since the
    evaluation before it: what the policy did in training while the evaluation moved."""
    frames = table["frames"]
    ev = table.get("eval/success", np.full(len(frames), np.nan))
    extra = {name: table[c] for name, c in OPTIONAL_EVALS.items() if c in table}
    shares = [*_SHARES, *split_columns(table)]
    rows, prev = [], -1
    for i in np.flatnonzero(np.isfinite(ev)):
        inside = (frames > prev) & (frames <= frames[i])
        prev = int(frames[i])
        if frames[i] <= since:
            continue
        rows.append(
            {
                "frames": float(frames[i]),
                "minutes": _stat(_logged(table, "time/minutes", inside), lambda v: v[-1]),
                "eval": float(ev[i]),
                **{name: float(col[i]) for name, col in extra.items()},
                **{key: _stat(_logged(table, key, inside), np.mean) for key in shares},
            }
        )
    return rows


def _num(v: float, digits: int) -> str:
    return "–" if not math.isfinite(v) else f"{v:.{digits}f}"


def _kinds(rows: Sequence[dict[str, float]]) -> list[str]:
    """The kinds of episode ("nominal", "road", ...) whose shares `rows` hold."""
    cols = split_columns(rows[0]) if rows else []
    return list(dict.fromkeys(c.rsplit("_", 1)[1] for c in cols))


def _by_kind(row: dict[str, float], kinds: Sequence[str]) -> str:
    """ "goal / clean / RC" for each kind, e.g. "nominal 90 / 40 / 2; road 10 / 5 / 80"."""
    return "; ".join(
        f"{kind} " + " / ".join(_num(row.get(f"{b}_{kind}", math.nan), 0) for b in SPLIT_METRICS)
        for kind in kinds
    )


def _markdown(
    columns: Sequence[str],
    rows: Sequence[dict[str, float]],
    cells: Callable[[dict[str, float]], list[str]],
) -> str:
    """A Markdown table of `rows`, one `cells(row)` each; rows of a run that mixed kinds of
    episode get a last column with goal / clean success / RC per kind."""
    kinds = _kinds(rows)
    names = [*columns, *(["goal / clean / RC by kind (%)"] if kinds else [])]
    out = ["| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
    for r in rows:
        out.append("| " + " | ".join([*cells(r), *([_by_kind(r, kinds)] if kinds else [])]) + " |")
    return "\n".join(out) + "\n"


def _shares(row: dict[str, float]) -> str:
    return " / ".join(_num(row[k], 0) for k in _SHARES)


def stretches_markdown(rows: Sequence[dict[str, float]]) -> str:
    """`stretches` as the Markdown table of the probes' READMEs."""

    def cells(r: dict[str, float]) -> list[str]:
        ev = (
            "–"
            if not math.isfinite(r["eval_mean"])
            else f"{r['eval_mean']:.0f}, {r['eval_best']:.0f}"
        )
        return [
            f"{r['from'] / 1e6:.1f}–{r['upto'] / 1e6:.1f} M",
            _num(r["gap"], 2),
            _num(r["k"], 0),
            _num(r["minutes"], 1),
            _shares(r),
            ev,
        ]

    columns = ("env-steps", "gap", "k", "minutes", "goal / RC / OC / TO / stuck (%)")
    return _markdown([*columns, "eval (mean, best)"], rows, cells)


def evaluations_markdown(rows: Sequence[dict[str, float]]) -> str:
    """`evaluations` as a Markdown table."""

    extra = [name for name in OPTIONAL_EVALS if rows and name in rows[0]]

    def cells(r: dict[str, float]) -> list[str]:
        evals = [f"{r['eval']:.1f}", *(_num(r[name], 1) for name in extra)]
        return [f"{r['frames'] / 1e6:.2f} M", _num(r["minutes"], 1), *evals, _shares(r)]

    columns = ("env-steps", "minutes", "eval (%)", *(f"{n.replace('_', ' ')} (%)" for n in extra))
    return _markdown([*columns, "training since: goal / RC / OC / TO / stuck (%)"], rows, cells)
