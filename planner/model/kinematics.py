"""Firmware kinematics: from a neutral description of a flight to its timed :class:`Trajectory`.

The paper (Qin et al. 2019, Eq. (18)) times a route as length / v plus the hover times: instant acceleration,
starting and ending at mission altitude. A multicopter autopilot flies a mission differently, and this module
says how, in one place that the flight plan (gcs.mission.flight_plan) and the planner both use:

* it waits on its pad for ``start_delay_s`` (GROUND), then climbs vertically to the mission altitude: at
  ``takeoff_mps`` up to ``takeoff_alt_m``, then at ``climb_mps`` (PX4's mission take-off climbs at MPC_TKO_SPEED
  while closer to the ground than MPC_LAND_ALT1 and at MPC_Z_V_AUTO_UP above, FlightTaskAuto; ArduCopter's
  NAV_TAKEOFF climbs at WPNAV_SPEED_UP throughout, ``takeoff_mps`` None);
* every leg is a straight line: it accelerates at ``accel_mps2`` (WPNAV_ACCEL, MPC_ACC_HOR) up to the cruise
  speed, cruises, and brakes at the same rate; with ``jerk_mps3`` (WPNAV_JERK, MPC_JERK_AUTO) each ramp is an
  S-curve, dv / a + a / j long instead of dv / a (planner.model.ramps: one constant-acceleration piece of the
  S-curve's exact duration and length, so times and positions at the ramp ends are exact and only the speed
  inside a ramp is a straight line), else a trapezoid; it comes to rest at
  every hover point (NAV_LOITER_TIME stops) and at the end, and passes pass-through waypoints at speed, no
  faster than the firmware's corner speed for the turn there (planner.model.corners: PX4's tangent circle at
  NAV_ACC_RAD, ArduCopter's S-curve blend within WPNAV_RADIUS; the template's ``corner_rule``). When a
  leg is too short to reach the cruise speed the profile is a triangle; the speeds at pass-through points are
  the fastest that still allow every later stop and corner (a forward and a backward pass over the knots, the
  classic time-optimal profile for a chain of straight segments);
* a hover's timer starts when the item counts as reached: ArduCopter once it stands at the point
  (``hold_radius_m`` 0), PX4 on entering NAV_ACC_RAD (``hold_radius_m`` 10 m) while it still brakes, so it holds
  at the point for the item's time less that brake-in (:func:`hold_lead_s`; the flight plan lengthens PX4's
  items by it, so the time over the point is what the planner asked for);
* back over the pad at mission altitude it descends at ``descent_mps`` (WPNAV_SPEED_DN, MPC_Z_V_AUTO_DN) to
  ``land_alt_m`` (LAND_ALT_LOW, MPC_LAND_ALT2) and from there at ``land_mps`` (LAND_SPEED, MPC_LAND_SPEED).

Choices (documented in the README): vertical speed changes are instant (the vertical acceleration limits
WPNAV_ACCEL_Z / MPC_ACC_UP_MAX cost well under a second per climb); a corner is a speed cap at its waypoint on
straight legs (the arc that cuts it is not flown: a few metres longer, a little conservative); the corner caps
are computed from trapezoidal ramps even with a jerk limit (planner.model.corners); ``accel_mps2=None`` keeps
the paper's instant acceleration (and then corners and jerk cost nothing either).

Completion time (the one definition): from the common start t = 0 (every mission started) to the arrival back
over the pad at mission altitude; waiting, the take-off climb and accelerations count, the final descent does
not (it ends at ``landed_s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.model.corners import check_corner_fields, corner_caps
from planner.model.ramps import check_jerk, peak_mps, ramp_m, ramp_s, reach_mps
from planner.model.trajectory import Phase, Piece, Trajectory

__all__ = ["Limits", "Point", "FlightSpec", "TimedFlight", "timed_flight", "leg_times", "knot_speeds", "route_time_s",
           "stop_cost_s", "hold_lead_s", "route_spec", "plan_time_s", "ramp_accels"]


@dataclass(frozen=True)
class Limits:
    """Kinematic limits of one airframe and firmware (from a mission template). ``accel_mps2=None``: instant."""

    speed_mps: float
    accel_mps2: float | None
    climb_mps: float
    descent_mps: float
    land_mps: float
    land_alt_m: float = 0.0
    hold_radius_m: float = 0.0
    takeoff_mps: float | None = None  # the take-off's slow climb below ``takeoff_alt_m`` (None: climb_mps)
    takeoff_alt_m: float = 0.0
    corner_rule: str | None = None  # planner.model.corners: how pass-through corners slow it (None: they do not)
    corner_radius_m: float = 0.0
    corner_accel_mps2: float | None = None
    jerk_mps3: float | None = None  # planner.model.ramps: S-curve ramps (None: trapezoids at accel_mps2)

    def __post_init__(self) -> None:
        for name in ("speed_mps", "climb_mps", "descent_mps", "land_mps"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, not {value!r}")
        if self.accel_mps2 is not None and not (math.isfinite(self.accel_mps2) and self.accel_mps2 > 0):
            raise ValueError(f"accel_mps2 must be a positive number or None (instant), not {self.accel_mps2!r}")
        for name in ("land_alt_m", "hold_radius_m", "takeoff_alt_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0, not {value!r}")
        if self.takeoff_mps is not None and not (math.isfinite(self.takeoff_mps) and self.takeoff_mps > 0):
            raise ValueError(f"takeoff_mps must be a positive number or None (climb_mps), not {self.takeoff_mps!r}")
        check_corner_fields(self.corner_rule, self.corner_radius_m, self.corner_accel_mps2)
        check_jerk(self.jerk_mps3)

    def climb_stages(self, altitude_m: float) -> tuple[tuple[float, float], ...]:
        """The take-off climb to ``altitude_m`` as (metres, m/s) stages: the slow band near the ground at
        ``takeoff_mps`` (when set), then ``climb_mps``."""
        slow = 0.0 if self.takeoff_mps is None else min(float(altitude_m), self.takeoff_alt_m)
        stages = ((slow, self.takeoff_mps or self.climb_mps), (float(altitude_m) - slow, self.climb_mps))
        return tuple((h, v) for h, v in stages if h > 0)

    def climb_s(self, altitude_m: float) -> float:
        """Seconds of the take-off climb from the pad to ``altitude_m``."""
        return float(sum(h / v for h, v in self.climb_stages(altitude_m)))

    @property
    def instant(self) -> bool:
        return self.accel_mps2 is None


@dataclass(frozen=True)
class Point:
    """A point the flight visits (local metres, z above the pad), its hover seconds, and whether the drone comes
    to rest there (every hover point does; a plain waypoint is passed at speed)."""

    x: float
    y: float
    z: float
    hover_s: float = 0.0
    stop: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.hover_s) and self.hover_s >= 0):
            raise ValueError(f"hover_s must be finite and >= 0, not {self.hover_s}")
        if self.hover_s > 0 and not self.stop:
            raise ValueError("a point with a hover must be a stop")

    @property
    def xyz(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z], float)


@dataclass(frozen=True)
class FlightSpec:
    """One drone's flight, items-neutral: wait ``start_delay_s`` on ``pad`` (x, y), climb to ``altitude_m``,
    visit ``points`` in order, come back over the pad at ``altitude_m`` and land there."""

    pad: tuple[float, float]
    altitude_m: float
    points: tuple[Point, ...]
    start_delay_s: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.altitude_m) and self.altitude_m > 0):
            raise ValueError(f"altitude_m must be positive, not {self.altitude_m}")
        if not (math.isfinite(self.start_delay_s) and self.start_delay_s >= 0):
            raise ValueError(f"start_delay_s must be >= 0, not {self.start_delay_s}")


@dataclass(frozen=True, eq=False)
class TimedFlight:
    """A flight in time: the trajectory and its landmarks (seconds from the common start t = 0).

    ``arrival_s[i]`` / ``departure_s[i]``: when the drone reaches / leaves ``points[i]`` (equal for a
    pass-through point; the time between is what it holds over the point, ``points[i].hover_s`` less the
    brake-in when the timer starts inside ``hold_radius_m``); ``completion_time_s``: back over the pad at mission altitude; ``landed_s``: on the pad.
    """

    spec: FlightSpec
    trajectory: Trajectory
    airborne_s: float
    arrival_s: np.ndarray
    departure_s: np.ndarray
    completion_time_s: float
    landed_s: float


def leg_times(dist_m, u0, u1, speed_mps: float, accel_mps2: float | None, jerk_mps3: float | None = None):
    """Speed profile of straight legs: (accelerate s, cruise s, brake s, peak speed) per leg.

    ``u0``/``u1`` are the entry/exit speeds (feasible: the ramp between them fits in the leg). With
    ``accel_mps2=None`` a leg is flown at ``speed_mps`` throughout; with ``jerk_mps3`` each ramp is an S-curve
    (planner.model.ramps: longer, same mean speed), else a trapezoid's constant acceleration."""
    d = np.asarray(dist_m, float)
    if accel_mps2 is None:
        z = np.zeros_like(d)
        return z, d / speed_mps, z, np.full_like(d, speed_mps)
    a = float(accel_mps2)
    u0 = np.asarray(u0, float) * np.ones_like(d)
    u1 = np.asarray(u1, float) * np.ones_like(d)
    if jerk_mps3 is not None:
        peak = peak_mps(d, u0, u1, speed_mps, a, jerk_mps3)
        d_mid = np.maximum(0.0, d - ramp_m(u0, peak, a, jerk_mps3) - ramp_m(peak, u1, a, jerk_mps3))
        t_mid = np.where(peak > 0, d_mid / np.where(peak > 0, peak, 1.0), 0.0)
        return ramp_s(peak - u0, a, jerk_mps3), t_mid, ramp_s(peak - u1, a, jerk_mps3), peak
    peak = np.minimum(speed_mps, np.sqrt(np.maximum(0.0, (2 * a * d + u0 * u0 + u1 * u1) / 2)))
    peak = np.maximum(peak, np.maximum(u0, u1))
    t_acc = (peak - u0) / a
    t_brk = (peak - u1) / a
    d_mid = np.maximum(0.0, d - (peak * peak - u0 * u0) / (2 * a) - (peak * peak - u1 * u1) / (2 * a))
    t_mid = np.where(peak > 0, d_mid / np.where(peak > 0, peak, 1.0), 0.0)
    return t_acc, t_mid, t_brk, peak


