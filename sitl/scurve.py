"""Jerk-limited motion along one straight leg, integrated piece by piece with the acceleration as a state.

Both autopilots shape speed changes as S-curves: the acceleration itself changes at most at the jerk limit
(ArduCopter 4.x AC_WPNav / SCurve: WPNAV_JERK 1 m/s^3 up to WPNAV_ACCEL; PX4 v1.14's jerk-limited trajectory,
always on in missions: MPC_JERK_AUTO 4 m/s^3 up to MPC_ACC_HOR). The simulated vehicle plans each leg when it
starts it, the way both firmwares plan a leg ahead: from rest or the speed it enters with (acceleration 0),
up to the highest speed the leg allows (its cruise speed, or less on a leg too short), then down so that it
ends at rest at a stop or no faster than the speed passed on to it (``end_mps``: its corner and what follows,
``sitl.corners``). Each speed change is a sequence of constant-jerk pieces, +j until the acceleration limit,
held there, -j back to zero (only +j / -j when the change is too small to reach the limit); the distance each
change takes is integrated from those pieces, and the highest speed is found by bisection on it.

The leg is then a list of constant-jerk pieces; position, speed and acceleration at any time follow exactly
from the cubic of the piece, so events (reaching the end, crossing the acceptance radius) land at the same time
whatever step the caller takes. Not modelled: ArduCopter's snap limit on the jerk ramps (shorter still), an
acceleration that is not zero when a leg is cut short (a mode change or an RTL mid-leg restarts from the speed
with zero acceleration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["speed_change", "change_m", "reach_mps", "LegProfile", "plan_leg", "next_piece_s", "brake_m"]


def speed_change(v0: float, v1: float, accel: float, jerk: float) -> list[tuple[float, float]]:
    """(seconds, jerk) pieces that take the speed from ``v0`` to ``v1``, acceleration 0 at both ends."""
    dv = v1 - v0
    if abs(dv) < 1e-12:
        return []
    sign = 1.0 if dv > 0 else -1.0
    dv = abs(dv)
    if dv * jerk <= accel * accel:  # never reaches the acceleration limit: a triangle of acceleration
        t1 = math.sqrt(dv / jerk)
        return [(t1, sign * jerk), (t1, -sign * jerk)]
    t1 = accel / jerk
    return [(t1, sign * jerk), (dv / accel - t1, 0.0), (t1, -sign * jerk)]


def _advance(s: float, v: float, a: float, jerk: float, t: float) -> tuple[float, float, float]:
    """State after ``t`` seconds of constant ``jerk``."""
    return (s + v * t + a * t * t / 2.0 + jerk * t ** 3 / 6.0, v + a * t + jerk * t * t / 2.0, a + jerk * t)


def change_m(v0: float, v1: float, accel: float, jerk: float) -> float:
    """Metres flown while the speed changes from ``v0`` to ``v1`` (integrated over its pieces)."""
    s, v, a = 0.0, v0, 0.0
    for t, j in speed_change(v0, v1, accel, jerk):
        s, v, a = _advance(s, v, a, j, t)
    return s


def reach_mps(v0: float, dist_m: float, accel: float, jerk: float) -> float:
    """The highest speed a change starting at ``v0`` reaches within ``dist_m`` (by bisection)."""
    lo, hi = v0, v0 + math.sqrt(2.0 * accel * max(0.0, dist_m)) + 1.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if change_m(v0, mid, accel, jerk) <= dist_m else (lo, mid)
    return lo


@dataclass(frozen=True)
class LegProfile:
    """A planned leg: constant-jerk pieces (start s, start time, seconds, s0, v0, a0, jerk) and its length."""

    pieces: tuple[tuple[float, float, float, float, float, float], ...]  # (t0, dur, s0, v0, a0, jerk)
    length_m: float

    @property
    def duration_s(self) -> float:
        t0, dur, *_ = self.pieces[-1]
        return t0 + dur

    def state(self, t: float) -> tuple[float, float, float]:
        """(metres flown, speed, acceleration) ``t`` seconds after the leg started."""
        for t0, dur, s0, v0, a0, j in self.pieces:
            if t <= t0 + dur + 1e-12:
                return _advance(s0, v0, a0, j, max(0.0, t - t0))
        t0, dur, s0, v0, a0, j = self.pieces[-1]
        return _advance(s0, v0, a0, j, dur)

    def next_switch_s(self, t: float) -> float:
        """The end of the piece that runs at ``t`` (seconds after the leg started)."""
        for t0, dur, *_ in self.pieces:
            if t < t0 + dur - 1e-12:
                return t0 + dur
        return self.duration_s

    @property
    def arrive_s(self) -> float:
        """When the plan reaches the leg's end (before its last piece ends if the leg was too short for it)."""
        final = self.state(self.duration_s)[0]
        return self.duration_s if final <= self.length_m + 1e-9 else self.time_at_m(self.length_m)

    def time_at_m(self, dist_m: float) -> float:
        """When the leg has flown ``dist_m`` (the distance only grows: bisection on time)."""
        lo, hi = 0.0, self.duration_s
        if self.state(hi)[0] < dist_m:
            return math.inf
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.state(mid)[0] < dist_m else (lo, mid)
        return hi


