"""The flight-split bound (``Bound.flight_s``): the coupled LP of ``planner.model.bound`` with every drone-second
split into flying and waiting, so that what is heard in flight is limited by how far the drones fly.

**Split.** Let W be the drones' walks (closed, from the depot) and O_l the length of W farther than t_l from
every sensor with data (O_0 = |W|). Along W every point gets base time ds / v (the fastest pass); whatever
time a drone spends beyond that (slower flight, hovering) is excess. So the drones' total time is
k T >= |W| / v + excess. Sort every second in which sensor j is heard by the distance d_j to it, in levels
[rho_b, rho_{b+1}) (rate at most R(rho_b)); let beta_jb be the data heard from level b in base time divided
by R(rho_b), eps_jb the same for excess time. Each is at most the seconds it stands for.

**Rows** (each holds for every feasible plan with beta, eps as above, y_jb = [some drone comes within rho_b
of j], O_l the walk's lengths; so the LP minimum never exceeds any feasible T):

    sum_b R_b (beta_jb + eps_jb) >= C_j                              data, every sensor
    sum_{b' < b} R_b' (beta_jb' + eps_jb') <= C_j y_jb                 approach (as in the coupled LP)
    sum_j sum_{b' < b} beta_jb' <= (O_0 - O_b) / v                     heard in base time from closer than
                                                                      rho_b: only where W is inside the
                                                                      rho_b-discs, TDMA, one sensor at a time
    k T >= O_0 / v + sum_j sum_b eps_jb                                flying plus waiting
    O_l >= O_{l+1} >= 0;   O_b >= M(rho_b) - S_b(y)                   the MST rows of the coupled LP
    sum_l (phi(t_l) - phi(t_{l-1})) O_l >= HK - sum_j spurs_j(y)       the tour row (``planner.model.tour_bound``)

With O_0 = |W| the old rows follow: k T >= O_0 / v + eps >= O_b / v + beta(< b) + eps(< b)
>= (M_b - S_b) / v + heard(< rho_b); so this LP is never below the coupled one. What it adds: data heard in
flight needs flight, and flight costs time whether or not it hears anything; the tour row charges the walks'
loss as one tour through every sensor, not as a tree per distance level.
"""

from __future__ import annotations

import numpy as np

__all__ = ["flight_lp"]


def flight_lp(Cg: np.ndarray, ng: np.ndarray, rates: np.ndarray, rho: np.ndarray, r: float, M: np.ndarray,
              k: int, v: float, tour=None) -> float:
    """Minimum T (s) of the module docstring's LP over sensor groups (C_g Mbit, n_g sensors each); rates (B,)
    Mbit/s at rho (B,) with rho_0 = 0; M (B+1,) the MST rows at rho and r (metres). ``tour`` = (levels (L,),
    weights (L,), HK, P (B,)): the tour row's levels above 0 (any grid: every level gets an O variable of its own),
    their phi steps, the Held-Karp value (metres) and each approach level's spur cost (metres per sensor,
    ``tour_bound.spur_cost``). 0.0 if the solver fails."""
    from scipy import sparse
    from scipy.optimize import linprog

    G, B = len(Cg), len(rho)
    total = float(ng.sum())
    # O at every distance level: rho_0..rho_{B-1}, r and the tour row's levels
    olev = np.unique(np.concatenate([rho, [r], [] if tour is None else np.asarray(tour[0], float)]))
    at_rho = np.searchsorted(olev, np.append(rho, r))  # O index of rho_b, b = 0..B
    nO = len(olev)
    iT = 0
    iO = 1 + np.arange(nO)
    ib = 1 + nO + np.arange(G * B).reshape(G, B)
    ie = ib + G * B
    iy = 1 + nO + 2 * G * B + np.arange(G * (B - 1)).reshape(G, B - 1)  # y_gb, b = 1..B-1
    nvar = 1 + nO + 2 * G * B + G * (B - 1)
    A, rhs = [], []

    def row(entries, bound):
        A.append(entries)
        rhs.append(bound)

    widths = np.diff(np.append(rho, r))
    for g in range(G):
        # data: -sum R (beta + eps) <= -C
        row([(ib[g, b], -rates[b]) for b in range(B)] + [(ie[g, b], -rates[b]) for b in range(B)], -Cg[g])
        for b in range(1, B):
            row([(ib[g, c], rates[c]) for c in range(b)] + [(ie[g, c], rates[c]) for c in range(b)]
                + [(iy[g, b - 1], -Cg[g])], 0.0)
            if b < B - 1:
                row([(iy[g, b - 1], 1.0), (iy[g, b], -1.0)], 0.0)
    # base time from closer than rho_b (b = 1..B, rho_B = r) lies inside the discs
    for b in range(1, B + 1):
        row([(ib[g, c], ng[g]) for g in range(G) for c in range(b)]
            + [(iO[0], -1.0 / v), (iO[at_rho[b]], 1.0 / v)], 0.0)
    row([(ib[g, c], ng[g]) for g in range(G) for c in range(B)] + [(iO[0], -1.0 / v)], 0.0)
    # k T >= O_0 / v + excess
    row([(iO[0], 1.0 / v)] + [(ie[g, c], ng[g]) for g in range(G) for c in range(B)] + [(iT, -float(k))], 0.0)
    for l in range(nO - 1):
        row([(iO[l + 1], 1.0), (iO[l], -1.0)], 0.0)
    # MST rows: O_b + sum_{c >= b} w_c sum_g n_g y_gc >= M_b - sum_{c >= b} w_c total, y_g0 = 0, y_gB = 1
    for b in range(0, B + 1):
        ent = [(iO[at_rho[b]], -1.0)]
        const = M[b]
        for c in range(max(b, 1), B):
            ent += [(iy[g, c - 1], widths[c] * ng[g]) for g in range(G)]
        const -= sum(widths[c] for c in range(b, B)) * total
        row(ent, -const)
    if tour is not None:
        levels, weights, hk, P = tour
        at = np.searchsorted(olev, levels)
        ent = [(iO[a], -float(w)) for a, w in zip(at, weights)]
        ent += [(iy[g, c - 1], P[c] * ng[g]) for g in range(G) for c in range(1, B)]
        row(ent, -(hk - float(np.sum(P)) * total))
    r_idx = np.concatenate([np.full(len(e), i) for i, e in enumerate(A)])
    c_idx = np.concatenate([[j for j, _ in e] for e in A]).astype(int)
    vals = np.concatenate([[x for _, x in e] for e in A])
    a_ub = sparse.csr_matrix((vals, (r_idx, c_idx)), shape=(len(A), nvar))
    cost = np.zeros(nvar)
    cost[iT] = 1.0
    bounds = np.zeros((nvar, 2))
    bounds[:, 1] = np.inf
    bounds[iy.ravel(), 1] = 1.0
    res = linprog(cost, A_ub=a_ub, b_ub=np.array(rhs, float), bounds=bounds, method="highs")
    if res.status != 0:
        return 0.0
    return max(0.0, float(res.x[iT]) * (1 - 1e-7) - 1e-6)
