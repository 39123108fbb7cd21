"""Session 44: the default run (GAE lambda 0.98) from scratch on seeds 0, 1 (session 43) and 2
(session 44): the periodic evaluation at 0.85 m against each run's own minutes, with the
time-to-train target (95 % by 60 minutes) drawn in.

python results/probes/s44_cands/plot_seeds.py  (reads the committed CSVs in results/probes/,
writes s44_seeds.png beside this file)
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from giveway.analysis.ablations import summarise  # noqa: E402
from giveway.analysis.runs import read_csv  # noqa: E402

HERE = Path(__file__).resolve().parent
RUNS = {
    "seed 0": "s43_lmbda98_s0.csv",
    "seed 1": "s43_lmbda98_s1.csv",
    "seed 2": "s44_lmbda98_s2.csv",
}


def main() -> None:
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for seed, (label, name) in enumerate(RUNS.items()):  # seeds 0, 1, 2
        t = read_csv(HERE.parent / name)  # committed: a missing one is an error
        ok = np.isfinite(t["eval/success"])
        ax.plot(t["time/minutes"][ok], t["eval/success"][ok], color=f"C{seed}", lw=1.0, label=label)
        arrival = summarise(t, "bootstrap_gap", seed).gap_at_target  # the slowest slot
        if arrival is not None:
            ax.axvline(arrival.minutes, color=f"C{seed}", lw=0.6, ls="--")
    ax.fill_between([0, 60], 95, 100, color="0.85", zorder=0, label="target: ≥ 95 % by 60 min")
    ax.set(xlabel="minutes (2-core AMD EPYC)", ylabel="periodic evaluation at 0.85 m (%)")
    ax.set(xlim=(0, 63), ylim=(0, 100), title="default run, λ 0.98 (dashed: 0.85 m reached)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(HERE / "s44_seeds.png", dpi=110)


if __name__ == "__main__":
    main()
