import csv

import numpy as np
import pytest

from giveway.analysis.runs import COLUMNS, export_run, load_run, read_csv


def _write(root, name, rows):
    path = root / "logs" / "scalars" / f"{name}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{f},{v}\n" for f, v in rows))


@pytest.fixture
def run_dir(tmp_path):
    """Three batches; the run resumed at 8192 (rows appended again, the second ones win),
    eval logged every second batch, and the last line of one file half-written."""
    run = tmp_path / "run"
    _write(run, "frames", [(4096, 4096), (8192, 8192), (12288, 12288)])
    _write(
        run,
        "train/goal_success",
        [(4096, 50.0), (8192, 60.0), (8192, 62.5), (12288, 75.0)],
    )
    _write(run, "curriculum/k_mean", [(4096, 400.0), (8192, 380.0), (12288, 361.123456)])
    _write(run, "eval/success", [(8192, 10.0)])
    _write(run, "time/minutes", [(4096, 0.0712345678), (8192, 0.14), (12288, 0.21)])
    path = run / "logs" / "scalars" / "time" / "minutes.csv"
    path.write_text(path.read_text() + "16384,0.2")  # being written: no newline yet, kept
    with path.open("a") as f:
        f.write("\n20480\n")  # a truncated row: skipped
    return run


def test_load_run_aligns_scalars_on_frames(run_dir):
    t = load_run(run_dir)
    assert t["frames"].dtype == np.int64
    assert t["frames"].tolist() == [4096, 8192, 12288, 16384]
    assert set(t) == {  # the logged "frames" scalar is the index, not a column
        "frames",
        "train/goal_success",
        "curriculum/k_mean",
        "eval/success",
        "time/minutes",
    }
    np.testing.assert_array_equal(t["train/goal_success"], [50.0, 62.5, 75.0, np.nan])
    np.testing.assert_array_equal(t["eval/success"], [np.nan, 10.0, np.nan, np.nan])
    assert t["time/minutes"][-1] == pytest.approx(0.2)


def test_load_run_sorts_rows_written_out_of_order(tmp_path):
    _write(tmp_path, "train/success", [(300, 3.0), (100, 1.0), (200, 2.0), (100, 1.5)])
    t = load_run(tmp_path)
    assert t["frames"].tolist() == [100, 200, 300]
    assert t["train/success"].tolist() == [1.5, 2.0, 3.0]


def test_a_chain_of_run_dirs_is_one_run(run_dir, tmp_path):
    # continued in a new dir from the checkpoint at 8192: the first dir's rows from 12288 on
    # (logged after that checkpoint) are not the chain's
    later = tmp_path / "later"
    _write(later, "train/goal_success", [(12288, 80.0), (16384, 90.0)])
    _write(later, "eval/success", [(16384, 40.0)])
    t = load_run([run_dir, later])
    assert t["frames"].tolist() == [4096, 8192, 12288, 16384]
    np.testing.assert_array_equal(t["train/goal_success"], [50.0, 62.5, 80.0, 90.0])
    np.testing.assert_array_equal(t["eval/success"], [np.nan, 10.0, np.nan, 40.0])
    # the first dir's k at 12288 and its minutes at 16384 came after the cut
    np.testing.assert_array_equal(t["curriculum/k_mean"], [400.0, 380.0, np.nan, np.nan])
    assert np.isnan(t["time/minutes"][-1])
    out = export_run([run_dir, later], tmp_path / "chain.csv")
    assert read_csv(out)["train/goal_success"].tolist() == [50.0, 62.5, 80.0, 90.0]


def test_an_exported_run_can_begin_a_chain(run_dir, tmp_path):
    """The committed CSV of a run whose dir is gone, continued in a new dir: the chain is the
    one the two dirs would give, for the exported columns."""
    later = tmp_path / "later"
    _write(later, "train/goal_success", [(12288, 80.0), (16384, 90.0)])
    _write(later, "eval/success", [(16384, 40.0)])
    first = export_run(run_dir, tmp_path / "first.csv")
    a, b = load_run([first, later]), load_run([run_dir, later])
    assert a["frames"].tolist() == b["frames"].tolist()
    for name in ("train/goal_success", "eval/success", "curriculum/k_mean"):
        np.testing.assert_allclose(a[name], b[name], rtol=1e-3)


def test_load_run_without_logs_says_so(tmp_path):
    with pytest.raises(FileNotFoundError, match="no scalar logs"):
        load_run(tmp_path)


