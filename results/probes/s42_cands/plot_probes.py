"""Session 42: the default run of seed 0 on this machine beside session 38's (other CPU, same
command), and two runs resumed from this run's arrival at 0.85 m (the default's constants, as
the resume bug of that day left them, and GAE lambda 0.98 with the fix): the periodic
evaluation at 0.85 m by env-steps, and the default runs by minutes.

python results/probes/s42_cands/plot_probes.py  (reads the committed CSVs in results/probes/,
writes s42_probes.png beside this file)
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from giveway.analysis.runs import read_csv  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULTS = {  # the same command, seed 0, two machines
    "seed 0, session 42 (this machine)": "s42_default_s0.csv",
    "seed 0, session 38 (another CPU)": "s38_default_s0.csv",
}
PROBES = {  # resumed from s42_default_s0's 0.85 m milestone
    "the default's constants (a resumed replica)": "s42_resume_replica_at_0.85.csv",
    "algo.lmbda=0.98": "s42_lmbda98_at_0.85.csv",
}


def _evals(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = read_csv(HERE.parent / name)  # committed: a missing one is an error
    ok = np.isfinite(t["eval/success"])
    return t["frames"][ok] / 1e6, t["time/minutes"][ok], t["eval/success"][ok]


def main() -> None:
    fig, (ax_f, ax_m) = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for label, name in DEFAULTS.items():
        f, m, e = _evals(name)
        (line,) = ax_f.plot(f, e, lw=1.1, label=label)
        ax_m.plot(m, e, lw=1.1, color=line.get_color(), label=label)
    for label, name in PROBES.items():
        f, _, e = _evals(name)
        ax_f.plot(f, e, lw=1.1, label=f"from its 0.85 m arrival: {label}")
    for ax in (ax_f, ax_m):
        ax.axhline(95, color="k", ls=":", lw=0.8)
    ax_m.axvline(60, color="k", lw=0.8)
    ax_f.set(xlabel="env-steps (M)", ylabel="periodic evaluation at 0.85 m (%)", ylim=(0, 100))
    ax_m.set(xlabel="minutes (each run's own machine)")
    ax_f.legend(fontsize=7, loc="upper left")
    fig.suptitle(
        "session 42: the default run, and two runs resumed from its 0.85 m arrival", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(HERE / "s42_probes.png", dpi=110)


if __name__ == "__main__":
    main()
