"""Path discretisation (Section 5): cut each route's legs into short straight pieces and find, for every piece,
the sensors that may transmit on it.

A leg of a route is one straight flight depot -> stop, stop -> stop or stop -> depot (leg 0 leaves the depot).
Each leg of length L is cut into ceil(L / mu_max) equal pieces, so every piece is at most ``mu_max_m`` long
(the paper's mu_max^i). A sensor may be served on a piece only if the whole piece lies within r of it
(Eq. (13)/(31)); the ground disc is convex, so that holds exactly when both ends do. Its rate on the piece is
taken at the piece's farthest point from the sensor, which for a segment is always one of its ends: a rate the
drone has everywhere on the piece (conservative, and the rule ``planner.model.plan.collected_bits`` re-checks).

Adaptive pieces (``AdaptivePieces``, GCS only; the paper's FLY, its baselines and SHP+LP keep the uniform
pieces). The far-end rule gives away, on a piece of length L, the difference between the rate the sensor has
there and the one it is credited with: at most (R(near) - R(far)) L / v bits, near / far the piece's closest /
farthest ground distance to it. Next to a sensor at H = 50 m the rate falls from 8.1 to 6.8 Mbit/s over the
first 50 m, so a 50 m piece there gives away a lot; 300 m away it changes by 0.4 Mbit/s over 50 m. The rule:
start from the uniform pieces and halve a piece while, for the sensor with the best far-end rate on it,

    (R(near) - R(far)) / R(H) * L  >  loss_m      and   L / 2 >= min_m,

i.e. while it gives away more than ``loss_m`` metres of full-rate flight. Equal loss per piece is what
minimises the total loss for a given number of pieces (the loss of a piece is about R'(d) L^2 / 2, so
L ~ 1 / sqrt(|R'|)). With ``GCS``'s rule (0.5 m, 2 m) at the paper's radio, out of a stop above a sensor, the
pieces come out 12.5 m (0-25 m from it: the rate is flat overhead), 6.25 m (25-150 m, where it is steepest),
12.5 m (to 250 m), 25 m (to r) and 50 m beyond r. Halving keeps every adaptive piece inside one uniform piece, and the far-end rate
of a sub-piece is never below the whole piece's (the farthest point of a sub-segment is no farther), so the
LP on adaptive pieces is never worse than on the uniform ones: any uniform schedule spread over the halves in
proportion to their lengths is feasible there. ``top`` (LP size) keeps on each piece only the sensors with the
``top`` best far-end rates, except sensors that no stop can serve (they keep every piece): see
``planner.paper.allocate``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["DEFAULT_MU_MAX_M", "LONG_LEG_PIECES", "Pieces", "route_pieces", "piece_sensor_pairs", "AdaptivePieces", "refine_pieces",
           "best_pairs", "split_shared"]

#: Longest flight piece (m). 50 m is 1 s at the paper's 50 m/s; halving it changes FLY's T by well under 1 %
#: at the Figure 5 setting (README, "Choices where the paper is vague").
DEFAULT_MU_MAX_M = 50.0


@dataclass(frozen=True, eq=False)
class Pieces:
    """The straight pieces of one route, in flight order. Arrays are aligned: piece p flies
    ``start[p] -> end[p]`` on leg ``leg[p]``, ``length_m[p]`` long."""

    leg: np.ndarray  # (P,) int
    start: np.ndarray  # (P, 2) m
    end: np.ndarray  # (P, 2) m
    length_m: np.ndarray  # (P,)

    def __len__(self) -> int:
        return len(self.leg)


#: A leg cut into more uniform pieces than this (100 km at the default 50 m) is cut only where a sensor can
#: hear it when ``route_pieces`` is given the sensors: no leg of a real field is that long (a multirotor's
#: battery flies 10-40 km), so the paper's figures and every ordinary plan keep exactly their pieces, while a
#: sensor 10,000 km away in an x/y file no longer makes 200,000 pieces per leg (gcs plan ran for minutes).
LONG_LEG_PIECES = 2000


def route_pieces(depot_xy, stops_xy, mu_max_m: float = DEFAULT_MU_MAX_M, reach=None) -> Pieces:
    """Pieces of the closed route depot -> stops -> depot, each at most ``mu_max_m`` long.

    Zero-length legs (a stop on the depot, two stops at one place) give no piece. ``reach`` = (sensors_xy,
    radius_m): on a leg of more than ``LONG_LEG_PIECES`` pieces, each run of pieces no sensor's disc touches is
    one piece (it carries no data: the LP only needs its flight time); the pieces a sensor may hear are the
    uniform ones, exactly.
    """
    if not (math.isfinite(mu_max_m) and mu_max_m > 0):
        raise ValueError(f"mu_max_m must be a positive number, not {mu_max_m!r}")
    depot = np.asarray(depot_xy, float).reshape(1, 2)
    stops = np.asarray(stops_xy, float).reshape(-1, 2)
    if len(stops) == 0:
        empty = np.zeros((0, 2))
        return Pieces(np.zeros(0, int), empty, empty, np.zeros(0))
    pts = np.vstack([depot, stops, depot])  # (m+2, 2)
    a, b = pts[:-1], pts[1:]
    leg_len = np.hypot(*(b - a).T)
    count = np.where(leg_len > 0, np.ceil(leg_len / mu_max_m - 1e-9).astype(int), 0)
    count = np.maximum(count, (leg_len > 0).astype(int))
    long = np.flatnonzero(count > LONG_LEG_PIECES) if reach is not None else np.zeros(0, int)
    uniform = count.copy()
    uniform[long] = 0
    leg = np.repeat(np.arange(len(leg_len)), uniform)
    # Piece i of a leg cut into c pieces runs from fraction i/c to (i+1)/c of the leg.
    first = np.repeat(np.cumsum(uniform) - uniform, uniform)
    i0 = np.arange(len(leg)) - first
    i1 = i0 + 1
    if len(long):
        cuts = [_heard_cuts(a[g], b[g], int(count[g]), reach) for g in long]
        leg = np.concatenate([leg] + [np.full(len(c) - 1, g) for g, c in zip(long, cuts)])
        i0 = np.concatenate([i0] + [c[:-1] for c in cuts])
        i1 = np.concatenate([i1] + [c[1:] for c in cuts])
        order = np.argsort(leg, kind="stable")
        leg, i0, i1 = leg[order], i0[order], i1[order]
    c = count[leg]
    t0 = (i0 / c)[:, None]
    t1 = (i1 / c)[:, None]
    start = a[leg] + t0 * (b - a)[leg]
    end = a[leg] + t1 * (b - a)[leg]
    # The last piece of a leg ends exactly on the leg's end point, so lengths add up to the leg's.
    length = np.hypot(*(end - start).T)
    return Pieces(leg, start, end, length)


def _heard_cuts(a, b, count: int, reach) -> np.ndarray:
    """Boundary indices (0 .. count, increasing) of one leg a -> b cut into ``count`` uniform pieces, keeping
    every piece that touches a sensor's disc and joining each run of the others into one piece."""
    sensors, radius = reach
    sensors = np.asarray(sensors, float).reshape(-1, 2)
    d = b - a
    length = float(np.hypot(*d))
    u = d / length
    rel = sensors - a
    along = rel @ u
    across = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
    near = across <= radius
    half = np.sqrt(np.maximum(radius ** 2 - across[near] ** 2, 0.0))
    step = length / count
    lo = np.clip(np.floor((along[near] - half) / step) - 1, 0, count).astype(int)
    hi = np.clip(np.ceil((along[near] + half) / step) + 1, 0, count).astype(int)
    # the heard ranges of boundaries, merged (no array of the leg's whole count: it may be huge)
    parts = [np.array([0, count])]
    order = np.argsort(lo, kind="stable")
    run_lo = run_hi = None
    for x, y in zip(lo[order], hi[order]):
        if run_hi is not None and x <= run_hi:
            run_hi = max(run_hi, y)
            continue
        if run_hi is not None:
            parts.append(np.arange(run_lo, run_hi + 1))
        run_lo, run_hi = x, y
    if run_hi is not None:
        parts.append(np.arange(run_lo, run_hi + 1))
    return np.unique(np.concatenate(parts))


