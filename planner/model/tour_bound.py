"""A Held-Karp lower bound on the flight loss of closed walks that pass every sensor (``planner.model.bound``).

**The loss of a walk.** Let phi(d) = 1 - R(d) / R(H) (non-decreasing, phi(0) = 0) and d_near(p) the distance
from p to the nearest sensor with data. The loss of a curve P is L(P) = integral over P of phi(d_near) ds. By
the layer-cake formula L(P) = integral_0^inf phi'(t) out_t(P) dt, where out_t(P) is the length of P farther
than t from every sensor (outside the union U_t of the t-discs). out_t(P) does not increase with t, so for
levels 0 = t_0 < t_1 < ... < t_L

    L(P) >= sum_l (phi(t_l) - phi(t_{l-1})) out_{t_l}(P)                                          (lower sum)

**A path between two sensors.** Let g_t(a, b) = max(0, |a - b| - 2 t) between sensors and
max(0, |depot - b| - t) between the depot (a point, not a disc) and a sensor, and g*_t its shortest-path
closure over all sensors and the depot. A curve from sensor a to sensor b passes through a sequence of discs;
each piece of it outside U_t joins two discs (or the depot) and is at least as long as their gap, so
out_t(P) >= g*_t(a, b), for every t at once. Hence L(P) >= c(a, b) := sum_l (phi(t_l) - phi(t_{l-1}))
g*_{t_l}(a, b): the cost of the cheapest combination of hops at every level, which no single curve needs to
attain, so it is a lower bound on every curve, bent or straight, passing near other sensors or not.

**Closed walks.** Concatenate the drones' closed walks at the depot and order the sensors by first visit
(a walk "visits" a sensor when it passes over it). The pieces between consecutive first visits are curves
between sensors (or the depot), disjoint parts of the walks, so the walks' loss is at least the cost, in c, of
a Hamiltonian cycle on the depot and the sensors, and so at least the Held-Karp bound (``held_karp``):
for any node prices pi, the cheapest 1-tree in c_ij + pi_i + pi_j minus 2 sum pi is below every Hamiltonian
cycle, since a cycle is a 1-tree whose every node has degree 2. The subgradient method only picks pi; every
value it reports is such a 1-tree bound.

**Walks that do not pass over every sensor** are handled in ``planner.model.bound``: a walk whose closest
approach to sensor j is x_j becomes one that passes over it by adding a radial spur of length x_j, out and
back; a spur's length outside U_t is at most (x_j - t)^+, so the walks' lower sum falls by at most
2 sum_l (phi(t_l) - phi(t_{l-1})) (x_j - t_l)^+ per sensor (``spur_cost``), about 2 integral_0^x phi.
"""

from __future__ import annotations

import numpy as np

__all__ = ["level_costs", "held_karp", "spur_cost", "MAX_NODES"]

#: Above this many nodes the bound is skipped (0 is always a valid bound): the closures cost O(n^3) per level.
MAX_NODES = 260


def _closure(g: np.ndarray) -> np.ndarray:
    """All-pairs shortest paths of the complete graph with weights ``g`` (Floyd-Warshall, vectorised)."""
    d = g.copy()
    for m in range(len(d)):
        np.minimum(d, d[:, m, None] + d[None, m, :], out=d)
    return d


def level_costs(depot: np.ndarray, sensors: np.ndarray, levels: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """c (m+1, m+1), node 0 the depot: sum_l weights_l g*_{levels_l} (module docstring), metres."""
    pts = np.vstack([np.asarray(depot, float).reshape(1, 2), np.asarray(sensors, float)])
    dist = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    # the depot is a point: its gaps lose one disc radius, a sensor pair's two
    half = np.ones(len(pts))
    half[0] = 0.0
    shrink = half[:, None] + half[None, :]
    c = np.zeros_like(dist)
    for t, w in zip(levels, weights):
        if w <= 0:
            continue
        g = np.maximum(0.0, dist - shrink * t)
        np.fill_diagonal(g, 0.0)
        c += w * _closure(g)
    return c


def _one_tree(c: np.ndarray) -> tuple[float, np.ndarray]:
    """(cost, degrees) of the cheapest 1-tree: a spanning tree on nodes 1.. plus node 0's two cheapest edges."""
    from scipy.sparse.csgraph import minimum_spanning_tree

    m = len(c)
    sub = c[1:, 1:]
    # a constant shift keeps every weight positive (the dense form reads zeros as missing edges) and moves
    # every spanning tree by the same amount, so it leaves the tree unchanged
    shift = 1.0 - float(sub.min())
    w = sub + shift
    np.fill_diagonal(w, 0.0)
    tree = minimum_spanning_tree(w).tocoo()
    deg = np.zeros(m)
    np.add.at(deg, tree.row + 1, 1.0)
    np.add.at(deg, tree.col + 1, 1.0)
    cost = float(tree.data.sum()) - shift * (m - 2)
    two = np.argpartition(c[0, 1:], 1)[:2] + 1
    deg[0] = 2.0
    deg[two] += 1.0
    return cost + float(c[0, two].sum()), deg


def held_karp(c: np.ndarray, iterations: int = 60) -> float:
    """A lower bound on the cheapest Hamiltonian cycle in the symmetric cost matrix ``c`` (module docstring):
    the best 1-tree bound over the prices the subgradient method visits. Two nodes: the cycle 0-1-0."""
    m = len(c)
    if m < 2:
        return 0.0
    if m == 2:
        return 2.0 * float(c[0, 1])
    pi = np.zeros(m)
    best, step = -np.inf, None
    for _ in range(iterations):
        cost, deg = _one_tree(c + pi[:, None] + pi[None, :])
        value = cost - 2.0 * float(pi.sum())
        best = max(best, value)
        grad = deg - 2.0
        norm = float(grad @ grad)
        if norm == 0.0:  # the 1-tree is a tour: optimal
            break
        if step is None:
            step = 0.02 * max(value, 1e-9) / m
        pi += step * grad
        step *= 0.95
    # the float sums of a few hundred terms: give back a relative hair
    return max(0.0, best * (1 - 1e-9))


def spur_cost(levels: np.ndarray, weights: np.ndarray, lo: float, hi: float) -> float:
    """2 sum_l weights_l |(lo, hi] beyond levels_l|: what a spur's part in (lo, hi] can take off the lower sum."""
    return 2.0 * float(np.sum(weights * np.maximum(0.0, hi - np.maximum(lo, levels))))
