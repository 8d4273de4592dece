"""Sweeps on a Dask cluster: the same rows as a local run, and a worker killed mid-sweep costs no row.

A ``LocalCluster`` of two worker processes (each under a nanny, which restarts a killed worker) on this
machine; ``gcs bench compare`` runs on it through ``--scheduler`` exactly as it would on remote machines.
"""

import csv
import json
import os
import signal

import numpy as np
import pytest
from click.testing import CliRunner

from gcs.cli import main

distributed = pytest.importorskip("distributed")  # the cluster fixture: tests/gcs/bench/conftest.py

ARGS = ["bench", "compare", "--seeds", "2", "--figures", "5", "--values", "10,20", "--no-data-sweep", "--no-flight",
        "--json"]  # the flight-true table is planned locally, not swept: it would only cost time here


def _rows(path):
    with open(path) as fh:
        return [{k: v for k, v in r.items() if k != "plan_time_s"} for r in csv.DictReader(fh)]


def test_compare_on_a_cluster_writes_the_local_rows(cluster, tmp_path):
    local = CliRunner().invoke(main, ARGS + ["--out", str(tmp_path / "local"), "--jobs", "1"])
    assert local.exit_code == 0, local.output
    remote = CliRunner().invoke(main, ARGS + ["--out", str(tmp_path / "dask"), "--scheduler",
                                              cluster.scheduler_address])
    assert remote.exit_code == 0, remote.output
    a, b = _rows(tmp_path / "local" / "compare.csv"), _rows(tmp_path / "dask" / "compare.csv")
    algs = {r["algorithm"] for r in a}
    assert {"FLY", "FHF", "GCS"} <= algs and len(a) == 2 * 2 * len(algs) and a == b


def test_a_killed_worker_costs_no_row(cluster, tmp_path):
    from gcs.bench.compare import run_compare

    client = distributed.Client(cluster.scheduler_address, set_as_default=False)
    pids = list(client.run(os.getpid).values())
    client.close()
    killed = []

    def kill_one_after_the_first_row(_):
        if not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    res = run_compare(2, ("FLY", "FHF", "GCS"), (5,), (), 2.0, scheduler=cluster.scheduler_address,
                      progress=kill_one_after_the_first_row, out_dir=tmp_path, values={10, 20})
    assert killed
    assert [(r.x, r.seed, r.algorithm) for r in res.runs] == [(x, s, a) for x in (10, 20) for s in (0, 1)
                                                             for a in ("FLY", "FHF", "GCS")]
    assert len(_rows(tmp_path / "compare.csv")) == 12


def test_scheduler_with_jobs_is_refused(tmp_path):
    res = CliRunner().invoke(main, ARGS + ["--out", str(tmp_path), "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"])
    assert res.exit_code == 2 and "gcs: error: --jobs:" in res.output


def test_an_unreachable_scheduler_is_one_line(tmp_path, monkeypatch):
    import gcs.parallel

    monkeypatch.setattr(gcs.parallel, "CONNECT_TIMEOUT_S", 1.0)
    res = CliRunner().invoke(main, ARGS + ["--out", str(tmp_path / "x"), "--scheduler", "tcp://127.0.0.1:9"])
    assert res.exit_code == 2 and "gcs: error: --scheduler: cannot reach" in res.output
    assert not (tmp_path / "x").exists()


def test_without_dask_scheduler_says_what_to_install(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    res = CliRunner().invoke(main, ARGS + ["--out", str(tmp_path), "--scheduler", "tcp://127.0.0.1:8786"])
    assert res.exit_code == 2
    assert res.output.strip().splitlines()[-1] == ("gcs: error: --scheduler: needs Dask distributed: pip install -e "
                                                   "'.[cluster]' (or: pip install 'dask[distributed]')")


def test_gcs_plan_sends_the_sectors_to_the_cluster(cluster, tmp_path, monkeypatch):
    import planner.gcs.partition

    monkeypatch.setattr(planner.gcs.partition, "ROUND_SENSORS", 0)  # one round of sectors keeps the test short
    rng = np.random.default_rng(11)
    lat, lon = 41.9 + rng.uniform(0, 0.12, 450), -93.7 + rng.uniform(0, 0.16, 450)
    field = tmp_path / "field.csv"
    field.write_text("id,lat,lon\n" + "".join(f"S{i},{a:.6f},{b:.6f}\n" for i, (a, b) in enumerate(zip(lat, lon))))
    docs = []
    for extra in (["--jobs", "1"], ["--scheduler", cluster.scheduler_address]):
        res = CliRunner().invoke(main, ["plan", str(field), "-k", "2", "--out", str(tmp_path / extra[0][2:]),
                                        "--json"] + extra)
        assert res.exit_code == 0, res.output
        docs.append(json.loads(res.stdout))
    assert docs[0]["completion_time_s"] == docs[1]["completion_time_s"]
    assert [u["hover_points"] for u in docs[0]["uavs"]] == [u["hover_points"] for u in docs[1]["uavs"]]


def test_a_dask_worker_address_is_refused_as_not_the_scheduler(cluster):
    from gcs.errors import GcsInputError
    from gcs.parallel import executor

    worker = next(iter(cluster.workers.values())).worker_address
    with pytest.raises(GcsInputError, match=r"is open but is not a Dask scheduler \(a Dask Worker"):
        with executor(scheduler=worker):
            pass
    with executor(scheduler=cluster.scheduler_address) as ex:  # the scheduler itself passes
        assert ex is not None
