import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from planner.paper.tour import AcoSettings, aco_tour, christofides_tour, distance_matrix, rotate_to_start, tour_length


def _optimum(dist):
    n = len(dist)
    return min(tour_length(dist, (0, *p)) for p in itertools.permutations(range(1, n)))


def _is_tour(t, n):
    return t[0] == 0 and sorted(t.tolist()) == list(range(n))


def test_distance_matrix_and_tour_length():
    d = distance_matrix([(0, 0), (3, 4), (3, 0)])
    assert d[0, 1] == 5 and d[1, 2] == 4 and np.allclose(d, d.T)
    assert tour_length(d, [0, 1, 2]) == pytest.approx(12)
    assert tour_length(d, [2]) == 0.0
    assert rotate_to_start([3, 1, 0, 2], 0).tolist() == [0, 2, 3, 1]


def test_aco_finds_the_polygon_order_on_points_in_convex_position():
    ang = np.random.default_rng(0).permutation(np.linspace(0, 2 * np.pi, 25)[:-1])
    xy = np.c_[np.cos(ang), np.sin(ang)] * 1000
    d = distance_matrix(xy)
    t = aco_tour(d, np.random.default_rng(1))
    assert _is_tour(t, 24)
    assert tour_length(d, t) == pytest.approx(tour_length(d, np.argsort(ang)))


@pytest.mark.parametrize("seed", range(4))
def test_aco_reaches_the_optimum_on_small_instances(seed):
    d = distance_matrix(np.random.default_rng(seed).uniform(0, 5000, (8, 2)))
    t = aco_tour(d, np.random.default_rng(seed))
    assert tour_length(d, t) == pytest.approx(_optimum(d))


def test_aco_is_deterministic_for_a_seed_and_uses_its_settings():
    d = distance_matrix(np.random.default_rng(7).uniform(0, 5000, (30, 2)))
    a = aco_tour(d, np.random.default_rng(3))
    b = aco_tour(d, np.random.default_rng(3))
    assert np.array_equal(a, b) and _is_tour(a, 30)
    one_ant = aco_tour(d, np.random.default_rng(3), AcoSettings(ants=1, iterations=1))
    assert _is_tour(one_ant, 30)
    assert tour_length(d, a) <= tour_length(d, one_ant)
    with pytest.raises(ValueError):
        AcoSettings(rho=0)


def test_aco_handles_coincident_nodes_and_tiny_inputs():
    xy = np.array([(0, 0), (0, 0), (100, 0), (100, 0), (50, 80)], float)
    d = distance_matrix(xy)
    t = aco_tour(d, np.random.default_rng(0))
    assert _is_tour(t, 5)
    assert tour_length(d, t) == pytest.approx(_optimum(d))
    for n in (1, 2, 3):
        assert aco_tour(distance_matrix(np.zeros((n, 2))), np.random.default_rng(0)).tolist() == list(range(n))


def test_aco_with_every_node_at_one_spot_is_a_tour_without_nan(recwarn):
    # SHP over sensors all placed at the depot: the nearest-neighbour length is 0 and tau0 = ants / 0 filled
    # the pheromone with inf and the weights with NaN (RuntimeWarnings; the ants then walked node 0 only)
    d = distance_matrix(np.zeros((7, 2)))
    with np.errstate(all="raise"):
        t = aco_tour(d, np.random.default_rng(0))
    assert _is_tour(t, 7)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 50), st.integers(0, 50)), min_size=1, max_size=8))
def test_christofides_is_a_tour_within_three_halves_of_optimum(pts):
    d = distance_matrix(np.asarray(pts, float) * 10)
    t = christofides_tour(d)
    assert _is_tour(t, len(pts))
    if len(pts) > 3:
        assert tour_length(d, t) <= 1.5 * _optimum(d) + 1e-6
