"""The shared sweep runner: rows in spec order wherever they ran, finished specs skipped, resumable CSVs."""

import csv
import os

import pytest
from click.testing import CliRunner

from gcs.bench.sweep import SweepJournal, run_sweep
from gcs.cli import main
from gcs.errors import GcsInputError


def square_with_pid(spec):
    return spec * spec, os.getpid()


@pytest.mark.parametrize("jobs", [1, 2])
def test_rows_keep_spec_order_and_done_specs_are_not_run(jobs):
    ticks, finished = [], []
    rows = run_sweep([3, 1, 2, 5], square_with_pid, jobs=jobs, done={2: (-1, 0)}, progress=ticks.append,
                     on_row=lambda spec, row: finished.append(spec))
    assert [r[0] for r in rows] == [9, 1, -1, 25]
    assert sorted(finished) == [1, 3, 5]  # the done spec was neither run nor journaled again
    assert ticks == [1, 1, 1, 1]  # the progress bar counts every instance, done ones included
    if jobs == 2:
        assert all(r[1] != os.getpid() for r in rows if r[0] != -1)


def test_journal_keeps_finished_rows_and_drops_a_torn_line(tmp_path):
    path = tmp_path / "s.csv"
    j = SweepJournal(path, ("a", "b"))
    j.append([1, 2])
    j.close()
    with path.open("a") as fh:
        fh.write("3\n")  # a line cut short by an interruption
    j = SweepJournal(path, ("a", "b"), resume=True)
    assert j.rows() == [{"a": "1", "b": "2"}]
    j.finish("a,b\n1,2\n5,6\n")
    assert path.read_text() == "a,b\n1,2\n5,6\n"
    with pytest.raises(GcsInputError, match="cannot resume"):
        SweepJournal(path, ("a", "c"), resume=True)


def test_bench_paper_resume_keeps_rows_and_runs_only_the_missing(tmp_path):
    args = ["bench", "paper", "--figure", "5", "--seeds", "1", "--algorithms", "FHF", "--jobs", "1",
            "--out", str(tmp_path), "--json"]
    assert CliRunner().invoke(main, args).exit_code == 0
    path = tmp_path / "figure5.csv"
    with path.open() as fh:
        full = list(csv.DictReader(fh))
    kept = [dict(r) for r in full[:4]]
    kept[0]["completion_time_s"] = "1.234"  # a kept row is not run again: its value survives
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(full[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(kept)
    res = CliRunner().invoke(main, args + ["--resume"])
    assert res.exit_code == 0, res.output
    with path.open() as fh:
        again = list(csv.DictReader(fh))
    assert [(r["x"], r["algorithm"]) for r in again] == [(r["x"], r["algorithm"]) for r in full]
    assert again[0]["completion_time_s"] == "1.234"
    assert [r["completion_time_s"] for r in again[1:]] == [r["completion_time_s"] for r in full[1:]]


def test_bench_compare_resumes_both_csvs(tmp_path, monkeypatch):
    from gcs.bench import compare as bc

    monkeypatch.setattr(bc, "DATA_SWEEP_MBIT", (1.0,))
    args = ["bench", "compare", "--seeds", "1", "--figures", "5", "--values", "10", "--jobs", "1",
            "--no-flight", "--out", str(tmp_path), "--json"]
    assert CliRunner().invoke(main, args).exit_code == 0
    full = {}
    for name in ("compare.csv", "compare_data.csv"):
        with (tmp_path / name).open() as fh:
            full[name] = list(csv.DictReader(fh))
        assert len(full[name]) == len({r["algorithm"] for r in full[name]}) >= 3
        kept = [dict(r) for r in full[name][:2]]
        kept[0]["completion_time_s"] = "9.999"
        with (tmp_path / name).open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(kept[0]), lineterminator="\n")
            w.writeheader()
            w.writerows(kept)
    res = CliRunner().invoke(main, args + ["--resume"])
    assert res.exit_code == 0, res.output
    for name, rows in full.items():
        with (tmp_path / name).open() as fh:
            again = list(csv.DictReader(fh))
        assert [r["algorithm"] for r in again] == [r["algorithm"] for r in rows]
        assert again[0]["completion_time_s"] == "9.999"
        assert [r["completion_time_s"] for r in again[2:]] == [r["completion_time_s"] for r in rows[2:]]


def test_journal_refuses_to_resume_rows_of_other_options_or_of_none_recorded(tmp_path):
    path = tmp_path / "s.csv"
    j = SweepJournal(path, ("a",), options={"--data-mbit": 2.0})
    j.append([1])
    j.close()
    assert SweepJournal(path, ("a",), resume=True, options={"--data-mbit": 2.0}).rows() == [{"a": "1"}]
    with pytest.raises(GcsInputError, match=r"s\.csv: --resume: its rows were run with --data-mbit 2\.0, not 50"):
        SweepJournal(path, ("a",), resume=True, options={"--data-mbit": 50.0})
    (tmp_path / "s.options.json").unlink()
    with pytest.raises(GcsInputError, match="no record of the options"):
        SweepJournal(path, ("a",), resume=True, options={"--data-mbit": 2.0})
    path.write_text("a\n")  # no row to keep: nothing can be mixed, the sweep starts afresh
    assert SweepJournal(path, ("a",), resume=True, options={"--data-mbit": 9.0}).rows() == []


def test_bench_paper_resume_at_another_data_size_is_refused_not_mixed(tmp_path):
    """The CSV has no data-size column: resuming at another --data-mbit used to keep the old rows as if they
    were the new size's."""
    args = ["bench", "paper", "--figure", "5", "--seeds", "1", "--algorithms", "FHF", "--jobs", "1",
            "--out", str(tmp_path), "--json"]
    assert CliRunner().invoke(main, args + ["--data-mbit", "2"]).exit_code == 0
    before = (tmp_path / "figure5.csv").read_text()
    res = CliRunner().invoke(main, args + ["--data-mbit", "50", "--resume"])
    assert res.exit_code == 2, res.output
    assert "figure5.csv: --resume: its rows were run with --data-mbit 2.0, not 50.0" in res.output
    assert (tmp_path / "figure5.csv").read_text() == before  # nothing rewritten
    assert CliRunner().invoke(main, args + ["--data-mbit", "2", "--resume"]).exit_code == 0
