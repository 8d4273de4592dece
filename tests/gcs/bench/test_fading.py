"""gcs bench fading on a small field: rows per flight, the summary, the CLI's refusals."""

import json
from pathlib import Path

from click.testing import CliRunner

from gcs.bench.fading import run_fading, summarise
from gcs.cli import main
from tests.sitl.test_payload import SENSORS_CSV


def test_rows_and_summary(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text(SENSORS_CSV)
    rows = run_fading(path, uavs=2, seeds=2, data_sizes=(None, 5.0), shadowing=(4.0,),
                      policies=("ergodic", "adaptive"))
    assert len(rows) == 2 * 2 * 2
    for r in rows:
        assert 0 < r.bits_frac <= 1 and 0 <= r.sensors_frac <= 1
        assert r.all_complete == (r.sensors_frac == 1.0)
        assert r.t_measured_s > 0.9 * r.t_planned_s
        assert (r.extra_s > 0) <= (r.policy == "adaptive")
    summary = {(s["data"], s["policy"]): s for s in summarise(rows)}
    assert set(summary) == {("file", "ergodic"), ("file", "adaptive"), ("5", "ergodic"), ("5", "adaptive")}
    assert summary[("file", "adaptive")]["sensors_frac"] >= summary[("file", "ergodic")]["sensors_frac"]


def test_cli_json_and_refusals(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text(SENSORS_CSV)
    runner = CliRunner()
    result = runner.invoke(main, ["bench", "fading", "--sensors", str(path), "--seeds", "1", "--data", "2",
                                  "--shadowing-db", "0", "--policies", "ergodic", "-k", "1", "--json",
                                  "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["summary"][0]["policy"] == "ergodic" and len(doc["flights"]) == 1
    assert (tmp_path / "out" / "fading.csv").read_text().startswith("data,shadowing_db,policy,seed")
    result = runner.invoke(main, ["bench", "fading", "--sensors", str(path), "--policies", "magic"])
    assert result.exit_code == 2 and "gcs: error: --policies" in result.output
    result = runner.invoke(main, ["bench", "fading", "--sensors", str(path), "--data", "x"])
    assert result.exit_code == 2 and "gcs: error: --data" in result.output


def test_a_resumed_sweep_keeps_its_rows_and_plans_only_the_missing(tmp_path):
    """--resume: the rows of a finished plan are read back, not flown again (a changed value survives), and
    the missing plan's rows are added, in the same order as an uninterrupted sweep."""
    import csv

    path = tmp_path / "s.csv"
    path.write_text(SENSORS_CSV)
    args = ["bench", "fading", "--sensors", str(path), "--seeds", "2", "--data", "file", "--shadowing-db", "4",
            "--policies", "ergodic,margin", "-k", "1", "--jobs", "1", "--out", str(tmp_path / "out"), "--json"]
    runner = CliRunner()
    assert runner.invoke(main, args).exit_code == 0
    csv_path = tmp_path / "out" / "fading.csv"
    with csv_path.open() as fh:
        full = list(csv.DictReader(fh))
    assert [r["policy"] for r in full] == ["ergodic", "ergodic", "margin", "margin"]
    kept = [dict(r) for r in full[:2]]  # the ergodic plan's flights: as if the sweep stopped after them
    kept[0]["bits_frac"] = "0.123"
    with csv_path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(full[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(kept)
    res = runner.invoke(main, args + ["--resume"])
    assert res.exit_code == 0, res.output
    with csv_path.open() as fh:
        again = list(csv.DictReader(fh))
    assert [(r["policy"], r["seed"]) for r in again] == [(r["policy"], r["seed"]) for r in full]
    assert again[0]["bits_frac"] == "0.123" and again[2:] == full[2:]
    assert json.loads(res.stdout)["flights"][0]["bits_frac"] == 0.123


def test_two_processes_give_the_rows_of_one(tmp_path):
    from gcs.bench.fading import run_fading

    path = tmp_path / "s.csv"
    path.write_text(SENSORS_CSV)
    kw = dict(uavs=1, seeds=1, data_sizes=(None,), shadowing=(4.0,), policies=("ergodic", "outage"))
    assert run_fading(path, jobs=2, **kw) == run_fading(path, jobs=1, **kw)


def test_resume_without_out_and_jobs_with_scheduler_are_refused(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text(SENSORS_CSV)
    res = CliRunner().invoke(main, ["bench", "fading", "--sensors", str(path), "--resume"])
    assert res.exit_code == 2 and "gcs: error: --resume" in res.output
    res = CliRunner().invoke(main, ["bench", "fading", "--sensors", str(path), "--jobs", "2", "--scheduler",
                                    "tcp://127.0.0.1:1"])
    assert res.exit_code == 2 and "gcs: error: --jobs" in res.output


def test_a_resume_with_another_field_or_setting_is_refused_not_mixed(tmp_path):
    """fading.csv rows are keyed by (data, shadowing, policy, seed) only: a resume with another -k, margin or
    sensors file used to keep the old rows as the new setting's."""
    path = tmp_path / "s.csv"
    path.write_text(SENSORS_CSV)
    args = ["bench", "fading", "--sensors", str(path), "--seeds", "1", "--data", "file", "--shadowing-db", "0",
            "--policies", "ergodic", "--jobs", "1", "--out", str(tmp_path / "out"), "--json"]
    runner = CliRunner()
    assert runner.invoke(main, args + ["-k", "1"]).exit_code == 0
    res = runner.invoke(main, args + ["-k", "2", "--resume"])
    assert res.exit_code == 2 and "its rows were run with --uavs 1, not 2" in res.output
    path.write_text(SENSORS_CSV.replace("\n", "\n", 1) + "\n")  # same sensors, other bytes: refused too
    res = runner.invoke(main, args + ["-k", "1", "--resume"])
    assert res.exit_code == 2 and "--sensors (sha256)" in res.output


def test_the_default_field_is_the_bundled_one_from_any_directory(tmp_path, monkeypatch):
    """`--sensors` defaulted to the relative examples/sensors.csv: run anywhere but the repository's root,
    `gcs bench fading` refused its own default."""
    import gcs.bench.fading as fading_mod

    seen = []

    def capture(sensors_path, **kwargs):
        seen.append(sensors_path)
        raise KeyboardInterrupt  # stop before any flight

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(fading_mod, "fading_cases", capture)
    CliRunner().invoke(main, ["bench", "fading", "--seeds", "1"])
    assert len(seen) == 1 and Path(seen[0]).is_file() and Path(seen[0]).name == "sensors.csv"
