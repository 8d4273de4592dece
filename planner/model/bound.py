"""A certified lower bound on the mission completion time T that couples flying and collecting.

The classic bound (``classic_s``) is the larger of (a) the round trip to within r of the farthest sensor and
(b) all data at the best rate R(H) shared by k drones, sum_j C_j / (k R(H)). It is weak where it matters: with
mid/heavy data both flying and hovering take long, and (b) ignores that a drone cannot collect at R(H) from a
sensor without flying there. The coupled bound (``coupled_s``) counts both, through one argument.

**Argument.** Write K = k T for the drones' total time; every drone-second is counted once. Fix a radius
rho <= r and draw the disc D_j(rho) around every sensor j with data (C_j > 0). Each drone-second is either
inside the union of the discs or outside it.

1. *Outside.* Take the union of the drones' closed walks (all contain the depot, so it is connected) and add,
   for every sensor whose rho-disc no walk enters, a segment of length (r - rho) toward it from where a walk
   enters its r-disc (every r-disc is entered: a sensor with data is only heard within r). This connected set
   touches every rho-disc; cut it at the disc boundaries: the pieces outside the discs join the clusters of
   overlapping discs (and the depot) into one connected whole, and a piece between two clusters is at least
   as long as their gap. So its length outside the discs is at least the minimum spanning tree of the discs
   in the gap metric g(a, b) = max(0, |a - b| - 2 rho), which is the Euclidean MST over sensors and depot with
   every edge shortened by 2 rho (g is a non-decreasing function of the distance, so the Euclidean MST is also
   a g-MST; treating the depot as a disc too only lowers the bound): M(rho) = sum_e max(0, |e| - 2 rho).
   A sensor whose closest approach d_j is at least rho needs a spur of d_j - rho, not r - rho: with the levels
   below, d_j in [rho_c, rho_{c+1}) costs rho_{c+1} - rho_b = sum_{c' = b..c} (rho_{c'+1} - rho_c') at level
   b, so all spurs together cost S(rho_b) = sum_{c >= b} (rho_{c+1} - rho_c) N(rho_c), N(rho_c) the number of
   sensors no drone comes within rho_c of. A drone flies at most v, so the time outside the rho_b-discs is at
   least (M(rho_b) - S(rho_b)) / v.
2. *Inside.* With TDMA a drone hears one sensor at a time (Eqs. (29)-(30)), and R falls with distance, so the
   seconds spent hearing sensors from closer than rho are all inside the union, and disjoint.

Hence K >= (seconds heard from closer than rho_b) + (M(rho_b) - S(rho_b)) / v for every level. With rho
levels 0 = rho_0 < ... < rho_B = r, let x_jb be the seconds sensor j is heard from a distance in
[rho_b, rho_{b+1}) (rate at most R(rho_b)), and y_jb in [0, 1] say whether a drone came within rho_b of j. The
linear programme

    minimise T  s.t.  sum_b R(rho_b) x_jb >= C_j                                    every sensor j  (data)
                      sum_{b' < b} R(rho_b') x_jb' <= C_j y_jb                       j, b = 1..B-1   (approach)
                      y_jb <= y_j,b+1                                                (within rho_b: within rho_b+1)
                      k T >= sum_j sum_{b' < b} x_jb'
                             + (M(rho_b) - sum_{c >= b} (rho_{c+1} - rho_c) sum_j (1 - y_jc)) / v   b = 1..B
                      x >= 0, 0 <= y <= 1, y_jB = 1

is a relaxation of every feasible plan (set x_jb to the data the plan hears from j at level b divided by
R(rho_b), at most the seconds it takes, and y to 0/1 by its closest approach), so its optimum never exceeds
any feasible T. At b = B it reads k T >= sum of all hearing seconds + M(r) / v, which
alone already couples the two terms. Sensors with equal data share variables (``_groups``), so the LP stays
small at any n; the Delaunay MST is O(n log n).

**Levels.** Any levels 0 = rho_0 < ... < rho_B = r give a valid LP; each level's rate is the one at its near
edge, so coarse levels give data away. ``RHO_LEVELS`` has 64 (``RHO_LEVELS_MANY``, 32, when the data fall into
more than ``FINE_GROUPS`` groups, to keep the LP small).

**Flight split** (``flight_s``, ``planner.model.flight_bound``): the same LP with every drone-second split
into base flight (ds / v along the walks) and excess, so that data heard in flight needs flight inside the
discs; it implies every row above. **Tour row** (``certified_bound(tour=True)``, ``planner.model.tour_bound``):
a Held-Karp bound on the walks' loss integral as one tour through every sensor, with spurs for the sensors
not passed over; and ``overflown_s``, the same with no spurs, a bound only for plans that hover straight above
every sensor.

Visit-all problems hover at every sensor for a fixed service time, standing still: k T >= sum of service
times + MST(depot, sensors) / v.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Bound", "certified_bound", "emst_edges", "GROUPS", "RHO_LEVELS", "RHO_LEVELS_MANY"]

#: Distance levels rho_b / r of the coupled LP (denser near 0, where the rate changes fastest). Each level's
#: rate is the one at its near edge, so coarse levels give data away: 16 levels (b / 16)^2 gave 306.3 s at
#: 50 Mbit (Figure 5, n = 120, seed 0), these 64 give 313.9 s, 128 even ones 315.0 s at 3x the LP time.
RHO_LEVELS = tuple(float((b / 64) ** 1.5) for b in range(64))
#: The levels when the sensors' data fall into more than FINE_GROUPS groups (``_groups``).
RHO_LEVELS_MANY = tuple(float((b / 32) ** 1.5) for b in range(32))
FINE_GROUPS = 8
#: The flight-split LP (``flight_s``) runs by default only up to this many data groups: it costs 2-4x the
#: coupled LP and gained only with equal data (Figure 5, 10-20 Mbit: +0.3-1.5 %).
FLIGHT_GROUPS = 2

#: Levels t / r of the tour row beyond r (phi still rises there, towards 1); below r it uses RHO_LEVELS.
BEYOND_R = (1.1, 1.2, 1.35, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0, 6.0)

#: Sensor groups of the LP (``_groups``): sensors with equal data share variables.
GROUPS = 32


@dataclass(frozen=True)
class Bound:
    """Lower bounds on T (seconds): each a valid bound on its own; ``value`` is the largest."""

    trip_s: float  # round trip to within r of the farthest sensor
    work_s: float  # all data at R(H) over k drones
    coupled_s: float  # flying and collecting together (module docstring)
    flight_s: float = 0.0  # the coupled LP split into flying and waiting, with the tour row (flight_bound)
    #: NOT a bound on every plan: T of any plan that passes straight over every sensor with data (SHP, SHP+LP,
    #: PB) is at least this (all data at R(H) plus the Held-Karp loss of one tour through them, over k drones)
    overflown_s: float = 0.0

    @property
    def classic_s(self) -> float:
        return max(self.trip_s, self.work_s)

    @property
    def value(self) -> float:
        return max(self.trip_s, self.work_s, self.coupled_s, self.flight_s)


def emst_edges(points: np.ndarray) -> np.ndarray:
    """Edge lengths of the Euclidean minimum spanning tree of ``points`` (m, 2): on the Delaunay graph, which
    contains it; on the complete graph when the points are too few or collinear for a triangulation."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import minimum_spanning_tree

    pts = np.unique(np.asarray(points, float), axis=0)
    m = len(pts)
    if m < 2:
        return np.zeros(0)
    try:
        if m < 4:
            raise ValueError("too few points")
        from scipy.spatial import Delaunay

        tri = Delaunay(pts)
        s = tri.simplices
        i = np.concatenate([s[:, 0], s[:, 1], s[:, 2]])
        j = np.concatenate([s[:, 1], s[:, 2], s[:, 0]])
    except Exception:  # QhullError (collinear) or too few points: the complete graph, small by construction
        i, j = np.triu_indices(m, 1)
    w = np.hypot(*(pts[i] - pts[j]).T)
    tree = minimum_spanning_tree(coo_matrix((w, (i, j)), shape=(m, m)).tocsr())
    return np.asarray(tree.data, float)


