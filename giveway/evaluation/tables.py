"""Results as the paper prints them (Table I) and the paper's own numbers beside ours."""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Any

# SPEC section 8: the paper's Table I (PyBullet, 100 trials; Hybrid A* in Gazebo, 30 trials)
# as {method: {gap: cell}} plus TTG leader & follower, and Table II (noisy sensors).
PAPER_TABLE1: dict[str, dict[str, str]] = {
    "mappo": {"1.5": "100", "1.0": "100", "0.85": "99 (1 OC)", "ttg": "9.5 & 11.9"},
    "brw": {"1.5": "100", "1.0": "95 (5 OC)", "0.85": "85 (15 OC)", "ttg": "9.6 & 16.6"},
    "rr": {"1.5": "100", "1.0": "96 (4 OC)", "0.85": "84 (16 OC)", "ttg": "9.5 & 16.5"},
    "hybrid_astar": {"1.5": "0 (30 RC)", "1.0": "–", "0.85": "–", "ttg": "–"},
}
PAPER_TABLE2 = {
    "mappo (Gazebo)": {"1.5": "100", "1.0": "93.3", "0.85": "73.3", "ttg": "–"},
    "mappo (field)": {"1.5": "100", "1.0": "70", "0.85": "60", "ttg": "–"},
}


def _gap_key(gap: float) -> str:
    return f"{gap:g}" if gap != int(gap) else f"{gap:.1f}"


def cell(row: dict[str, Any]) -> str:
    """'95 (5 OC)' style: success %, then the failures by kind."""
    text = (
        f"{row['success']:.0f}"
        if row["success"] == int(row["success"])
        else (f"{row['success']:.1f}")
    )
    fails = [
        f"{row[k]} {label}"
        for k, label in (
            ("robot_collisions", "RC"),
            ("obstacle_collisions", "OC"),
            ("timeouts", "TO"),
        )
        if row[k]
    ]
    return f"{text} ({', '.join(fails)})" if fails else text


def _num(x: float | None) -> str:
    return "–" if x is None else f"{x:.1f}"


def per_gap_table(result: dict[str, Any]) -> str:
    """One method, one line per gap, every metric (a row from before the opening clearance
    existed shows it as –)."""
    head = (
        "| gap (m) | trials | success % | RC | OC | timeouts | TTG leader (s) | "
        "TTG follower (s) | follower delay (s) | min separation (m) | opening clearance (cm) |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in result["rows"]:
        sep = "–" if r["min_separation_mean"] is None else f"{r['min_separation_mean']:.2f}"
        room = r.get("opening_clearance_median")
        room = "–" if room is None else f"{100 * room:.1f}"
        lines.append(
            f"| {r['gap']:g} | {r['trials']} | {r['success']:.1f} | {r['robot_collisions']} | "
            f"{r['obstacle_collisions']} | {r['timeouts']} | "
            f"{_num(r['ttg_leader_mean'])} ± {_num(r['ttg_leader_std'])} | "
            f"{_num(r['ttg_follower_mean'])} ± {_num(r['ttg_follower_std'])} | "
            f"{_num(r['follower_delay_mean'])} | {sep} | {room} |"
        )
    return "\n".join(lines)


def table1(
    results: list[dict[str, Any]],
    gaps: tuple[float, ...] = (1.5, 1.0, 0.85),
    paper: dict[str, dict[str, str]] | None = PAPER_TABLE1,
) -> str:
    """Methods x gaps like the paper's Table I (success %, failures), TTG leader & follower
    and the follower's delay at the narrowest gap with a success; with `paper`, the
    paper's cell below ours where it has one."""
    keys = [_gap_key(g) for g in gaps]
    head = (
        "| method | "
        + " | ".join(f"gap {k}" for k in keys)
        + (" | TTG leader & follower (s) | follower delay (s) |")
    )
    lines = [head, "|" + "---|" * (len(gaps) + 3)]
    for res in results:
        by_gap = {_gap_key(r["gap"]): r for r in res["rows"]}
        cells = [cell(by_gap[k]) if k in by_gap else "–" for k in keys]
        # times at the narrowest gap with a successful trial (noted when not the narrowest)
        timed = [k for k in reversed(keys) if k in by_gap and by_gap[k]["ttg_leader_mean"]]
        last = by_gap[timed[0]] if timed else None
        note = f" (at {timed[0]} m)" if timed and timed[0] != keys[-1] else ""
        ttg = (
            f"{_num(last['ttg_leader_mean'])} & {_num(last['ttg_follower_mean'])}{note}"
            if last
            else "–"
        )
        delay = _num(last["follower_delay_mean"]) + note if last else "–"
        lines.append(f"| {res['method']} | " + " | ".join(cells) + f" | {ttg} | {delay} |")
        if paper and res["method"] in paper:
            p = paper[res["method"]]
            lines.append(
                f"| *paper: {res['method']}* | "
                + " | ".join(f"*{p.get(k, '–')}*" for k in keys)
                + f" | *{p['ttg']}* | |"
            )
    return "\n".join(lines)


def measured_lines(results: list[dict[str, Any]]) -> list[str]:
    """One line per command that measured some of `results`, naming its rows' methods."""
    lines = [r.get("measured") or f"Machine: {r.get('machine', '?')}." for r in results]
    out = []
    for line in dict.fromkeys(lines):
        who = dict.fromkeys(r["method"] for r, x in zip(results, lines, strict=True) if x == line)
        out.append(f"{line} Rows: {', '.join(who)}.")
    return out


def machine() -> str:
    """The machine a number was measured on, for results files."""
    import os

    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, " + (
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}"
    )


def write_json(path: str | Path, obj: Any) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, indent=1, allow_nan=False) + "\n")
    return path