def piece_sensor_pairs(pieces: Pieces, sensors_xy, radius_m: float, tree: cKDTree | None = None):
    """(piece index, sensor index, farthest ground distance m) for every sensor whose disc of radius
    ``radius_m`` holds the whole piece. Sorted by piece, then sensor."""
    sensors = np.asarray(sensors_xy, float).reshape(-1, 2)
    if len(pieces) == 0 or len(sensors) == 0:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    tree = tree or cKDTree(sensors)
    mid = (pieces.start + pieces.end) / 2
    # A sensor within r of both ends is within r + half the piece of its midpoint: a superset to filter.
    near = tree.query_ball_point(mid, radius_m + pieces.length_m / 2 + 1e-9)
    sizes = np.fromiter((len(x) for x in near), int, len(near))
    p = np.repeat(np.arange(len(pieces)), sizes)
    if len(p) == 0:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    j = np.concatenate([np.asarray(x, int) for x in near if x])
    far = np.maximum(np.hypot(*(sensors[j] - pieces.start[p]).T), np.hypot(*(sensors[j] - pieces.end[p]).T))
    keep = far <= radius_m
    p, j, far = p[keep], j[keep], far[keep]
    order = np.lexsort((j, p))
    return p[order], j[order], far[order]


@dataclass(frozen=True)
class AdaptivePieces:
    """The adaptive cut (module docstring): halve a piece while it gives away more than ``loss_m`` metres of
    full-rate flight and its halves stay at least ``min_m`` long; keep the ``top`` best sensors per piece in the
    LP (0: all)."""

    loss_m: float = 0.5
    min_m: float = 3.0
    top: int = 3

    def __post_init__(self) -> None:
        for name in ("loss_m", "min_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, not {value!r}")
        if self.top < 0:
            raise ValueError(f"top must be >= 0, not {self.top!r}")


