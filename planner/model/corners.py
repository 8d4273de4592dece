"""Corner speed at pass-through waypoints: how fast a multicopter autopilot may pass a waypoint where the route
turns, from the turn angle and the template's corner parameters (planner.model.kinematics applies it as a cap on
the knot speed inside its forward/backward pass, so time and energy both see it).

Two rules, one per firmware family (the template's ``corner_rule``; facts from the firmware sources):

``"tangent-circle"`` (PX4 v1.14 multicopter, FlightTaskAutoLineSmoothVel -> PositionSmoothing::_getMaxXYSpeed
-> TrajectoryConstraints computeStartXYSpeedFromWaypoints / TrajMath computeMaxSpeedInWaypoint): the legs are
joined by a circle tangent to both at ``corner_radius_m`` (NAV_ACC_RAD, 10 m) from the waypoint, flown at the
centripetal acceleration ``corner_accel_mps2`` (MPC_XY_TRAJ_P 0.5 x MPC_ACC_HOR 3 m/s^2 = 1.5 m/s^2):

    v = sqrt(a_c * R * tan(alpha / 2)),   alpha = pi - turn (the angle between the legs at the waypoint)

capped at the cruise speed (straight on: tan -> inf; a U-turn: 0). PX4 also plans to stop at a waypoint whose
next waypoint lies closer than NAV_ACC_RAD (``waypoint_overlap``): cap 0.

``"scurve-blend"`` (ArduCopter 4.x, AC_WPNav with SCurve::advance_target_along_track): each straight leg is its
own S-curve ending at rest at the waypoint; at a fast waypoint the next leg's acceleration is started while this
leg still decelerates, once the middle of that overlap lies within ``corner_radius_m`` (WPNAV_RADIUS, 2 m) of the
waypoint and its lateral acceleration is below ``corner_accel_mps2`` (WPNAV_ACCEL_C; 0 means 2 x WPNAV_ACCEL =
5 m/s^2 since Copter 4.5). With ramps at the acceleration a (WPNAV_ACCEL) the overlap's middle lies
a tau^2 sin(turn / 2) from the waypoint (tau: half the overlap), so the overlap lasts

    T = min(V / a, 2 sqrt(R / (a sin(turn / 2))))

(V / a: the whole ramp, a straight pass loses nothing), and no overlap at all (a stop) when the overlap's lateral
acceleration 2 a sin(turn / 2) reaches a_c. Stopping and restarting costs V / a against cruising through, the
overlap saves T of it; on our trapezoidal legs the knot speed that loses the same V / a - T seconds is

    v = V - sqrt(V^2 - a V T)

which is the cap (it keeps the time of the corner, not the exact speed trace inside the blend).

Choices: the legs stay straight in length (the corner's arc is a few metres shorter: a little conservative);
the caps come from trapezoidal ramps even when the template limits jerk (planner.model.ramps lengthens the
ramps to and from the cap, not the cap itself; the simulator does the same). The
simulated vehicles (sitl.corners) implement the same firmware rules on their own, from the firmware's parameters.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CORNER_RULES", "SAME_POINT_M", "turn_angles", "corner_caps", "check_corner_fields"]

CORNER_RULES = ("tangent-circle", "scurve-blend")


#: Points closer than this (m) count as one for the direction of the legs: a leg of millimetres (a waypoint
#: beside a hover point, coordinates rounded to 1e-7 degree) has no meaningful heading.
SAME_POINT_M = 0.1


def turn_angles(points) -> np.ndarray:
    """(n,) horizontal turn angle (radians, 0 = straight on, pi = U-turn) at each of ``points`` (n, 2 or 3);
    0 at both ends. Runs of points within ``SAME_POINT_M`` of the one before share the turn of the first."""
    p = np.asarray(points, float)
    n = len(p)
    out = np.zeros(n)
    if n < 3:
        return out
    step = np.hypot(*np.diff(p[:, :2], axis=0).T)
    group = np.concatenate([[0], np.cumsum(step > SAME_POINT_M)])
    first = np.flatnonzero(np.concatenate([[True], step > SAME_POINT_M]))
    if len(first) < 3:
        return out
    out[:] = _turns(p[first, :2])[group]
    return out


def _turns(p: np.ndarray) -> np.ndarray:
    out = np.zeros(len(p))
    seg = np.diff(p, axis=0)
    length = np.hypot(*seg.T)
    a, b = seg[:-1], seg[1:]
    la, lb = length[:-1], length[1:]
    ok = (la > 1e-9) & (lb > 1e-9)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ij,ij->i", a, b) / (la * lb)
    out[1:-1] = np.where(ok, np.arccos(np.clip(np.nan_to_num(cos, nan=1.0), -1.0, 1.0)), 0.0)
    return out


def corner_caps(points, limits) -> np.ndarray:
    """(n,) the fastest each of ``points`` may be passed for its turn under ``limits`` (planner.model.kinematics
    Limits; inf where nothing limits it: no corner rule, instant acceleration, the ends, straight passes)."""
    p = np.asarray(points, float)
    n = len(p)
    caps = np.full(n, np.inf)
    rule = getattr(limits, "corner_rule", None)
    if rule is None or limits.accel_mps2 is None or n < 3:
        return caps
    turn = turn_angles(p)[1:-1]
    radius, a_c, speed, accel = limits.corner_radius_m, limits.corner_accel_mps2, limits.speed_mps, limits.accel_mps2
    half = 0.5 * turn
    with np.errstate(divide="ignore", invalid="ignore"):
        if rule == "tangent-circle":
            # tan(alpha / 2) with alpha = pi - turn is cot(turn / 2)
            v = np.sqrt(a_c * radius * np.cos(half) / np.sin(half))
        elif rule == "scurve-blend":
            overlap = np.minimum(speed / accel, 2.0 * np.sqrt(radius / (accel * np.sin(half))))
            v = speed - np.sqrt(np.maximum(0.0, speed * speed - accel * speed * overlap))
            v = np.where(2.0 * accel * np.sin(half) >= a_c, 0.0, v)
        else:
            raise ValueError(f"unknown corner_rule {rule!r} (known: {', '.join(CORNER_RULES)})")
    v = np.where(turn <= 1e-9, np.inf, v)
    if rule == "tangent-circle":  # the next waypoint inside the acceptance radius: PX4 plans a stop here
        v = np.where(np.hypot(*np.diff(p[1:, :2], axis=0).T) < radius, 0.0, v)
    caps[1:-1] = np.nan_to_num(v, nan=np.inf, posinf=np.inf)
    return caps


def check_corner_fields(rule, radius_m, accel_mps2) -> None:
    """ValueError naming the field when a corner rule's parameters are missing or not positive."""
    if rule is None:
        return
    if rule not in CORNER_RULES:
        raise ValueError(f"corner_rule must be one of {', '.join(CORNER_RULES)} or null, not {rule!r}")
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ValueError(f"corner_radius_m must be a positive number of m with corner_rule {rule!r}, not {radius_m!r}")
    if accel_mps2 is None or not (math.isfinite(accel_mps2) and accel_mps2 > 0):
        raise ValueError(f"corner_accel_mps2 must be a positive number of m/s^2 with corner_rule {rule!r}, "
                         f"not {accel_mps2!r}")
