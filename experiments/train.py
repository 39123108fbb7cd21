"""Train the give-way MAPPO policy.

    python experiments/train.py                                  # the paper's bootstrap_gap
    python experiments/train.py curriculum=gap_only seed=1
    python experiments/train.py resume=runs/bootstrap_gap/seed0/checkpoint.pt
    python experiments/train.py -m curriculum=bootstrap_gap,gap_only,bootstrap_only,end_to_end \
        seed=0,1,2 hydra/launcher=local
"""

from __future__ import annotations

import os
import signal
import sys

import hydra
from omegaconf import DictConfig

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from giveway.cli import CONFIG_ERRORS, exit_on_user_error  # noqa: E402
from giveway.training.loop import request_stop, stopped, train  # noqa: E402


def _stop(signum: int, frame: object) -> None:
    """First signal: finish the batch, checkpoint, exit. A second: stop at once (the loop's
    `finally` still writes the checkpoint)."""
    if request_stop():
        raise KeyboardInterrupt(f"signal {signum}")
    print(f"signal {signum}: stopping after this batch (again to stop now)", file=sys.stderr)


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    # SIGTERM (kill, a cluster's pre-emption) and SIGINT stop with a checkpoint; SIGINT is set
    # explicitly because shells start background jobs with it ignored
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    with exit_on_user_error(CONFIG_ERRORS):
        run_dir = train(cfg, command=" ".join(["python", *sys.argv]))
    print(f"run directory: {run_dir}")
    if stopped():
        sys.exit(130)  # stopped by a signal, not finished


if __name__ == "__main__":
    main()
