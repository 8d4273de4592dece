"""Where independent pieces of work run: here, on a local process pool, or on a Dask cluster.

``executor(jobs=N)`` is a ``concurrent.futures`` process pool of N workers (N = 1 runs in this process, no
pool); ``executor(scheduler="tcp://host:8786")`` is a Dask distributed ``Client`` (which speaks the same
``concurrent.futures`` interface) connected to a running scheduler. Both give ``map_unordered`` (results as they
complete, with the caller's keys) and ``map`` (results in input order). Functions and arguments are pickled: a
function must be defined at a module's top level, and on a cluster every worker needs gcs installed.

On Dask each task may be retried (``RETRIES``): a worker that dies mid-task costs only that task, which the
scheduler runs again on another worker. Dask is an optional extra (``pip install -e '.[cluster]'``); asking for
a scheduler without it is refused in one line that says what to install.
"""

from __future__ import annotations

import contextlib
import os

from gcs.errors import GcsInputError

__all__ = ["executor", "process_pool", "default_jobs", "check_backend", "RETRIES", "INSTALL_HINT"]

#: Times Dask re-runs a task whose worker died or which raised (a lost worker does not count against
#: ``distributed.scheduler.allowed-failures`` retries of a deterministic error more than this).
RETRIES = 2

#: How long to wait for the scheduler to answer before refusing ``--scheduler``.
CONNECT_TIMEOUT_S = 20.0

#: How long a port that accepts the connection has to answer Dask's handshake and ``identity`` as a scheduler:
#: a scheduler answers in milliseconds on a LAN and well under a second through an ssh tunnel; a port held
#: by something else (a web server, a silent service) would otherwise hang ``Client`` for good (measured: a
#: silent listener held ``gcs plan --scheduler`` 11 minutes, past Client's own 20 s timeout).
HANDSHAKE_TIMEOUT_S = 5.0

#: What ``--scheduler`` says when Dask is missing.
INSTALL_HINT = "needs Dask distributed: pip install -e '.[cluster]' (or: pip install 'dask[distributed]')"


def default_jobs() -> int:
    """Local workers when the user says nothing: up to 2 (what the benchmarks' figures were measured with)."""
    return max(1, min(2, os.cpu_count() or 1))


def check_backend(jobs: int | None, scheduler: str | None) -> None:
    """Refuse ``--jobs`` with ``--scheduler`` (the cluster decides its own parallelism), and ``--scheduler``
    without Dask installed, before any work starts."""
    if scheduler is None:
        return
    if jobs is not None:
        raise GcsInputError("give --jobs (local processes) or --scheduler (a Dask cluster), not both",
                            field="--jobs")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise GcsInputError(INSTALL_HINT, field="--scheduler") from None


#: Linux prctl(2) option: the signal a process gets when the thread that created it ends.
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    """Pool worker initializer: end this worker when the process that started it dies. A pool's workers
    otherwise outlive a parent that was killed (SIGKILL, or SIGTERM, whose default action skips the pool's
    shutdown), idle but holding memory, since each keeps its own copy of the task queue's write end open and
    never sees it close. Ctrl-C reaches the whole process group and needs no help."""
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: workers may outlive a killed parent, as before
        return
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)


