import numpy as np
import pytest

from planner.paper.allocate import allocate
from planner.model.plan import Stop, check_plan, lower_bound, make_plan, make_route
from planner.model.problem import Problem


def hover_plan(problem, groups, stops_xy=None):
    """A hover-only plan: route i visits, in order, the stops of groups[i]; each stop hovers long enough to
    collect its sensors' data at the stop. ``stops_xy`` maps a group entry to its position (default: the
    sensor itself) and a group entry may be a tuple of sensors served together."""
    ch = problem.channel()
    routes = []
    for group in groups:
        stops = []
        for entry in group:
            sensors = entry if isinstance(entry, tuple) else (entry,)
            pos = stops_xy[entry] if stops_xy else problem.sensors_xy[sensors[0]]
            d = np.hypot(*(problem.sensors_xy[list(sensors)] - pos).T)
            shares = tuple(float(t) for t in problem.data_bits[list(sensors)] / ch.rate(d))
            stops.append(Stop(float(pos[0]), float(pos[1]), float(sum(shares)), sensors, shares))
        routes.append(make_route(problem.depot_xy, stops, problem.params.speed_mps))
    return make_plan(problem, "HAND", routes)


def angular_plan(problem):
    """Hover above every sensor, sensors dealt to the k drones by angle around the depot, each route in
    angle order."""
    rel = problem.sensors_xy - problem.depot_xy
    order = np.argsort(np.arctan2(rel[:, 1], rel[:, 0]))
    return hover_plan(problem, [list(map(int, g)) for g in np.array_split(order, problem.k)])


def test_one_sensor_hover_shrinks_by_the_bits_collected_in_flight():
    # Depot 100 m from the sensor: both legs lie inside r, cut into two 50 m pieces each.
    p = Problem([[100.0, 0.0]], 50e6, [0.0, 0.0], 1)
    ch = p.channel()
    plan = hover_plan(p, [[0]])
    out = allocate(p, plan, mu_max_m=50.0)
    check_plan(p, out)
    # Each piece lasts 1 s; its rate is taken at its end farther from the sensor (100 m, then 50 m).
    flown_bits = 2 * float(ch.rate(100.0) + ch.rate(50.0))
    (stop,) = out.routes[0].stops
    assert stop.hover_s == pytest.approx(plan.routes[0].stops[0].hover_s - flown_bits / ch.best_rate, rel=1e-6)
    assert out.completion_time_s == pytest.approx(4.0 + stop.hover_s, rel=1e-9)
    assert sum(c.seconds for c in out.routes[0].collections) == pytest.approx(4.0, rel=1e-6)
    assert dict(out.settings)["allocation"] == "lp"


def test_sensor_collected_entirely_in_flight_needs_no_hover():
    p = Problem([[100.0, 0.0]], 1e6, [0.0, 0.0], 1)
    out = allocate(p, hover_plan(p, [[0]]), mu_max_m=50.0)
    check_plan(p, out)
    assert out.routes[0].stops[0].hover_s == 0.0
    assert out.completion_time_s == pytest.approx(4.0)


def test_legs_outside_every_disc_change_nothing():
    # The depot is 10 km away; only the last ~500 m of each leg is near the sensor, and a sensor needing no
    # data is allowed: the LP must still meet C_j exactly and never lengthen the mission.
    p = Problem([[10_000.0, 0.0], [10_100.0, 0.0]], [20e6, 0.0], [0.0, 0.0], 2)
    plan = hover_plan(p, [[0], [1]])
    out = allocate(p, plan)
    check_plan(p, out)
    assert out.completion_time_s <= plan.completion_time_s
    # Drone 1 flies 2 x ~500 m within r of sensor 0 at 50 m/s: ~20 s of flight collection.
    assert out.routes[0].stops[0].hover_s < plan.routes[0].stops[0].hover_s


