"""`gcs bench link --scheduler`: the runs on a Dask cluster (gcs.parallel, as bench compare and fading), each
run with its own vehicle, radio and MAVSDK in a worker; a seeded run gives the same outcome wherever it runs."""

import json

import pytest
from click.testing import CliRunner

from gcs.cli import main

pytest.importorskip("distributed")

ARGS = ["bench", "link", "--loss", "0", "--items", "10", "--runs", "2", "--method", "ours", "--firmware", "px4",
        "--json"]


def test_bench_link_runs_on_a_cluster(cluster):
    result = CliRunner().invoke(main, ARGS + ["--scheduler", cluster.scheduler_address])
    assert result.exit_code == 0, result.output
    (row,) = json.loads(result.stdout[result.stdout.index("["):])
    assert (row["method"], row["runs"], row["ok"], row["false_ok"]) == ("ours", 2, 2, 0)
    assert row["scheduler"] == cluster.scheduler_address and row["jobs"] is None
    assert row["uploads"] == 2 and row["downloads"] == 2  # no loss: one transfer each way per run


def test_bench_link_refuses_jobs_with_a_scheduler():
    result = CliRunner().invoke(main, ["bench", "link", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"])
    assert result.exit_code == 2
    assert "--jobs" in result.output and "--scheduler" in result.output and len(result.output.strip().splitlines()) == 1


def test_a_worker_that_cannot_see_the_mission_folder_flies_the_callers_bytes(tmp_path, monkeypatch):
    """A remote worker used to rebuild the mission from its own templates in a new temporary folder per run;
    it now writes the caller's files once, in a folder named by their hash, and every run shares it."""
    import tempfile

    from gcs.bench import link

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "worker-tmp"))
    (tmp_path / "worker-tmp").mkdir()
    folder = link._mission_folder(tmp_path / "caller", 12, "px4")
    files = link._folder_files(folder)
    assert {n for n, _ in files} == {"plan.json", "uav-1.plan"}
    assert link._materialise(folder, files) == folder  # seen here: used as it is
    elsewhere = tmp_path / "gone" / folder.name
    first = link._materialise(elsewhere, files)
    assert first != elsewhere and link._folder_files(first) == files
    assert link._materialise(elsewhere, files) == first  # the next run reuses it
    assert len(list((tmp_path / "worker-tmp").iterdir())) == 1
    other = link._materialise(elsewhere, files[:1] + ((files[1][0], files[1][1] + b" "),))
    assert other != first and len(list((tmp_path / "worker-tmp").iterdir())) == 2


def test_the_test_cluster_takes_no_fixed_dashboard_port(cluster):
    """Port 8787 is distributed's default for the scheduler's HTTP server, dashboard or not: a fixed port
    collides with any other cluster on the machine (a "Port 8787 is already in use" warning in the suite)."""
    assert cluster.scheduler.http_server.port != 8787
