"""Hovering and fly-collection time allocation on fixed routes (Section 5, Eqs. (27)-(33)), and FLY = FHF + it.

With the routes fixed and every leg cut into pieces of at most mu_max (``planner.model.discretize``), the paper's
problem becomes a linear programme once TDMA is read as time shares (a drone hears one sensor at a time,
Eqs. (29)-(30), so on a stop or a piece the sensors' shares add up to at most its duration):

    minimise T over  a_mj >= 0 (seconds sensor j transmits while the drone hovers at stop m),
                     b_pj >= 0 (seconds sensor j transmits while the drone flies piece p)
    s.t.  sum_m R(d_mj) a_mj + sum_p R(far_pj) b_pj >= C_j        for every sensor j      (28)
          sum_j b_pj <= pi_p = mu_p / v                          for every piece p       (33)
          sum_j a_mj <= T_H,m (the input plan's hover time)     for every stop m        (32)
          F_i + sum_{m on route i} sum_j a_mj <= T               for every drone i       (18)

The new hover time of a stop is the sum of its shares. Pairs exist only within r (Eq. (31)): at a stop when the
sensor is within r of it, on a piece when the whole piece is. By default a sensor may be served at any stop
within r of one route (``serve="any"``), a superset of the paper's per-hover-point assignment
(``serve="assigned"`` keeps each sensor to the stops that served it in the input plan). The input plan's own
schedule is a feasible point whenever it served each sensor from one route (FHF's and OPT's do), so the optimum
then never exceeds its T.

One UAV per sensor (Section 3, Eq. (16): sum_i f_ij(t) <= 1, a sensor transmits to at most one UAV at a time).
The LP has no clock - when a stop is reached depends on the hovers it chooses - so it keeps Eq. (16) by
construction: each sensor is served by one route only, its *owner*, the route that delivered most of its data
in the input plan (or, for one it did not serve, a route with a stop within r of it).

Two entry points: ``allocate_routes`` returns the LP's own answer as an ``Allocation`` (its plan, or why there is
none) and judges nothing, so a caller whose input hover times are not achievable (routes moved since they were
computed) can compare the result with whatever it likes; ``allocate`` is the paper's use: if the LP fails or its
answer is not better than the input plan, the input is returned unchanged and ``settings["allocation"]`` says why.

``fine`` (an ``AdaptivePieces``, GCS's choice; default None, the paper's uniform pieces) cuts the pieces finer
where a route's own sensors' rates change fast (``planner.model.discretize``), and, with ``cap_hover=False``,
keeps on each piece only its ``top`` best sensors, except sensors no stop of their route can serve, which keep
all their pieces: without a hover cap a sensor with a stop is always served, and dropping other sensors' pairs
only frees the others' pieces, so the restricted LP is feasible whenever the full one is.

A second pass (``balance=True``) keeps T and minimises the total hover time, so drones that are not critical
do not hover longer than they need to.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np
from scipy.spatial import cKDTree

from planner.model.discretize import (DEFAULT_MU_MAX_M, AdaptivePieces, best_pairs, piece_sensor_pairs, refine_pieces,
                                      route_pieces)
from planner.model.plan import Collection, Plan, PlanError, Stop, check_plan, make_plan, make_route
from planner.model.problem import Problem

__all__ = ["allocate", "allocate_routes", "Allocation", "Serve", "fly", "SERVE_MODES"]


class Serve(str, Enum):
    """Which stops may serve a sensor: any stop within r (``ANY``) or only those that served it (``ASSIGNED``)."""

    ANY = "any"
    ASSIGNED = "assigned"


SERVE_MODES = tuple(m.value for m in Serve)


@dataclass(frozen=True)
class Allocation:
    """The LP's answer on fixed routes: ``plan`` (checked by ``check_plan``) or None, and ``reason`` when None."""

    plan: Plan | None
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.plan is not None

_MBIT = 1e6  # the LP works in seconds and megabits, so its coefficients stay near 1
_DROP_S = 1e-6  # shares shorter than this are dropped (and the loss repaired)


