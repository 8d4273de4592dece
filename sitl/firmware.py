"""What each simulated autopilot does with its defaults: speeds, accelerations, radii, RTL and landing.

Every number is the firmware's documented default (parameter name beside it). ``gcs sitl --firmware``
picks the set; the vehicle reports the same values as parameters (PARAM_REQUEST_LIST). These are the
vehicle's own numbers, kept apart from the planner's templates on purpose: a prediction that agrees with a
flight flown on them is evidence, not an echo.

ArduCopter 4.x (AC_WPNav.cpp / AC_WPNav.h, ArduCopter/config.h and Parameters.cpp):
  WPNAV_SPEED 1000 cm/s, WPNAV_ACCEL 250 cm/s^2, WPNAV_SPEED_UP 250 cm/s, WPNAV_SPEED_DN 150 cm/s,
  WPNAV_RADIUS 200 cm, LAND_SPEED 50 cm/s below LAND_ALT_LOW 1000 cm (above it LAND_SPEED_HIGH 0, i.e.
  WPNAV_SPEED_DN), RTL_ALT 1500 cm (the return is flown at least that high), RTL_SPEED 0 (the return is flown
  at WPNAV_SPEED, not at the mission's DO_CHANGE_SPEED), RTL_LOIT_TIME 5000 ms over home before the descent.
  A waypoint counts as reached once its S-curve has ended and the vehicle is within WPNAV_RADIUS: for a stop
  that is the moment it stands at the point, so a LOITER_TIME timer starts there.
PX4 v1.14 multicopter (mc_pos_control_params.c, navigator_params.c, rtl_params.c):
  MPC_XY_CRUISE 5 m/s, MPC_ACC_HOR 3 m/s^2, MPC_Z_V_AUTO_UP 3 m/s, MPC_Z_V_AUTO_DN 1.5 m/s,
  MPC_LAND_SPEED 0.7 m/s below MPC_LAND_ALT2 5 m, MPC_Z_V_AUTO_DN above MPC_LAND_ALT1 10 m, linear in
  altitude between; NAV_ACC_RAD 10 m: a mission item counts as reached inside that radius, and a hold time
  (LOITER_TIME, waypoint hold) is counted from then, while the vehicle still brakes to the point;
  RTL_RETURN_ALT 60 m (it stops and climbs there first if lower), RTL_LAND_DELAY 0 s; the return is flown
  at MPC_XY_CRUISE. A take-off climbs at MPC_TKO_SPEED 1.5 m/s while lower than MPC_LAND_ALT1 10 m above
  home, then at MPC_Z_V_AUTO_UP (FlightTaskAuto limits a takeoff waypoint's climb so near the ground).

Corners (``sitl.corners``): a waypoint passed without stopping is passed no faster than the firmware's corner
speed for the turn there, braked for at the acceleration above.
  ArduCopter: WPNAV_RADIUS 200 cm (the S-curve blend of two legs starts once the middle of the blend lies
  within it), WPNAV_ACCEL_C 0 cm/s^2 (corner acceleration; 0 = 2 x WPNAV_ACCEL, the default since Copter 4.5,
  AC_WPNav::get_corner_acceleration).
  PX4: NAV_ACC_RAD 10 m and MPC_XY_TRAJ_P 0.5 (the waypoint speed sqrt(MPC_XY_TRAJ_P MPC_ACC_HOR NAV_ACC_RAD
  tan(alpha / 2)), TrajectoryConstraints::computeStartXYSpeedFromWaypoints).

Jerk (``sitl.scurve``): every horizontal speed change is an S-curve, the acceleration built up and taken back
at the jerk limit: ArduCopter WPNAV_JERK 1 m/s^3 (AC_WPNav JERK), PX4 MPC_JERK_AUTO 4 m/s^3 (mc_pos_control
params; the jerk-limited trajectory is always used in missions). A ramp to full acceleration lasts accel / jerk
longer than a constant-acceleration one: 2.5 s on ArduCopter, 0.75 s on PX4.

Not modelled, on purpose and the same for both: ArduCopter's snap limit on its jerk ramps, the arcs that cut
corners (the legs stay straight, only the speed at the waypoint follows the firmware), vertical acceleration,
wind, yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Kinematics", "ARDUCOPTER", "PX4", "KINEMATICS"]


@dataclass(frozen=True)
class Kinematics:
    """One autopilot's motion limits and mode behaviour (SI units)."""

    cruise_mps: float  # horizontal speed until a DO_CHANGE_SPEED, and of the RTL return
    accel_mps2: float  # horizontal acceleration and braking
    climb_mps: float
    descent_mps: float  # descent in flight and in the first stage of landing
    land_mps: float  # final stage of landing
    land_slow_alt_m: float  # below this altitude the landing descends at land_mps
    land_blend_alt_m: float  # between this and land_slow_alt_m the landing speed is blended linearly
    acceptance_m: float  # radius within which a mission item counts as reached
    hold_from_radius: bool  # hold times start on entering acceptance_m (PX4), not on standing at the point
    rtl_alt_m: float  # minimum altitude of the RTL return
    rtl_climb_first: bool  # stop and climb to rtl_alt_m before the return (PX4), else fly it at altitude
    rtl_loiter_s: float  # hover over home before the RTL descent
    takeoff_mps: float | None = None  # a take-off's climb speed below takeoff_slow_alt_m (None: climb_mps)
    takeoff_slow_alt_m: float = 0.0
    corner: str = "none"  # corner rule at pass-through waypoints (sitl.corners): "ardupilot", "px4" or "none"
    traj_p: float = 0.0  # PX4 MPC_XY_TRAJ_P: the corner's share of accel_mps2
    corner_accel_mps2: float = 0.0  # ArduCopter WPNAV_ACCEL_C in m/s^2 (0: twice accel_mps2)
    jerk_mps3: float | None = None  # WPNAV_JERK / MPC_JERK_AUTO: S-curve ramps (sitl.scurve); None: trapezoids
    params: tuple[tuple[str, float], ...] = ()  # (name, value in the firmware's own unit) for PARAM_VALUE

    def land_speed_mps(self, alt_m: float) -> float:
        """Descent speed of a landing at ``alt_m`` above home."""
        if alt_m <= self.land_slow_alt_m:
            return self.land_mps
        if alt_m >= self.land_blend_alt_m:
            return self.descent_mps
        k = (alt_m - self.land_slow_alt_m) / (self.land_blend_alt_m - self.land_slow_alt_m)
        return self.land_mps + k * (self.descent_mps - self.land_mps)

    def takeoff_rate(self, alt_m: float) -> tuple[float, float]:
        """(climb m/s, altitude up to which it holds) of a take-off climbing through ``alt_m``."""
        if self.takeoff_mps is not None and alt_m < self.takeoff_slow_alt_m - 1e-9:
            return self.takeoff_mps, self.takeoff_slow_alt_m
        return self.climb_mps, float("inf")


