"""One drone's telemetry during ``gcs fly``, read with MAVSDK's ``mavlink_direct`` plugin (see ``gcs.vehicle.fly``)."""

from __future__ import annotations

import logging
import math
import re
import threading
import time

from gcs.vehicle.clock import HOME_TOLERANCE_M, MissionClock
from gcs.vehicle.energy_watch import EnergyWatch
from gcs.vehicle.fly_report import DroneResult, DroneStatus
from gcs.vehicle.link import message_fields
from gcs.vehicle.sortie_clock import VehicleClock
from gcs.vehicle.targets import MissionTarget

__all__ = ["DroneWatch", "LANDED_ALTITUDE_M"]

_log = logging.getLogger(__name__)

#: Below this relative altitude (m), after having flown, a drone that stopped descending has landed.
LANDED_ALTITUDE_M = 0.3

_MAV_CMD_NAV_TAKEOFF = 22
_MAV_CMD_NAV_WAYPOINT = 16
_MAV_CMD_NAV_LOITER_TIME = 19
_MAV_MODE_FLAG_SAFETY_ARMED = 128
_MAV_LANDED_STATE_ON_GROUND = 1
_MARKER = re.compile(r"mission (start|home|landed) t=([0-9]+(?:\.[0-9]*)?) s")


class DroneWatch:
    """Telemetry of one drone, updated from MAVSDK's callback thread, read as snapshots."""

    def __init__(self, system, target: MissionTarget, items, vclock: VehicleClock | None = None,
                 fresh_pack: bool = False):
        from mavsdk.plugins.mavlink_direct import MavlinkDirect

        self.target = target
        self.sys_id = target.sys_id
        self.items = items
        self._lock = threading.Lock()
        self.phase = "arming"
        self.current = 0
        self.time_s: float | None = None
        self.armed = False
        self.was_armed = False
        self.airborne = False
        self.on_ground_state = False
        self.ext_airborne = False
        self.commanded = False  # arming was commanded; from then on home is fixed
        self.commanded_vehicle_s: float | None = None  # vehicle clock when it was
        self.rel_alt_m = 0.0
        self.lat = self.lon = None
        self.home = None
        self.clock: MissionClock | None = None
        self.hover_seq = None
        self.hover_arrival_s = None
        self.error: str | None = None
        self.fence_breach: str | None = None
        self.markers: dict[str, float] = {}  # "start"/"home" -> vehicle-clock s, from STATUSTEXT
        self.home_marker_wall_s: float | None = None
        self._last_vz = 0.0
        self.energy = EnergyWatch(fresh_pack)  # a later sortie (fresh_pack): its swapped pack counts from 0
        #: the pack's charge (%) the vehicle last reported (BATTERY_STATUS / SYS_STATUS battery_remaining), and
        #: the wall clock it came at; None until one says (-1 there: the vehicle does not estimate it)
        self.battery_pct: float | None = None
        self.battery_wall_s: float | None = None
        self.vclock = vclock or VehicleClock()  # the vehicle's clock between samples (kept across its sorties)
        self._created_s = time.monotonic()
        self.last_heard_s = time.monotonic()  # wall clock of the last message from this drone
        self.lost: str | None = None  # set when its telemetry stopped for the link timeout
        self._plugin = MavlinkDirect(system)
        self._subs = [
            self._plugin.subscribe_message(name, self._on_message)
            for name in ("GLOBAL_POSITION_INT", "MISSION_CURRENT", "HEARTBEAT", "EXTENDED_SYS_STATE", "STATUSTEXT",
                         "BATTERY_STATUS", "SYS_STATUS")
        ]

    def command_start(self, wait_s: float = 3.0) -> None:
        """Fix home at the current position (waiting up to ``wait_s`` for one) before arming."""
        deadline = time.monotonic() + wait_s
        while self.home is None and time.monotonic() < deadline:
            time.sleep(0.02)
        # the pack's reading on the pad, the flight's energy is counted from (BATTERY_STATUS comes at 1 Hz)
        battery_deadline = min(deadline, self._created_s + 1.5)
        while self.energy.pre_hj is None and time.monotonic() < battery_deadline:
            time.sleep(0.02)
        with self._lock:
            self.commanded = True
            self.commanded_vehicle_s = self.time_s

    def close(self) -> None:
        for handle in self._subs:
            self._plugin.unsubscribe_message(handle)
        self._plugin.destroy()

    def _mission_alt_m(self) -> float:
        for item in self.items:
            if item.command == _MAV_CMD_NAV_TAKEOFF:
                return float(item.z)
        nav = [i for i in self.items if i.command in (_MAV_CMD_NAV_WAYPOINT, _MAV_CMD_NAV_LOITER_TIME)]
        return float(nav[-1].z) if nav else 0.0

    def _on_message(self, message, _user_data) -> None:
        f = message_fields(message, self.sys_id)
        if f is None:
            return
        self.last_heard_s = time.monotonic()
        with self._lock:
            name = message.message_name
            if name == "HEARTBEAT":
                self.armed = bool(f.get("base_mode", 0) & _MAV_MODE_FLAG_SAFETY_ARMED)
                self.was_armed |= self.armed
            elif name == "MISSION_CURRENT":
                seq = int(f.get("seq", 0))
                if seq > self.current and self.clock is not None:
                    for done in self.items[self.current:seq]:
                        if done.command in (_MAV_CMD_NAV_WAYPOINT, _MAV_CMD_NAV_LOITER_TIME) and done.x:
                            self.clock.visit(done.x / 1e7, done.y / 1e7)
                self.current = seq
            elif name == "EXTENDED_SYS_STATE":
                # Only an ON_GROUND that follows an airborne report counts: one sent just before the
                # takeoff may arrive after the first climbing position.
                state = f.get("landed_state", 0)
                if state > _MAV_LANDED_STATE_ON_GROUND:
                    self.ext_airborne = True
                self.on_ground_state = self.ext_airborne and state == _MAV_LANDED_STATE_ON_GROUND
            elif name == "GLOBAL_POSITION_INT":
                self._on_position(f)
            elif name in ("BATTERY_STATUS", "SYS_STATUS"):
                if name == "BATTERY_STATUS":
                    self.energy.sample(f, self.commanded)
                pct = f.get("battery_remaining", -1)
                if isinstance(pct, (int, float)) and 0 <= pct <= 100:
                    self.battery_pct, self.battery_wall_s = float(pct), time.monotonic()
            elif name == "STATUSTEXT":
                text = str(f.get("text", ""))
                if self.commanded and self.fence_breach is None and text.lower().startswith("fence breach"):
                    self.fence_breach = text  # ArduPilot/PX4 and gcs sitl say so, then return (FENCE_ACTION RTL)
                    self.error = (f"vehicle {self.sys_id}: {text}: it stopped and returned to launch, "
                                  "the mission was not completed")
                self.energy.text(text)
                match = _MARKER.search(text)
                if match and self.commanded:
                    # A later start (a second flight) replaces the earlier one and its home.
                    if match.group(1) == "start" and self.markers.get("start") != float(match.group(2)):
                        self.markers.pop("home", None)
                    self.markers[match.group(1)] = float(match.group(2))
                    if match.group(1) == "start" and self.clock is not None:
                        self.clock.mission_start_s = float(match.group(2))
                    if match.group(1) == "home":
                        self.home_marker_wall_s = self.home_marker_wall_s or time.monotonic()

    def _on_position(self, f) -> None:
        t_s = f["time_boot_ms"] / 1000.0
        self.vclock.sample(t_s)
        lat, lon = f["lat"] / 1e7, f["lon"] / 1e7
        rel_alt = f["relative_alt"] / 1000.0
        speed = math.hypot(f.get("vx", 0), f.get("vy", 0)) / 100.0
        if not self.commanded:
            # Home is where it stands when told to arm: heartbeats (armed) come too rarely to tell.
            self.home = (lat, lon)
        self.time_s, self.lat, self.lon, self.rel_alt_m = t_s, lat, lon, rel_alt
        self._last_vz = f.get("vz", 0) / 100.0
        if self.commanded and rel_alt > 2 * LANDED_ALTITUDE_M:
            self.airborne = True
        if self.airborne:
            if self.clock is None:
                self.clock = MissionClock(self.home, self._mission_alt_m(),
                                          start_s=self.markers.get("start", self.commanded_vehicle_s),
                                          brakes=True, accel_mps2=self.target.accel_mps2)
            self.clock.add(t_s, lat, lon, rel_alt, speed)
            self._track_hover(t_s, lat, lon)

    def _track_hover(self, t_s: float, lat: float, lon: float) -> None:
        from gcs.field.geodesy import geodesic_distance_m

        if not 0 <= self.current < len(self.items):
            return
        item = self.items[self.current]
        if item.command not in (_MAV_CMD_NAV_LOITER_TIME, _MAV_CMD_NAV_WAYPOINT) or item.param1 <= 0:
            return
        near = float(geodesic_distance_m(lat, lon, item.x / 1e7, item.y / 1e7)) <= HOME_TOLERANCE_M
        if near and self.hover_seq != self.current:
            self.hover_seq, self.hover_arrival_s = self.current, t_s

    # --- read side ----------------------------------------------------------------------------
    def _measured_locked(self) -> float | None:
        if "start" in self.markers and "home" in self.markers:
            return self.markers["home"] - self.markers["start"]
        return self.clock.measured_s if self.clock is not None else None

    @property
    def returned(self) -> bool:
        with self._lock:
            if "start" in self.markers:  # gcs sitl marks its own arrival: wait for that marker, do not race it
                return "home" in self.markers  # with positions (a LAND at the pad is current all the way back)
            at_end = self.current >= len(self.items) - 1
            return at_end and self.clock is not None and self.clock.end_s is not None

    @property
    def landed(self) -> bool:
        with self._lock:
            if not self.airborne:
                return False
            if self.was_armed and not self.armed:
                return True
            return self.on_ground_state or (self.rel_alt_m < LANDED_ALTITUDE_M and abs(self._last_vz) < 0.05)

    def finished(self) -> bool:
        """Landed (every drone is flown to the ground), failed to start, or lost."""
        if self.lost or (self.error and self.fence_breach is None):  # after a fence breach: watch it land
            return True
        return self.landed and self.energy.settled()  # the battery's report after touchdown, if it sends one

    @property
    def airborne_now(self) -> bool:
        """In the air as far as the last telemetry tells (for Ctrl-C: only these are sent home)."""
        with self._lock:
            flying = self.airborne or self.rel_alt_m > 2 * LANDED_ALTITUDE_M or self.ext_airborne
        return flying and not self.landed

    def describe(self) -> str:
        """The last known state, for a lost-link line."""
        s = self.status()
        where = "no position" if self.lat is None else f"{self.lat:.7f},{self.lon:.7f} {self.rel_alt_m:.1f} m up"
        return f"{s.phase}, item {s.current_item}/{s.total_items}, {where}"

    def status(self) -> DroneStatus:
        landed, returned = self.landed, self.returned
        with self._lock:
            clock = self.clock
            hover_left = 0.0
            if self.hover_seq == self.current and self.hover_arrival_s is not None and self.time_s is not None:
                hold = float(self.items[self.current].param1)
                hover_left = max(0.0, hold - (self.time_s - self.hover_arrival_s))
            mission_s = None
            if returned:
                mission_s = self._measured_locked()
            elif clock is not None and clock.start_s is not None:
                mission_s = self.time_s - self.markers.get("start", clock.start_s)
            if self.lost:
                phase = "lost"
            elif self.error:
                phase = "failed"
            elif landed:
                phase = "landed"
            elif returned:
                phase = "returned"
            elif not self.airborne:
                phase = "arming" if not self.was_armed else "takeoff"
            elif clock is None or clock.start_s is None:
                phase = "takeoff"
            elif hover_left > 0:
                phase = "hover"
            else:
                phase = "flying"
            return DroneStatus(
                uav_id=self.target.uav_id,
                sys_id=self.sys_id,
                phase=phase,
                current_item=self.current,
                total_items=len(self.items),
                distance_m=clock.distance_m if clock is not None else 0.0,
                hover_remaining_s=hover_left,
                mission_s=mission_s,
            )

    def result(self) -> DroneResult:
        landed, returned = self.landed, self.returned
        with self._lock:
            clock = self.clock
            if clock is not None and clock.measured_s is not None and "home" in self.markers:
                _log.info("vehicle %d: mission time %.3f s from its markers, %.3f s from its positions",
                          self.sys_id, self._measured_locked(), clock.measured_s)
            return DroneResult(
                uav_id=self.target.uav_id,
                sys_id=self.sys_id,
                predicted_s=self.target.predicted_s,
                measured_s=None if self.fence_breach else self._measured_locked(),  # the mission was cut short
                distance_m=clock.distance_m if clock is not None else 0.0,
                returned=returned,
                landed=landed,
                error=self.error or self.lost,
                position_measured_s=clock.measured_s if clock is not None else None,
                landed_s=(self.markers["landed"] - self.markers["start"]
                          if {"landed", "start"} <= self.markers.keys() else None),
                fence_breach=self.fence_breach,
                predicted_wh=self.target.predicted_wh,
                energy_wh=self.energy.used_wh,
                failsafe=self.energy.failsafe,
            )