@pytest.mark.parametrize("seed", range(6))
def test_random_instances_meet_every_c_j_and_never_raise_t(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 60))
    k = int(rng.integers(1, 4))
    side = float(rng.choice([1500.0, 5000.0]))
    p = Problem(rng.uniform(0, side, (n, 2)), rng.uniform(1e6, 80e6, n), [side / 2, side / 2], k)
    plan = angular_plan(p)
    check_plan(p, plan)
    out = allocate(p, plan)
    check_plan(p, out)
    assert lower_bound(p) <= out.completion_time_s <= plan.completion_time_s
    # Eq. (32): no stop hovers longer than before (up to the repair of solver round-off).
    for before, after in zip(plan.routes, out.routes):
        assert len(before.stops) == len(after.stops)
        for s0, s1 in zip(before.stops, after.stops):
            assert (s0.x, s0.y) == (s1.x, s1.y)
            assert s1.hover_s <= s0.hover_s * (1 + 1e-6) + 1e-6
    # The routes are unchanged, so the flight times are too.
    assert [r.flight_time_s for r in out.routes] == pytest.approx([r.flight_time_s for r in plan.routes])


def test_serving_at_any_stop_is_never_worse_than_the_assigned_stop():
    rng = np.random.default_rng(7)
    p = Problem(rng.uniform(0, 2000, (30, 2)), 30e6, [1000.0, 1000.0], 2)
    plan = angular_plan(p)
    any_stop = allocate(p, plan, serve="any")
    assigned = allocate(p, plan, serve="assigned")
    for out in (any_stop, assigned):
        check_plan(p, out)
    assert any_stop.completion_time_s <= assigned.completion_time_s * (1 + 1e-7)
    assert assigned.completion_time_s <= plan.completion_time_s
    # With serve="assigned" a sensor's hover share stays at its own stop.
    for route in assigned.routes:
        for s in route.stops:
            for j in s.sensors:
                assert np.allclose(p.sensors_xy[j], s.xy)


def test_uncapped_hover_is_never_worse_than_capped():
    rng = np.random.default_rng(3)
    p = Problem(rng.uniform(0, 3000, (25, 2)), 40e6, [1500.0, 1500.0], 3)
    plan = angular_plan(p)
    capped = allocate(p, plan)
    free = allocate(p, plan, cap_hover=False)
    check_plan(p, free)
    assert free.completion_time_s <= capped.completion_time_s * (1 + 1e-7)


def test_balance_pass_keeps_t_and_does_not_add_hover():
    rng = np.random.default_rng(11)
    p = Problem(rng.uniform(0, 5000, (40, 2)), 50e6, [2500.0, 2500.0], 3)
    plan = angular_plan(p)
    plain = allocate(p, plan, balance=False)
    balanced = allocate(p, plan, balance=True)
    check_plan(p, balanced)
    assert balanced.completion_time_s == pytest.approx(plain.completion_time_s, rel=1e-6, abs=1e-5)
    total = lambda q: sum(r.hover_time_s for r in q.routes)  # noqa: E731
    assert total(balanced) <= total(plain) + 1e-5


def test_visit_all_problems_are_returned_unchanged():
    p = Problem([[100.0, 0.0], [300.0, 50.0]], 10e6, [0.0, 0.0], 1, visit_all=True)
    plan = hover_plan(p, [[0, 1]])
    out = allocate(p, plan)
    assert out.routes == plan.routes
    assert dict(out.settings)["allocation"].startswith("input kept")


def test_unknown_serve_mode_is_rejected():
    p = Problem([[100.0, 0.0]], 1e6, [0.0, 0.0], 1)
    with pytest.raises(ValueError, match="serve"):
        allocate(p, hover_plan(p, [[0]]), serve="nearest")


@pytest.mark.parametrize("n,seed", [(12, 0), (40, 1), (90, 2)])
def test_fly_is_fhf_then_the_lp_and_never_worse(n, seed):
    from planner.paper.allocate import fly
    from planner.paper.fhf import fhf

    rng = np.random.default_rng((n, seed))
    p = Problem(rng.uniform(0, 5000, (n, 2)), 2e6, [2500.0, 2500.0], 3)
    base = fhf(p, np.random.default_rng(seed), None)
    out = fly(p, np.random.default_rng(seed), None)
    check_plan(p, out)
    assert out.algorithm == "FLY"
    assert dict(out.settings)["input_time_s"] == pytest.approx(base.completion_time_s)
    assert lower_bound(p) <= out.completion_time_s <= base.completion_time_s
    # Same routes as FHF: the LP only re-times them.
    assert [len(r.stops) for r in out.routes] == [len(r.stops) for r in base.routes]
    assert [r.length_m for r in out.routes] == pytest.approx([r.length_m for r in base.routes])


