import csv
import json

import numpy as np
from click.testing import CliRunner

from gcs.bench.paper import CSV_COLUMNS, FIGURES, instance
from gcs.cli import main
from planner.paper.opt import MAX_SENSORS


def test_instances_are_seeded_and_follow_the_sweep():
    a, b = instance(7, 300, 2), instance(7, 300, 2)
    assert np.array_equal(a.sensors_xy, b.sensors_xy)
    assert a.radius == 300 and a.n == 120 and a.k == 3
    assert not np.array_equal(instance(7, 300, 3).sensors_xy, a.sensors_xy)
    big = instance(8, 10, 0)
    assert np.all((big.sensors_xy >= 0) & (big.sensors_xy <= 10_000))
    assert tuple(big.depot_xy) == (5000.0, 5000.0)
    assert [instance(6, k, 0).k for k in FIGURES[6].xs] == list(range(1, 11))


def test_bench_paper_writes_the_csv_and_fly_never_loses_to_fhf(tmp_path):
    out = tmp_path / "bench"
    result = CliRunner().invoke(main, ["bench", "paper", "--figure", "5", "--seeds", "1", "--jobs", "1",
                                       "--algorithms", "FLY,FHF,OPT", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["figure"] == 5
    with open(out / "figure5.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0].keys()) == CSV_COLUMNS
    by = {(int(r["x"]), r["algorithm"]): float(r["completion_time_s"]) for r in rows}
    for n in FIGURES[5].xs:
        assert by[(n, "FLY")] <= by[(n, "FHF")] * (1 + 1e-9)
        assert ((n, "OPT") in by) == (n <= MAX_SENSORS)
    assert by[(10, "OPT")] <= by[(10, "FHF")] * (1 + 1e-9)
    assert all(float(r["lower_bound_s"]) <= float(r["completion_time_s"]) * (1 + 1e-9) for r in rows)


def test_bench_paper_refuses_an_unknown_algorithm(tmp_path):
    result = CliRunner().invoke(main, ["bench", "paper", "--figure", "5", "--algorithms", "FLY,NOPE",
                                       "--out", str(tmp_path / "b")])
    assert result.exit_code == 2
    assert "NOPE" in result.output
    assert not (tmp_path / "b").exists()


def test_bench_paper_refuses_a_data_size_that_is_not_a_number(tmp_path):
    # click's FloatRange let nan and inf through: the sweep then died in a worker with a traceback (exit 1)
    for value, words in (("nan", "not a number"), ("inf", "not a finite number")):
        result = CliRunner().invoke(main, ["bench", "paper", "--figure", "5", "--seeds", "1",
                                           "--data-mbit", value, "--out", str(tmp_path / "b")])
        assert result.exit_code == 2, result.output
        assert f"gcs: error: --data-mbit: '{value}' is {words}" in result.output
        assert "Traceback" not in result.output and not (tmp_path / "b").exists()


def test_bench_paper_refuses_an_empty_algorithm_list(tmp_path):
    result = CliRunner().invoke(main, ["bench", "paper", "--figure", "5", "--algorithms", " , ",
                                       "--out", str(tmp_path / "b")])
    assert result.exit_code == 2 and "--algorithms" in result.output and "no algorithm" in result.output
    assert not (tmp_path / "b").exists()
