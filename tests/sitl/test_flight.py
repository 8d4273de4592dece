"""The simulated flight: firmware kinematics integrated step by step, checked against closed-form times.

The expected times here are written out from the firmware rules (trapezoidal legs at the firmware's
acceleration, stops at hold points, climbs and landings at its vertical speeds), not taken from the planner.
"""

import math
from dataclasses import replace

from hypothesis import given, settings, strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pyproj import Geod

from sitl.firmware import ARDUCOPTER as ARDUCOPTER_JERK, PX4 as PX4_JERK

#: These tests check the trapezoid integration (no jerk limit) against its closed forms; the S-curve ramps the
#: firmware defaults fly are tested in tests/sitl/test_scurve.py.
ARDUCOPTER = replace(ARDUCOPTER_JERK, jerk_mps3=None)
PX4 = replace(PX4_JERK, jerk_mps3=None)
from sitl.flight import Flight, FlightConfig
from sitl.mission_store import MissionItem

HOME = (47.397742, 8.545594)
GEOD = Geod(ellps="WGS84")
REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
ALT = 30.0


def _point(azimuth_deg, dist_m, origin=HOME):
    lon, lat, _ = GEOD.fwd(origin[1], origin[0], azimuth_deg, dist_m)
    return lat, lon


def _dist(a, b):
    return GEOD.inv(a[1], a[0], b[1], b[0])[2]


def _wp(seq, lat, lon, command=mavlink.MAV_CMD_NAV_WAYPOINT, hold_s=0.0, alt=ALT):
    return MissionItem(seq, REL, command, 0, 1, hold_s, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), alt)


def _mission(points, speed_mps=8.0, hover_s=(), rtl=True, seq0_home=False, delay_s=None, stop=True):
    items = [MissionItem(0, REL, mavlink.MAV_CMD_NAV_WAYPOINT)] if seq0_home else []
    if delay_s is not None:
        items.append(MissionItem(len(items), mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_NAV_DELAY,
                                 param1=delay_s, param2=-1, param3=-1, param4=-1))
    items.append(MissionItem(len(items), REL, mavlink.MAV_CMD_NAV_TAKEOFF, z=ALT))
    items.append(MissionItem(len(items), REL, mavlink.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=speed_mps,
                             param3=-1))
    for k, (lat, lon) in enumerate(points):
        hover = hover_s[k] if k < len(hover_s) else 0.0
        command = mavlink.MAV_CMD_NAV_LOITER_TIME if stop else mavlink.MAV_CMD_NAV_WAYPOINT
        items.append(_wp(len(items), lat, lon, command, hover))
    if rtl:
        items.append(MissionItem(len(items), REL, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH))
    return tuple(items)


def _stop_to_stop_s(length_m, v, a, j=None):
    """A leg from rest to rest: trapezoidal (or, if short, triangular) without a jerk limit; with jerk ``j``
    two S-curve ramps of tau = v / a + a / j (2 sqrt(v / j) below v = a^2 / j), each covering v tau / 2."""
    if j is None:
        return length_m / v + v / a if length_m >= v * v / a else 2.0 * math.sqrt(length_m / a)

    def tau(dv):
        return dv / a + a / j if dv >= a * a / j else 2.0 * math.sqrt(dv / j)

    if length_m >= v * tau(v):
        return length_m / v + tau(v)
    vp = (-a / j + math.sqrt((a / j) ** 2 + 4.0 * length_m / a)) * a / 2.0  # vp tau(vp) = L, long ramps
    if vp < a * a / j:
        vp = (length_m * math.sqrt(j) / 2.0) ** (2.0 / 3.0)  # short ramps: 2 vp sqrt(vp / j) = L
    return 2.0 * tau(vp)


def _fly(items, kin=ARDUCOPTER, step_s=1.0, skip_seq0=False, limit_s=1e6):
    flight = Flight(FlightConfig(*HOME, kinematics=kin, skip_seq0=skip_seq0), lambda: items)
    flight.start_mission(0)
    events = []
    while flight.time_s < limit_s and not (events and events[-1].kind == "landed"):
        events += flight.advance(step_s)
    return flight, events


