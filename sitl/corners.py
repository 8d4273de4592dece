"""How fast the simulated autopilot passes a waypoint it does not stop at: its corner rule and its braking.

The vehicle flies straight geodesic legs; at a pass-through waypoint it may be no faster than the firmware's
corner speed for the turn there, and it must still be able to brake, at its acceleration, for every corner and
for the stop that follow. Both are the firmware's own rules with its own parameters (``sitl.firmware``):

PX4 v1.14 (PositionSmoothing::_getMaxXYSpeed -> computeXYSpeedFromWaypoints): the speed at a waypoint is
sqrt(MPC_XY_TRAJ_P * MPC_ACC_HOR * NAV_ACC_RAD * tan(alpha / 2)), alpha the angle between the leg in and the leg
out as seen from the waypoint (180 deg straight on), capped at the cruise speed, and 0 when the waypoint after
lies within NAV_ACC_RAD of it.

ArduCopter 4.x (SCurve::advance_target_along_track): every leg ends at rest on its own, and the next leg is
started while this one still brakes once the middle of that overlap is within WPNAV_RADIUS of the waypoint
(with WPNAV_ACCEL ramps the middle lies a t^2 sin(turn / 2) away, t half the overlap) and its lateral
acceleration, 2 WPNAV_ACCEL sin(turn / 2), below the corner acceleration WPNAV_ACCEL_C (0: twice WPNAV_ACCEL).
The overlap (at most a whole ramp, cruise / WPNAV_ACCEL) is time the corner saves against a stop; the vehicle
here brakes to the waypoint speed that loses the rest of the stop's time on its straight-leg profile.

What is passed on (``pass_speed_mps``): the fastest speed at this leg's end from which every later corner and
the final stop can still be met, the least of sqrt(v_k^2 + 2 a D_k) over the points k ahead (v_k their corner
speed, D_k the distance there along the legs), walked forward point by point.
"""

from __future__ import annotations

import math

from pyproj import Geod

from sitl.scurve import reach_mps

__all__ = ["corner_mps", "pass_speed_mps"]

_GEOD = Geod(ellps="WGS84")


def corner_mps(turn_deg: float, out_leg_m: float, cruise_mps: float, kin) -> float:
    """The firmware's speed limit at a waypoint where the route turns by ``turn_deg`` (0 straight on) onto a leg
    ``out_leg_m`` long, at cruise ``cruise_mps``, for kinematics ``kin`` (sitl.firmware.Kinematics)."""
    turn = math.radians(min(180.0, abs(turn_deg)))
    if kin.corner == "none":
        return math.inf
    if kin.corner == "px4" and out_leg_m < kin.acceptance_m:
        return 0.0  # the next waypoint lies inside the acceptance radius: PX4 plans to stop here
    if turn < 1e-9:
        return math.inf
    if kin.corner == "px4":
        alpha = math.pi - turn
        if alpha <= 0.0:
            return 0.0
        return min(cruise_mps, math.sqrt(kin.traj_p * kin.accel_mps2 * kin.acceptance_m * math.tan(alpha / 2.0)))
    if kin.corner == "ardupilot":
        a = kin.accel_mps2
        corner_accel = kin.corner_accel_mps2 if kin.corner_accel_mps2 > 0 else 2.0 * a
        s = math.sin(turn / 2.0)
        if 2.0 * a * s >= corner_accel:
            return 0.0
        half = math.sqrt(kin.acceptance_m / (a * s))
        overlap = min(cruise_mps / a, 2.0 * half)
        lost_s = cruise_mps / a - overlap  # what the corner still costs against cruising through
        # braking from cruise to v and accelerating back costs (cruise - v)^2 / (a cruise) on a straight leg
        return max(0.0, cruise_mps - math.sqrt(lost_s * a * cruise_mps))
    raise ValueError(f"unknown corner rule {kin.corner!r}")


#: Points closer than this (m) are one point for the headings of the legs beside them: a leg of millimetres
#: (mission coordinates are kept to 1e-7 degree) has no heading the autopilot could follow.
_SAME_POINT_M = 0.1


def _turn_at(points, i: int) -> float:
    """Heading change (degrees) at ``points[i]`` between the legs from and to the nearest points more than
    ``_SAME_POINT_M`` away on either side (0 where there is none)."""
    lat, lon = points[i]
    j = i - 1
    while j >= 0 and _GEOD.inv(points[j][1], points[j][0], lon, lat)[2] <= _SAME_POINT_M:
        j -= 1
    m = i + 1
    while m < len(points) and _GEOD.inv(lon, lat, points[m][1], points[m][0])[2] <= _SAME_POINT_M:
        m += 1
    if j < 0 or m >= len(points):
        return 0.0
    _, back, _ = _GEOD.inv(points[j][1], points[j][0], lon, lat)
    az_out = _GEOD.inv(lon, lat, points[m][1], points[m][0])[0]
    return abs((az_out - (back + 180.0) + 180.0) % 360.0 - 180.0)


def pass_speed_mps(here, path, cruise_mps: float, kin) -> float:
    """The fastest the vehicle may pass the end of the leg from ``here`` (lat, lon) to ``path[0]``.

    ``path``: (lat, lon, stop) of the leg's end (a pass-through waypoint) and of the points after it, up to and
    including the next point it stops at (the last; one that is not a stop ends the look-ahead)."""
    a = kin.accel_mps2
    points = [(float(here[0]), float(here[1]))] + [(float(p[0]), float(p[1])) for p in path]
    best = math.inf
    ahead_m = 0.0  # distance from the leg's end to point k along the legs
    for k, (lat, lon, stop) in enumerate(path):
        i = k + 1
        if k > 0:
            ahead_m += _GEOD.inv(points[i - 1][1], points[i - 1][0], lon, lat)[2]
        if stop:
            v = 0.0
        elif i + 1 < len(points):
            out_m = _GEOD.inv(lon, lat, points[i + 1][1], points[i + 1][0])[2]
            v = corner_mps(_turn_at(points, i), out_m, cruise_mps, kin)
        else:
            v = math.inf
        if not math.isfinite(v):
            continue
        reach = (reach_mps(v, ahead_m, a, kin.jerk_mps3) if kin.jerk_mps3 else math.sqrt(v * v + 2.0 * a * ahead_m))
        best = min(best, reach)
    return best
