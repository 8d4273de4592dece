import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.channel import Channel
from planner.model.params import Params
from planner.model.tour_bound import held_karp, level_costs, spur_cost


def _best_cycle(c: np.ndarray) -> float:
    m = len(c)
    return min(sum(c[a, b] for a, b in zip((0,) + p, p + (0,))) for p in itertools.permutations(range(1, m)))


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 7), st.integers(0, 10_000))
def test_held_karp_is_never_above_the_cheapest_cycle(m, seed):
    rng = np.random.default_rng(seed)
    c = rng.uniform(0, 100, (m, m))
    c = (c + c.T) / 2
    np.fill_diagonal(c, 0)
    hk = held_karp(c, iterations=80)
    best = _best_cycle(c)
    assert hk <= best + 1e-9
    assert hk >= 0.6 * best  # and it is a bound worth having, not 0


def test_held_karp_is_exact_on_a_square():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    c = np.hypot(*(sq[:, None] - sq[None]).transpose(2, 0, 1))
    assert held_karp(c) == pytest.approx(4.0, rel=1e-6)
    assert held_karp(c[:2, :2]) == pytest.approx(2.0)  # depot and one sensor: out and back


def _segment_loss(a, b, sensors, phi, step=0.25):
    """The loss integral of the straight segment a -> b, midpoint rule (a curve the bound must not exceed)."""
    length = float(np.hypot(*(b - a)))
    m = max(2, int(length / step))
    t = (np.arange(m) + 0.5) / m
    pts = a + t[:, None] * (b - a)
    d = np.min(np.hypot(*(pts[:, None, :] - sensors[None]).transpose(2, 0, 1)), axis=1)
    return float(np.sum(phi(d)) * length / m)


@settings(max_examples=15, deadline=None)
@given(st.integers(2, 6), st.integers(0, 10_000))
def test_level_costs_never_exceed_the_loss_of_a_straight_leg(n, seed):
    """c(a, b) bounds the loss of every curve between a and b, so in particular of the straight one; the depot
    is a point, not a disc."""
    rng = np.random.default_rng(seed)
    ch = Channel(Params(radius_m=300.0))
    sensors = rng.uniform(0, 1200, (n, 2))
    depot = rng.uniform(0, 1200, 2)
    levels = np.concatenate([np.linspace(0, 300, 25)[1:], [450, 600, 900, 1500]])
    phi_at = 1 - ch.rate(np.concatenate([[0.0], levels])) / ch.best_rate
    c = level_costs(depot, sensors, levels, np.diff(phi_at))
    assert np.allclose(c, c.T) and np.all(c >= 0)
    pts = np.vstack([depot, sensors])
    phi = lambda d: 1 - ch.rate(d) / ch.best_rate  # noqa: E731
    for a in range(n + 1):
        for b in range(a + 1, n + 1):
            straight = _segment_loss(pts[a], pts[b], sensors, phi)
            assert c[a, b] <= straight * 1.002 + 1e-6, (a, b)


def test_level_costs_of_two_lone_sensors_approach_the_straight_leg_from_below():
    """Far from every other sensor the cheapest curve is the straight leg: with fine levels the bound comes
    within a few per cent of it."""
    ch = Channel(Params(radius_m=500.0))
    sensors = np.array([[0.0, 0.0], [400.0, 0.0]])
    levels = np.linspace(0, 400, 401)[1:]
    phi_at = 1 - ch.rate(np.concatenate([[0.0], levels])) / ch.best_rate
    c = level_costs(np.array([0.0, 5000.0]), sensors, levels, np.diff(phi_at))
    straight = _segment_loss(sensors[0], sensors[1], sensors, lambda d: 1 - ch.rate(d) / ch.best_rate)
    assert 0.98 * straight <= c[1, 2] <= straight


def test_spur_cost_counts_only_the_part_beyond_each_level():
    levels = np.array([10.0, 20.0, 30.0])
    w = np.array([0.1, 0.2, 0.3])
    # spur part (5, 25]: beyond 10 -> 15 m, beyond 20 -> 5 m, beyond 30 -> 0
    assert spur_cost(levels, w, 5.0, 25.0) == pytest.approx(2 * (0.1 * 15 + 0.2 * 5))
    assert spur_cost(levels, w, 30.0, 40.0) == pytest.approx(2 * (0.1 * 10 + 0.2 * 10 + 0.3 * 10))