def _gap_mst(edges: np.ndarray, rho: float) -> float:
    return float(np.sum(np.maximum(0.0, edges - 2.0 * rho)))


def _groups(C: np.ndarray, most: int = GROUPS) -> tuple[np.ndarray, np.ndarray]:
    """(C_g, n_g): sensors grouped by data, at most ``most`` groups, each group's C the smallest of its members.
    The LP is symmetric within a group (one shared solution is optimal: it is convex), and lowering any C_j can
    only lower its optimum, so the grouped LP is still a lower bound."""
    uniq, counts = np.unique(C, return_counts=True)
    if len(uniq) <= most:
        return uniq, counts.astype(float)
    edges = np.quantile(C, np.linspace(0, 1, most + 1)[:-1])
    idx = np.searchsorted(edges, C, side="right") - 1
    return np.array([C[idx == g].min() for g in np.unique(idx)]), np.bincount(idx)[np.unique(idx)].astype(float)


def _coupled_lp(C: np.ndarray, rates: np.ndarray, rho: np.ndarray, M: np.ndarray, r: float, k: int,
                v: float) -> float:
    """The module docstring's LP over sensor groups (``_groups``); C in Mbit, rates in Mbit/s, one rate per
    level. Returns T (s), or 0.0 if the solver fails (0 is always a valid bound)."""
    from scipy import sparse
    from scipy.optimize import linprog

    Cg, ng = _groups(C)
    n, B = len(Cg), len(rho)
    total = float(ng.sum())
    nx = n * B
    # columns: T, x (groups, B) row-major, y (groups, B-1) for b = 1..B-1
    col_x = 1 + np.arange(nx).reshape(n, B)
    col_y = 1 + nx + np.arange(n * (B - 1)).reshape(n, B - 1)
    rows, cols, vals, rhs = [], [], [], []
    row = 0
    # data: -sum_b R_b x_gb <= -C_g
    rows.append(np.repeat(row + np.arange(n), B))
    cols.append(col_x.ravel())
    vals.append(-np.tile(rates, n))
    rhs.append(-Cg)
    row += n
    # approach: sum_{b'<b} R_b' x_gb' - C_g y_gb <= 0
    for b in range(1, B):
        rr = row + np.arange(n)
        rows += [np.repeat(rr, b), rr]
        cols += [col_x[:, :b].ravel(), col_y[:, b - 1]]
        vals += [np.tile(rates[:b], n), -Cg]
        rhs.append(np.zeros(n))
        row += n
    # monotone approach: within rho_b implies within rho_{b+1} (y_gb <= y_g,b+1)
    for b in range(1, B - 1):
        rr = row + np.arange(n)
        rows += [rr, rr]
        cols += [col_y[:, b - 1], col_y[:, b]]
        vals += [np.ones(n), -np.ones(n)]
        rhs.append(np.zeros(n))
        row += n
    # time at each level b = 1..B (level B: rho = r, every sensor approached); the spurs (step 1) cost
    # sum_{c >= b} (rho_{c+1} - rho_c) (sensors not approached within rho_c), rho_B = r:
    # sum_g n_g sum_{b'<b} x_gb' + sum_{c>=b} (rho_{c+1} - rho_c)/v sum_g n_g y_gc - k T
    #     <= -(M_b - (r - rho_b) n) / v
    widths = np.diff(np.append(rho, r))  # rho_{c+1} - rho_c, c = 0..B-1
    for b in range(1, B + 1):
        rho_b = rho[b] if b < B else r
        rows += [np.full(n * b, row), [row]]
        cols += [col_x[:, :b].ravel(), [0]]
        vals += [np.repeat(ng, b), [-float(k)]]
        const = M[b] / v
        if b < B:
            rows.append(np.full(n * (B - b), row))
            cols.append(col_y[:, b - 1:].ravel())
            vals.append(np.outer(ng, widths[b:]).ravel() / v)
            const -= (r - rho_b) * total / v
        rhs.append(np.array([-const]))
        row += 1
    a_ub = sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(row, 1 + nx + n * (B - 1)))
    c = np.zeros(a_ub.shape[1])
    c[0] = 1.0
    bounds = np.zeros((len(c), 2))
    bounds[:, 1] = np.inf
    bounds[1 + nx:, 1] = 1.0
    res = linprog(c, A_ub=a_ub, b_ub=np.concatenate(rhs), bounds=bounds, method="highs")
    if res.status != 0:
        return 0.0
    # the solver's tolerance may put T a hair above the true optimum: give it back
    return max(0.0, float(res.x[0]) * (1 - 1e-7) - 1e-6)


