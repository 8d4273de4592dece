"""Corner speed at pass-through waypoints (planner.model.corners) and its effect on the kinematics' time and
energy. Expected values are written out from the firmware rules (PX4's tangent circle, ArduCopter's S-curve
overlap), not taken from the module."""

import math
from dataclasses import replace

import numpy as np
import pytest

from planner.model.corners import corner_caps, turn_angles
from planner.model.trajectory import Phase
from planner.model.kinematics import FlightSpec, Limits, Point, knot_speeds, route_time_s, timed_flight

PX4 = Limits(5.0, 3.0, 3.0, 1.5, 0.7, corner_rule="tangent-circle", corner_radius_m=10.0, corner_accel_mps2=1.5)
ARDU = Limits(10.0, 2.5, 2.5, 1.5, 0.5, corner_rule="scurve-blend", corner_radius_m=2.0, corner_accel_mps2=5.0)
PLAIN = Limits(10.0, 2.5, 2.5, 1.5, 0.5)


def _vee(turn_deg, leg_m=200.0):
    th = math.radians(turn_deg)
    return np.array([[-leg_m, 0.0], [0.0, 0.0], [leg_m * math.cos(th), leg_m * math.sin(th)]])


def test_turn_angles_are_the_heading_change():
    assert turn_angles(_vee(90.0))[1] == pytest.approx(math.pi / 2)
    assert turn_angles(_vee(0.0))[1] == pytest.approx(0.0, abs=1e-12)
    assert turn_angles(_vee(180.0))[1] == pytest.approx(math.pi)
    assert turn_angles(_vee(30.0))[[0, 2]].tolist() == [0.0, 0.0]  # the ends do not turn


def test_px4_corner_speed_at_90_degrees_is_the_tangent_circle_speed():
    # sqrt(MPC_XY_TRAJ_P x MPC_ACC_HOR x NAV_ACC_RAD x tan(alpha / 2)), alpha = 90 deg between the legs
    assert corner_caps(_vee(90.0), PX4)[1] == pytest.approx(math.sqrt(0.5 * 3.0 * 10.0 * 1.0))
    assert corner_caps(_vee(60.0), PX4)[1] == pytest.approx(math.sqrt(15.0 * math.tan(math.radians(60.0))))


def test_arducopter_corner_speed_at_90_degrees_loses_what_the_overlap_does_not_save():
    overlap = 2.0 * math.sqrt(2.0 / (2.5 * math.sin(math.radians(45.0))))  # the middle within WPNAV_RADIUS
    v = corner_caps(_vee(90.0), ARDU)[1]
    # braking to v and back on straight legs loses (V - v)^2 / (a V): the stop's V / a less the overlap
    assert (10.0 - v) ** 2 / (2.5 * 10.0) == pytest.approx(10.0 / 2.5 - overlap)
    assert 3.0 < v < 3.3


@pytest.mark.parametrize("limits", [PX4, ARDU])
def test_a_straight_pass_keeps_cruise_speed(limits):
    pts = np.array([[0.0, 0.0], [300.0, 0.0], [600.0, 0.0]])
    assert np.isinf(corner_caps(pts, limits)).all()
    u = knot_speeds(np.array([300.0, 300.0]), np.array([True, False, True]), limits.speed_mps,
                    limits.accel_mps2, corner_caps(pts, limits))
    assert u[1] == limits.speed_mps


@pytest.mark.parametrize("limits", [PX4, ARDU])
def test_a_u_turn_is_nearly_a_stop(limits):
    assert corner_caps(_vee(180.0), limits)[1] == pytest.approx(0.0, abs=1e-6)
    if limits is PX4:
        assert corner_caps(_vee(179.0), limits)[1] < 0.4


def test_sharper_turns_are_slower():
    for limits in (PX4, ARDU):
        caps = [corner_caps(_vee(d), limits)[1] for d in (20.0, 45.0, 90.0, 135.0)]
        assert all(a >= b for a, b in zip(caps, caps[1:])) and caps[-1] < caps[0]


