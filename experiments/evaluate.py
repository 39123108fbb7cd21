"""Evaluate one method over gaps: the paper's Table I (SPEC section 8) for that method.

python experiments/evaluate.py policy=brw eval.trials=100 eval.out=results/brw.json
python experiments/evaluate.py policy=mappo policy.checkpoint=runs/.../checkpoint.pt
python experiments/evaluate.py policy=rr env/noise=noisy           # Table II analogue
python experiments/evaluate.py policy=prior env=road env.heading_noise=0.3
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.cli import exit_on_user_error  # noqa: E402
from giveway.config import EvaluateConfig, structured  # noqa: E402
from giveway.evaluation.harness import evaluate, result_json  # noqa: E402
from giveway.evaluation.tables import per_gap_table, table1, write_json  # noqa: E402


@hydra.main(version_base="1.3", config_path="../conf", config_name="evaluate")
def main(cfg: DictConfig) -> None:
    with exit_on_user_error():
        c = structured(EvaluateConfig, cfg, "config")
        given = {o.split("=")[0].lstrip("+~") for o in HydraConfig.get().overrides.task}
        if c.policy.eval_trials is not None and "eval.trials" not in given:
            c.eval.trials = c.policy.eval_trials
        if c.policy.eval_gaps is not None and "eval.gaps" not in given:
            c.eval.gaps = list(c.policy.eval_gaps)
        if c.policy.eval_trials is not None or c.policy.eval_gaps is not None:
            print(f"{c.policy.name}: {c.eval.trials} trials at {c.eval.gaps} m", file=sys.stderr)
        if c.eval.out:  # fail now, not after every trial has run
            Path(c.eval.out).parent.mkdir(parents=True, exist_ok=True)
        result = evaluate(c.policy, c.env, c.eval, c.reward)
    print(per_gap_table(result))
    print()
    print(table1([result], gaps=tuple(c.eval.gaps)))
    print(f"\n{result['trials_per_minute']:.0f} trials/minute")
    if c.eval.out:
        config = OmegaConf.to_container(OmegaConf.structured(c))
        path = write_json(c.eval.out, result_json(result, config))
        print(f"results: {path}")


if __name__ == "__main__":
    main()
