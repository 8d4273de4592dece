"""SHP+LP, the practitioner's plan GCS has to beat: hover above every sensor, route the stops with the
project's own min-max router at its default effort (``planner.routing.mtsp``), then run the paper's Section 5
time-allocation LP on those routes (``planner.paper.allocate.allocate``, which keeps the routed schedule if
the LP does not improve it).

It differs from the paper's SHP (Section 6.2) only in the routing (min-max mTSP instead of ACO + k-cycles) and
in the LP afterwards, so it isolates what GCS gains from choosing stops and shaping paths.

SHP+LP-AP (``shp_lp_ap``) is the same plan with GCS's adaptive pieces in the LP (``options.PIECES``,
``planner.model.discretize``): beside GCS / SHP+LP it shows how much of GCS's gain is the discretisation alone.
"""

from __future__ import annotations

import numpy as np

from planner.gcs.clustering import assigned_schedule, cluster_stops, members_of, route_stops, stops_plan
from planner.model.plan import Plan
from planner.model.problem import Problem

__all__ = ["shp_lp", "shp_lp_ap"]


def shp_lp(problem: Problem, rng: np.random.Generator, time_budget_s: float | None = None) -> Plan:
    """SHP+LP (module docstring). ``time_budget_s`` is accepted for the common signature and not used: the
    router runs its default, seeded effort."""
    return _shp_lp(problem, rng, None, "SHP+LP")


def shp_lp_ap(problem: Problem, rng: np.random.Generator, time_budget_s: float | None = None) -> Plan:
    """SHP+LP with GCS's adaptive pieces in its LP (module docstring): the same routes as ``shp_lp`` on the
    same seed."""
    from planner.gcs.options import PIECES

    return _shp_lp(problem, rng, PIECES, "SHP+LP-AP")


def _shp_lp(problem: Problem, rng: np.random.Generator, fine, name: str) -> Plan:
    from dataclasses import replace

    from planner.paper.allocate import allocate

    stops, assign = cluster_stops(problem.sensors_xy, 0.0)
    if problem.visit_all:
        share = np.asarray(problem.stop_service_s(), float)
        hover = np.bincount(assign, weights=share, minlength=len(stops))
    else:
        hover, share = assigned_schedule(problem, stops, assign, problem.channel())
    routes = route_stops(problem, stops, hover, rng)
    members, shares = members_of(assign, len(stops), share)
    plan = allocate(problem, stops_plan(problem, stops, hover, routes, members, shares), fine=fine)
    return replace(plan, algorithm=name)