def certified_bound(problem, tour: bool = False) -> Bound:
    """The ``Bound`` of a ``planner.model.problem.Problem`` (module docstring). ``tour`` adds the Held-Karp
    tour row to the flight-split LP and fills ``overflown_s`` (about 0.4 s more at n = 120, so not by
    default: it raised the bound by at most 0.5 s on Figure 5's instances)."""
    p = problem.params
    v = p.speed_mps
    k = problem.k
    dist = np.hypot(*(problem.sensors_xy - problem.depot_xy).T)
    if problem.visit_all:
        service = np.asarray(problem.stop_service_s(), float)
        trip = 2 * float(np.max(dist)) / v
        work = float(np.sum(service)) / k
        edges = emst_edges(np.vstack([problem.depot_xy, problem.sensors_xy]))
        return Bound(trip, work, (float(np.sum(service)) + float(np.sum(edges)) / v) / k)
    r = p.radius
    ch = problem.channel()
    has = problem.data_bits > 0
    trip = 2 * float(np.max(np.maximum(0.0, dist[has] - r), initial=0.0)) / v
    work = float(np.sum(problem.data_bits)) / (k * ch.best_rate)
    if not np.any(has):
        return Bound(trip, work, 0.0)
    edges = emst_edges(np.vstack([problem.depot_xy, problem.sensors_xy[has]]))
    heard = float(np.sum(problem.data_bits)) / ch.best_rate
    coupled = (heard + _gap_mst(edges, r) / v) / k
    C = problem.data_bits[has] / 1e6
    groups = len(_groups(C)[0])
    # the LP grows as groups x levels^2: many data sizes get the coarser grid (either is valid)
    rho = r * np.asarray(RHO_LEVELS if groups <= FINE_GROUPS else RHO_LEVELS_MANY)
    M = np.array([_gap_mst(edges, x) for x in rho] + [_gap_mst(edges, r)])
    rates = ch.rate(rho) / 1e6
    lp = _coupled_lp(C, rates, rho, M, r, k, v)
    flight, overflown = _flight(problem, C, rates, rho, M, tour) if tour or groups <= FLIGHT_GROUPS else (0, 0)
    return Bound(trip, work, max(coupled, lp), flight, overflown)


