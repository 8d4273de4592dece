"""The lean one-drone planner for the sectors of a large instance (``planner.gcs.partition``).

One cover chosen by a rule (sparse, stops on sensors within 0.8 r, when the data takes under ``SPARSE_BELOW_S``
at the best rate; else a stop on every sensor), routed, allocated and shrunk once. No FLY run (its Algorithm 1
cover is O(n^4)).

No pass-through waypoints at the sensors' circles (``planner.gcs.crossings``): a large field is as fast as its
slowest sector, and on the ones measured that sector gained nothing from them while the others multiplied
their stops (``gcs bench scale``, n = 10,000, k = 10: 2,867 stops with the lean plan as first written,
24,296 with the crossings, T 4209.4 s both; at n = 100,000 the peak memory went from 1.5 to 7.2 GB).
"""

from __future__ import annotations

import numpy as np

from planner.gcs.clustering import assigned_schedule, cluster_stops, members_of, route_stops, stops_plan
from planner.gcs.options import LEAN_EFFORT, REACH_FRAC, SPARSE_BELOW_S
from planner.gcs.shrink import shrink_refine
from planner.model.plan import Plan
from planner.model.problem import Problem
from planner.paper.allocate import Serve, allocate_routes

__all__ = ["lean_plan", "large_plan"]


def lean_plan(problem: Problem, rng) -> Plan:
    """The one-drone plan of a sector (module docstring)."""
    channel = problem.channel()
    sparse = float(np.mean(problem.data_bits)) / channel.best_rate < SPARSE_BELOW_S
    stops, assign = cluster_stops(problem.sensors_xy, 0.8 * problem.radius if sparse else 0.0, at_seed=True)
    hover, share = assigned_schedule(problem, stops, assign, channel)
    routes = route_stops(problem, stops, hover, rng, iterations=LEAN_EFFORT.routing_iterations)
    members, shares = members_of(assign, len(stops), share)
    plan = stops_plan(problem, stops, hover, routes, members, shares)
    res = allocate_routes(problem, plan, serve=Serve.ANY, cap_hover=False, balance=False)
    if res.ok and res.plan.completion_time_s <= plan.completion_time_s:
        plan = res.plan
    # No circle-crossing waypoints here: only the sectors that do not set T gain from them (the LP's pieces),
    # and on large fields they made the plan 8x the stops and 4.7x the memory (module docstring).
    return shrink_refine(problem, plan, rng, LEAN_EFFORT.routing_iterations, LEAN_EFFORT.rounds, REACH_FRAC,
                         crossings=False)


def large_plan(problem: Problem, rng, time_budget_s: float | None, sector_map=None) -> Plan:
    """Above ``partition.LARGE_N`` sensors: one angular sector per drone, each planned by ``lean_plan``
    (``sector_map`` may run the sectors in parallel: ``partition.partition_plan``)."""
    from dataclasses import replace

    from planner.gcs.partition import partition_plan

    plan = partition_plan(problem, rng, lean_plan, time_budget_s, rounds=3, sector_map=sector_map)
    return replace(plan, algorithm="GCS")