def process_pool(jobs: int, *, spawn: bool = False):
    """A ``ProcessPoolExecutor`` of ``jobs`` workers that end with this process (``_die_with_parent``);
    ``spawn`` starts them fresh rather than forked (for callers holding threads and locks, e.g. MAVSDK's)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn") if spawn else None
    return ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_die_with_parent,
                               initargs=(os.getpid(),))


class _Inline:
    """jobs = 1: no pool, no pickling; exceptions surface with their own traceback."""

    def map_unordered(self, fn, items, keys=None):
        keys = range(len(items)) if keys is None else keys
        for key, item in zip(keys, items):
            yield key, fn(item)


class _Pool:
    """Up to ``jobs`` local processes, started at the first ``map`` and no more than it has items: a fork pool
    starts all its workers at once, so ``--jobs 64`` for 5 files would fork 59 processes that never work."""

    def __init__(self, jobs: int):
        self.jobs = jobs
        self.pool = None

    def map_unordered(self, fn, items, keys=None):
        from concurrent.futures import as_completed

        keys = list(range(len(items)) if keys is None else keys)
        if not items:
            return
        if self.pool is None:
            self.pool = process_pool(min(self.jobs, len(items)))
        futures = {self.pool.submit(fn, item): key for key, item in zip(keys, items)}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()

    def close(self):
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)


def _probe(address: str) -> None:
    """Refuse at once, in one line, a scheduler address that is malformed or where nothing listens (tcp, tls).
    ``Client`` would first wait ``CONNECT_TIMEOUT_S`` for it, and a client it failed to make then spends 40 s
    more closing itself on garbage collection and prints a traceback ("Exception ignored in Client.__del__")."""
    import socket

    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme not in ("tcp", "tls"):
            return  # another transport (inproc, ucx): Client tells
        host, port = parse_host_port(location)
    except ValueError as exc:
        raise GcsInputError(f"not a scheduler address: {address!r} ({exc}; expected tcp://host:8786)",
                            field="--scheduler") from None
    if not 0 < int(port) < 65536:
        raise GcsInputError(f"not a scheduler address: {address!r} (port {port} is not in 1-65535)",
                            field="--scheduler")
    try:
        with socket.create_connection((host or "127.0.0.1", int(port)), timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        raise GcsInputError(f"cannot reach the Dask scheduler at {address}: {exc.strerror or exc}",
                            field="--scheduler") from None
    kind = _identity(address, HANDSHAKE_TIMEOUT_S)
    if kind != "Scheduler":
        what = f"a Dask {kind}" if kind else f"no Dask scheduler answered within {HANDSHAKE_TIMEOUT_S:g} s"
        raise GcsInputError(f"{address} is open but is not a Dask scheduler ({what}; start one with "
                            "`dask scheduler` and give its tcp://host:8786)", field="--scheduler")


def _identity(address: str, timeout_s: float) -> str | None:
    """The ``type`` a Dask server at ``address`` gives for itself ("Scheduler", "Worker", ...), or None when what
    listens there does not finish Dask's handshake and ``identity`` within ``timeout_s``. Runs its own event
    loop in a thread, joined within the limit, so that neither a running loop nor a stuck peer holds it."""
    import asyncio
    import threading

    from distributed.comm import connect

    async def ask():
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s), timeout_s)
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), timeout_s)
            return await asyncio.wait_for(comm.read(), timeout_s)
        finally:
            comm.abort()

    box = {}

    def run():
        try:
            box["reply"] = asyncio.run(ask())
        except Exception:  # closed, garbage, timeout: not a Dask server
            box["reply"] = None

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(timeout_s * 3 + 1.0)
    reply = box.get("reply")
    return str(reply.get("type")) if isinstance(reply, dict) and reply.get("type") else None


class _Dask:
    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise GcsInputError(INSTALL_HINT, field="--scheduler") from None
        _probe(address)
        try:
            self.client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise GcsInputError(f"cannot reach the Dask scheduler at {address}: {exc}", field="--scheduler") \
                from None

    def map_unordered(self, fn, items, keys=None):
        from distributed import as_completed

        keys = list(range(len(items)) if keys is None else keys)
        if not items:
            return
        futures = self.client.map(fn, list(items), pure=False, retries=RETRIES)
        by = dict(zip(futures, keys))
        try:
            for fut in as_completed(futures, loop=self.client.loop):
                yield by[fut], fut.result()
        finally:
            self.client.cancel(futures)

    def close(self):
        self.client.close()


class _Executor:
    def __init__(self, backend):
        self._backend = backend

    def map_unordered(self, fn, items, keys=None):
        """(key, fn(item)) for every item as it completes; keys default to the items' positions."""
        return self._backend.map_unordered(fn, list(items), keys)

    def map(self, fn, items) -> list:
        """[fn(item) for item in items], in input order."""
        items = list(items)
        out = [None] * len(items)
        for i, r in self._backend.map_unordered(fn, items, None):
            out[i] = r
        return out


@contextlib.contextmanager
def executor(jobs: int | None = 1, scheduler: str | None = None):
    """A context with ``map`` and ``map_unordered`` over ``jobs`` local processes or a Dask cluster."""
    if scheduler is not None:
        backend = _Dask(scheduler)
    elif jobs is None or jobs <= 1:
        backend = _Inline()
    else:
        backend = _Pool(jobs)
    try:
        yield _Executor(backend)
    finally:
        close = getattr(backend, "close", None)
        if close:
            close()