def _segment_dist(a, b, s):
    """(near, far) ground distance from points s to segments a -> b (rows aligned)."""
    ab = b - a
    ll = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", s - a, ab) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    near = np.hypot(*(a + t[:, None] * ab - s).T)
    far = np.maximum(np.hypot(*(s - a).T), np.hypot(*(s - b).T))
    return near, far


def _halve(start: np.ndarray, end: np.ndarray, split: np.ndarray):
    """Each piece with ``split`` set becomes its two halves, in place, so the order stays the flight order.
    Returns (reps, pos, new start, new end): ``reps`` (1 or 2) the parts of each old piece, ``pos`` where its
    first part lands."""
    reps = 1 + split
    pos = np.cumsum(reps) - reps
    half = (start + end) / 2
    new_start = np.repeat(start, reps, axis=0)
    new_end = np.repeat(end, reps, axis=0)
    new_end[pos[split]] = half[split]
    new_start[pos[split] + 1] = half[split]
    return reps, pos, new_start, new_end


def refine_pieces(pieces: Pieces, sensors_xy, rate, radius_m: float, rule: AdaptivePieces,
                  nearest: int = 4) -> Pieces:
    """``pieces`` halved by the adaptive rule (module docstring), in flight order. ``rate(d)`` is the link rate
    at ground distance d (any unit: only ratios to ``rate(0)`` are used); only ``sensors_xy`` count (a route
    passes its own sensors' ``rate``), the ``nearest`` ones to each piece's middle."""
    sensors = np.asarray(sensors_xy, float).reshape(-1, 2)
    if len(pieces) == 0 or len(sensors) == 0:
        return pieces
    tree = cKDTree(sensors)
    best = float(rate(0.0))
    kq = min(nearest, len(sensors))
    leg, start, end = pieces.leg, pieces.start, pieces.end
    while True:
        length = np.hypot(*(end - start).T)
        can = np.flatnonzero(length >= 2 * rule.min_m)
        if len(can) == 0:
            break
        mid = (start[can] + end[can]) / 2
        _, idx = tree.query(mid, kq)
        idx = np.asarray(idx).reshape(len(can), kq)
        a = np.repeat(start[can], kq, axis=0)
        b = np.repeat(end[can], kq, axis=0)
        near, far = _segment_dist(a, b, sensors[idx.ravel()])
        near, far = near.reshape(-1, kq), far.reshape(-1, kq)
        far_in = np.where(far <= radius_m, far, np.inf)
        pick = np.argmin(far_in, axis=1)  # the sensor with the best far-end rate: the one the LP leans on
        rows = np.arange(len(can))
        f, n = far_in[rows, pick], near[rows, pick]
        ok = np.isfinite(f)
        gap = np.zeros(len(can))
        gap[ok] = (rate(n[ok]) - rate(f[ok])) / best
        split = np.zeros(len(leg), bool)
        split[can[gap * length[can] > rule.loss_m]] = True
        if not split.any():
            break
        reps, pos, start, end = _halve(start, end, split)
        leg = np.repeat(leg, reps)
    return Pieces(leg, start, end, np.hypot(*(end - start).T))