def test_export_then_read_round_trips(run_dir, tmp_path):
    out = export_run(run_dir, tmp_path / "out" / "seed0.csv")
    with out.open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(COLUMNS)
    assert len(rows) == 5  # header + 4 frames values
    i = COLUMNS.index
    assert rows[2][i("train/goal_success")] == "62.5"
    assert rows[3][i("curriculum/k_mean")] == "361.12"  # 5 significant digits
    assert rows[1][i("time/minutes")] == "0.071235"
    assert rows[1][i("eval/success")] == ""  # sparse: empty between evaluations
    assert rows[1][i("train/entropy")] == ""  # not logged by this run at all

    back = read_csv(out)
    assert list(back) == list(COLUMNS)
    assert back["frames"].tolist() == [4096, 8192, 12288, 16384]
    np.testing.assert_array_equal(back["eval/success"], [np.nan, 10.0, np.nan, np.nan])
    assert np.isnan(back["train/kl_approx"]).all()
    np.testing.assert_allclose(back["curriculum/k_mean"][:3], [400, 380, 361.12])


def test_export_keeps_only_the_chosen_columns_and_drops_empty_rows(run_dir, tmp_path):
    out = export_run(run_dir, tmp_path / "e.csv", columns=["eval/success", "train/nothing"])
    back = read_csv(out)
    assert list(back) == ["frames", "eval/success", "train/nothing"]
    assert back["frames"].tolist() == [8192]  # the only row with a chosen value
    assert np.isnan(back["train/nothing"]).all()


def test_read_csv_reads_the_probe_format(tmp_path):
    path = tmp_path / "probe.csv"
    path.write_text(
        "frames,train/goal_success,curriculum/k_mean,eval/success\n"
        "4096,93.75,400,\n"
        "8192,81.25,380,0\n"
    )
    t = read_csv(path)
    assert t["frames"].tolist() == [4096, 8192]
    np.testing.assert_array_equal(t["eval/success"], [np.nan, 0.0])


def test_read_csv_refuses_an_empty_file(tmp_path):
    (tmp_path / "e.csv").write_text("")
    with pytest.raises(ValueError, match="header"):
        read_csv(tmp_path / "e.csv")


def test_stretches_summarise_each_span_of_env_steps(tmp_path):
    """Two stretches of 8192 env-steps: the curriculum where each ends, the mean of its
    training shares, its evaluations; a stretch with no evaluation says so."""
    from giveway.analysis.runs import stretches, stretches_markdown

    run = tmp_path / "run"
    _write(run, "frames", [(4096, 4096), (8192, 8192), (12288, 12288), (16384, 16384)])
    _write(run, "train/timeout", [(4096, 10.0), (8192, 30.0), (12288, 90.0), (16384, 100.0)])
    _write(run, "curriculum/gap_mean", [(4096, 2.0), (8192, 1.9), (12288, 1.9), (16384, 1.8)])
    _write(run, "curriculum/k_mean", [(4096, 0.0), (8192, 0.0), (12288, 0.0), (16384, 0.0)])
    _write(run, "time/minutes", [(4096, 0.1), (8192, 0.2), (12288, 0.3), (16384, 0.4)])
    _write(run, "eval/success", [(8192, 25.0), (4096, 75.0)])
    rows = stretches(load_run(run), 8192)
    assert [(r["from"], r["upto"]) for r in rows] == [(0, 8192), (8192, 16384)]
    assert [r["gap"] for r in rows] == [1.9, 1.8]
    assert [r["train/timeout"] for r in rows] == [20.0, 95.0]
    assert (rows[0]["eval_mean"], rows[0]["eval_best"]) == (50.0, 75.0)
    assert np.isnan(rows[1]["eval_mean"]) and np.isnan(rows[0]["train/goal_success"])
    text = stretches_markdown(rows)
    assert "| 0.0–0.0 M | 1.90 | 0 | 0.2 | – / – / – / 20 / – | 50, 75 |" in text
    assert text.splitlines()[-1].endswith("| – |")
    with pytest.raises(ValueError, match="positive"):
        stretches(load_run(run), 0)


@pytest.fixture
def mixed_run(tmp_path):
    """Four batches of a run with nominal and road episodes side by side, evaluated after
    the second and the fourth batch."""
    run = tmp_path / "mixed"
    frames = [4096, 8192, 12288, 16384]
    _write(run, "frames", [(f, f) for f in frames])
    _write(run, "train/goal_success", list(zip(frames, [50.0, 70.0, 80.0, 90.0], strict=True)))
    _write(run, "train/timeout", list(zip(frames, [10.0, 20.0, 30.0, 40.0], strict=True)))
    _write(run, "train/goal_success_nominal", list(zip(frames, [60.0, 80, 90, 100], strict=True)))
    _write(run, "train/goal_success_road", list(zip(frames, [0.0, 20, 40, 60], strict=True)))
    _write(run, "train/robot_collision_road", list(zip(frames, [90.0, 70, 50, 30], strict=True)))
    _write(run, "train/goal_success_nominal_old", [(4096, 1.0)])  # not a kind: no "_" in kinds
    _write(run, "time/minutes", list(zip(frames, [0.1, 0.2, 0.3, 0.4], strict=True)))
    _write(run, "eval/success", [(8192, 25.0), (16384, 50.0)])
    return run


