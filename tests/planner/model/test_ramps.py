"""Jerk-limited (S-curve) ramps (planner.model.ramps) and what they do to the kinematics' time and energy.
Expected values are written out from the S-curve's closed form (tau = dv / a + a / j, or 2 sqrt(dv / j) for a
ramp too short to reach a), not taken from the module."""

import math

import numpy as np
import pytest

from planner.model.kinematics import FlightSpec, Limits, Point, leg_times, route_time_s, stop_cost_s, timed_flight
from planner.model.ramps import peak_mps, ramp_m, ramp_s, reach_mps
from planner.model.trajectory import Phase

ARDU_J = Limits(10.0, 2.5, 2.5, 1.5, 0.5, jerk_mps3=1.0)
ARDU = Limits(10.0, 2.5, 2.5, 1.5, 0.5)


def test_a_full_ramp_lasts_dv_over_a_plus_a_over_j():
    assert float(ramp_s(10.0, 2.5, 1.0)) == pytest.approx(10.0 / 2.5 + 2.5 / 1.0)
    assert float(ramp_s(5.0, 3.0, 4.0)) == pytest.approx(5.0 / 3.0 + 0.75)
    assert float(ramp_s(10.0, 2.5, None)) == pytest.approx(4.0)  # no jerk limit: the trapezoid


def test_a_short_ramp_never_reaches_the_acceleration_limit():
    # dv = 1 < a^2 / j = 6.25: a triangle of acceleration, peak sqrt(j dv) = 1 m/s^2, 2 s in all
    assert float(ramp_s(1.0, 2.5, 1.0)) == pytest.approx(2.0 * math.sqrt(1.0 / 1.0))
    assert float(ramp_s(6.25, 2.5, 1.0)) == pytest.approx(5.0)  # both branches meet at dv = a^2 / j


def test_a_ramp_covers_its_mean_speed_times_its_time():
    assert float(ramp_m(2.0, 10.0, 2.5, 1.0)) == pytest.approx(6.0 * (8.0 / 2.5 + 2.5))
    for v0, d in ((0.0, 5.0), (0.0, 100.0), (3.0, 2.0), (2.0, 50.0)):
        v1 = reach_mps(v0, d, 2.5, 1.0)
        assert v1 > v0 and float(ramp_m(v0, v1, 2.5, 1.0)) == pytest.approx(d, rel=1e-12)
    assert reach_mps(1.0, 10.0, 2.5, None) == pytest.approx(math.sqrt(1.0 + 2 * 2.5 * 10.0))


def test_a_rest_to_rest_leg_too_short_to_cruise_peaks_where_both_ramps_fill_it():
    vp = float(peak_mps(8.0, 0.0, 0.0, 10.0, 2.5, 1.0))
    assert vp * float(ramp_s(vp, 2.5, 1.0)) == pytest.approx(8.0, rel=1e-9)
    t_acc, t_mid, t_brk, peak = leg_times(np.array([8.0]), 0.0, 0.0, 10.0, 2.5, 1.0)
    assert t_mid[0] == pytest.approx(0.0, abs=1e-9) and t_acc[0] == pytest.approx(2 * math.sqrt(vp / 1.0))


def test_every_stop_costs_a_over_j_more_with_jerk():
    # a rest-to-rest leg long enough to cruise: D / V + tau(V), against D / V + V / a for the trapezoid
    spec = FlightSpec((0.0, 0.0), 50.0, (Point(500.0, 0.0, 50.0, 10.0),))
    assert route_time_s(ARDU_J, spec) - route_time_s(ARDU, spec) == pytest.approx(2 * 2.5 / 1.0)
    assert stop_cost_s(ARDU_J) == pytest.approx(10.0 / 2.5 + 2.5)


def test_the_trajectory_ends_each_ramp_where_the_s_curve_does():
    spec = FlightSpec((0.0, 0.0), 50.0, (Point(30.0, 0.0, 50.0, 0.0, False), Point(60.0, 40.0, 50.0, 5.0)))
    flight = timed_flight(ARDU_J, spec)
    assert flight.completion_time_s == pytest.approx(route_time_s(ARDU_J, spec), rel=1e-12)
    assert flight.completion_time_s > timed_flight(ARDU, spec).completion_time_s
    # at rest at the hover point and back over the pad: positions at ramp ends are exact
    assert flight.trajectory.position(flight.arrival_s[1]).ravel()[:2] == pytest.approx([60.0, 40.0], abs=1e-6)
    assert flight.trajectory.position(flight.completion_time_s).ravel()[:2] == pytest.approx([0.0, 0.0], abs=1e-6)


@pytest.mark.parametrize("template", ["px4-multicopter", "ardupilot-copter"])
def test_chain_legs_with_jerk_equal_the_trajectory_integral(template):
    """The sortie DP's leg prices see the same S-curve ramps as the timed trajectory."""
    from dataclasses import replace

    from gcs.mission.templates import load_template
    from planner.model.energy import chain_legs, climb_and_landing, trajectory_energy_wh

    t = load_template(template)
    assert t.jerk_mps3 is not None
    e, lim = t.energy, replace(t.limits(), corner_rule=None)
    pts = ((40.0, 0.0, False), (40.0, 15.0, False), (300.0, 15.0, True), (310.0, 0.0, True))
    spec = FlightSpec((0.0, 0.0), 50.0, tuple(Point(x, y, 50.0, 3.0 if s else 0.0, s) for x, y, s in pts))
    xy = np.array([[0.0, 0.0]] + [[p.x, p.y] for p in spec.points] + [[0.0, 0.0]])
    stop = np.array([True] + [p.stop for p in spec.points] + [True])
    lt, le = chain_legs(e, lim, np.hypot(*np.diff(xy, axis=0).T), stop)
    flight = timed_flight(lim, spec)
    held = flight.trajectory.time_in(Phase.HOVER)
    assert lt.sum() + held + lim.climb_s(50.0) == pytest.approx(flight.completion_time_s, rel=1e-12)
    assert le.sum() + held * float(e.hover_power_w) / 3600.0 + climb_and_landing(e, lim, 50.0)[2] == pytest.approx(
        trajectory_energy_wh(flight.trajectory, e), rel=1e-9)
    slower = chain_legs(e, replace(lim, jerk_mps3=None), np.hypot(*np.diff(xy, axis=0).T), stop)
    assert lt.sum() > slower[0].sum()


def test_a_bad_jerk_is_refused_naming_the_field(tmp_path):
    import json

    from gcs.mission.templates import TemplateError, load_template, templates_dir

    doc = json.loads((templates_dir() / "ardupilot-copter.json").read_text())
    for bad in (0.0, -1.0, "fast"):
        doc["jerk_mps3"] = bad
        path = tmp_path / "t.json"
        path.write_text(json.dumps(doc))
        with pytest.raises(TemplateError, match="jerk_mps3"):
            load_template(str(path))
    with pytest.raises(ValueError, match="jerk_mps3"):
        Limits(10.0, 2.5, 2.5, 1.5, 0.5, jerk_mps3=-2.0)