def test_arducopter_mission_time_is_climb_trapezoids_hovers_and_rtl_at_wpnav_speed():
    points = [_point(30, 2000), _point(100, 3500), _point(200, 1200)]
    hover = (20.0, 35.0, 0.0)
    flight, events = _fly(_mission(points, 12.0, hover), step_s=3.7)
    kinds = [e.kind for e in events]
    assert kinds.count("mission_start") == 1 and kinds.count("mission_home") == 1 and kinds[-1] == "landed"
    path = [HOME, *points]
    expected = ALT / 2.5 + sum(_stop_to_stop_s(_dist(a, b), 12.0, 2.5) for a, b in zip(path, path[1:]))
    expected += sum(hover) + _stop_to_stop_s(_dist(points[-1], HOME), 10.0, 2.5)  # RTL_SPEED 0: WPNAV_SPEED
    assert flight.mission_start_s == 0.0
    assert math.isclose(flight.mission_home_s, expected, rel_tol=1e-6)
    # RTL_LOIT_TIME 5 s, then WPNAV_SPEED_DN 1.5 m/s down to LAND_ALT_LOW 10 m, LAND_SPEED 0.5 m/s below
    assert math.isclose(flight.mission_landed_s, expected + 5.0 + 20 / 1.5 + 10 / 0.5, rel_tol=1e-6)
    assert flight.landed and flight.alt_m == 0.0


def test_plain_waypoints_are_passed_at_speed():
    points = [_point(0, 300), _point(0, 600), _point(0, 900)]  # collinear: one long trapezoid
    flight, _ = _fly(_mission(points, 10.0, stop=False))
    out = _stop_to_stop_s(_dist(HOME, points[-1]), 10.0, 2.5)  # the last one stops: RTL follows
    assert math.isclose(flight.mission_home_s, ALT / 2.5 + 2 * out, abs_tol=0.01)  # positions at 1e-7 degree


def test_px4_counts_hold_from_the_acceptance_radius_and_climbs_to_rtl_altitude_first():
    p = _point(45, 600)
    flight, events = _fly(_mission([p], 8.0, (30.0,)), kin=PX4, step_s=0.9)
    a, r = PX4.accel_mps2, PX4.acceptance_m
    braking_inside_s = math.sqrt(2 * r / a)  # from NAV_ACC_RAD to standing still (8 m/s brakes over 10.7 m)
    takeoff_s = 10.0 / 1.5 + (ALT - 10.0) / 3.0  # MPC_TKO_SPEED below MPC_LAND_ALT1, then MPC_Z_V_AUTO_UP
    expected = takeoff_s + _stop_to_stop_s(_dist(HOME, p), 8.0, a) + 30.0 - braking_inside_s
    expected += (60.0 - ALT) / 3.0 + _stop_to_stop_s(_dist(p, HOME), 5.0, a)  # RTL_RETURN_ALT, MPC_XY_CRUISE
    assert math.isclose(flight.mission_home_s, expected, rel_tol=1e-6)
    blend_s = math.log(1.5 / 0.7) / ((1.5 - 0.7) / (10.0 - 5.0))  # MPC_LAND_ALT1 -> ALT2, speed linear
    assert math.isclose(flight.mission_landed_s, expected + 50 / 1.5 + blend_s + 5 / 0.7, rel_tol=1e-6)


def test_speed_and_acceleration_stay_within_the_limits():
    items = _mission([_point(0, 400), _point(90, 50), _point(180, 700)], 12.0, (3.0, 0.0, 1.0))
    flight = Flight(FlightConfig(*HOME, kinematics=ARDUCOPTER), lambda: items)
    flight.start_mission(0)
    previous = 0.0
    for _ in range(4000):
        flight.advance(0.1)
        assert flight.v_mps <= 12.0 + 1e-9
        assert abs(flight.v_mps - previous) <= 2.5 * 0.1 + 1e-9
        previous = flight.v_mps
        if flight.state == "hover":
            assert flight.v_mps == 0.0


def test_long_legs_are_geodesic():
    p = _point(45, 50_000)
    flight, _ = _fly(_mission([p], 15.0), step_s=50.0)
    expected = ALT / 2.5 + _stop_to_stop_s(50_000, 15.0, 2.5) + _stop_to_stop_s(50_000, 10.0, 2.5)
    assert math.isclose(flight.mission_home_s, expected, rel_tol=1e-6)


