"""The simulated vehicles' jerk-limited ramps (sitl.scurve, the firmware defaults WPNAV_JERK 1 m/s^3 and
MPC_JERK_AUTO 4 m/s^3) against the S-curve's closed form: a full ramp lasts dv / a + a / j, a short one
2 sqrt(dv / j), and covers its mean speed times that."""

import math
from dataclasses import replace

import pytest

from sitl.firmware import ARDUCOPTER, PX4
from sitl.scurve import change_m, plan_leg, speed_change
from tests.sitl.test_flight import ALT, HOME, _dist, _fly, _mission, _point, _stop_to_stop_s


def test_the_firmware_defaults_limit_jerk():
    assert ARDUCOPTER.jerk_mps3 == 1.0 and dict(ARDUCOPTER.params)["WPNAV_JERK"] == 1.0
    assert PX4.jerk_mps3 == 4.0 and dict(PX4.params)["MPC_JERK_AUTO"] == 4.0


def test_a_full_speed_change_takes_dv_over_a_plus_a_over_j_and_its_mean_speed_times_that():
    pieces = speed_change(0.0, 10.0, 2.5, 1.0)
    assert sum(t for t, _ in pieces) == pytest.approx(10.0 / 2.5 + 2.5 / 1.0)
    assert max(abs(j) for _, j in pieces) == 1.0
    assert change_m(0.0, 10.0, 2.5, 1.0) == pytest.approx(5.0 * 6.5)
    assert change_m(4.0, 1.0, 3.0, 4.0) == pytest.approx(2.5 * (3.0 / 3.0 + 0.75))


def test_a_short_speed_change_never_reaches_the_acceleration_limit():
    pieces = speed_change(0.0, 1.0, 2.5, 1.0)  # dv = 1 < a^2 / j = 6.25
    assert sum(t for t, _ in pieces) == pytest.approx(2.0)
    prof = plan_leg(1000.0, 0.0, 1.0, 0.0, 2.5, 1.0)
    assert max(abs(prof.state(t)[2]) for t in (0.5, 1.0, 1.5)) <= 1.0 + 1e-12  # peak acceleration sqrt(j dv)


def test_a_planned_leg_ends_at_rest_exactly_at_its_end():
    for length in (3.0, 8.0, 40.0, 500.0):
        prof = plan_leg(length, 0.0, 10.0, 0.0, 2.5, 1.0)
        s, v, a = prof.state(prof.duration_s)
        assert s == pytest.approx(length, abs=1e-6) and v == pytest.approx(0.0, abs=1e-9)
        assert abs(a) < 1e-9
        assert prof.duration_s == pytest.approx(_stop_to_stop_s(length, 10.0, 2.5, 1.0), rel=1e-6)


@pytest.mark.parametrize("step_s", [0.3, 1.0, 3.7])
def test_the_simulated_copter_ramps_slower_with_jerk_whatever_the_step(step_s):
    points = [_point(30, 2000), _point(100, 300)]
    flight, _ = _fly(_mission(points, 12.0, (20.0, 0.0)), kin=ARDUCOPTER, step_s=step_s)
    trapezoid, _ = _fly(_mission(points, 12.0, (20.0, 0.0)), kin=replace(ARDUCOPTER, jerk_mps3=None), step_s=step_s)
    path = [HOME, *points]
    expected = ALT / 2.5 + sum(_stop_to_stop_s(_dist(a, b), 12.0, 2.5, 1.0) for a, b in zip(path, path[1:]))
    expected += 20.0 + _stop_to_stop_s(_dist(points[-1], HOME), 10.0, 2.5, 1.0)  # RTL at WPNAV_SPEED
    assert math.isclose(flight.mission_home_s, expected, abs_tol=0.01)  # positions at 1e-7 degree
    # three stops, each ramp a / j = 2.5 s longer: 2 x 1.25 s per leg
    assert flight.mission_home_s - trapezoid.mission_home_s == pytest.approx(3 * 2.5, abs=1e-6)


def test_land_brakes_on_an_s_curve_where_it_is():
    from sitl.flight import Flight, FlightConfig

    items = _mission([_point(0, 1000)], 10.0, rtl=False)
    flight = Flight(FlightConfig(*HOME, kinematics=ARDUCOPTER), lambda: items)
    flight.start_mission(0)
    flight.advance(ALT / 2.5 + 6.5 + 50.0)  # climb, the 6.5 s S-curve to 10 m/s over 32.5 m, cruise 500 m
    flight.land()
    flight.advance(6.5 + 20 / 1.5 + 10 / 0.5 + 1)
    assert flight.landed
    assert _dist(HOME, (flight.lat_deg, flight.lon_deg)) == pytest.approx(532.5 + 32.5, abs=0.01)  # braked 32.5 m
