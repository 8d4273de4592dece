"""Test oracle: the completion time of a QGroundControl .plan under the firmware rules, in closed form.

Written from the documented firmware behaviour (``sitl/firmware.py`` lists the parameters), independently of
the simulator's step-by-step integration and of the planner: climb at the climb speed (PX4: MPC_TKO_SPEED
near the ground), legs from stop to stop
with S-curve speed changes at the firmware's acceleration and jerk (WPNAV_JERK, MPC_JERK_AUTO: each change
lasts dv / a + a / j, 2 sqrt(dv / j) when too small to reach a, and covers its mean speed times that; plain
waypoints between two waypoints passed at speed), hold
times from the moment the item is reached (PX4: inside NAV_ACC_RAD), the RTL return at the cruise-speed
parameter (PX4 first climbs to RTL_RETURN_ALT). A plain waypoint passed at speed is passed no faster than the
firmware's corner speed for its turn (PX4: sqrt(MPC_XY_TRAJ_P MPC_ACC_HOR NAV_ACC_RAD tan(alpha / 2)), alpha the
angle between the legs; ArduCopter: the speed that loses what the S-curve overlap within WPNAV_RADIUS does not
save of a stop). Completion time ends on arrival over home.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from pyproj import Geod

_GEOD = Geod(ellps="WGS84")

#: cruise (m/s), accel (m/s^2), climb (m/s), acceptance radius counted for holds (m), RTL altitude, climb first
RULES = {"ardupilot": (10.0, 2.5, 2.5, 0.0, 15.0, False), "px4": (5.0, 3.0, 3.0, 10.0, 60.0, True)}
#: horizontal jerk limit (m/s^3): ArduCopter WPNAV_JERK 1, PX4 MPC_JERK_AUTO 4 (S-curve speed changes)
JERK = {"ardupilot": 1.0, "px4": 4.0}
#: the take-off's climb near the ground: (m/s, up to this height): PX4 MPC_TKO_SPEED below MPC_LAND_ALT1;
#: ArduCopter climbs at WPNAV_SPEED_UP from the ground up
TAKEOFF = {"ardupilot": (2.5, 0.0), "px4": (1.5, 10.0)}


def _ramp_s(dv: float, a: float, j: float) -> float:
    """An S-curve speed change by ``dv`` from and to zero acceleration (WPNAV_JERK / MPC_JERK_AUTO ``j``)."""
    dv = abs(dv)
    return dv / a + a / j if dv >= a * a / j else 2.0 * math.sqrt(dv / j)


def _ramp_m(v0: float, v1: float, a: float, j: float) -> float:
    """The change is point-symmetric in time, so it covers its mean speed times its duration."""
    return 0.5 * (v0 + v1) * _ramp_s(v1 - v0, a, j)


def _run_s(length_m: float, v0: float, v1: float, cruise: float, a: float, j: float) -> float:
    """Time over ``length_m`` starting at v0 and ending at v1 (both <= cruise), S-curve ramps at ``a``, ``j``."""
    if _ramp_m(v0, cruise, a, j) + _ramp_m(cruise, v1, a, j) <= length_m:
        rest = length_m - _ramp_m(v0, cruise, a, j) - _ramp_m(cruise, v1, a, j)
        return _ramp_s(cruise - v0, a, j) + _ramp_s(cruise - v1, a, j) + rest / cruise
    lo, hi = max(v0, v1), cruise
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _ramp_m(v0, mid, a, j) + _ramp_m(mid, v1, a, j) <= length_m else (lo, mid)
    return _ramp_s(lo - v0, a, j) + _ramp_s(lo - v1, a, j)


def _from_rest_m(t: float, peak: float, a: float, j: float) -> float:
    """Metres covered t s into an S-curve from rest to ``peak``: jerk j up to the acceleration a_m, held, then
    -j (closed form per phase); by time symmetry also the metres of a brake's last t seconds."""
    a_m = min(a, math.sqrt(peak * j))
    t1 = a_m / j
    t2 = peak / a_m - t1  # the time held at a_m (0 for a short ramp)
    if t <= t1:
        return j * t ** 3 / 6.0
    s1, v1 = j * t1 ** 3 / 6.0, j * t1 * t1 / 2.0
    if t <= t1 + t2:
        u = t - t1
        return s1 + v1 * u + a_m * u * u / 2.0
    s2, v2 = s1 + v1 * t2 + a_m * t2 * t2 / 2.0, v1 + a_m * t2
    u = min(t - t1 - t2, t1)
    return s2 + v2 * u + a_m * u * u / 2.0 - j * u ** 3 / 6.0