def _stop_pairs(problem, plan, tree, serve):
    """(stop index, sensor index, ground distance m) of every (stop, sensor) pair the LP may use."""
    xy = problem.sensors_xy
    r = problem.radius * (1 + 1e-9)  # the tolerance collected_bits accepts
    stops = [s for route in plan.routes for s in route.stops]
    m_list, j_list = [], []
    for m, s in enumerate(stops):
        js = tree.query_ball_point(s.xy, r) if serve is Serve.ANY else list(s.sensors)
        m_list.append(np.full(len(js), m, int))
        j_list.append(np.asarray(js, int))
    if not stops:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    m = np.concatenate(m_list)
    j = np.concatenate(j_list)
    pos = np.array([[s.x, s.y] for s in stops]).reshape(-1, 2)
    d = np.hypot(*(xy[j] - pos[m]).T) if len(j) else np.zeros(0)
    keep = d <= r
    m, j, d = m[keep], j[keep], d[keep]
    order = np.lexsort((j, m))
    return m[order], j[order], d[order]


def _owners(problem, plan) -> np.ndarray:
    """(n,) the route (0-based) that serves each sensor: the one that delivered most of its bits in the input
    plan; for a sensor the input did not serve, a route with a stop within r of it; -1 for sensors with no data."""
    from planner.model.plan import collected_bits

    k = len(plan.routes)
    bits = np.vstack([collected_bits(problem, replace(plan, routes=(r,))) for r in plan.routes]) if k else \
        np.zeros((0, problem.n))
    near = np.zeros((k, problem.n), bool)
    r = problem.radius * (1 + 1e-9)
    for i, route in enumerate(plan.routes):
        if route.stops:
            pos = np.array([s.xy for s in route.stops])
            d = np.hypot(problem.sensors_xy[:, None, 0] - pos[None, :, 0], problem.sensors_xy[:, None, 1] - pos[None, :, 1])
            near[i] = (d <= r).any(axis=1)
    score = np.where(bits.max(axis=0, initial=0.0) > 0, bits, near.astype(float)) if k else bits
    owner = np.argmax(score, axis=0) if k else np.zeros(problem.n, int)
    owner[problem.data_bits <= 0] = -1
    return owner


def _solve_lp(c, a_ub, b_ub, t_max=None):
    from scipy.optimize import linprog

    bounds = np.zeros((len(c), 2))
    bounds[:, 1] = np.inf
    if t_max is not None:
        bounds[0, 1] = t_max
    return linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")


def allocate(problem: Problem, plan: Plan, *, mu_max_m: float = DEFAULT_MU_MAX_M, serve: Serve | str = Serve.ANY,
             cap_hover: bool = True, balance: bool = True, fine: AdaptivePieces | None = None) -> Plan:
    """The plan's routes with hover and fly-collection times re-allocated by the Section 5 LP, or the input plan
    (``settings["allocation"]`` says why) when the LP fails or is not better.

    ``cap_hover=False`` drops Eq. (32) (a stop may hover longer than in the input plan); the result is still
    never worse than the input. Visit-all problems (fixed service times) are returned unchanged.
    """
    started = time.perf_counter()
    res = allocate_routes(problem, plan, mu_max_m=mu_max_m, serve=serve, cap_hover=cap_hover, balance=balance,
                          fine=fine)
    reason = res.reason
    if res.ok and res.plan.completion_time_s <= plan.completion_time_s:
        return res.plan
    if res.ok:
        reason = "LP answer not better than the input"
    base = dict(plan.settings)
    base.update(mu_max_m=mu_max_m, serve=Serve(serve).value, cap_hover=cap_hover,
                input_time_s=plan.completion_time_s, allocation=f"input kept: {reason}",
                lp_time_s=time.perf_counter() - started)
    return replace(plan, settings=tuple(sorted(base.items())))


