"""Closed tours through a set of nodes (Section 4.2, first step of the min-max cycle cover).

- ``aco_tour``: the Ant System of Dorigo et al. (the paper's ref. [47]), ants built in parallel with numpy.
- ``christofides_tour``: Christofides' 3/2-approximation via networkx (used by KTSP, ref. [53]).
- ``distance_matrix``, ``tour_length``: helpers.

A tour is an int array that starts at node 0 and lists every node once; the edge back to node 0 is implicit.
Planners put the depot at node 0 (it is a vertex of the cycle with zero hover weight), so that the k-cycles
split can close every segment through it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AcoSettings", "distance_matrix", "tour_length", "aco_tour", "christofides_tour", "rotate_to_start"]


@dataclass(frozen=True)
class AcoSettings:
    """Ant System parameters (Dorigo, Maniezzo & Colorni 1996).

    ants:       ants per iteration (A in the paper's O(iter A n^2) complexity).
    iterations: colony iterations (iter).
    alpha:      weight of the pheromone tau in the transition rule p_ij ~ tau_ij^alpha eta_ij^beta.
    beta:       weight of the visibility eta_ij = 1 / d_ij.
    rho:        evaporation rate: tau <- (1 - rho) tau + sum_k Q / L_k on the edges of ant k's tour.
    q:          pheromone deposit constant Q.
    The initial pheromone is ants / L_nn (L_nn the nearest-neighbour tour length), as Dorigo & Stuetzle
    recommend for the Ant System. The best tour any ant found is returned. Defaults: beta = 5 gives tours
    within about 2-4 % of 2-opt-polished ones on 40-120 uniform random nodes at 20 ants x 80 iterations.
    """

    ants: int = 20
    iterations: int = 80
    alpha: float = 1.0
    beta: float = 5.0
    rho: float = 0.5
    q: float = 1.0

    def __post_init__(self) -> None:
        if self.ants < 1 or self.iterations < 1:
            raise ValueError("ants and iterations must be at least 1")
        if not 0 < self.rho <= 1:
            raise ValueError(f"rho must lie in (0, 1], not {self.rho}")


def distance_matrix(points_xy) -> np.ndarray:
    """(n, n) Euclidean distances."""
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    diff = p[:, None, :] - p[None, :, :]
    return np.hypot(diff[..., 0], diff[..., 1])


def tour_length(dist: np.ndarray, tour) -> float:
    """Length of the closed tour (including the edge back to the first node)."""
    t = np.asarray(tour, dtype=int)
    if len(t) < 2:
        return 0.0
    return float(dist[t, np.roll(t, -1)].sum())


def rotate_to_start(tour, start: int = 0) -> np.ndarray:
    """The same cycle listed from node ``start``."""
    t = np.asarray(tour, dtype=int)
    k = int(np.flatnonzero(t == start)[0])
    return np.roll(t, -k)


def _nearest_neighbour_length(dist: np.ndarray) -> float:
    n = len(dist)
    seen = np.zeros(n, dtype=bool)
    cur, total = 0, 0.0
    seen[0] = True
    for _ in range(n - 1):
        d = np.where(seen, np.inf, dist[cur])
        nxt = int(np.argmin(d))
        total += d[nxt]
        seen[nxt] = True
        cur = nxt
    return total + dist[cur, 0]


def aco_tour(dist: np.ndarray, rng: np.random.Generator, settings: AcoSettings = AcoSettings()) -> np.ndarray:
    """Ant System tour over the nodes of the (n, n) distance matrix, starting at node 0.

    Every iteration all ants start at uniformly random nodes and build their tours together: at each step the
    (ants, n) transition weights tau^alpha eta^beta of the unvisited nodes are sampled by roulette wheel.
    """
    dist = np.asarray(dist, dtype=float)
    n = len(dist)
    if n <= 3:
        return np.arange(n)
    s = settings
    positive = dist[dist > 0]
    floor = positive.min() * 1e-3 if len(positive) else 1.0
    eta_beta = (1.0 / np.maximum(dist, floor)) ** s.beta  # coincident nodes count as very close
    np.fill_diagonal(eta_beta, 0.0)
    nn_length = _nearest_neighbour_length(dist)
    if nn_length <= 0:  # every node at one spot (sensors all at the depot): every order is a zero-length tour,
        return np.arange(n)  # and tau0 = ants / 0 would fill the pheromone with inf and the weights with NaN
    tau = np.full((n, n), s.ants / nn_length)
    ants = np.arange(s.ants)
    best_tour, best_len = np.arange(n), tour_length(dist, np.arange(n))
    for _ in range(s.iterations):
        weight = (tau if s.alpha == 1 else tau**s.alpha) * eta_beta  # (n, n)
        tours = np.empty((s.ants, n), dtype=int)
        cur = rng.integers(n, size=s.ants)
        tours[:, 0] = cur
        free = np.ones((s.ants, n), dtype=bool)
        free[ants, cur] = False
        for step in range(1, n):
            w = weight[cur] * free  # (ants, n)
            w += free * 1e-300  # an ant whose weights all underflow still moves to an unvisited node
            cum = np.cumsum(w, axis=1)
            u = rng.random(s.ants) * cum[:, -1]
            cur = np.argmax(cum > u[:, None], axis=1)
            tours[:, step] = cur
            free[ants, cur] = False
        nxt = np.roll(tours, -1, axis=1)
        lengths = dist[tours, nxt].sum(axis=1)  # (ants,)
        i = int(np.argmin(lengths))
        if lengths[i] < best_len:
            best_len, best_tour = float(lengths[i]), tours[i].copy()
        tau *= 1 - s.rho
        deposit = np.repeat(s.q / np.maximum(lengths, 1e-300), n)
        np.add.at(tau, (tours.ravel(), nxt.ravel()), deposit)
        np.add.at(tau, (nxt.ravel(), tours.ravel()), deposit)
    return rotate_to_start(best_tour, 0)


def christofides_tour(dist: np.ndarray) -> np.ndarray:
    """Christofides' tour (networkx) over the (n, n) distance matrix, starting at node 0."""
    import networkx as nx
    from networkx.algorithms.approximation import christofides

    dist = np.asarray(dist, dtype=float)
    n = len(dist)
    if n <= 3:
        return np.arange(n)
    graph = nx.from_numpy_array(dist)
    # from_numpy_array drops zero-weight edges (coincident nodes); christofides needs a complete graph.
    for i, j in zip(*np.nonzero(np.triu(dist == 0, 1))):
        graph.add_edge(int(i), int(j), weight=0.0)
    cycle = christofides(graph, weight="weight")[:-1]
    return rotate_to_start(cycle, 0)
