"""Flight of one simulated multirotor on a simulated clock, with its firmware's kinematics.

The vehicle is integrated step by step (``sitl.motion``): horizontal speed changes at the firmware's
acceleration, legs that end in a stop are braked so the vehicle stands at the point, climbs and descents run
at the firmware's vertical speeds, landings follow its landing profile (``sitl.firmware``). Legs follow the
WGS84 geodesic (pyproj.Geod). ``advance(dt_s)`` integrates piece by piece with each piece ending at the next
switch, so event times do not depend on the step the caller uses.

Items are flown as ``sitl.mission_steps`` says (MISSION_ITEM_INT), corners as ``sitl.corners`` says.

Mission time (plan.json's completion time): ``mission_start_s`` is the simulated time the mission was started
(on the ground: the start command; waiting, climb and accelerations count); ``mission_home_s`` is the time the
vehicle last arrived back over home (within ``home_tolerance_m``, at the end of a leg that moved it);
``mission_landed_s`` the touchdown after it. The final descent is outside mission time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pyproj import Geod

from sitl.corners import pass_speed_mps
from sitl.firmware import ARDUCOPTER, Kinematics
from sitl.mission_store import MissionItem
from sitl.mission_steps import item_steps, rtl_steps
from sitl.motion import leg_step
from sitl.leg import Leg as _Leg
from sitl.scurve import brake_m, next_piece_s, plan_leg

__all__ = ["FlightConfig", "Event", "Flight"]

_GEOD = Geod(ellps="WGS84")

_MAX_PIECE_S = 0.5  # simulated seconds: even a long cruise is integrated in small steps


@dataclass(frozen=True)
class FlightConfig:
    home_lat_deg: float
    home_lon_deg: float
    home_alt_amsl_m: float = 0.0
    kinematics: Kinematics = ARDUCOPTER
    default_speed_mps: float | None = None  # cruise speed parameter (WPNAV_SPEED / MPC_XY_CRUISE)
    home_tolerance_m: float = 1.0
    skip_seq0: bool = False
    start_unix_s: float = 0.0  # UTC time at simulated time 0 (for NAV_DELAY's time of day)

    @property
    def cruise_mps(self) -> float:
        return self.default_speed_mps if self.default_speed_mps else self.kinematics.cruise_mps


@dataclass(frozen=True)
class Event:
    """Something the telemetry must tell: ``kind`` is one of "current" (item ``seq`` became current),
    "reached" (arrived at item ``seq``), "mission_start", "mission_home", "mission_end", "landed"."""

    kind: str
    time_s: float
    seq: int = -1


class Flight:
    """One vehicle's position and what it is doing; ``items()`` returns the stored mission."""

    def __init__(self, config: FlightConfig, items: Callable[[], Sequence[MissionItem]]):
        self.config = config
        self._items = items
        self.lat_deg, self.lon_deg = config.home_lat_deg, config.home_lon_deg
        self.alt_m = 0.0  # relative to home
        self.time_s = 0.0
        self.speed_mps = config.cruise_mps  # commanded cruise speed
        self.v_mps = 0.0  # actual horizontal speed
        self.vz_mps = 0.0  # actual vertical speed (up)
        self.azimuth_deg = 0.0
        self.landed = True
        self.in_mission = False
        self.current_seq = 0
        self.distance_m = 0.0  # horizontal distance flown since take-off
        self.mission_start_s: float | None = None
        self.mission_home_s: float | None = None
        self._held_over_home = False  # a mission hold began over home after the last leg home (a landing wait)
        self.mission_landed_s: float | None = None
        self._steps: list[tuple] = []
        self._leg: _Leg | None = None
        self._alt_target: float | None = None
        self._takeoff = False  # the current climb left the ground (PX4 climbs slower near it)
        self._landing = False
        self._wait_left_s = 0.0
        self._early_s = 0.0  # how long before standing at the point the last item counted as reached
        self._holding = False
        self._events: list[Event] = []
        self.on_piece = None  # callback(dt_s, v0_mps, v1_mps, dz_m, airborne) per integrated piece (battery)

    # --- state for telemetry ---------------------------------------------------------------------
    @property
    def kin(self) -> Kinematics:
        return self.config.kinematics

    @property
    def state(self) -> str:
        """"landed", "climb", "leg", "hover", "hold", "descend"."""
        if self.landed and self._alt_target is None:
            return "landed"
        if self._leg is not None or self.v_mps > 0:
            return "leg"
        if self._landing or self._alt_target is not None:
            return "climb" if self._alt_target is not None and self._alt_target > self.alt_m else "descend"
        return "hover" if self._wait_left_s > 0 else "hold"

    @property
    def landing(self) -> bool:
        """Descending to the ground (LAND, RTL's end, or the mission's end over home)."""
        return self._landing and not self.landed

    @property
    def hover_left_s(self) -> float:
        return self._wait_left_s if self._leg is None and not self.landed else 0.0

    def velocity_mps(self) -> tuple[float, float, float]:
        """(north, east, down) in m/s."""
        az = math.radians(self.azimuth_deg)
        return self.v_mps * math.cos(az), self.v_mps * math.sin(az), -self.vz_mps

    def heading_deg(self) -> float:
        return self.azimuth_deg % 360.0

    # --- commands --------------------------------------------------------------------------------
    def start_mission(self, seq: int | None = None) -> None:
        """Fly the stored mission from ``seq`` (default: the current item)."""
        if seq is not None:
            self.current_seq = seq
        self._reset_activity(brake=False)
        self.in_mission = True
        if self.landed:
            self.mission_start_s, self.mission_home_s, self.mission_landed_s = self.time_s, None, None
            self.distance_m = 0.0
            self._emit("mission_start")

    def hold(self) -> None:
        self._reset_activity()
        self.in_mission = False
        if not self.landed:
            self._steps.append(("hold",))

    def return_to_launch(self, brake: bool = False) -> None:
        """RTL; ``brake`` stops first (a fence breach) instead of turning home at speed."""
        self._reset_activity(brake=brake)
        self.in_mission = False
        if not self.landed:
            self._steps += rtl_steps(self.alt_m, self.config)

    def land(self, lat_deg: float | None = None, lon_deg: float | None = None) -> None:
        self._reset_activity(brake=lat_deg is None)
        self.in_mission = False
        if not self.landed:
            self._steps += ([("leg", lat_deg, lon_deg, None, True)] if lat_deg is not None else []) + [("land",)]

    def takeoff(self, alt_m: float) -> None:
        self._reset_activity()
        self.in_mission = False
        self._steps += [("climb", alt_m), ("hold",)]

    def set_speed(self, speed_mps: float) -> None:
        if speed_mps > 0:
            self.speed_mps = speed_mps

    def _reset_activity(self, brake: bool = True) -> None:
        self._steps, self._leg, self._wait_left_s, self._holding = [], None, 0.0, False
        self._landing, self._alt_target, self._takeoff = False, None, False
        if brake and self.v_mps > 0:
            self._steps.append(("brake",))

    # --- time ------------------------------------------------------------------------------------
    def advance(self, dt_s: float) -> list[Event]:
        """Fly ``dt_s`` simulated seconds; returns the events in time order."""
        end_s = self.time_s + dt_s
        for _ in range(1_000_000):  # each pass integrates one piece or starts the next step
            left = end_s - self.time_s
            if left <= 1e-12:
                break
            before = (self.time_s, self.v_mps, self.alt_m, self.landed)
            if self._leg is not None:
                self._leg_piece(min(left, _MAX_PIECE_S))
            elif self._landing:
                self._land_piece(min(left, _MAX_PIECE_S))
            elif self._alt_target is not None:
                self._vertical_piece(min(left, _MAX_PIECE_S))
            elif self._wait_left_s > 0:
                used = min(left, self._wait_left_s)
                self._wait_left_s -= used
                self.time_s += used
            elif self._steps or (self.in_mission and not self._holding):
                if not self._next_step():
                    self._holding = not self.landed
            else:  # holding in the air, or standing on the ground with nothing to do
                self.time_s = end_s
            self._report_piece(before)
        self.time_s = max(self.time_s, end_s)
        events, self._events = self._events, []
        return events

    def _report_piece(self, before) -> None:
        """Hand the piece just integrated to ``on_piece`` (the battery, sitl.battery): its duration, the
        horizontal speed at both ends (linear in between), the altitude change, and whether it was airborne."""
        if self.on_piece is not None and self.time_s > before[0]:
            self.on_piece(self.time_s - before[0], before[1], self.v_mps, self.alt_m - before[2],
                          not (before[3] and self.landed))

    def _vertical_rate(self) -> float:
        return self.kin.climb_mps if self._alt_target > self.alt_m else -self.kin.descent_mps

    def _vertical_piece(self, left: float) -> None:
        rate, goal = self._vertical_rate(), self._alt_target
        if self._takeoff and goal > self.alt_m:  # a take-off: the firmware's own speed near the ground
            rate, band_top = self.kin.takeoff_rate(self.alt_m)
            goal = min(goal, band_top)
        need = (goal - self.alt_m) / rate
        if left < need:
            self.alt_m += rate * left
            self.vz_mps = rate
            self.time_s += left
            return
        self.time_s += max(0.0, need)
        if goal < self._alt_target:  # out of the slow band: the rest of the climb is the next piece
            self.alt_m = goal
            return
        self.alt_m, self._alt_target, self.vz_mps, self._takeoff = self._alt_target, None, 0.0, False

    def _leg_piece(self, left: float) -> None:
        leg = self._leg
        cruise = leg.cruise_mps or self.speed_mps
        jerk = self.kin.jerk_mps3
        if not leg.arrived and jerk:
            leg.profile = leg.profile or plan_leg(  # planned once, at the leg's start (sitl.scurve)
                leg.length_m, self.v_mps, cruise, 0.0 if leg.stop else leg.end_mps, self.kin.accel_mps2, jerk)
            dt, arrives, acc = *next_piece_s(leg.profile, leg.t_s, left, leg.marks, leg.done_m), 0.0
        elif not leg.arrived:
            dt, acc, arrives = leg_step(leg.done_m, self.v_mps, leg.length_m, cruise, self.kin.accel_mps2,
                                        leg.stop, left, leg.marks, leg.end_mps)
        else:
            dt, acc, arrives = left, 0.0, True
        if self._alt_target is not None:  # the vertical move runs alongside
            rate = self._vertical_rate()
            need = (self._alt_target - self.alt_m) / rate
            if need < dt:
                dt, arrives = need, False
        if not leg.arrived:
            if jerk:  # the planned S-curve, evaluated exactly at the piece's end
                leg.t_s += dt
                done, v, _ = leg.profile.state(leg.t_s)
                step = max(0.0, min(leg.length_m, done) - leg.done_m)
            else:
                step, v = self.v_mps * dt + 0.5 * acc * dt * dt, self.v_mps + acc * dt
            leg.done_m = min(leg.length_m, leg.done_m + step)
            self.distance_m += step
            self.v_mps = max(0.0, v)
            lon, lat, _ = _GEOD.fwd(leg.lon0, leg.lat0, leg.azimuth_deg, leg.done_m)
            self.lat_deg, self.lon_deg = lat, lon
        if self._alt_target is not None:
            rate = self._vertical_rate()
            need = (self._alt_target - self.alt_m) / rate
            if dt >= need - 1e-12:
                self.alt_m, self._alt_target, self.vz_mps = self._alt_target, None, 0.0
            else:
                self.alt_m += rate * dt
                self.vz_mps = rate
        self.time_s += dt
        if leg.reached_s is None and leg.done_m >= leg.length_m - leg.radius_m - 1e-6:
            leg.reached_s = self.time_s
        if not leg.arrived and (arrives or leg.done_m >= leg.length_m):
            leg.arrived = True
            if leg.stop:
                self.v_mps = 0.0
        if leg.arrived and (self._alt_target is None or not leg.stop):
            self._leg = None
            self._early_s = self.time_s - (leg.reached_s if leg.reached_s is not None else self.time_s)
            if leg.length_m > self.config.home_tolerance_m:
                self._held_over_home = False
                if self._home_distance_m() <= self.config.home_tolerance_m:
                    self.mission_home_s = self.time_s

    def _land_piece(self, left: float) -> None:
        """Landing descent at the firmware's landing speed for the altitude (exact within each band)."""
        k = self.kin
        if self.alt_m > k.land_blend_alt_m + 1e-9:
            floor, rate = k.land_blend_alt_m, k.descent_mps
        elif self.alt_m > k.land_slow_alt_m + 1e-9 and k.land_blend_alt_m > k.land_slow_alt_m:
            # speed linear in altitude: u = v(h) decays exponentially, u(t) = u0 exp(-c t)
            c = (k.descent_mps - k.land_mps) / (k.land_blend_alt_m - k.land_slow_alt_m)
            u0 = k.land_speed_mps(self.alt_m)
            need = math.log(u0 / k.land_mps) / c
            t = min(left, need)
            u = u0 * math.exp(-c * t)
            self.alt_m = k.land_slow_alt_m if t >= need else k.land_slow_alt_m + (u - k.land_mps) / c
            self.vz_mps, self.time_s = -u, self.time_s + t
            return
        else:
            floor, rate = 0.0, k.land_mps
        need = (self.alt_m - floor) / rate
        t = min(left, max(0.0, need))
        self.alt_m = floor if t >= need else self.alt_m - rate * t
        self.vz_mps, self.time_s = -rate, self.time_s + t
        if self.alt_m <= 0.0:
            self.alt_m, self.vz_mps, self._landing, self.landed = 0.0, 0.0, False, True
            self.in_mission, self._steps = False, []
            if self.mission_start_s is not None and self.mission_landed_s is None:
                self.mission_landed_s = self.time_s
            self._emit("landed")

    def _next_step(self) -> bool:
        """Start the next step (from the queue, else from the mission); False if there is nothing to do."""
        while not self._steps:
            if not self.in_mission or not self._expand_next_item():
                return False
        step = self._steps.pop(0)
        kind = step[0]
        if kind == "climb":
            if step[1] > self.alt_m:
                self._takeoff = self.landed
                self.landed = False
                self._alt_target = step[1]
        elif kind == "leg":
            self._start_leg(*step[1:])
        elif kind == "brake":
            if self.v_mps > 0:
                length = brake_m(self.v_mps, self.kin.accel_mps2, self.kin.jerk_mps3)
                self._leg = _Leg(self.lat_deg, self.lon_deg, self.azimuth_deg, length, True)
        elif kind == "hover":
            self._wait_left_s = max(0.0, step[1] - self._early_s)
            if self.mission_home_s is not None and self._home_distance_m() <= self.config.home_tolerance_m:
                self._held_over_home = True
        elif kind == "wait":
            self._wait_left_s = max(0.0, step[1])
        elif kind == "hold":
            self._holding = True
        elif kind == "land":
            if self.mission_home_s is not None and self._home_distance_m() <= self.config.home_tolerance_m:
                if self._held_over_home:
                    # a mission hold over the pad before landing (a landing wait) is mission time: the drone
                    # leaves its last hold only now; an RTL's own loiter ("wait") is not
                    self.mission_home_s = self.time_s
                self._emit("mission_home")
            self._landing = not self.landed
        elif kind == "reached":
            self._emit("reached", seq=step[1])
        return True

    def _start_leg(self, lat, lon, alt, stop, cruise=None, radius=0.0, ahead=None) -> None:
        lat = self.lat_deg if lat is None else lat
        lon = self.lon_deg if lon is None else lon
        end = math.inf if stop or ahead is None else pass_speed_mps(  # its corner, those after, the next stop
            (self.lat_deg, self.lon_deg), ((lat, lon, False),) + tuple(ahead), cruise or self.speed_mps, self.kin)
        if alt is not None and abs(alt - self.alt_m) > 1e-9:
            self._alt_target = alt
        az, _, length = _GEOD.inv(self.lon_deg, self.lat_deg, lon, lat)
        if length > 1e-6:
            self.azimuth_deg = az
        marks = (length - radius,) if 0 < radius < length else ()
        self._leg = _Leg(self.lat_deg, self.lon_deg, az, length, stop, cruise, radius, end_mps=end, marks=marks,
                         reached_s=self.time_s if length <= radius else None)
        self._early_s = 0.0

    def _home_distance_m(self) -> float:
        return _GEOD.inv(self.lon_deg, self.lat_deg, self.config.home_lon_deg, self.config.home_lat_deg)[2]

    def _expand_next_item(self) -> bool:
        """Queue the steps of the current item and move on; False when the mission is over."""
        items = self._items()
        if self.config.skip_seq0 and self.current_seq == 0:
            self.current_seq = 1
        if self.current_seq >= len(items):
            self._mission_over()
            return bool(self._steps)
        item = items[self.current_seq]
        self._steps = item_steps(items, self.current_seq, self.landed, self.alt_m, self.time_s, self.config)
        self.current_seq += 1
        if item.command == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            self.set_speed(item.param2)
        self._emit("current", seq=item.seq)
        return True

    def _mission_over(self) -> None:
        self.in_mission = False
        self._emit("mission_end", seq=self.current_seq)
        if not self.landed and self._home_distance_m() <= self.config.home_tolerance_m:
            self._steps = [("brake",), ("land",)]
        elif not self.landed:
            self._steps = [("brake",), ("hold",)]

    def _emit(self, kind: str, seq: int = -1) -> None:
        self._events.append(Event(kind, self.time_s, seq))