def _inside_s(radius: float, cruise: float, a: float, j: float) -> float:
    """Time from entering the acceptance radius to standing at the point (braking at the end of a leg)."""
    brake_m = _ramp_m(cruise, 0.0, a, j)
    if brake_m <= radius:
        return (radius - brake_m) / cruise + _ramp_s(cruise, a, j)
    lo, hi = 0.0, _ramp_s(cruise, a, j)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _from_rest_m(mid, cruise, a, j) <= radius else (lo, mid)
    return lo


def _corner_mps(firmware: str, turn_deg: float, out_m: float, cruise: float, a: float) -> float:
    turn = math.radians(turn_deg)
    if firmware == "px4":  # NAV_ACC_RAD 10 m, MPC_XY_TRAJ_P 0.5
        if out_m < 10.0:
            return 0.0
        return cruise if turn < 1e-9 else min(cruise, math.sqrt(0.5 * a * 10.0 / math.tan(turn / 2)))
    if turn < 1e-9:  # ArduCopter: WPNAV_RADIUS 2 m, WPNAV_ACCEL_C 0 = 2 x WPNAV_ACCEL
        return cruise
    if 2 * a * math.sin(turn / 2) >= 2 * a:
        return 0.0
    overlap = min(cruise / a, 2 * math.sqrt(2.0 / (a * math.sin(turn / 2))))
    return cruise - math.sqrt(cruise * cruise - a * cruise * overlap)


def _turn_deg(a, b, c) -> float:
    _, back, _ = _GEOD.inv(a[1], a[0], b[1], b[0])
    out = _GEOD.inv(b[1], b[0], c[1], c[0])[0]
    return abs((out - back - 180.0 + 180.0) % 360.0 - 180.0)


def completion_s(plan_path, firmware: str) -> float:
    """Mission start to arrival back over home, for the mission of ``plan_path`` flown from its home."""
    cruise0, a, climb, radius, rtl_alt, rtl_climb = RULES[firmware]
    jerk = JERK[firmware]
    doc = json.loads(Path(plan_path).read_text())["mission"]
    home = doc["plannedHomePosition"][:2]
    items = [(i["command"], i["params"]) for i in doc["items"]]
    t, alt, speed, here = 0.0, 0.0, cruise0, home
    legs = []  # (from, to, stop) of the horizontal route, hold times separately
    for k, (cmd, p) in enumerate(items):
        if cmd == 22:
            slow_mps, band_m = TAKEOFF[firmware]
            slow = max(0.0, min(p[6], band_m) - alt)
            t += slow / slow_mps + (p[6] - alt - slow) / climb
            alt = p[6]
        elif cmd == 178 and p[1] and p[1] > 0:
            speed = p[1]
        elif cmd in (16, 19):
            hold = (p[0] or 0.0)
            nxt = next((c for c, _ in items[k + 1:] if c < 95), None)
            stop = cmd == 19 or hold > 0 or nxt not in (16, 19)
            legs.append((here, (p[4], p[5]), stop, speed, hold))
            here = (p[4], p[5])
        elif cmd == 21 and (p[4] or p[5]):  # LAND at a position: fly there at the mission speed, then land
            legs.append((here, (p[4], p[5]), True, speed, 0.0))
            here = (p[4], p[5])
        elif cmd == 20:
            if rtl_climb and alt < rtl_alt:
                t += (rtl_alt - alt) / climb
            legs.append((here, home, True, cruise0, 0.0))
            here = home
    v = 0.0
    for k, (start, end, stop, cruise, hold) in enumerate(legs):
        length = _GEOD.inv(start[1], start[0], end[1], end[0])[2]
        v_end = 0.0 if stop else cruise
        if not stop and k + 1 < len(legs):
            after = legs[k + 1][1]
            out_m = _GEOD.inv(end[1], end[0], after[1], after[0])[2]
            v_end = _corner_mps(firmware, _turn_deg(start, end, after), out_m, cruise, a)
        t += _run_s(length, min(v, cruise), v_end, cruise, a, jerk)
        if stop and hold > 0:
            t += hold - (min(hold, _inside_s(radius, cruise, a, jerk)) if radius else 0.0)
        v = v_end
    return t