def allocate_routes(problem: Problem, plan: Plan, *, mu_max_m: float = DEFAULT_MU_MAX_M,
                    serve: Serve | str = Serve.ANY, cap_hover: bool = True, balance: bool = True,
                    fine: AdaptivePieces | None = None) -> Allocation:
    """The Section 5 LP on the plan's routes (module docstring), not compared with the input plan's T: the
    ``Allocation`` holds the checked LP plan, or the reason there is none."""
    from scipy import sparse

    try:
        serve = Serve(serve)
    except ValueError:
        raise ValueError(f"serve must be one of {SERVE_MODES}, not {serve!r}") from None
    started = time.perf_counter()
    base = dict(plan.settings)
    base.update(mu_max_m=mu_max_m, serve=serve.value, cap_hover=cap_hover, input_time_s=plan.completion_time_s)
    base.pop("pieces", None)
    if fine is not None:
        base.update(pieces=f"adaptive loss {fine.loss_m:g} m, min {fine.min_m:g} m, top {fine.top}")

    if problem.visit_all:
        return Allocation(None, "visit-all service times are fixed")

    xy = problem.sensors_xy
    ch = problem.channel()
    v = problem.params.speed_mps
    need = problem.data_bits / _MBIT  # (n,) Mbit
    tree = cKDTree(xy)
    routes = plan.routes
    k = len(routes)
    stops = [s for route in routes for s in route.stops]
    stop_route = np.repeat(np.arange(k), [len(r.stops) for r in routes])
    cap = np.array([s.hover_s for s in stops])

    owner = _owners(problem, plan)
    sm, sj, sd = _stop_pairs(problem, plan, tree, serve)
    mine = (owner[sj] < 0) | (owner[sj] == stop_route[sm])  # Eq. (16): only the owner route serves a sensor
    sm, sj, sd = sm[mine], sj[mine], sd[mine]
    s_rate = ch.rate(sd) / _MBIT if len(sd) else np.zeros(0)
    # with ``fine`` and no hover cap: the sensors no stop serves keep all their pieces (module docstring)
    flight_only = None
    if fine is not None and fine.top and not cap_hover:
        flight_only = np.ones(problem.n, bool)
        flight_only[sj] = False

    # Flight pieces of every route, numbered globally.
    pp, pj, pf = [], [], []
    piece_time, piece_data = [], []
    offset = 0
    for i, route in enumerate(routes):
        pieces = route_pieces(plan.depot_xy, [s.xy for s in route.stops], mu_max_m, reach=(xy, problem.radius))
        if fine is not None:
            own = xy[(owner == i) & (problem.data_bits > 0)]
            pieces = refine_pieces(pieces, own, ch.rate, problem.radius, fine)
        p, j, far = piece_sensor_pairs(pieces, xy, problem.radius, tree)
        keep = (owner[j] < 0) | (owner[j] == i)  # Eq. (16)
        p, j, far = p[keep], j[keep], far[keep]
        if flight_only is not None:
            p, j, far = best_pairs(p, j, far, fine.top, flight_only)
        pp.append(p + offset)
        pj.append(j)
        pf.append(far)
        piece_time.append(pieces.length_m / v)
        piece_data.append((pieces, offset))
        offset += len(pieces)
    pp = np.concatenate(pp) if pp else np.zeros(0, int)
    pj = np.concatenate(pj) if pj else np.zeros(0, int)
    pf = np.concatenate(pf) if pf else np.zeros(0)
    piece_time = np.concatenate(piece_time) if piece_time else np.zeros(0)
    p_rate = ch.rate(pf) / _MBIT if len(pf) else np.zeros(0)

    na, nb = len(sm), len(pp)
    col_a = 1 + np.arange(na)
    col_b = 1 + na + np.arange(nb)
    rows, cols, vals, rhs = [], [], [], []
    row = 0
    if cap_hover:  # Eq. (32)
        rows += [row + sm]
        cols += [col_a]
        vals += [np.ones(na)]
        rhs.append(cap)
        row += len(stops)
    # Eq. (33): TDMA on each flight piece.
    rows += [row + pp]
    cols += [col_b]
    vals += [np.ones(nb)]
    rhs.append(piece_time)
    row += len(piece_time)
    # Eq. (28): every sensor's data.
    rows += [row + sj, row + pj]
    cols += [col_a, col_b]
    vals += [-s_rate, -p_rate]
    rhs.append(-need)
    row += problem.n
    # Eq. (18): each drone's flight plus hover time is at most T.
    rows += [row + stop_route[sm], row + np.arange(k)]
    cols += [col_a, np.zeros(k, int)]
    vals += [np.ones(na), -np.ones(k)]
    rhs.append(-np.array([r.flight_time_s for r in routes]))
    row += k
    a_ub = sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(row, 1 + na + nb))
    b_ub = np.concatenate(rhs)

    c = np.zeros(1 + na + nb)
    c[0] = 1.0
    res = _solve_lp(c, a_ub, b_ub)
    if res.status != 0:
        return Allocation(None, f"LP {res.message}")
    t_star = float(res.x[0])
    x = res.x
    if balance and na:
        c2 = np.zeros_like(c)
        c2[col_a] = 1.0
        res2 = _solve_lp(c2, a_ub, b_ub, t_max=t_star + 1e-6)
        if res2.status == 0:
            x = res2.x

    a = np.where(x[col_a] >= _DROP_S, x[col_a], 0.0)
    b = np.where(x[col_b] >= _DROP_S, x[col_b], 0.0)
    # TDMA on a piece may be over by the solver's tolerance: scale back into the piece.
    used = np.bincount(pp, weights=b, minlength=len(piece_time))
    over = used > piece_time
    if np.any(over):
        b *= np.where(over, piece_time / np.where(used > 0, used, 1.0), 1.0)[pp]
    # Repair what dropping and tolerances lost: top up at the sensor's best-rate stop pair.
    got = np.bincount(sj, weights=s_rate * a, minlength=problem.n).astype(float)  # float even with no stop pairs
    got += np.bincount(pj, weights=p_rate * b, minlength=problem.n)
    short = np.flatnonzero(got < need * (1 - 1e-8))  # check_plan allows 1e-6 relative
    for j in short:
        mine = np.flatnonzero(sj == j)
        if len(mine) == 0:
            return Allocation(None, f"sensor {j} has no stop within r to repair its share")
        best = mine[np.argmax(s_rate[mine])]
        a[best] += (need[j] * (1 + 1e-9) - got[j]) / s_rate[best]

    # Pairs are sorted by stop (and pieces by route), so each stop's and route's share is one slice.
    kept_a = np.flatnonzero(a > 0)
    stop_cut = np.searchsorted(sm[kept_a], np.arange(len(stops) + 1))
    kept_b = np.flatnonzero(b > 0)
    new_routes = []
    m = 0
    for i, route in enumerate(routes):
        pieces, off = piece_data[i]
        new_stops = []
        for s in route.stops:
            mine = kept_a[stop_cut[m]:stop_cut[m + 1]]
            m += 1
            shares = tuple(a[mine].tolist())
            new_stops.append(Stop(s.x, s.y, float(sum(shares)), tuple(sj[mine].tolist()), shares))
        lo, hi = np.searchsorted(pp[kept_b], [off, off + len(pieces)])
        mine = kept_b[lo:hi]
        local = pp[mine] - off
        colls = tuple(
            Collection(leg, (x0, y0), (x1, y1), j, t)
            for leg, x0, y0, x1, y1, j, t in zip(
                pieces.leg[local].tolist(), *pieces.start[local].T.tolist(), *pieces.end[local].T.tolist(),
                pj[mine].tolist(), b[mine].tolist()))
        new_routes.append(make_route(plan.depot_xy, new_stops, v, colls))

    base.update(allocation="lp", lp_time_s=time.perf_counter() - started, lp_variables=1 + na + nb)
    out = make_plan(problem, plan.algorithm, new_routes, **base)
    try:
        check_plan(problem, out)
    except PlanError as exc:
        return Allocation(None, f"LP plan failed its check ({exc})")
    return Allocation(out)


def fly(problem: Problem, rng: np.random.Generator, time_budget_s: float | None = None) -> Plan:
    """FLY (Sections 4-5): FHF's hover points, tour and split, then the time allocation LP on its routes."""
    from planner.paper.fhf import fhf

    plan = allocate(problem, fhf(problem, rng, time_budget_s))
    return replace(plan, algorithm="FLY")
