"""The default run on three seeds: periodic evaluation at 0.85 m by env-steps and by minutes,
with each run's arrival at the target gap marked.

python results/probes/s41_cands/plot_seeds.py  (reads results/probes/s38_default_s0.csv and
s41_default_s{1,2}.csv, writes s41_seeds.png beside this file)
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
    "seed 0 (session 38, bench_train 1,437)": "s38_default_s0.csv",
    "seed 1 (session 41, bench_train 1,142)": "s41_default_s1.csv",
    "seed 2 (session 41, bench_train 1,142)": "s41_default_s2.csv",
}


def main() -> None:
    fig, (ax_f, ax_m) = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for seed, (label, name) in enumerate(RUNS.items()):  # seeds 0, 1, 2
        t = read_csv(HERE.parent / name)  # all three are committed: a missing one is an error
        f, m, e = t["frames"] / 1e6, t["time/minutes"], t["eval/success"]
        ok = np.isfinite(e)
        arrival = summarise(t, "bootstrap_gap", seed).gap_at_target  # the slowest slot
        (line,) = ax_f.plot(f[ok], e[ok], lw=1.1, label=label)
        ax_m.plot(m[ok], e[ok], lw=1.1, color=line.get_color())
        if arrival is not None:
            ax_f.axvline(arrival.frames / 1e6, color=line.get_color(), ls="--", lw=0.8)
            ax_m.axvline(arrival.minutes, color=line.get_color(), ls="--", lw=0.8)
    for ax in (ax_f, ax_m):
        ax.axhline(95, color="k", ls=":", lw=0.8)
    ax_m.axvline(60, color="k", lw=0.8)
    ax_f.set(xlabel="env-steps (M)", ylabel="periodic evaluation at 0.85 m (%)", ylim=(0, 100))
    ax_m.set(xlabel="minutes (each run's own machine)")
    ax_f.legend(fontsize=8, loc="upper left")
    fig.suptitle("the default run (dashed: the gap curriculum reaches 0.85 m)", fontsize=10)
    fig.tight_layout()
    fig.savefig(HERE / "s41_seeds.png", dpi=110)


if __name__ == "__main__":
    main()
