"""Session 38's time-to-train runs: periodic evaluation at 0.85 m and timeouts by env-steps.

python results/probes/s38_cands/plot_ttt.py  (reads results/probes/s38_*.csv, writes s38_ttt.png)
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from giveway.analysis.runs import read_csv  # noqa: E402

HERE = Path(__file__).resolve().parent
RUNS = {
    "default, seed 0 (collision_scale 300)": "s38_default_s0.csv",
    "branch at 0.85 m: 1000": "s38_c1000_at_0.85.csv",
    "branch at the gap curriculum's start: 1000": "s38_c1000_from_2.0.csv",
    "1000 to 0.85 m, then 300": "s38_c1000_to_0.85.csv",
}


def main() -> None:
    fig, (ax_e, ax_t) = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for label, name in RUNS.items():
        t = read_csv(HERE.parent / name)  # all four are committed: a missing one is an error
        f = t["frames"] / 1e6
        e = t["eval/success"]
        ok = np.isfinite(e)
        ax_e.plot(f[ok], e[ok], label=label, lw=1.2)
        timeout = t["train/timeout"]
        k = np.isfinite(timeout)
        mean = np.convolve(timeout[k], np.ones(15) / 15, mode="valid")  # trailing, unpadded
        ax_t.plot(f[k][14:], mean, lw=1.2)
    ax_e.axhline(95, color="k", ls=":", lw=0.8)
    ax_e.set(xlabel="env-steps (M)", ylabel="periodic evaluation at 0.85 m (%)", ylim=(0, 100))
    ax_t.set(xlabel="env-steps (M)", ylabel="training episodes timed out (%, last 15 batches)")
    ax_e.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(HERE / "s38_ttt.png", dpi=110)


if __name__ == "__main__":
    main()
