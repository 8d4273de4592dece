"""Exact min-max split of a giant tour into at most k closed routes through the depot (vertex weights).

The paper's k-cycles split (Section 4.2) cuts the cycle at fixed fractions ``i/k`` of its weight; here the cut
points are optimal for the order given. A route serving the tour slice ``t_i .. t_j`` costs

    c(i, j) = (d(depot, t_i) + sum_{l=i}^{j-1} d(t_l, t_{l+1}) + d(t_j, depot)) / v + sum_{l=i}^{j} s(t_l),

flying time plus service (hover) time, Eq. (18). By the triangle inequality c(i, j) grows with j and shrinks
with i, so for a bound B the greedy "extend the current route while c <= B" uses the fewest routes; the least
feasible B is found by bisection and then tightened to the exact max route cost of the greedy cut, which is
one of the c(i, j) values. Cost O(m log(1/eps)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SplitResult", "split_tour", "segment_costs"]


@dataclass(frozen=True)
class SplitResult:
    """``cuts`` are start indices into the tour of each route (ascending, first 0); ``costs`` per route."""

    cuts: tuple[int, ...]
    costs: tuple[float, ...]

    @property
    def max_cost(self) -> float:
        return max(self.costs, default=0.0)

    def routes(self, tour) -> list[list[int]]:
        tour = list(tour)
        ends = list(self.cuts[1:]) + [len(tour)]
        return [tour[a:b] for a, b in zip(self.cuts, ends)]


class _Costs:
    """O(1) slice costs from prefix sums along the tour."""

    def __init__(self, tour_xy: np.ndarray, depot_xy: np.ndarray, service_s: np.ndarray, speed: float):
        step = np.hypot(*np.diff(tour_xy, axis=0).T) if len(tour_xy) > 1 else np.zeros(0)
        self.path = np.concatenate([[0.0], np.cumsum(step)]) / speed  # path time t_0 -> t_j
        self.serv = np.concatenate([[0.0], np.cumsum(service_s)])  # service of t_0 .. t_{j-1}
        self.home = np.hypot(*(tour_xy - depot_xy).T) / speed
        self.m = len(tour_xy)

    def cost(self, i: int, j: int) -> float:
        return float(self.home[i] + self.path[j] - self.path[i] + self.home[j] + self.serv[j + 1] - self.serv[i])


def segment_costs(tour_xy, depot_xy, service_s, speed: float = 1.0) -> np.ndarray:
    """(m, m) matrix of c(i, j) for i <= j (upper triangle; +inf below): for tests and small instances."""
    c = _Costs(np.asarray(tour_xy, float), np.asarray(depot_xy, float), np.asarray(service_s, float), speed)
    i, j = np.triu_indices(c.m)
    out = np.full((c.m, c.m), np.inf)
    out[i, j] = c.home[i] + c.path[j] - c.path[i] + c.home[j] + c.serv[j + 1] - c.serv[i]
    return out


def _greedy(c: _Costs, bound: float) -> list[int] | None:
    """Fewest-route cut under ``bound`` (start indices), or None if one vertex alone exceeds it."""
    cuts = [0]
    i = 0
    path, serv, home = c.path, c.serv, c.home
    for j in range(c.m):
        if home[i] + path[j] - path[i] + home[j] + serv[j + 1] - serv[i] > bound:
            if i == j:
                return None
            i = j
            cuts.append(j)
            if home[j] + home[j] + serv[j + 1] - serv[j] > bound:
                return None
    return cuts


def split_tour(tour_xy, depot_xy, service_s, k: int, speed: float = 1.0, rel_tol: float = 1e-10) -> SplitResult:
    """Cut the visiting order ``tour_xy`` (m, 2) into at most ``k`` contiguous routes minimising the longest."""
    tour_xy = np.asarray(tour_xy, float).reshape(-1, 2)
    c = _Costs(tour_xy, np.asarray(depot_xy, float), np.asarray(service_s, float).reshape(-1), speed)
    if c.m == 0:
        return SplitResult((), ())
    lo = float(np.max(2 * c.home + np.diff(c.serv)))  # the costliest single-vertex route: a lower bound
    best = _greedy(c, lo)
    if best is None or len(best) > k:
        # One route for everything is feasible. Its bound is the largest prefix cost, not c(0, m-1): a stop on
        # the straight line between the one before it and the depot (a coincident stop, or GCS's crossing
        # points on a home leg) adds nothing in exact arithmetic, and rounding can put c(0, m-2) one ulp above
        # c(0, m-1), so the greedy at c(0, m-1) would cut there and return more than k routes.
        hi = max(c.cost(0, j) for j in range(c.m))
        best = _greedy(c, hi)
        while hi - lo > rel_tol * max(hi, 1e-12):
            mid = 0.5 * (lo + hi)
            cuts = _greedy(c, mid)
            if cuts is not None and len(cuts) <= k:
                # tighten to the realised max: it is one of the c(i, j) and still feasible
                hi = max(_route_costs(c, cuts))
                best = cuts
            else:
                lo = mid
    return SplitResult(tuple(best), tuple(_route_costs(c, best)))


def _route_costs(c: _Costs, cuts: list[int]) -> list[float]:
    ends = list(cuts[1:]) + [c.m]
    return [c.cost(a, b - 1) for a, b in zip(cuts, ends)]
