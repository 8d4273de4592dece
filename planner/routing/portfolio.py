"""Both cores on one routing budget: the annealing here, the iterated local search in a second process.

``solve_mtsp`` with a wall-clock budget anneals (``planner.routing.sisr``) in this process and, when a second
worker is allowed, starts the iterated local search of its step 4 (ruin, recreate, local search after every
move, threshold acceptance) on the same instance in a spawned process with the same deadline; the better plan
(longest route, then total) is kept. The two are complementary, measured on TSPLIB under issue 14: the
annealing escapes the basins the local search stays in (berlin52 m = 3: 3069.59 against 3149.82), and the
local search after every move wins on clustered instances with a tight budget (pr152 m = 3). A spawned process
rather than a fork: the parent may hold threads (BLAS, a Dask client), and a fork would copy their locks.
If the process cannot start, the annealing alone answers. The child reports its own plan; nothing is shared.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["start_local_search", "collect", "MIN_PARALLEL_S"]

#: Budgets shorter than this stay in one process: spawning and importing the router take about a second on a
#: busy machine, which a short budget cannot repay.
MIN_PARALLEL_S = 4.0


def _local_search_worker(conn, points, depot, service, k, speed, seed, end_epoch_s, time_matrix, initial):
    from planner.routing.mtsp import solve_mtsp

    # the deadline travels as epoch seconds: perf_counter's origin is per process
    seconds = max(0.1, end_epoch_s - time.time())
    sol = solve_mtsp(points, depot, service, k, speed, rng=np.random.default_rng(seed), time_budget_s=seconds,
                     time_matrix=time_matrix, initial_routes=initial, search="ils")
    try:
        conn.send(([list(r) for r in sol.routes], list(sol.costs), sol.iterations))
    except (BrokenPipeError, OSError):  # the parent stopped waiting (``collect``'s grace): its answer stands
        pass
    conn.close()


def start_local_search(points, depot, service, k, speed, seed, deadline, time_matrix=None, initial=None):
    """Start the iterated local search in a spawned process to end by ``deadline`` (``time.perf_counter``);
    returns a handle for ``collect``, or None when it cannot start or the time left is too short."""
    seconds = deadline - time.perf_counter()
    if seconds < MIN_PARALLEL_S:
        return None
    try:
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        recv, send = ctx.Pipe(duplex=False)
        # the child pays its own start-up out of the same deadline, less the time to send its answer back
        proc = ctx.Process(target=_local_search_worker, daemon=True,
                           args=(send, np.asarray(points), np.asarray(depot), np.asarray(service), k, speed, seed,
                                 time.time() + seconds - 0.3, time_matrix, initial))
        proc.start()
        send.close()
    except (OSError, RuntimeError, ImportError):
        return None
    return proc, recv, deadline


def collect(handle, grace_s: float = 0.5):
    """The child's (routes as point indices, costs, iterations), or None if it failed or has not answered
    ``grace_s`` after the deadline (a start-up slowed by a busy machine): it is then stopped, so the budget
    holds."""
    if handle is None:
        return None
    proc, recv, deadline = handle
    try:
        if recv.poll(max(0.0, deadline - time.perf_counter()) + grace_s):
            return recv.recv()
        return None
    except (EOFError, OSError):  # the child died: the annealing's answer stands
        return None
    finally:
        recv.close()
        if proc.is_alive():
            proc.terminate()
        proc.join(1.0)
