"""Very large fields: the look-up shrink/repair decide exactly as the dense ones."""

import numpy as np
import pytest

import planner.gcs.shrink as shrink
from planner.gcs.lean import lean_plan
from planner.gcs.shrink_local import path_distance
from planner.gcs.geometry import legs, seg_dist
from planner.model.params import DEFAULT_DATA_MBIT
from planner.model.plan import check_plan
from planner.model.problem import Problem

DENSITY = 120 / 25e6


def _field(n, k, seed=0):
    side = np.sqrt(n / DENSITY)
    rng = np.random.default_rng((n, seed))
    return Problem(rng.uniform(0, side, (n, 2)), DEFAULT_DATA_MBIT * 1e6, (side / 2, side / 2), k)


def test_path_distance_is_the_dense_minimum(monkeypatch):
    import planner.gcs.shrink_local as sl

    rng = np.random.default_rng(1)
    P = rng.uniform(0, 1000, (300, 2))
    routes = [[rng.uniform(0, 1000, 2) for _ in range(7)], [], [rng.uniform(0, 1000, 2) for _ in range(4)]]
    monkeypatch.setattr(sl, "CHUNK", 50)  # several blocks
    d, arg = path_distance(P, np.array([500.0, 500.0]), routes)
    D = seg_dist(P, *legs(np.array([500.0, 500.0]), routes))
    assert np.allclose(d, D.min(axis=1)) and np.array_equal(arg, D.argmin(axis=1))


@pytest.mark.parametrize("n", [500])
def test_look_ups_decide_as_the_dense_matrices(monkeypatch, n):
    problem = _field(n, 1)
    monkeypatch.setattr(shrink, "LOCAL_ABOVE", 10**18)
    dense = lean_plan(problem, np.random.default_rng(3))
    monkeypatch.setattr(shrink, "LOCAL_ABOVE", 0)
    local = lean_plan(problem, np.random.default_rng(3))
    check_plan(problem, local)
    assert local.completion_time_s == pytest.approx(dense.completion_time_s, rel=1e-9)
    assert [[tuple(s.xy) for s in r.stops] for r in local.routes] == [[tuple(s.xy) for s in r.stops]
                                                                      for r in dense.routes]


def test_lean_sector_plans_carry_no_circle_crossings():
    """Light data, where ``crossings_pay`` holds: the lean plan still places no pass-through waypoint on a
    sensor's circle (they multiplied a large field's stops and memory for no gain in T; planner.gcs.lean)."""
    from scipy.spatial import cKDTree

    from planner.gcs.crossings import INSIDE, crossings_pay

    problem = _field(400, 1, seed=2)
    assert crossings_pay(problem)
    plan = lean_plan(problem, np.random.default_rng(0))
    check_plan(problem, plan)
    xy = np.array([s.xy for r in plan.routes for s in r.stops])
    d, _ = cKDTree(problem.sensors_xy).query(xy)
    on_circle = np.abs(d - problem.radius * (1 - INSIDE)) < 1e-6 * problem.radius
    assert xy.size and not on_circle.any()
