import math

import numpy as np
import pytest

from experiments.ablations import main
from giveway.analysis.ablations import collect, markdown, seed_files, summarise
from giveway.analysis.runs import export_run

NAN = math.nan


def _table(k, gap, evals, goal=None):
    n = len(k)
    return {
        "frames": np.arange(1, n + 1, dtype=np.int64) * 1000,
        "time/minutes": np.arange(1, n + 1, dtype=float),
        "curriculum/k_mean": np.array(k, dtype=float),
        "curriculum/gap_mean": np.array(gap, dtype=float),
        "eval/success": np.array(evals, dtype=float),
        "train/goal_success": np.array(goal if goal is not None else [50.0] * n, dtype=float),
    }


def test_milestones_are_the_first_logged_hits():
    t = _table(
        k=[400, 100, 0, 0, 0, 0],
        gap=[2.0, 2.0, 1.5, 0.85, 0.85, 0.85],
        evals=[NAN, 0.0, NAN, 94.9, 95.0, 100.0],  # 95 itself counts, as in the loop
    )
    s = summarise(t, "bootstrap_gap", 3)
    assert (s.bootstrap_done.frames, s.bootstrap_done.minutes) == (3000, 3.0)
    assert not s.bootstrap_done.at_start
    assert s.gap_at_target.frames == 4000
    assert s.target_reached.frames == 5000
    assert s.last_eval_mean == pytest.approx((0 + 94.9 + 95 + 100) / 4)  # NaNs not counted
    assert s.last_eval_min == 0.0
    assert (s.frames, s.minutes, s.seed) == (6000, 6.0, 3)


def test_a_run_without_bootstrap_or_success_says_so():
    t = _table(k=[0, 0, 0], gap=[2.0, 2.0, 1.9], evals=[0.0, NAN, 0.0], goal=[0, 0, 10])
    s = summarise(t, "gap_only", 0)
    assert s.bootstrap_done.at_start
    assert s.gap_at_target is None and s.final_gap == pytest.approx(1.9)
    assert s.target_reached is None
    assert s.goal_success == pytest.approx(10 / 3)
    row = markdown([s]).splitlines()[2]
    assert "no bootstrap" in row and "never (1.90 m at the end)" in row


def test_collect_orders_curricula_as_the_paper_and_counts_successes(tmp_path, capsys):
    def write(curriculum, seed, evals):
        run = tmp_path / "run" / f"{curriculum}{seed}" / "logs" / "scalars"
        for name, col in _table([0] * len(evals), [0.85] * len(evals), evals).items():
            if name == "frames":
                continue
            (run / name).parent.mkdir(parents=True, exist_ok=True)
            frames = np.arange(1, len(col) + 1) * 1000
            (run / f"{name}.csv").write_text(
                "".join(f"{f},{v}\n" for f, v in zip(frames, col, strict=True) if v == v)
            )
        export_run(run.parent.parent, tmp_path / "abl" / curriculum / f"seed{seed}.csv")

    write("end_to_end", 0, [0.0, 0.0])
    write("bootstrap_gap", 1, [50.0, 96.0])
    write("bootstrap_gap", 0, [97.0, 99.0])
    (tmp_path / "abl" / "bootstrap_gap" / "notes.csv").write_text("frames\n1\n")  # not a seed
    runs = collect(tmp_path / "abl")
    assert [(r.curriculum, r.seed) for r in runs] == [
        ("bootstrap_gap", 0),
        ("bootstrap_gap", 1),
        ("end_to_end", 0),
    ]
    assert [r.target_reached.frames if r.target_reached else None for r in runs] == [
        1000,
        2000,
        None,
    ]
    text = markdown(runs)
    assert "`bootstrap_gap`: 2 of 2 seeds" in text and "(at 1.0, 2.0 minutes)" in text
    assert "`end_to_end`: 0 of 1 seeds" in text

    assert main(["--root", str(tmp_path / "abl")]) == 0
    assert (tmp_path / "abl" / "summary.md").read_text().count("| bootstrap_gap |") == 2
    assert main(["--root", str(tmp_path / "abl"), "--out", "-"]) == 0
    assert "| end_to_end | 0 |" in capsys.readouterr().out


def test_seed_files_sort_seeds_as_numbers_and_curricula_as_the_paper(tmp_path):
    for curriculum, seed in [("gap_only", 10), ("gap_only", 2), ("mine", 0), ("bootstrap_gap", 0)]:
        (tmp_path / curriculum).mkdir(exist_ok=True)
        (tmp_path / curriculum / f"seed{seed}.csv").write_text("frames\n1\n")
    files = seed_files(tmp_path)
    assert list(files) == ["bootstrap_gap", "gap_only", "mine"]
    assert [p.name for p in files["gap_only"]] == ["seed2.csv", "seed10.csv"]


def test_missing_root_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no ablation results"):
        collect(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit):
        main(["--root", str(tmp_path / "empty")])