ARDUCOPTER = Kinematics(
    cruise_mps=10.0, accel_mps2=2.5, climb_mps=2.5, descent_mps=1.5, land_mps=0.5, land_slow_alt_m=10.0,
    land_blend_alt_m=10.0, acceptance_m=2.0, hold_from_radius=False, rtl_alt_m=15.0, rtl_climb_first=False,
    rtl_loiter_s=5.0, corner="ardupilot", corner_accel_mps2=0.0, jerk_mps3=1.0,
    params=(("WPNAV_SPEED", 1000.0), ("WPNAV_ACCEL", 250.0), ("WPNAV_SPEED_UP", 250.0),
            ("WPNAV_SPEED_DN", 150.0), ("WPNAV_RADIUS", 200.0), ("WPNAV_ACCEL_C", 0.0), ("WPNAV_JERK", 1.0),
            ("LAND_SPEED", 50.0), ("LAND_ALT_LOW", 1000.0), ("RTL_ALT", 1500.0), ("RTL_SPEED", 0.0),
            ("RTL_LOIT_TIME", 5000.0)),
)

PX4 = Kinematics(
    cruise_mps=5.0, accel_mps2=3.0, climb_mps=3.0, descent_mps=1.5, land_mps=0.7, land_slow_alt_m=5.0,
    land_blend_alt_m=10.0, acceptance_m=10.0, hold_from_radius=True, rtl_alt_m=60.0, rtl_climb_first=True,
    rtl_loiter_s=0.0, takeoff_mps=1.5, takeoff_slow_alt_m=10.0, corner="px4", traj_p=0.5, jerk_mps3=4.0,
    params=(("MPC_XY_CRUISE", 5.0), ("MPC_TKO_SPEED", 1.5), ("MPC_ACC_HOR", 3.0), ("MPC_Z_V_AUTO_UP", 3.0), ("MPC_Z_V_AUTO_DN", 1.5),
            ("MPC_LAND_SPEED", 0.7), ("MPC_LAND_ALT1", 10.0), ("MPC_LAND_ALT2", 5.0), ("NAV_ACC_RAD", 10.0),
            ("MPC_XY_TRAJ_P", 0.5), ("MPC_JERK_AUTO", 4.0), ("RTL_RETURN_ALT", 60.0), ("RTL_LAND_DELAY", 0.0)),
)

KINEMATICS = {"ardupilot": ARDUCOPTER, "px4": PX4}