def best_pairs(p, j, far, top: int, keep_all=None):
    """The pairs (sorted by piece, then sensor) restricted to each piece's ``top`` smallest far distances (best
    far-end rates); pairs whose sensor is in the boolean mask ``keep_all`` are always kept."""
    if top <= 0 or len(p) == 0:
        return p, j, far
    order = np.lexsort((far, p))
    ps = p[order]
    first = np.searchsorted(ps, ps)  # index of the piece's first pair in the sorted order
    rank = np.empty(len(p), int)
    rank[order] = np.arange(len(p)) - first
    keep = rank < top
    if keep_all is not None:
        keep |= keep_all[j]
    return p[keep], j[keep], far[keep]


def split_shared(start, end, pair_piece, pair_xy, rate, rule: AdaptivePieces):
    """Pieces ``start[p] -> end[p]`` (P, 2) halved by the adaptive rule for the sensors that transmit on them:
    pair t says that a sensor at ``pair_xy[t]`` transmits on piece ``pair_piece[t]``, and a piece is halved
    while, for its worst such sensor, (R(near) - R(far)) / R(0) * L > ``rule.loss_m`` and L / 2 >= ``rule.min_m``
    (the rule of ``refine_pieces``, applied to the sensors actually scheduled there rather than the nearest).
    Returns (sub_start, sub_end, parent): the sub-pieces in order along each piece, ``parent`` (S,) the piece
    each belongs to."""
    start = np.asarray(start, float).reshape(-1, 2)
    end = np.asarray(end, float).reshape(-1, 2)
    pp = np.asarray(pair_piece, int)
    pxy = np.asarray(pair_xy, float).reshape(-1, 2)
    parent = np.arange(len(start))
    best = float(rate(0.0))
    while len(pp):
        length = np.hypot(*(end - start).T)
        near, far = _segment_dist(start[pp], end[pp], pxy)
        gap = np.zeros(len(start))
        np.maximum.at(gap, pp, (rate(near) - rate(far)) / best * length[pp])
        split = (gap > rule.loss_m) & (length >= 2 * rule.min_m)
        if not split.any():
            break
        reps, pos, start, end = _halve(start, end, split)
        # every pair on a split piece goes to both halves
        pair_reps = reps[pp]
        first = np.repeat(pos[pp], pair_reps)
        second = np.arange(len(first)) - np.repeat(np.cumsum(pair_reps) - pair_reps, pair_reps)
        pp, pxy = first + second, np.repeat(pxy, pair_reps, axis=0)
        parent = np.repeat(parent, reps)
    return start, end, parent