@settings(max_examples=20, deadline=None)
@given(st.floats(min_value=0.05, max_value=40.0))
def test_event_times_do_not_depend_on_the_step(step_s):
    items = _mission([_point(10, 800), _point(250, 600)], 8.0, (12.0, 7.0))
    _, reference = _fly(items, kin=PX4, step_s=0.5)
    _, events = _fly(items, kin=PX4, step_s=step_s)
    assert [(e.kind, e.seq) for e in events] == [(e.kind, e.seq) for e in reference]
    for a, b in zip(events, reference):
        assert math.isclose(a.time_s, b.time_s, abs_tol=1e-6)


def test_nav_delay_holds_the_take_off_and_counts_in_mission_time():
    p = _point(0, 500)
    plain, _ = _fly(_mission([p], 10.0, (5.0,)))
    delayed, events = _fly(_mission([p], 10.0, (5.0,), delay_s=42.0), step_s=0.3)
    assert math.isclose(delayed.mission_home_s - plain.mission_home_s, 42.0, abs_tol=1e-6)
    takeoff = [e for e in events if e.kind == "reached"][1]  # seq 0 is the delay, seq 1 the take-off
    assert math.isclose(takeoff.time_s, 42.0 + ALT / 2.5, abs_tol=1e-6)


def test_nav_delay_until_a_time_of_day():
    item = MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_NAV_DELAY, param1=-1, param2=10, param3=0,
                       param4=30)
    flight = Flight(FlightConfig(*HOME, start_unix_s=10 * 3600.0), lambda: (item,))
    flight.start_mission(0)
    events = flight.advance(100.0)
    assert [round(e.time_s, 6) for e in events if e.kind == "reached"] == [30.0]


def test_ardupilot_seq0_is_home_and_not_flown():
    far = _point(90, 5000)
    items = (_wp(0, *far),) + _mission([_point(0, 300)], 10.0, (5.0,), seq0_home=True)[1:]
    flight, events = _fly(items, skip_seq0=True)
    assert 0 not in [e.seq for e in events if e.kind == "reached"]
    assert math.isclose(flight.mission_home_s, ALT / 2.5 + 2 * _stop_to_stop_s(300, 10.0, 2.5) + 5.0,
                        abs_tol=0.01)  # the item's position is rounded to 1e-7 degree


def test_mission_ending_away_from_home_holds_and_rtl_brings_it_back():
    p = _point(270, 400)
    items = _mission([p], 10.0, rtl=False)
    flight = Flight(FlightConfig(*HOME, kinematics=ARDUCOPTER), lambda: items)
    flight.start_mission(0)
    events = flight.advance(500.0)
    assert "mission_end" in [e.kind for e in events] and flight.state == "hold" and not flight.landed
    flight.return_to_launch()
    events = flight.advance(500.0)
    assert [e.kind for e in events] == ["mission_home", "landed"] and flight.landed
    assert math.isclose(flight.mission_home_s, 500.0 + _stop_to_stop_s(400, 10.0, 2.5), rel_tol=1e-6)


def test_land_brakes_and_descends_where_it_is():
    items = _mission([_point(0, 1000)], 10.0, rtl=False)
    flight = Flight(FlightConfig(*HOME, kinematics=ARDUCOPTER), lambda: items)
    flight.start_mission(0)
    flight.advance(ALT / 2.5 + 4.0 + 46.0)  # climb, accelerate to 10 m/s over 20 m, cruise 460 m
    flight.land()
    events = flight.advance(10 / 2.5 + 20 / 1.5 + 10 / 0.5 + 1)
    assert [e.kind for e in events] == ["landed"] and flight.landed
    assert math.isclose(_dist(HOME, (flight.lat_deg, flight.lon_deg)), 480 + 20, abs_tol=0.01)  # braked 20 m