def test_px4_stops_where_the_next_waypoint_is_inside_the_acceptance_radius():
    pts = np.array([[0.0, 0.0], [300.0, 0.0], [305.0, 0.0], [600.0, 0.0]])
    assert corner_caps(pts, PX4)[1] == 0.0 and np.isinf(corner_caps(pts, PX4)[2])


def test_no_corner_rule_or_instant_acceleration_changes_nothing():
    assert np.isinf(corner_caps(_vee(90.0), PLAIN)).all()
    instant = Limits(50.0, None, 2.5, 1.5, 0.5, corner_rule="tangent-circle", corner_radius_m=10.0,
                     corner_accel_mps2=1.5)
    assert np.isinf(corner_caps(_vee(90.0), instant)).all()


def _zigzag(n=6, leg=150.0):
    pts = [Point(leg * (k + 1), leg * (k % 2), 50.0, 0.0, False) for k in range(n)]
    pts[-1] = Point(pts[-1].x, pts[-1].y, 50.0, 20.0, True)
    return FlightSpec((0.0, 0.0), 50.0, tuple(pts))


@pytest.mark.parametrize("limits", [PX4, ARDU])
def test_corners_make_a_zigzag_slower_and_the_trajectory_agrees(limits):
    spec = _zigzag()
    plain = replace(limits, corner_rule=None)
    slow, fast = route_time_s(limits, spec), route_time_s(plain, spec)
    v, a = limits.speed_mps, limits.accel_mps2
    cap = np.minimum(v, corner_caps(np.array([[0.0, 0.0]] + [[p.x, p.y] for p in spec.points]), limits)[1:-1])
    # legs long enough for whole ramps: each corner loses (V - v)^2 / (a V) against passing at cruise speed
    assert slow - fast == pytest.approx(float(((v - cap) ** 2 / (a * v)).sum()), rel=1e-9)
    assert slow - fast > 0.3
    flight = timed_flight(limits, spec)
    assert flight.completion_time_s == pytest.approx(slow)
    # the trajectory passes each corner at its cap
    speeds = np.linalg.norm(flight.trajectory.velocity(flight.arrival_s[:-1])[:, :2], axis=1)
    assert speeds == pytest.approx(cap, abs=1e-6)


@pytest.mark.parametrize("template", ["px4-multicopter", "ardupilot-copter"])
def test_chain_legs_with_corners_equal_the_trajectory_integral(template):
    """The sortie DP's leg prices (chain_legs with the corner caps) add up to the energy integrated over the
    timed trajectory of the same zigzag: one pricing of corners, not two."""
    from gcs.mission.templates import load_template
    from planner.model.energy import chain_legs, climb_and_landing, trajectory_energy_wh

    t = load_template(template)
    e, lim = t.energy, t.limits()
    spec = _zigzag()
    xy = np.array([[0.0, 0.0]] + [[p.x, p.y] for p in spec.points] + [[0.0, 0.0]])
    stop = np.array([True] + [p.stop for p in spec.points] + [True])
    d = np.hypot(*np.diff(xy, axis=0).T)
    caps = corner_caps(xy, lim)
    assert np.isfinite(caps[1:-2]).all()  # every zigzag knot is a corner
    lt, le = chain_legs(e, lim, d, stop, caps)
    flight = timed_flight(lim, spec)
    held = flight.trajectory.time_in(Phase.HOVER)  # PX4 holds less the brake-in inside NAV_ACC_RAD
    hover_wh = held * float(e.hover_power_w) / 3600.0
    assert le.sum() + hover_wh + climb_and_landing(e, lim, 50.0)[2] == pytest.approx(
        trajectory_energy_wh(flight.trajectory, e), rel=1e-9)
    assert lt.sum() + held + lim.climb_s(50.0) == pytest.approx(flight.completion_time_s, rel=1e-12)
    no_corner = chain_legs(e, lim, d, stop)
    assert le.sum() > no_corner[1].sum() and lt.sum() > no_corner[0].sum()