def plan_leg(length_m: float, v0: float, cruise_mps: float, end_mps: float, accel: float, jerk: float) -> LegProfile:
    """The leg's S-curve plan: up from ``v0`` to the highest speed that still leaves room to come down to
    ``end_mps`` by the end (at most the cruise speed), held, then down. If even the direct change from ``v0`` to
    ``end_mps`` does not fit, the leg is the full-jerk change and ends (short of it) when the length is flown."""
    end = min(end_mps, max(cruise_mps, v0))
    top = max(cruise_mps, v0)

    def used(p: float) -> float:
        return change_m(v0, p, accel, jerk) + change_m(p, end, accel, jerk)

    low = max(v0, end)
    if used(top) <= length_m:
        peak = top
    elif used(low) <= length_m:
        lo, hi = low, top
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if used(mid) <= length_m else (lo, mid)
        peak = lo
    else:
        peak = None  # infeasible: brake as hard as the jerk allows, the leg ends before the change does
    plan = speed_change(v0, end, accel, jerk) if peak is None else speed_change(v0, peak, accel, jerk)
    if peak is not None:
        hold_m = length_m - used(peak)
        if hold_m > 1e-9 and peak > 0:
            plan = plan + [(hold_m / peak, 0.0)]
        plan = plan + speed_change(peak, end, accel, jerk)
    pieces, t, s, v, a = [], 0.0, 0.0, v0, 0.0
    for dur, j in plan:
        if dur > 0:
            pieces.append((t, dur, s, v, a, j))
            s, v, a = _advance(s, v, a, j, dur)
            t += dur
    if not pieces:
        pieces.append((0.0, 0.0, 0.0, v0, 0.0, 0.0))
    return LegProfile(tuple(pieces), float(length_m))


def next_piece_s(profile: LegProfile, t: float, left: float, marks, done_m: float) -> tuple[float, bool]:
    """(seconds, arrives) of the next step of a planned leg ``t`` s after its start: it ends at the next jerk
    switch, a distance mark (the acceptance radius), the leg's end or after ``left``."""
    arrive = profile.arrive_s
    ends = [profile.next_switch_s(t), arrive, t + left]
    ends += [profile.time_at_m(mark) for mark in marks if mark > done_m + 1e-7]
    dt = max(0.0, min(ends) - t)
    return dt, t + dt >= arrive - 1e-12


def brake_m(v_mps: float, accel: float, jerk: float | None) -> float:
    """Metres to brake from ``v_mps`` to rest: the S-curve with a jerk limit, else v^2 / (2 a)."""
    return change_m(v_mps, 0.0, accel, jerk) if jerk else v_mps * v_mps / (2.0 * accel)