def _flight(problem, C: np.ndarray, rates: np.ndarray, rho: np.ndarray, M: np.ndarray,
            tour: bool) -> tuple[float, float]:
    """(flight_s, overflown_s) of ``Bound``: the flight-split LP (``planner.model.flight_bound``), with the
    Held-Karp tour row when ``tour``, and the tour row alone with every sensor passed over (0 without
    ``tour`` or above ``tour_bound.MAX_NODES`` sensors)."""
    from planner.model import tour_bound as tb
    from planner.model.flight_bound import flight_lp

    p, ch, k = problem.params, problem.channel(), problem.k
    r, v = p.radius, p.speed_mps
    has = problem.data_bits > 0
    row, overflown = None, 0.0
    if tour and int(np.sum(has)) + 1 <= tb.MAX_NODES:
        levels = np.concatenate([rho[1:], [r], r * np.asarray(BEYOND_R)])
        phi = 1.0 - ch.rate(np.concatenate([[0.0], levels])) / ch.best_rate
        weights = np.maximum(0.0, np.diff(phi))  # phi never falls (R does not rise with distance)
        hk = tb.held_karp(tb.level_costs(problem.depot_xy, problem.sensors_xy[has], levels, weights))
        edges = np.append(rho, r)
        spurs = np.array([tb.spur_cost(levels, weights, edges[b], edges[b + 1]) for b in range(len(rho))])
        row = (levels, weights, hk, spurs)
        overflown = (float(np.sum(C)) / (ch.best_rate / 1e6) + hk / v) / k
    Cg, ng = _groups(C)
    return flight_lp(Cg, ng, rates, rho, r, M, k, v, row), overflown
