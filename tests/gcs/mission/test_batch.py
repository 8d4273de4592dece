"""``gcs plan-batch``: a folder of sensor files -> one mission folder each and summary.csv; a bad file is a row."""

import csv
import json

import numpy as np
from click.testing import CliRunner

from gcs.cli import main
from gcs.mission.batch import SUMMARY_COLUMNS, mission_dirs


def _field(path, seed, n=6):
    rng = np.random.default_rng(seed)
    lat = 41.96 + rng.uniform(0, 0.01, n)
    lon = -93.68 + rng.uniform(0, 0.01, n)
    rows = "".join(f"S{i},{a:.6f},{b:.6f},5\n" for i, (a, b) in enumerate(zip(lat, lon)))
    path.write_text("id,lat,lon,data_mbit\n" + rows)


def test_twenty_files_one_malformed(tmp_path):
    fields = tmp_path / "fields"
    fields.mkdir()
    for i in range(20):
        _field(fields / f"field{i:02d}.csv", i)
    (fields / "field07.csv").write_text("id,lat,lon,data_mbit\nS0,41.96,-93.68,5\nS1,91.5,-93.68,5\n")
    out = tmp_path / "out"
    # FHF: this test is about batching (files, folders, the summary), not about which planner fills them
    res = CliRunner().invoke(main, ["plan-batch", str(fields), "--uavs", "2", "--out", str(out), "--jobs", "2",
                                    "--algorithm", "FHF"])
    assert res.exit_code == 2, res.output
    folders = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert len(folders) == 19 and "field07" not in folders
    # a small field may leave a drone idle (no file for it), but every folder holds a mission
    assert all((out / f / "plan.json").exists() and any((out / f).glob("uav-*.plan")) for f in folders)
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == SUMMARY_COLUMNS
    assert [r["file"] for r in rows] == [str(fields / f"field{i:02d}.csv") for i in range(20)]
    bad = rows[7]
    assert "field07.csv:3" in bad["error"] and "91.5" in bad["error"] and bad["T"] == "" and bad["mission"] == ""
    good = [r for i, r in enumerate(rows) if i != 7]
    assert all(r["error"] == "" and r["checks ok"] == "yes" and r["n"] == "6" and r["k"] == "2" for r in good)
    assert all(float(r["T/LB"]) >= 1 - 1e-9 and float(r["T"]) > 0 for r in good)
    # the same file planned alone gives the same mission
    one = CliRunner().invoke(main, ["plan", str(fields / "field03.csv"), "--uavs", "2", "--out", str(tmp_path / "one"),
                                    "--algorithm", "FHF", "--json"])
    alone = json.loads(one.stdout)
    batch = json.loads((out / "field03" / "plan.json").read_text())
    assert alone["completion_time_s"] == batch["completion_time_s"]
    assert abs(batch["completion_time_s"] - float(rows[3]["T"])) < 1e-3


def test_a_glob_and_repeated_names(tmp_path):
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        _field(tmp_path / d / "site.csv", ord(d))
    res = CliRunner().invoke(main, ["plan-batch", str(tmp_path / "*" / "site.csv"), "-k", "1", "--out",
                                    str(tmp_path / "out"), "--jobs", "1", "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)["rows"]
    assert [r["mission"] for r in rows] == [str(p) for p in mission_dirs(["a/site.csv", "b/site.csv"],
                                                                         tmp_path / "out")]
    assert all(r["error"] is None for r in rows)


def test_nothing_to_plan_is_one_line(tmp_path):
    res = CliRunner().invoke(main, ["plan-batch", str(tmp_path / "none-*.csv"), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "gcs: error:" in res.output and "matches no file" in res.output
    assert not (tmp_path / "o").exists()


def _batch(fields, out):
    return CliRunner().invoke(main, ["plan-batch", str(fields), "-k", "1", "--out", str(out), "--jobs", "1",
                                     "--algorithm", "FHF"])


def test_an_earlier_batch_is_replaced_whole_and_any_other_folder_refused(tmp_path):
    """Before: a second plan-batch into its own --out was refused ('a folder with other files and no plan.json'),
    while gcs plan replaces its own earlier folder."""
    fields, out = tmp_path / "fields", tmp_path / "out"
    fields.mkdir()
    for name in ("a", "b"):
        _field(fields / f"{name}.csv", ord(name))
    assert _batch(fields, out).exit_code == 0
    (fields / "b.csv").unlink()
    _field(fields / "c.csv", 3)
    res = _batch(fields, out)
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == ["a", "c", "summary.csv"]  # b's old folder is gone
    with open(out / "summary.csv") as fh:
        assert [r["mission"] for r in csv.DictReader(fh)] == [str(out / "a"), str(out / "c")]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]  # no temporary folder left
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    res = _batch(fields, other)
    assert res.exit_code == 2 and "no plan-batch summary.csv: not replacing it" in res.stderr
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]


def test_an_interrupted_batch_leaves_the_earlier_folder_as_it_was(tmp_path, monkeypatch):
    import gcs.mission.batch

    fields, out = tmp_path / "fields", tmp_path / "out"
    fields.mkdir()
    _field(fields / "a.csv", 1)
    assert _batch(fields, out).exit_code == 0
    before = (out / "summary.csv").read_text()
    _field(fields / "b.csv", 2)
    monkeypatch.setattr(gcs.mission.batch, "summary_csv", lambda rows: (_ for _ in ()).throw(KeyboardInterrupt))
    _batch(fields, out)
    assert (out / "summary.csv").read_text() == before and sorted(p.name for p in out.iterdir()) == ["a", "summary.csv"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]
