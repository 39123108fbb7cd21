"""The paper's Fig. 6 scenarios with any method: plots, GIFs, detected behaviours, and how
often each behaviour appears per method.

    python experiments/behaviours.py policy=mappo policy.checkpoint=PATH scenario=A
    python experiments/behaviours.py policy=brw scenario=all   # + results/behaviours/index_brw.md
    python experiments/behaviours.py stats.enabled=true stats.policies=[mappo,brw,rr]
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.analysis.behaviours import BEHAVIOURS, detect, frequencies  # noqa: E402
from giveway.analysis.plots import animate_episode, plot_episode, plot_gallery_index  # noqa: E402
from giveway.cli import exit_on_user_error  # noqa: E402
from giveway.config import (  # noqa: E402
    BehavioursConfig,
    EvaluationConfig,
    PolicyConfig,
    ScenarioConfig,
    replace,
    structured,
)
from giveway.evaluation.harness import evaluate  # noqa: E402
from giveway.evaluation.scenarios import run_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("A", "B", "C", "D")


def load_scenario(name: str) -> ScenarioConfig:
    path = ROOT / "conf" / "scenario" / f"{name}.yaml"
    return structured(ScenarioConfig, OmegaConf.load(path), "scenario")


def scenarios(cfg: BehavioursConfig) -> list[ScenarioConfig]:
    return [load_scenario(n) for n in SCENARIOS] if cfg.scenario.name == "all" else [cfg.scenario]


def one(cfg: BehavioursConfig, policy: PolicyConfig, sc: ScenarioConfig, out: Path) -> dict:
    (trial,), scene = run_scenario(policy, cfg.env, sc, seed=cfg.seed)
    found = detect(trial.trajectory, gap_offset=cfg.env.gap_offset)
    stem = f"{policy.name}_{sc.name}"
    who = policy.name
    if policy.name == "mappo" and policy.checkpoint:  # which actor: a shipped one or a probe
        who += f" ({Path(policy.checkpoint).stem})"
    title = f"{who}, scenario {sc.name}: {sc.description}"
    plot_episode(trial.trajectory, scene, found, title=title, path=out / f"{stem}.png")
    if cfg.gif:
        animate_episode(trial.trajectory, scene, out / f"{stem}.gif", behaviours=found)
    outcome = (
        "success"
        if trial.success
        else (
            "robot-robot collision"
            if trial.robot_collision
            else "obstacle contact"
            if trial.obstacle_contact
            else "timeout"
            if trial.timeout
            else "failed"
        )
    )
    names = sorted({b.name for b in found})
    print(
        f"scenario {sc.name} ({sc.description}), {policy.name}: {outcome}; behaviours: "
        + (
            ", ".join(f"{b.name} (robot {b.robot}, {b.start:.1f}-{b.end:.1f} s)" for b in found)
            or "none"
        )
    )
    return {
        "scenario": sc.name,
        "title": title,
        "stem": stem,
        "outcome": outcome,
        "behaviours": names,
        "expected": list(sc.expect),
        "trajectory": trial.trajectory,
    }


def stats(cfg: BehavioursConfig, out: Path) -> None:
    """% of trajectories showing each behaviour, per method: evaluation trials at one gap,
    and the four scenarios."""
    rows = {}
    for name in cfg.stats.policies:
        policy = (
            replace(cfg.policy, name=name)
            if name == cfg.policy.name
            else PolicyConfig(
                name=name, checkpoint=cfg.policy.checkpoint if name == "mappo" else None
            )
        )
        ev = EvaluationConfig(
            gaps=[cfg.stats.gap], trials=cfg.stats.trials, seed=cfg.seed, progress=False
        )
        res = evaluate(policy, cfg.env, ev, cfg.reward, record=True)
        trajs = [t.trajectory for t in res["trials"][float(cfg.stats.gap)]]
        sc_trajs = [one(cfg, policy, load_scenario(s), out)["trajectory"] for s in SCENARIOS]
        rows[name] = {
            "trials": frequencies(trajs, [cfg.env.gap_offset] * len(trajs)),
            "scenarios": frequencies(sc_trajs, [cfg.env.gap_offset] * len(sc_trajs)),
            "success": res["rows"][0]["success"],
        }
    (out / "frequencies.json").write_text(
        json.dumps({"gap": cfg.stats.gap, "trials": cfg.stats.trials, "rows": rows}, indent=1)
        + "\n"
    )
    head = (
        "| behaviour | "
        + " | ".join(
            f"{n}: {cfg.stats.trials} trials at {cfg.stats.gap} m | {n}: scenarios A–D"
            for n in rows
        )
        + " |"
    )
    lines = [head, "|" + "---|" * (1 + 2 * len(rows))]
    for b in BEHAVIOURS:
        lines.append(
            f"| {b} | "
            + " | ".join(
                f"{r['trials'][b]:.0f} % | {r['scenarios'][b]:.0f} %" for r in rows.values()
            )
            + " |"
        )
    lines.append(
        "| *success %* | " + " | ".join(f"*{r['success']:.0f}* | " for r in rows.values()) + " |"
    )
    (out / "frequencies.md").write_text(
        "# Behaviour frequencies (% of trajectories showing each)\n\n" + "\n".join(lines) + "\n"
    )
    print("\n".join(lines))


@hydra.main(version_base="1.3", config_path="../conf", config_name="behaviours")
def main(dcfg: DictConfig) -> None:
    with exit_on_user_error():
        cfg = structured(BehavioursConfig, dcfg, "config")
        out = Path(cfg.out_dir)
        out.mkdir(parents=True, exist_ok=True)
        if cfg.stats.enabled:
            stats(cfg, out)
            return
        done = [one(cfg, cfg.policy, sc, out) for sc in scenarios(cfg)]
    if cfg.scenario.name == "all":
        summary = [
            {k: v for k, v in d.items() if k != "trajectory"} | {"gif": cfg.gif} for d in done
        ]
        (out / f"summary_{cfg.policy.name}.json").write_text(json.dumps(summary, indent=1))
        print(f"gallery: {gallery(out)}")


def gallery(out: Path) -> Path:
    """index.md over every method's scenario summary in `out` (scenario by scenario)."""
    done = []
    for f in sorted(out.glob("summary_*.json")):
        done += json.loads(f.read_text())
    done.sort(key=lambda d: (d["scenario"], d["stem"]))
    entries = [
        (
            d["title"] + f" — {d['outcome']}",
            f"{d['stem']}.png",
            f"{d['stem']}.gif" if d["gif"] else None,
            "detected: "
            + (", ".join(d["behaviours"]) or "none")
            + "; the paper saw: "
            + (", ".join(d["expected"]) or "–"),
        )
        for d in done
    ]
    intro = (
        "The scenarios of SPEC section 9 (`conf/scenario/`), run with "
        "`python experiments/behaviours.py policy=<name> scenario=all`; behaviours are "
        "detected by the rules of `giveway/analysis/behaviours.py`, not by eye."
    )
    if (out / "frequencies.md").exists():
        intro += " How often each behaviour appears per method: [frequencies.md](frequencies.md)."
    return plot_gallery_index(entries, out / "index.md", intro=intro)


if __name__ == "__main__":
    main()
