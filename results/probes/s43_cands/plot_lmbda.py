"""Session 43: the default run from scratch with GAE lambda 0.98 beside lambda 0.95 (the
default of the time), seeds 0 and 1: the periodic evaluation at 0.85 m by env-steps and by
minutes of each run's own machine (session 41's was slower), and the training episodes'
obstacle contacts by env-steps.

python results/probes/s43_cands/plot_lmbda.py  (reads the committed CSVs in results/probes/,
writes s43_lmbda.png beside this file)
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from giveway.analysis.runs import read_csv  # noqa: E402

HERE = Path(__file__).resolve().parent
RUNS = {  # label: (CSV, line style); the same command but for lambda and the seed
    "seed 0, λ 0.95 (session 42)": ("s42_default_s0.csv", ("C0", "--")),
    "seed 0, λ 0.98": ("s43_lmbda98_s0.csv", ("C0", "-")),
    "seed 1, λ 0.95 (session 41)": ("s41_default_s1.csv", ("C1", "--")),
    "seed 1, λ 0.98": ("s43_lmbda98_s1.csv", ("C1", "-")),
}


def main() -> None:
    fig, (ax_f, ax_e, ax_c) = plt.subplots(1, 3, figsize=(15, 4.2))
    for label, (name, (color, ls)) in RUNS.items():
        t = read_csv(HERE.parent / name)  # committed: a missing one is an error
        ok = np.isfinite(t["eval/success"])
        style = {"color": color, "ls": ls, "lw": 1.0, "label": label}
        ax_f.plot(t["frames"][ok] / 1e6, t["eval/success"][ok], **style)
        ax_e.plot(t["time/minutes"][ok], t["eval/success"][ok], **style)
        oc = np.isfinite(t["train/obstacle_contact"])
        w = 10  # batches: a running mean, the per-batch share is noisy
        smooth = np.convolve(t["train/obstacle_contact"][oc], np.ones(w) / w, mode="valid")
        ax_c.plot(t["frames"][oc][w - 1 :] / 1e6, smooth, **style)
        at = t["curriculum/gap_mean"] <= 0.85 + 1e-6
        if at.any():  # the arrival at the target gap
            ax_f.axvline(t["frames"][at][0] / 1e6, color=color, ls=ls, lw=0.6, alpha=0.6)
            ax_e.axvline(t["time/minutes"][at][0], color=color, ls=ls, lw=0.6, alpha=0.6)
    for ax in (ax_f, ax_e):
        ax.axhline(95, color="k", ls=":", lw=0.8)
    ax_e.axvline(60, color="k", lw=0.8)
    ax_f.set(xlabel="env-steps (M)", ylabel="periodic evaluation at 0.85 m (%)", ylim=(0, 100))
    ax_e.set(xlabel="minutes (each run's own machine)", ylim=(0, 100))
    ax_c.set(
        xlabel="env-steps (M)",
        ylabel="training episodes with an obstacle contact (%)",
        ylim=(0, 100),
        title="10-batch running mean",
    )
    ax_f.legend(fontsize=7, loc="upper left")
    fig.suptitle(
        "session 43: GAE λ 0.98 against 0.95 from scratch (verticals: 0.85 m reached)", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(HERE / "s43_lmbda.png", dpi=110)


if __name__ == "__main__":
    main()