def test_a_failed_solve_returns_the_input_plan(monkeypatch):
    import planner.paper.allocate as allocate_module

    class Failed:
        status, message, x = 2, "The problem is infeasible.", None

    monkeypatch.setattr(allocate_module, "_solve_lp", lambda *args, **kw: Failed())
    p = Problem([[100.0, 0.0]], 5e6, [0.0, 0.0], 1)
    plan = hover_plan(p, [[0]])
    out = allocate(p, plan)
    assert out.routes == plan.routes
    assert dict(out.settings)["allocation"] == "input kept: LP The problem is infeasible."


def test_allocate_routes_returns_the_lp_answer_unjudged_and_allocate_keeps_a_better_input():
    from dataclasses import replace

    from planner.paper.allocate import allocate_routes

    # Pass-through stops (hover 0) are not a feasible schedule, so their T means nothing: allocate_routes
    # answers anyway, and the answer collects every bit.
    p = Problem([[300.0, 0.0], [300.0, 400.0]], 500e6, [0.0, 0.0], 1)
    routes = [make_route(p.depot_xy, [Stop(300.0, 0.0, 0.0), Stop(300.0, 400.0, 0.0)], p.params.speed_mps)]
    res = allocate_routes(p, make_plan(p, "HAND", routes), cap_hover=False)
    assert res.ok and res.reason == ""
    check_plan(p, res.plan)
    assert res.plan.completion_time_s > routes[0].completion_time_s
    # allocate compares with its input: an input claiming a far shorter T is kept, with the reason
    claimed = replace(make_plan(p, "HAND", routes), settings=())
    kept = allocate(p, claimed, cap_hover=False)
    assert kept.routes == claimed.routes
    assert dict(kept.settings)["allocation"] == "input kept: LP answer not better than the input"


def test_allocate_routes_says_why_there_is_no_answer():
    from planner.paper.allocate import allocate_routes

    p = Problem([[100.0, 0.0]], 1e6, [0.0, 0.0], 1, hover_s=[3.0], visit_all=True)
    res = allocate_routes(p, hover_plan(p, [[0]]))
    assert not res.ok and res.plan is None and "visit-all" in res.reason
    with pytest.raises(ValueError, match="serve must be one of"):
        allocate_routes(p, hover_plan(p, [[0]]), serve="nearest")


@pytest.mark.parametrize("data_mbit", [2.0, 50.0])
def test_adaptive_pieces_never_slower_than_uniform_and_checked(make_problem, data_mbit):
    # the adaptive pieces nest in the uniform ones, so the LP on them is never worse (discretize's docstring)
    from planner.model.discretize import AdaptivePieces
    from planner.paper.allocate import allocate_routes

    p = make_problem(25, k=2, seed=3, side=2000.0, data_mbit=data_mbit)
    plan = angular_plan(p)
    uniform = allocate_routes(p, plan, cap_hover=False)
    fine = allocate_routes(p, plan, cap_hover=False, fine=AdaptivePieces(loss_m=0.5, min_m=2.0, top=0))
    assert uniform.ok and fine.ok
    check_plan(p, fine.plan)
    assert fine.plan.completion_time_s <= uniform.plan.completion_time_s * (1 + 1e-7)
    assert dict(fine.plan.settings)["pieces"].startswith("adaptive")
    assert "pieces" not in dict(uniform.plan.settings)
    pieces = [c for r in fine.plan.routes for c in r.collections]
    assert min(np.hypot(*(np.subtract(c.end, c.start))) for c in pieces) < 25.0  # actually cut finer
    if data_mbit == 50.0:  # heavy data: every flight second counts, and the finer pieces pay
        assert fine.plan.completion_time_s < uniform.plan.completion_time_s * 0.995
