"""Every method on held-out variations of layout, geometry and starts (`conf/robustness.yaml`).

    python experiments/robustness.py                              # mappo, brw, rr; 50 trials
    python experiments/robustness.py methods=[mappo] trials=20 checkpoint=runs/.../checkpoint.pt
    python experiments/robustness.py only=[nominal,mine] '+variations.mine={gap_offset:0.4}'

Each variation is a set of `env.*` overrides on the nominal task (noise-free sensors), run
through the same evaluation as Tables I and II. Writes `<out>.json` (a list of evaluate.py's
result objects, without the per-trial lists, each with its `variation` and `overrides`),
`<out>.md` (the matrix and the command) and `<out>.png` (a heatmap).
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
from giveway.analysis.robustness import plot_robustness, robustness_markdown  # noqa: E402
from giveway.cli import run_or_exit  # noqa: E402
from giveway.config import (  # noqa: E402
    EnvConfig,
    EvaluationConfig,
    RewardConfig,
    structured,
)
from giveway.evaluation.harness import measure  # noqa: E402
from giveway.evaluation.tables import machine, measured_lines, write_json  # noqa: E402
from giveway.policies.registry import METHODS  # noqa: E402


@hydra.main(version_base="1.3", config_path="../conf", config_name="robustness")
def main(cfg: DictConfig) -> None:
    run_or_exit(run, cfg)


def variation_envs(base: DictConfig, variations: DictConfig) -> dict[str, EnvConfig]:
    """Each variation's EnvConfig: the base env with its overrides (checked, by field name)."""
    out = {}
    for name, over in variations.items():
        merged = OmegaConf.merge(OmegaConf.to_container(base), over or {})  # checked below
        out[str(name)] = structured(EnvConfig, merged, f"variations.{name}")
    return out


def run(cfg: DictConfig) -> None:
    unknown = [m for m in cfg.methods if m not in METHODS]
    if unknown or not cfg.methods:
        raise ValueError(f"methods: unknown {unknown}; known: {list(METHODS)}")
    if not cfg.variations:
        raise ValueError("variations is empty")
    if "mappo" in cfg.methods and not (cfg.checkpoint and Path(cfg.checkpoint).is_file()):
        raise ValueError(f"checkpoint: no policy file at {cfg.checkpoint} for mappo")
    missing = [v for v in cfg.only if v not in cfg.variations]
    if missing:
        raise ValueError(f"only: unknown variations {missing}; known: {list(cfg.variations)}")
    chosen = {v: cfg.variations[v] for v in (cfg.only or cfg.variations)}
    envs = variation_envs(cfg.env, chosen)  # every variation checked before any runs
    reward = structured(RewardConfig, cfg.reward, "reward")
    ev = EvaluationConfig(
        gaps=list(cfg.gaps),
        trials=cfg.trials,
        seed=cfg.seed,
        num_envs=cfg.num_envs,
        progress=cfg.progress,
    )
    header = (
        f"Machine: {machine()}. Command: `python experiments/robustness.py "
        f"{' '.join(sys.argv[1:])}`; {cfg.trials} trials a gap, seed {cfg.seed}; "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}."
    )
    results = []
    for name, env in envs.items():
        for method in cfg.methods:
            obj = measure(method, env, ev, reward, checkpoint=cfg.checkpoint, measured=header)
            over = cfg.variations[name]
            obj |= {"variation": name, "overrides": OmegaConf.to_container(over) if over else {}}
            results.append(obj)
            print(
                f"{name} {method}: "
                + ", ".join(f"{r['gap']:g} m {r['success']:.0f} %" for r in obj["rows"]),
                flush=True,
            )
    out = Path(cfg.out)
    if out.suffix in (".json", ".md", ".png"):  # out=results/robustness.json: the same stem
        out = out.with_suffix("")
    out.parent.mkdir(parents=True, exist_ok=True)

    def beside(ext: str) -> Path:  # not with_suffix: out=rob_gap1.5 must not lose its ".5"
        return out.with_name(out.name + ext)

    if cfg.merge and beside(".json").exists():  # keep the other methods' rows
        fresh = {(r["variation"], r["method"]) for r in results}
        kept = [
            r
            for r in json.loads(beside(".json").read_text())
            if (r["variation"], r["method"]) not in fresh
        ]
        # variations in the config's order (ones it no longer has: last, as they were), then
        # methods in the registry's order
        order = {v: i for i, v in enumerate(cfg.variations)}
        methods = {m: i for i, m in enumerate(METHODS)}
        merged = [*kept, *results]
        results = sorted(
            merged,
            key=lambda r: (
                order.get(r["variation"], len(order)),
                methods.get(r["method"], len(methods)),
                merged.index(r),
            ),
        )
    write_json(beside(".json"), results)
    md = [
        "# Robustness: held-out variations of layout, geometry and starts\n",
        *(f"{line}\n" for line in measured_lines(results)),
        "Success % (failures: RC robot-robot collisions, OC obstacle contacts, TO timeouts).\n",
        robustness_markdown(results),
        f"\n![heatmap]({beside('.png').name})\n",
    ]
    beside(".md").write_text("\n".join(md) + "\n")
    plot_robustness(results, beside(".png"))
    print(f"results: {out}.json, {out}.md, {out}.png")


if __name__ == "__main__":
    main()
