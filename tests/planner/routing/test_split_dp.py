"""Exact min-max split: equals brute force over every cut of small tours."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from planner.routing.split_dp import segment_costs, split_tour


def brute_force(tour_xy, depot, service, k, speed):
    c = segment_costs(tour_xy, depot, service, speed)
    m = len(tour_xy)
    best = np.inf
    for parts in range(1, min(k, m) + 1):
        for cuts in itertools.combinations(range(1, m), parts - 1):
            bounds = (0,) + cuts + (m,)
            best = min(best, max(c[a, b - 1] for a, b in zip(bounds, bounds[1:])))
    return best


@settings(max_examples=60, deadline=None)
@given(m=st.integers(1, 8), k=st.integers(1, 4), seed=st.integers(0, 10_000), speed=st.sampled_from([1.0, 7.5]))
def test_split_equals_brute_force(m, k, seed, speed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 100, (m, 2))
    depot = rng.uniform(0, 100, 2)
    service = rng.uniform(0, 30, m) * rng.integers(0, 2)
    res = split_tour(xy, depot, service, k, speed)
    assert len(res.cuts) <= k
    assert res.max_cost == np.float64(res.max_cost)
    assert abs(res.max_cost - brute_force(xy, depot, service, k, speed)) <= 1e-6 * max(1.0, res.max_cost)
    routes = res.routes(range(m))
    assert [v for r in routes for v in r] == list(range(m))


def test_one_far_vertex_sets_the_bound():
    # a single vertex far away: no split can beat its own round trip
    xy = np.array([[1.0, 0.0], [100.0, 0.0], [2.0, 0.0]])
    res = split_tour(xy, [0.0, 0.0], np.zeros(3), 3)
    assert abs(res.max_cost - 200.0) < 1e-9


def test_empty_tour():
    res = split_tour(np.zeros((0, 2)), [0.0, 0.0], np.zeros(0), 2)
    assert res.cuts == () and res.max_cost == 0.0


@settings(max_examples=200, deadline=None)
@given(m=st.integers(1, 6), k=st.integers(1, 3), seed=st.integers(0, 10_000),
       frac=st.floats(0.0, 1.0), digits=st.integers(0, 3))
def test_a_stop_on_the_way_home_never_adds_a_route(m, k, seed, frac, digits):
    # The last stop lies on the segment from the one before it to the depot (frac 1: the same point, a
    # coincident sensor): in exact arithmetic it costs nothing, so the split must still use at most k routes.
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-1000, 1000, (m, 2)).round(digits)
    xy = np.vstack([xy, xy[-1] * frac])
    res = split_tour(xy, [0.0, 0.0], np.zeros(len(xy)), k, 10.0)
    assert 1 <= len(res.cuts) <= k
    assert [v for r in res.routes(range(len(xy))) for v in r] == list(range(len(xy)))


def test_rounding_on_a_collinear_stop_keeps_one_route():
    # found on a 500-sensor field (gcs plan --uavs 4): c(0, 1) came out one ulp above c(0, 2), the greedy at
    # c(0, 2) cut there, and k = 1 got two routes ("2 routes for 1 drones")
    xy = np.array([[-219.851, 949.386], [250.523, 387.246], [121.59908408220859, 187.9618195315358]])
    res = split_tour(xy, [0.0, 0.0], np.zeros(3), 1, 10.0)
    assert res.cuts == (0,)


def test_a_tour_doubling_back_along_a_line_is_never_cut_into_more_than_k_routes():
    """Collinear stops, the last between the others: c(0, 1) = c(0, 2) exactly, but rounding put c(0, 1) one ulp
    above the single route's cost, and k = 1 came back with 2 routes (GCS at n = 1,000, k = 10, seed 5 then
    failed in a sector: "2 routes for 1 drones")."""
    a, b, c, ang = 88.93564024627199, 523.43472739492, 515.5888440421108, 3.5901844413707793
    depot = np.array([-493.59111733568983, 272.64920122538865])
    xy = depot + np.outer([a, b, c], [np.cos(ang), np.sin(ang)])
    res = split_tour(xy, depot, np.zeros(3), 1, 10.0)
    assert res.cuts == (0,) and res.max_cost == pytest.approx(2 * b / 10.0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        lo, hi = sorted(rng.uniform(0, 1000, 2))
        u = rng.uniform(0, 2 * np.pi)
        pts = depot + np.outer([lo, hi, rng.uniform(lo, hi), rng.uniform(0, lo)], [np.cos(u), np.sin(u)])
        for k in (1, 2, 3):
            assert len(split_tour(pts, depot, np.zeros(4), k, 10.0).cuts) <= k