def ramp_accels(u0, u1, times, accel_mps2: float, jerk_mps3: float | None):
    """(accelerating, braking) constant acceleration of each leg's two ramps from :func:`leg_times`' ``times``:
    ``accel_mps2`` for trapezoids, the S-curve's effective dv / tau with a jerk limit (same time, same metres)."""
    t_acc, _, t_brk, peak = times
    a = float(accel_mps2)
    if jerk_mps3 is None:
        return np.full_like(peak, a), np.full_like(peak, a)
    up = np.where(t_acc > 0, (peak - u0) / np.where(t_acc > 0, t_acc, 1.0), a)
    down = np.where(t_brk > 0, (peak - u1) / np.where(t_brk > 0, t_brk, 1.0), a)
    return up, down


def knot_speeds(dist_m: np.ndarray, stop: np.ndarray, speed_mps: float, accel_mps2: float | None,
                cap_mps=None, jerk_mps3: float | None = None) -> np.ndarray:
    """Speed at each knot (len(dist) + 1 knots): 0 at stops, else as fast as the cruise speed, the knot's
    corner cap ``cap_mps`` (planner.model.corners.corner_caps; None: none) and the acceleration limit allow in
    both directions (forward and backward pass: a corner is braked for before it and accelerated from after;
    with ``jerk_mps3`` the reach of an S-curve ramp, planner.model.ramps.reach_mps)."""
    u = np.where(stop, 0.0, speed_mps)
    if accel_mps2 is None or stop.all():  # every knot at rest: nothing to bound (rest-to-rest legs)
        return u
    if cap_mps is not None:
        u = np.minimum(u, np.asarray(cap_mps, float))
    if jerk_mps3 is not None:
        a = float(accel_mps2)
        for i in range(len(dist_m)):
            u[i + 1] = min(u[i + 1], reach_mps(u[i], dist_m[i], a, jerk_mps3))
        for i in range(len(dist_m) - 1, -1, -1):
            u[i] = min(u[i], reach_mps(u[i + 1], dist_m[i], a, jerk_mps3))
        return u
    two_a = 2.0 * float(accel_mps2)
    for i in range(len(dist_m)):
        u[i + 1] = min(u[i + 1], math.sqrt(u[i] * u[i] + two_a * dist_m[i]))
    for i in range(len(dist_m) - 1, -1, -1):
        u[i] = min(u[i], math.sqrt(u[i + 1] * u[i + 1] + two_a * dist_m[i]))
    return u