def test_split_columns_are_the_per_kind_shares_a_run_logged(mixed_run, tmp_path):
    from giveway.analysis.runs import split_columns

    t = load_run(mixed_run)
    assert split_columns(t) == [
        "train/goal_success_nominal",
        "train/goal_success_road",
        "train/robot_collision_road",
    ]
    out = export_run(mixed_run, tmp_path / "m.csv")
    header = next(csv.reader(out.open()))
    assert header[: len(COLUMNS)] == list(COLUMNS) and header[len(COLUMNS) :] == split_columns(t)
    assert read_csv(out)["train/goal_success_road"].tolist() == [0.0, 20.0, 40.0, 60.0]
    bare = export_run(mixed_run, tmp_path / "b.csv", splits=False)
    assert next(csv.reader(bare.open())) == list(COLUMNS)


def test_stretches_and_their_table_split_by_kind(mixed_run):
    from giveway.analysis.runs import stretches, stretches_markdown

    rows = stretches(load_run(mixed_run), 8192)
    assert [r["train/goal_success_road"] for r in rows] == [10.0, 50.0]
    lines = stretches_markdown(rows).splitlines()
    assert lines[0].endswith("| goal / clean / RC by kind (%) |")
    assert lines[2].endswith("| 25, 25 | nominal 70 / – / –; road 10 / – / 80 |")


def test_evaluations_read_the_training_since_the_one_before(mixed_run):
    from giveway.analysis.runs import evaluations, evaluations_markdown

    t = load_run(mixed_run)
    rows = evaluations(t)
    assert [(r["frames"], r["minutes"], r["eval"]) for r in rows] == [
        (8192, 0.2, 25.0),
        (16384, 0.4, 50.0),
    ]
    assert [r["train/timeout"] for r in rows] == [15.0, 35.0]  # batches 1-2, then 3-4
    assert [r["train/goal_success_nominal"] for r in rows] == [70.0, 95.0]
    later = evaluations(t, since=8192)
    assert len(later) == 1 and later[0]["train/goal_success"] == 85.0  # still since 8192
    text = evaluations_markdown(rows)
    row = "| 0.02 M | 0.4 | 50.0 | 85 / – / – / 35 / – | nominal 95 / – / –; road 50 / – / 40 |"
    assert row in text.splitlines()
    assert evaluations(load_run(mixed_run), since=10**9) == []


def test_run_table_prints_stretches_or_evaluations(mixed_run, capsys):
    from experiments import run_table as mod

    assert mod.main([str(mixed_run), "--every", "8192"]) == 0
    assert "by kind" in capsys.readouterr().out
    assert mod.main([str(mixed_run), "--evals", "--since", "8192"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3  # header, rule, one evaluation
    with pytest.raises(SystemExit):
        mod.main([str(mixed_run.parent / "nothing")])


def test_a_noise_steps_noisy_evaluation_is_exported_and_tabled(run_dir, tmp_path):
    """`eval.noisy` runs log `eval_noisy/success`: it must survive the export (the noise
    steps' CSVs are how their periodic noisy evaluation is read later) and show in --evals,
    while a run without it gains no empty column."""
    from giveway.analysis.runs import evaluations, evaluations_markdown

    assert "eval_noisy/success" not in next(
        csv.reader(export_run(run_dir, tmp_path / "a.csv").open())
    )
    _write(run_dir, "eval_noisy/success", [(8192, 40.0)])
    out = export_run(run_dir, tmp_path / "n.csv")
    header = next(csv.reader(out.open()))
    assert header[: len(COLUMNS)] == list(COLUMNS) and header[len(COLUMNS)] == "eval_noisy/success"
    back = read_csv(out)
    np.testing.assert_array_equal(back["eval_noisy/success"], [np.nan, 40.0, np.nan, np.nan])
    rows = evaluations(back)
    assert [(r["eval"], r["eval_noisy"]) for r in rows] == [(10.0, 40.0)]
    lines = evaluations_markdown(rows).splitlines()
    assert "| eval (%) | eval noisy (%) |" in lines[0]
    assert lines[2].startswith("| 0.01 M | 0.1 | 10.0 | 40.0 |")
