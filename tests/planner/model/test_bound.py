import numpy as np
import pytest

from planner.algorithms import solve
from planner.model.bound import _groups, certified_bound, emst_edges
from planner.model.problem import Problem


def test_emst_of_a_square_and_of_collinear_points():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
    assert np.sum(emst_edges(sq)) == pytest.approx(4 * np.sqrt(0.5))
    line = np.array([[0.0, 0.0], [3.0, 0.0], [1.0, 0.0], [2.0, 0.0], [5.0, 0.0]])
    assert np.sum(emst_edges(line)) == pytest.approx(5.0)


def test_groups_never_raise_a_sensors_data():
    C = np.random.default_rng(0).uniform(1, 100, 500)
    Cg, ng = _groups(C, most=8)
    assert ng.sum() == 500 and len(Cg) <= 8
    assert Cg.min() == C.min() and np.all(np.diff(Cg) > 0)


@pytest.mark.parametrize("seed,n,k,mbit,side", [(0, 25, 2, 50.0, 3000.0), (1, 40, 3, 10.0, 5000.0),
                                               (2, 30, 1, 20.0, 4000.0), (3, 35, 3, 2.0, 2000.0)])
def test_certified_bound_is_never_above_any_planners_time(seed, n, k, mbit, side):
    rng = np.random.default_rng(seed)
    data = rng.uniform(0.2, 2.0, n) * mbit * 1e6  # mixed data sizes
    p = Problem(rng.uniform(0, side, (n, 2)), data, (side / 2, side / 2), k)
    b = certified_bound(p)
    assert b.value >= b.classic_s
    for alg in ("GCS", "FLY", "SHP", "KMEAN"):
        plan = solve(p, alg, seed=seed)
        assert plan.lower_bound_s == b.value
        assert b.value <= plan.completion_time_s, alg


def test_coupled_bound_beats_the_classic_one_with_heavy_data_far_apart():
    rng = np.random.default_rng(4)
    p = Problem(rng.uniform(0, 5000, (60, 2)), 50e6, (2500, 2500), 3)
    b = certified_bound(p)
    assert b.coupled_s > 1.1 * b.classic_s
    assert b.value <= solve(p, "GCS", seed=0).completion_time_s


@pytest.mark.parametrize("seed,limit", [(0, 1.57), (1, 1.48)])  # with r - rho_b per spur: 1.62 and 1.53
def test_spurs_cost_only_the_distance_to_the_next_level_so_heavy_data_is_bounded_closely(seed, limit):
    """A sensor approached to within rho_{c+1} but not rho_c costs a spur of rho_{c+1} - rho_b at level b (not
    r - rho_b): with heavy data the bound then comes closer to the practitioner's plan, and stays below it."""
    rng = np.random.default_rng(seed)
    p = Problem(rng.uniform(0, 3000, (40, 2)), 50e6, (1500, 1500), 3)
    b = certified_bound(p)
    t = solve(p, "SHP+LP", seed=0).completion_time_s
    assert b.coupled_s <= t
    assert t / b.coupled_s < limit


@pytest.mark.parametrize("seed,n,k,mbit,mixed", [(5, 14, 2, 50.0, False), (6, 18, 3, 20.0, True),
                                                 (7, 12, 1, 100.0, False), (8, 16, 2, 5.0, False)])
def test_flight_split_and_tour_row_are_never_above_any_planners_time(seed, n, k, mbit, mixed):
    """flight_s (with the Held-Karp tour row) bounds every plan; overflown_s bounds the plans that hover
    straight above every sensor (SHP, PB, SHP+LP), and the flight split never falls below the coupled LP."""
    rng = np.random.default_rng(seed)
    side = 2500.0
    data = (rng.uniform(0.3, 2.0, n) if mixed else np.ones(n)) * mbit * 1e6
    p = Problem(rng.uniform(0, side, (n, 2)), data, (side / 2, side / 2), k)
    b = certified_bound(p, tour=True)
    assert b.flight_s > 0 and b.overflown_s > 0
    if not mixed:
        assert b.flight_s >= certified_bound(p).coupled_s - 1e-6
    for alg in ("GCS", "FLY", "SHP", "PB", "SHP+LP", "KMEAN"):
        t = solve(p, alg, seed=seed).completion_time_s
        assert b.value <= t, alg
        if alg in ("SHP", "PB", "SHP+LP"):
            assert b.overflown_s <= t, alg


def test_finer_levels_give_less_data_away_with_heavy_data(monkeypatch):
    """Each level's rate is taken at its near edge: the 64 levels bound a heavy-data field 2 % higher than the
    16 of issue 14's second session did."""
    import planner.model.bound as bound_mod

    rng = np.random.default_rng(0)
    p = Problem(rng.uniform(0, 5000, (120, 2)), 50e6, (2500, 2500), 3)
    fine = certified_bound(p).value
    monkeypatch.setattr(bound_mod, "RHO_LEVELS", tuple(float((b / 16) ** 2) for b in range(16)))
    coarse = certified_bound(p).value
    assert fine >= 1.015 * coarse
