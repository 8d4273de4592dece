"""One integration step of a vehicle's motion along a straight leg, with acceleration limits.

The horizontal controller of both autopilots, reduced to what changes a mission's timing: speed is driven
towards the commanded speed at most at ``accel`` m/s^2, and when the leg ends in a stop the vehicle brakes at
``accel`` on the curve v^2 = 2 a d so that it stands still exactly at the point. A leg that ends at a point
passed at speed may still have to end slower (``end_mps``): the next stop may lie closer beyond it than the
braking distance, and the vehicle cannot brake harder than ``accel`` there either, so it brakes on the curve
v^2 = end^2 + 2 a d. Each step has a constant
acceleration and ends early at the next switch (cruise speed reached, braking begins, a distance mark such
as the acceptance radius is crossed, the leg ends), so integrating step by step gives the same event times
whatever step size the caller uses.
"""

from __future__ import annotations

import math

__all__ = ["time_to_cover", "leg_step"]

_EPS = 1e-9


def time_to_cover(dist_m: float, v_mps: float, acc_mps2: float) -> float:
    """Smallest t >= 0 with v t + acc t^2 / 2 = dist (inf if never: it stops first)."""
    if dist_m <= 0:
        return 0.0
    if abs(acc_mps2) < _EPS:
        return dist_m / v_mps if v_mps > _EPS else math.inf
    disc = v_mps * v_mps + 2.0 * acc_mps2 * dist_m
    if disc < 0:
        return math.inf
    root = math.sqrt(disc)
    # numerically stable form of (-v + root) / acc
    return 2.0 * dist_m / (v_mps + root) if v_mps + root > _EPS else math.inf


def leg_step(done_m: float, v_mps: float, length_m: float, cruise_mps: float, accel_mps2: float, stop: bool,
             max_dt_s: float, marks_m=(), end_mps: float = math.inf) -> tuple[float, float, bool]:
    """The next constant-acceleration piece of a leg: (dt, acceleration, arrives).

    ``done_m`` of ``length_m`` are flown at ``v_mps``; the vehicle heads for ``cruise_mps`` and, if ``stop``,
    must stand still at the end, else be no faster than ``end_mps`` there. ``marks_m`` are along-track
    distances at which the step must end (so that the caller sees the moment it crosses them). ``arrives`` is
    True when the piece ends at the leg's end.
    """
    left = length_m - done_m
    if left <= 0.0:
        return 0.0, 0.0, True
    a = accel_mps2
    end = 0.0 if stop else end_mps
    brakes = end < max(cruise_mps, v_mps) - _EPS  # the leg must end slower than the vehicle flies or will
    arrive_t = None
    if brakes and v_mps > end and v_mps * v_mps - end * end >= 2.0 * a * left * (1.0 - 1e-9):
        # on the braking curve: the deceleration that reaches the end speed at the point
        acc = -(v_mps * v_mps - end * end) / (2.0 * left)
        arrive_t = 2.0 * left / (v_mps + end)
        limits = [arrive_t]
    elif v_mps < cruise_mps - _EPS:
        acc = a
        limits = [(cruise_mps - v_mps) / a]
        if brakes:  # until the braking curve: solve left - (v t + a t^2/2) = ((v + a t)^2 - end^2) / (2a)
            limits.append((-v_mps + math.sqrt(0.5 * (v_mps * v_mps + end * end) + a * left)) / a)
    elif v_mps > cruise_mps + _EPS:
        acc = -a
        limits = [(v_mps - cruise_mps) / a]
    else:
        acc = 0.0
        limits = [((left - (v_mps * v_mps - end * end) / (2.0 * a)) / v_mps) if brakes else left / v_mps]
    if arrive_t is None:
        arrive_t = time_to_cover(left, v_mps, acc)
        limits.append(arrive_t)
    for mark in marks_m:
        if mark > done_m + 1e-7:
            limits.append(time_to_cover(mark - done_m, v_mps, acc))
    dt = max(0.0, min(max_dt_s, *limits))
    return dt, acc, dt >= arrive_t - 1e-12
