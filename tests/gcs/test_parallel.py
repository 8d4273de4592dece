"""gcs.parallel: inline, pool and the refusals; a large instance's sectors give the same plan on a pool."""

import numpy as np
import pytest

from gcs.errors import GcsInputError
from gcs.parallel import check_backend, executor
from planner.algorithms import solve
from planner.model.params import DEFAULT_DATA_MBIT
from planner.model.plan import check_plan
from planner.model.problem import Problem


def _cube(x):
    return x ** 3


@pytest.mark.parametrize("jobs", [1, 2])
def test_map_keeps_input_order(jobs):
    with executor(jobs=jobs) as ex:
        assert ex.map(_cube, [3, 1, 2]) == [27, 1, 8]
        assert sorted(ex.map_unordered(_cube, [2, 4], keys=["a", "b"])) == [("a", 8), ("b", 64)]


def test_jobs_with_a_scheduler_is_refused():
    with pytest.raises(GcsInputError, match="not both"):
        check_backend(2, "tcp://127.0.0.1:8786")
    check_backend(None, None)


def test_sectors_on_a_pool_give_the_sequential_plan(monkeypatch):
    import planner.gcs.partition

    monkeypatch.setattr(planner.gcs.partition, "ROUND_SENSORS", 1000)  # one rebalancing round: short, still tested
    side = np.sqrt(450 / (120 / 25e6))
    rng = np.random.default_rng(5)
    problem = Problem(rng.uniform(0, side, (450, 2)), DEFAULT_DATA_MBIT * 1e6, (side / 2, side / 2), 2)
    alone = solve(problem, "GCS", seed=2)
    with executor(jobs=2) as ex:
        pooled = solve(problem, "GCS", seed=2, sector_map=ex.map)
    check_plan(problem, pooled)
    assert dict(pooled.settings).get("partition_sectors") == 2
    assert pooled.completion_time_s == alone.completion_time_s
    assert [[tuple(s.xy) for s in r.stops] for r in pooled.routes] == [[tuple(s.xy) for s in r.stops]
                                                                        for r in alone.routes]


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as fh:
            return [int(c) for c in fh.read().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="prctl(PR_SET_PDEATHSIG) is Linux's")
def test_pool_workers_end_with_a_killed_parent_and_no_more_start_than_items():
    """A SIGKILLed (or SIGTERMed) `gcs bench ... --jobs N` used to leave its N pool workers running forever."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = ("import time\nfrom gcs.parallel import executor\n"
              "with executor(jobs=8) as ex:\n    ex.map(time.sleep, [60, 60])\n")
    parent = subprocess.Popen([sys.executable, "-c", script])
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 30
        while len(workers) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
            workers = _children(parent.pid)
        assert len(workers) == 2  # 2 items: 2 workers, not 8
        time.sleep(0.3)
        assert _children(parent.pid) == workers
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 10
        while any(map(_alive, workers)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(map(_alive, workers))
    finally:
        parent.kill()
        for w in workers:
            try:
                os.kill(w, signal.SIGKILL)
            except ProcessLookupError:
                pass


@pytest.mark.parametrize("address, says", [
    (None, "cannot reach the Dask scheduler at tcp://127.0.0.1:"),  # a port nothing listens on
    ("notaurl", "missing port number"), ("tcp://[::1", "not a scheduler address"),
    ("tcp://127.0.0.1:99999", "not in 1-65535"), ("tcp://no-such-host.invalid:8786", "cannot reach")])
def test_a_scheduler_nobody_answers_at_is_refused_at_once_in_one_line(address, says):
    """It took 20 s (the connect timeout) and, for a malformed address, a 40 s wait and a traceback from the
    failed Client's __del__ after the error line."""
    import socket
    import time

    pytest.importorskip("distributed")
    if address is None:
        with socket.socket() as sock:
            sock.bind(("127.0.0.1", 0))
            address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
    t0 = time.monotonic()
    with pytest.raises(GcsInputError, match="--scheduler") as err:
        with executor(scheduler=address):
            pass
    assert says in str(err.value) and "\n" not in str(err.value)
    assert time.monotonic() - t0 < 5.0


@pytest.mark.parametrize("talks", [False, True])
def test_an_open_port_that_is_not_a_dask_scheduler_is_refused_within_the_handshake_limit(monkeypatch, talks):
    """A silent listener held gcs plan --scheduler for good (11 minutes measured, past Client's 20 s timeout)."""
    import socket
    import threading
    import time

    import gcs.parallel

    pytest.importorskip("distributed")
    monkeypatch.setattr(gcs.parallel, "HANDSHAKE_TIMEOUT_S", 0.5)
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    held = []

    def serve():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            if talks:  # a web server's answer to bytes it does not understand
                conn.sendall(b"HTTP/1.0 400 Bad Request\r\n\r\n")
                conn.close()
            else:
                held.append(conn)

    threading.Thread(target=serve, daemon=True).start()
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    t0 = time.monotonic()
    try:
        with pytest.raises(GcsInputError, match="--scheduler") as err:
            with executor(scheduler=address):
                pass
    finally:
        server.close()
        for conn in held:
            conn.close()
    assert "is open but is not a Dask scheduler" in str(err.value) and "\n" not in str(err.value)
    assert time.monotonic() - t0 < 3.0