def _knots(spec: FlightSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(knots (m+2, 3), stop flags (m+2,), hover s (m+2,)): top of the climb, the points, back over the pad."""
    top = np.array([spec.pad[0], spec.pad[1], spec.altitude_m], float)
    pts = [top] + [p.xyz for p in spec.points] + [top]
    stop = [True] + [p.stop for p in spec.points] + [True]
    hover = [0.0] + [p.hover_s for p in spec.points] + [0.0]
    return np.vstack(pts), np.array(stop, bool), np.array(hover, float)


def _tail_s(radius: float, dist, u1, peak, times, acc_up, acc_down, speed: float, accel) -> np.ndarray:
    """Per leg: seconds it takes to fly the leg's last ``radius`` metres (the whole leg if shorter); ``acc_up``
    / ``acc_down`` the constant acceleration of each leg's two ramps (:func:`ramp_accels`)."""
    t_acc, t_mid, t_brk, _ = times
    dist = np.asarray(dist, float)
    total = t_acc + t_mid + t_brk
    if radius <= 0:
        return np.zeros_like(dist)
    if accel is None:
        return np.minimum(dist, radius) / speed
    out = total.copy()
    d_brk = (peak * peak - u1 * u1) / (2 * acc_down)
    d_mid = peak * t_mid
    in_brk = radius <= d_brk  # inside the braking phase: solve u1 tau + a tau^2 / 2 = radius backwards
    tau = (np.sqrt(u1 * u1 + 2 * acc_down * radius) - u1) / acc_down
    out = np.where(in_brk, tau, out)
    in_mid = ~in_brk & (radius <= d_brk + d_mid)
    out = np.where(in_mid, t_brk + (radius - d_brk) / np.where(peak > 0, peak, 1.0), out)
    in_acc = ~in_brk & ~in_mid & (radius < dist)  # back into the acceleration phase
    rest = radius - d_brk - d_mid
    tau_a = (peak - np.sqrt(np.maximum(0.0, peak * peak - 2 * acc_up * rest))) / acc_up
    out = np.where(in_acc, t_brk + t_mid + tau_a, out)
    return np.minimum(out, total)


def _profile(limits: Limits, spec: FlightSpec):
    """Knots, stop flags, hover items, leg vectors and lengths, knot speeds, leg phases, and the time held over
    each knot (hover less the brake-in inside the hold radius, never negative), and each leg's ramp
    accelerations (:func:`ramp_accels`; None with instant acceleration)."""
    knots, stop, hover = _knots(spec)
    seg = np.diff(knots, axis=0)
    dist = np.linalg.norm(seg, axis=1)
    jerk = limits.jerk_mps3
    u = knot_speeds(dist, stop, limits.speed_mps, limits.accel_mps2, corner_caps(knots, limits), jerk)
    times = leg_times(dist, u[:-1], u[1:], limits.speed_mps, limits.accel_mps2, jerk)
    accs = None if limits.accel_mps2 is None else ramp_accels(u[:-1], u[1:], times, limits.accel_mps2, jerk)
    up, down = accs if accs is not None else (None, None)
    lead = np.concatenate([[0.0], _tail_s(limits.hold_radius_m, dist, u[1:], times[3], times, up, down,
                                          limits.speed_mps, limits.accel_mps2)])
    held = np.where(hover > 0, np.maximum(0.0, hover - lead), 0.0)
    return knots, seg, dist, u, times, lead, held, accs


def hold_lead_s(limits: Limits, spec: FlightSpec) -> np.ndarray:
    """(m,) seconds by which each point's hold timer starts before the drone stands at it (0 unless the
    firmware counts holds from inside ``hold_radius_m``): add it to a hover item to hold the full time."""
    return _profile(limits, spec)[5][1:-1]


def route_time_s(limits: Limits, spec: FlightSpec) -> float:
    """The flight's completion time (arrival back over the pad at altitude) without building its pieces: the
    planner's cost function, the same arithmetic :func:`timed_flight` uses."""
    _, _, _, _, (t_acc, t_mid, t_brk, _), _, held, _ = _profile(limits, spec)
    return float(spec.start_delay_s + limits.climb_s(spec.altitude_m) + held.sum()
                 + (t_acc + t_mid + t_brk).sum())


def stop_cost_s(limits: Limits) -> float:
    """Extra time a stop costs against passing at cruise speed, on legs long enough to reach it: braking to
    rest and accelerating again take 2 tau instead of covering their v tau metres in tau seconds, tau the ramp
    (v / a for a trapezoid, v / a + a / j for an S-curve, planner.model.ramps)."""
    if limits.accel_mps2 is None:
        return 0.0
    if limits.jerk_mps3 is None:
        return limits.speed_mps / limits.accel_mps2
    return float(ramp_s(limits.speed_mps, limits.accel_mps2, limits.jerk_mps3))


def timed_flight(limits: Limits, spec: FlightSpec) -> TimedFlight:
    """The trajectory of ``spec`` under ``limits`` (see the module docstring) and its landmarks."""
    pieces: list[Piece] = []
    t = 0.0
    pad0 = (float(spec.pad[0]), float(spec.pad[1]), 0.0)
    zero = (0.0, 0.0, 0.0)

    def add(duration, p0, v0, a, phase) -> None:
        nonlocal t
        if duration > 0:
            pieces.append(Piece(t, float(duration), tuple(map(float, p0)), tuple(map(float, v0)),
                                tuple(map(float, a)), phase))
            t += float(duration)

    add(spec.start_delay_s, pad0, zero, zero, Phase.GROUND)
    z = 0.0
    for h, rate in limits.climb_stages(spec.altitude_m):
        add(h / rate, (pad0[0], pad0[1], z), (0.0, 0.0, rate), zero, Phase.CLIMB)
        z += h
    airborne = t

    knots, seg, dist, u, (t_acc, t_mid, t_brk, peak), _, held, accs = _profile(limits, spec)
    up, down = accs if accs is not None else (np.zeros_like(dist), np.zeros_like(dist))
    arrival, departure = [], []
    for i in range(len(dist)):
        if dist[i] > 0:
            e = seg[i] / dist[i]
            p = knots[i].copy()
            for dur, v_start, acc in ((t_acc[i], u[i], up[i]), (t_mid[i], peak[i], 0.0),
                                      (t_brk[i], peak[i], -down[i])):
                if dur <= 0:
                    continue
                add(dur, p, e * v_start, e * acc, Phase.CRUISE)
                p = p + e * (v_start * dur + 0.5 * acc * dur * dur)
        if i + 1 < len(dist):  # knot i + 1 is spec.points[i]
            arrival.append(t)
            add(held[i + 1], knots[i + 1], zero, zero, Phase.HOVER)
            departure.append(t)
    completion = t
    over_pad = knots[-1]
    high = max(0.0, spec.altitude_m - limits.land_alt_m)
    low = spec.altitude_m - high
    add(high / limits.descent_mps, over_pad, (0.0, 0.0, -limits.descent_mps), zero, Phase.DESCENT)
    add(low / limits.land_mps, over_pad - np.array([0.0, 0.0, high]), (0.0, 0.0, -limits.land_mps), zero,
        Phase.DESCENT)
    return TimedFlight(spec, Trajectory.from_pieces(pieces), airborne, np.array(arrival, float),
                       np.array(departure, float), completion, t)


def route_spec(depot_xy, stops, altitude_m: float) -> FlightSpec:
    """A planner route (``planner.model.plan.Stop`` sequence) as a flight: every stop with a hover is a stop, the
    others are passed at speed (the last comes to rest before the landing, as the autopilots do)."""
    points = [Point(float(s.x), float(s.y), altitude_m, float(s.hover_s), s.hover_s > 0) for s in stops]
    if points and not points[-1].stop:
        p = points[-1]
        points[-1] = Point(p.x, p.y, p.z, 0.0, True)
    return FlightSpec((float(depot_xy[0]), float(depot_xy[1])), altitude_m, tuple(points))


def plan_time_s(problem, plan) -> float:
    """A plan's T as the planner should weigh it: with ``problem.kinematics`` the largest flight-true completion
    time of its routes (climb, stops braking and accelerating; the items' hover rounding aside), else the
    paper's Eq. (18) time."""
    limits = getattr(problem, "kinematics", None)
    if limits is None:
        return plan.completion_time_s
    alt = problem.params.altitude_m
    return max((route_time_s(limits, route_spec(plan.depot_xy, r.stops, alt)) for r in plan.routes if r.stops),
               default=0.0)
