"""Every baseline (and the learned policy) through the one evaluation: Tables I and II.

    python experiments/benchmark.py                       # all methods, nominal and noisy
    python experiments/benchmark.py methods=[brw,rr] noisy=false trials=20
    python experiments/benchmark.py checkpoint=runs/bootstrap_gap/seed0/checkpoint.pt
    python experiments/benchmark.py methods=[brw,rr,mappo] merge=true  # update those rows only

Writes `results/table1.json` (nominal sensors), `results/table2.json` (the `noisy` profile),
each a JSON list of per-method objects with evaluate.py's schema, and `results/tables.md`:
the Markdown tables beside the paper's numbers, with each method's throughput
(trials/minute) and the machine.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.cli import run_or_exit  # noqa: E402
from giveway.config import (  # noqa: E402
    EnvConfig,
    EvaluationConfig,
    NoiseConfig,
    RewardConfig,
    replace,
    structured,
)
from giveway.evaluation.harness import measure  # noqa: E402
from giveway.evaluation.tables import (  # noqa: E402
    PAPER_TABLE1,
    PAPER_TABLE2,
    machine,
    measured_lines,
    per_gap_table,
    table1,
    write_json,
)
from giveway.policies.registry import METHODS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def profiles(env: EnvConfig, noisy: bool) -> dict[str, EnvConfig]:
    out = {"table1": env}
    if noisy:
        preset = OmegaConf.load(ROOT / "conf" / "env" / "noise" / "noisy.yaml")
        out["table2"] = replace(env, noise=structured(NoiseConfig, preset, "env.noise"))
    return out


@hydra.main(version_base="1.3", config_path="../conf", config_name="benchmark")
def main(cfg: DictConfig) -> None:
    run_or_exit(run, cfg)


def run(cfg: DictConfig) -> None:
    unknown = [m for m in cfg.methods if m not in METHODS]
    if unknown or not cfg.methods:
        print(f"error: methods: unknown {unknown}; known: {list(METHODS)}", file=sys.stderr)
        sys.exit(2)
    env = structured(EnvConfig, cfg.env, "env")
    reward = structured(RewardConfig, cfg.reward, "reward")
    out_dir = Path(cfg.out_dir)
    if cfg.summary_only:  # redraw tables.md from the JSON files already in out_dir
        write_summary(out_dir, tuple(cfg.gaps))
        return
    header = (
        f"Machine: {machine()}. Command: `python experiments/benchmark.py "
        f"{' '.join(sys.argv[1:])}`; seed {cfg.seed}; "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}."
    )
    for table, env_cfg in profiles(env, cfg.noisy).items():
        results = []
        for name in cfg.methods:
            ev = EvaluationConfig(
                gaps=list(cfg.gaps),
                trials=cfg.trials,
                seed=cfg.seed,
                num_envs=cfg.num_envs,
                progress=cfg.progress,
            )
            if name == "hybrid_astar":
                ev = replace(ev, trials=cfg.hybrid_astar.trials, gaps=list(cfg.hybrid_astar.gaps))
            if name == "mappo" and not (cfg.checkpoint and Path(cfg.checkpoint).is_file()):
                print(f"note: skipping mappo, no checkpoint at {cfg.checkpoint}", file=sys.stderr)
                continue
            obj = measure(name, env_cfg, ev, reward, checkpoint=cfg.checkpoint, measured=header)
            results.append(obj)
            print(f"{table} {name}: {obj['trials_per_minute']:.0f} trials/minute", flush=True)
        path = out_dir / f"{table}.json"
        if cfg.merge and path.exists():  # keep the other methods' measured rows
            fresh = {r["method"] for r in results}
            kept = [r for r in json.loads(path.read_text()) if r["method"] not in fresh]
            results = sorted([*kept, *results], key=lambda r: _order(r["method"]))
        write_json(path, results)
    write_summary(out_dir, tuple(cfg.gaps))
    print(f"results: {out_dir}/table1.json, table2.json, tables.md")


def _order(method: str) -> int:
    return list(METHODS).index(method) if method in METHODS else len(METHODS)


def write_summary(out_dir: Path, gaps: tuple[float, ...]) -> Path:
    """tables.md from table1.json / table2.json: ours beside the paper's, throughput, and
    every metric per gap."""
    md = ["# Tables I and II, measured\n"]
    for table in ("table1", "table2"):
        path = out_dir / f"{table}.json"
        if not path.exists():
            continue
        results = json.loads(path.read_text())
        if table == "table1" and results:  # one line per run that measured these rows
            md += [f"{line}\n" for line in measured_lines(results)]
        title = (
            "Table I (nominal sensors)"
            if table == "table1"
            else ("Table II analogue (`env/noise=noisy`)")
        )
        md.append(f"## {title}\n")
        md.append(table1(results, gaps, paper=PAPER_TABLE1 if table == "table1" else None))
        if table == "table2":
            md.append(
                "\nThe paper's noisy results (MAPPO only, 0 RC in all): "
                + "; ".join(
                    f"{k}: " + " / ".join(v[g] for g in ("1.5", "1.0", "0.85")) + " %"
                    for k, v in PAPER_TABLE2.items()
                )
            )
        md.append("\n| method | trials/minute |\n|---|---|")
        md += [f"| {r['method']} | {r['trials_per_minute']:.0f} |" for r in results]
        md.append("\nPer gap, every metric:\n")
        for r in results:
            md.append(f"**{r['method']}**\n\n{per_gap_table(r)}\n")
    out = out_dir / "tables.md"
    out.write_text("\n".join(md) + "\n")
    return out


if __name__ == "__main__":
    main()