def test_a_waypoint_just_before_a_stop_is_passed_no_faster_than_the_vehicle_can_brake():
    """A pass-through waypoint 0.4 m short of a hover point at the end of a 600 m leg (gcs plan's fly-by entry
    points make such pairs): the vehicle brakes before it at its acceleration, so the two legs fly as one
    trapezoid. It used to pass the waypoint at 10 m/s and stop within 0.4 m, at 125 m/s^2, 2 s sooner than
    any multicopter can (found flying a field across the antimeridian: -0.98 % against the plan)."""
    near, far = _point(0, 600.0), _point(0, 600.4)
    items = (MissionItem(0, REL, mavlink.MAV_CMD_NAV_TAKEOFF, z=ALT),
             MissionItem(1, REL, mavlink.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=10.0, param3=-1),
             _wp(2, *near), _wp(3, *far, mavlink.MAV_CMD_NAV_LOITER_TIME, 5.0),
             MissionItem(4, REL, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH))
    flight = Flight(FlightConfig(*HOME, kinematics=ARDUCOPTER), lambda: items)
    flight.start_mission(0)
    previous, reached = 0.0, {}
    while 3 not in reached and flight.time_s < 400:
        for e in flight.advance(0.05):
            if e.kind == "reached":
                reached[e.seq] = e.time_s
        assert abs(flight.v_mps - previous) <= 2.5 * 0.05 + 1e-9  # WPNAV_ACCEL, braking included
        previous = flight.v_mps
    expected = ALT / 2.5 + _stop_to_stop_s(_dist(HOME, far), 10.0, 2.5)
    assert math.isclose(reached[3], expected, abs_tol=0.01)
    assert reached[3] - reached[2] > 0.3  # about sqrt(2 x 0.4 / 2.5) = 0.57 s from the waypoint to rest


def _corner_mission(turn_deg, speed_mps, leg_m=400.0):
    corner = _point(0, leg_m)
    end = _point(turn_deg, leg_m, corner)
    items = (MissionItem(0, REL, mavlink.MAV_CMD_NAV_TAKEOFF, z=ALT),
             MissionItem(1, REL, mavlink.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=speed_mps, param3=-1),
             _wp(2, *corner), _wp(3, *end, mavlink.MAV_CMD_NAV_LOITER_TIME, 1.0),
             MissionItem(4, REL, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH))
    return items, corner, end


def _fly_to_reached(items, kin, seq, step_s=0.05):
    flight = Flight(FlightConfig(*HOME, kinematics=kin), lambda: items)
    flight.start_mission(0)
    reached, slowest = {}, math.inf
    while seq not in reached and flight.time_s < 2000:
        for e in flight.advance(step_s):
            if e.kind == "reached":
                reached[e.seq] = e.time_s
        if flight.time_s > 20.0 and 2 not in reached or 2 in reached and flight.time_s - reached[2] < 0.5:
            slowest = min(slowest, flight.v_mps)  # over the corner (sampled every step_s: 0.12 m/s apart)
    return reached, slowest


def test_px4_slows_for_a_corner_to_its_tangent_circle_speed():
    """A 90-degree pass-through corner between 400 m legs: PX4 passes it at sqrt(MPC_XY_TRAJ_P MPC_ACC_HOR
    NAV_ACC_RAD tan(45 deg)) = 3.87 m/s and loses (V - v)^2 / (a V) against a straight pass."""
    v = math.sqrt(0.5 * 3.0 * 10.0)
    items, corner, end = _corner_mission(90.0, 5.0)
    reached, at_corner = _fly_to_reached(items, PX4, 3)
    assert v - 1e-6 <= at_corner < v + 0.16
    legs = reached[3] - _climb_s_px4()
    expected = _stop_to_stop_s(_dist(HOME, corner) + _dist(corner, end), 5.0, 3.0) + (5.0 - v) ** 2 / 15.0
    assert math.isclose(legs, expected, abs_tol=0.02)


def _climb_s_px4():
    return 10.0 / 1.5 + (ALT - 10.0) / 3.0  # MPC_TKO_SPEED below MPC_LAND_ALT1, then MPC_Z_V_AUTO_UP


def test_arducopter_slows_for_a_corner_by_what_the_s_curve_overlap_does_not_save():
    """A 90-degree corner at 10 m/s: the legs' ramps overlap 2 sqrt(WPNAV_RADIUS / (WPNAV_ACCEL sin 45 deg))
    seconds of the 4 s a stop would cost, and the corner costs the rest."""
    overlap = 2.0 * math.sqrt(2.0 / (2.5 * math.sin(math.radians(45.0))))
    items, corner, end = _corner_mission(90.0, 10.0)
    reached, at_corner = _fly_to_reached(items, ARDUCOPTER, 3)
    expected = ALT / 2.5 + _stop_to_stop_s(_dist(HOME, corner) + _dist(corner, end), 10.0, 2.5)
    assert math.isclose(reached[3], expected + 10.0 / 2.5 - overlap, abs_tol=0.02)
    assert 2.0 < at_corner < 5.0
    straight, _, _ = _corner_mission(0.0, 10.0)
    assert _fly_to_reached(straight, ARDUCOPTER, 3)[0][3] < reached[3] - 1.5
