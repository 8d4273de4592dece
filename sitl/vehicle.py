"""One simulated vehicle: mission protocol + flight + commands + telemetry, without a transport.

``Vehicle.handle(msg, wall_s)`` answers one decoded incoming message; ``Vehicle.step(wall_s)`` advances the
simulated clock and the flight and returns the telemetry due. Both return pymavlink message objects;
``Vehicle.pack(msg)`` turns one into MAVLink 2 bytes from this vehicle (system id, component 1, own sequence
counter). The transport (UDP sockets, fault injection) lives in ``sitl.link`` / ``sitl.fleet`` and the test
mock. See the package docstring (``sitl/__init__.py``) for the telemetry the ground station can rely on.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl import commands, telemetry
from sitl.fence import CHECK_S, FenceMonitor
from sitl.firmware import KINEMATICS
from sitl.flight import Event, Flight, FlightConfig
from sitl.mission_store import FENCE_CAPACITY, UPLOAD_TIMING, MissionStore, addressed_to
from sitl.modes import FIRMWARES, custom_mode, decode_mode

__all__ = ["VehicleConfig", "SimClock", "Vehicle"]

log = logging.getLogger(__name__)

_HEARTBEAT_S = 1.0
_TEXT_REPEATS_S = (0.0, 0.5, 1.0)  # the mission-time texts are sent three times, for lossy links


@dataclass(frozen=True)
class VehicleConfig:
    sys_id: int = 1
    firmware: str = "ardupilot"
    home_lat_deg: float = 47.397742
    home_lon_deg: float = 8.545594
    home_alt_amsl_m: float = 488.0
    capacity: int = 500
    default_speed_mps: float | None = None  # cruise-speed parameter; None: the firmware's default
    comp_id: int = mavlink.MAV_COMP_ID_AUTOPILOT1
    # put the vehicle down at the home of each mission uploaded while it is landed and disarmed
    auto_home: bool = False
    battery: object = None  # sitl.battery.BatteryModel: drained by the flight, RTL failsafe at the reserve
    #: simulated seconds the vehicle stands landed and disarmed before its drained pack is swapped for a full one
    #: (the operator's swap; inf: never). Our choice, not the plan's battery_swap_s, which sitl does not read.
    battery_swap_s: float = 60.0

    def __post_init__(self):
        if self.firmware not in FIRMWARES:
            raise ValueError(f"firmware must be one of {sorted(FIRMWARES)}, not {self.firmware!r}")
        if not 1 <= self.sys_id <= 255:
            raise ValueError(f"sys_id must be in 1..255, not {self.sys_id}")


class SimClock:
    """Simulated seconds since boot: wall time elapsed since ``start_wall_s``, times ``speedup``."""

    def __init__(self, speedup: float = 1.0, start_wall_s: float | None = None):
        if speedup <= 0:
            raise ValueError("speedup must be > 0")
        self.speedup = speedup
        self.start_wall_s = time.monotonic() if start_wall_s is None else start_wall_s
        self.start_unix_s = time.time()

    def sim_s(self, wall_s: float) -> float:
        return max(0.0, (wall_s - self.start_wall_s) * self.speedup)


class Vehicle:
    """A multirotor answering MAVLink as ArduPilot or PX4 would, for what a mission ground station uses."""

    def __init__(self, config: VehicleConfig, clock: SimClock, store: MissionStore | None = None):
        self.config = config
        self.clock = clock
        self.mav = mavlink.MAVLink(None, srcSystem=config.sys_id, srcComponent=config.comp_id)
        ardupilot = config.firmware == "ardupilot"
        retry_s, retries = UPLOAD_TIMING[config.firmware]
        self.store = store or MissionStore(
            config.sys_id, config.comp_id, capacity=config.capacity, atomic=not ardupilot,
            home_at_seq0=ardupilot, whole_seconds=ardupilot, request_timeout_s=retry_s, max_retries=retries,
            fence_capacity=FENCE_CAPACITY[config.firmware])
        self.store.home = self._home_e7
        self.store.log = self._log
        self.fence = FenceMonitor(config.home_lat_deg, config.home_lon_deg)
        previous = self.store.on_change
        self.store.on_change = lambda kind: (previous(kind), self._on_store_change(kind))
        self.flight = Flight(FlightConfig(config.home_lat_deg, config.home_lon_deg, config.home_alt_amsl_m,
                                          KINEMATICS[config.firmware], config.default_speed_mps,
                                          skip_seq0=ardupilot, start_unix_s=clock.start_unix_s),
                             lambda: self.store.items(mavlink.MAV_MISSION_TYPE_MISSION))
        self.armed = False
        self.mode = "HOLD" if not ardupilot else "MANUAL"
        self.custom_mode = self._custom_for(self.mode)
        self._intervals_s = dict(telemetry.DEFAULT_INTERVALS_S)
        self._next_due: dict[int, float] = {}
        self._next_heartbeat_s = 0.0
        self._delayed: list[tuple[float, object]] = []
        self.last_current = -1  # the item MISSION_CURRENT last announced
        self.mission_complete = False  # the last mission flown has ended (MISSION_CURRENT says COMPLETE)
        self._flying_mission = False
        self._last_landed_state = mavlink.MAV_LANDED_STATE_ON_GROUND
        self._params = commands.initial_params(self)
        self.battery = None
        if config.battery is not None:
            from sitl.battery import Battery

            self.battery = Battery(config.battery)
            self.flight.on_piece = self.battery.drain
        self._battery_state = "ok"  # "ok", "low" (failsafe RTL sent), "empty" (landing where it is)
        self._down_since_s: float | None = None  # simulated time it last stood landed and disarmed
        self.payload = None  # sitl.payload.Payload: the data-collection radio, if the vehicle carries one

    # --- small helpers -----------------------------------------------------------------------------
    @property
    def sys_id(self) -> int:
        return self.config.sys_id

    @property
    def ardupilot(self) -> bool:
        return self.config.firmware == "ardupilot"

    def pack(self, msg) -> bytes:
        data = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        return data

    def _log(self, text: str) -> None:
        log.info("vehicle %d: %s", self.sys_id, text)

    def _home_e7(self) -> tuple[int, int, float]:
        c = self.config
        return round(c.home_lat_deg * 1e7), round(c.home_lon_deg * 1e7), c.home_alt_amsl_m

    def _custom_for(self, mode: str) -> int:
        return custom_mode(self.config.firmware, mode)

    # --- incoming ----------------------------------------------------------------------------------
    def handle(self, msg, wall_s: float) -> list:
        """Replies to one incoming message."""
        if msg.get_srcSystem() == self.sys_id and msg.get_srcComponent() == self.config.comp_id:
            return []  # our own echo
        if not addressed_to(msg, self.sys_id, self.config.comp_id):
            return []
        self.step(wall_s, emit=False)  # commands act on the flight state of now
        kind = msg.get_type()
        if kind.startswith("MISSION_") and kind != "MISSION_SET_CURRENT":
            replies = self.store.handle(msg, wall_s)
            if self.config.auto_home and kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and any(
                    r.get_type() == "MISSION_ACK" and r.type == mavlink.MAV_MISSION_ACCEPTED
                    and r.mission_type == mavlink.MAV_MISSION_TYPE_MISSION for r in replies):
                self._move_to_mission_home()
            return replies
        if kind == "COMMAND_LONG":
            params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            return self._command(msg, msg.command, params)
        if kind == "COMMAND_INT":
            params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x * 1e-7, msg.y * 1e-7, msg.z)
            return self._command(msg, msg.command, params)
        if kind == "SET_MODE":
            self._log(f"SET_MODE base {msg.base_mode} custom {msg.custom_mode}")
            mode = self._decode_mode(msg.custom_mode, None)
            if mode is not None:
                self._set_mode(mode, msg.custom_mode)
            return []
        if kind == "MISSION_SET_CURRENT":
            self._set_current(msg.seq)
            return [telemetry.mission_current(self)]
        if kind.startswith("PARAM_"):
            return commands.param_reply(self, msg)
        if kind == "TIMESYNC" and msg.tc1 == 0:
            return [mavlink.MAVLink_timesync_message(time.monotonic_ns(), msg.ts1)]
        return []

    def _decode_mode(self, custom: float, sub: float | None) -> str | None:
        return decode_mode(self.config.firmware, custom, sub)

    def _command(self, msg, command: int, p: tuple) -> list:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        p = tuple(0.0 if math.isnan(v) else v for v in p)  # MAVSDK sends NaN for unused params
        result, extra = commands.run_command(self, command, p)
        name = mavlink.enums["MAV_CMD"][command].name if command in mavlink.enums["MAV_CMD"] else str(command)
        level = logging.DEBUG if command in (mavlink.MAV_CMD_REQUEST_MESSAGE,
                                             mavlink.MAV_CMD_SET_MESSAGE_INTERVAL) else logging.INFO
        log.log(level, "vehicle %d: %s %s -> %s", self.sys_id, name,
                ", ".join(f"{v:g}" for v in p), mavlink.enums["MAV_RESULT"][result].name)
        ack = mavlink.MAVLink_command_ack_message(command, result, 0, 0, src[0], src[1])
        return [ack, *extra]

    def _mission_home(self) -> tuple[float, float, float] | None:
        """(lat, lon, alt AMSL) where the stored mission starts: ArduPilot's seq 0, else the takeoff item's
        position, else the first navigation item's; None if the mission gives no position."""
        items = self.store.items()
        if self.ardupilot and items and (items[0].x or items[0].y):
            alt = items[0].z if items[0].frame in (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT) \
                else self.config.home_alt_amsl_m
            return items[0].lat_deg, items[0].lon_deg, alt
        nav = [i for i in items[1 if self.ardupilot else 0:] if i.command <= 79 and (i.x or i.y)]
        takeoff = [i for i in nav if i.command == mavlink.MAV_CMD_NAV_TAKEOFF]
        first = (takeoff or nav or [None])[0]
        return None if first is None else (first.lat_deg, first.lon_deg, self.config.home_alt_amsl_m)

    def _move_to_mission_home(self) -> None:
        """Like carrying the drone to the launch site: only on the ground and disarmed."""
        home = self._mission_home()
        if home is None or self.armed or not self.flight.landed:
            return
        lat, lon, alt = home
        if (lat, lon, alt) == (self.config.home_lat_deg, self.config.home_lon_deg, self.config.home_alt_amsl_m):
            return
        self.config = replace(self.config, home_lat_deg=lat, home_lon_deg=lon, home_alt_amsl_m=alt)
        f = self.flight
        f.config = replace(f.config, home_lat_deg=lat, home_lon_deg=lon, home_alt_amsl_m=alt)
        f.lat_deg, f.lon_deg, f.alt_m = lat, lon, 0.0
        self._log(f"moved to the mission's home {lat:.7f},{lon:.7f} (alt {alt:g} m)")
        self._text(mavlink.MAV_SEVERITY_INFO, f"home {lat:.7f},{lon:.7f}")

    def _set_current(self, seq: int) -> None:
        self.flight.current_seq = max(0, seq)
        self.mission_complete = False
        if self.flight.in_mission:
            self.flight.start_mission(self.flight.current_seq)

    def _start_mission(self) -> None:
        if self.mission_complete and self.flight.current_seq >= len(self.store.items()):
            self.flight.current_seq = 0
        self.mission_complete, self._flying_mission, self.last_current = False, True, -1
        self.flight.start_mission()

    def _set_mode(self, mode: str, custom: int, restart: bool = False) -> None:
        previous = self.mode
        self.mode, self.custom_mode = mode, custom
        if mode == "AUTO":
            if self.armed and (restart or previous != "AUTO" or not self.flight.in_mission):
                self._start_mission()
        elif mode == "RTL":
            self.flight.return_to_launch()
        elif mode == "LAND":
            self.flight.land()
        elif previous != mode or mode == "HOLD":
            self.flight.hold()
        if previous != mode:
            self._text(mavlink.MAV_SEVERITY_INFO, f"mode {mode}")
        self.announce()  # the new mode shows in the next HEARTBEAT at once

    def _disarm(self) -> None:
        if self.armed:
            self.armed = False
            self._text(mavlink.MAV_SEVERITY_INFO, "disarmed")
            self.announce()
        if not self.flight.landed:  # forced disarm in the air: it falls
            self.flight.alt_m = 0.0
            self.flight.landed = True
            self.flight.hold()

    # --- telemetry ---------------------------------------------------------------------------------
    def step(self, wall_s: float, emit: bool = True) -> list:
        """Advance the flight to the simulated time of ``wall_s``; return the messages due."""
        out: list = []
        dt = self.clock.sim_s(wall_s) - self.flight.time_s
        if dt > 0:
            for event in self._advance(dt):
                out += self._on_event(event, wall_s)
        if self.payload is not None:
            out += self.payload.messages(self.flight.time_s, wall_s)
        out += self.store.poll(wall_s)
        self._battery_watch()
        if not emit:  # hold what is due until the next full step
            self._delayed += [(wall_s, m) for m in out]
            return []
        landed_state = telemetry.landed_state(self.flight)
        if landed_state != self._last_landed_state:  # at a high speedup a phase may fit between two samples
            self._last_landed_state = landed_state
            self._next_due[mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE] = 0.0
        due = [m for t, m in self._delayed if t <= wall_s]
        self._delayed = [(t, m) for t, m in self._delayed if t > wall_s]
        out = due + out
        if wall_s >= self._next_heartbeat_s:
            self._next_heartbeat_s = wall_s + _HEARTBEAT_S
            out.append(telemetry.build(mavlink.MAVLINK_MSG_ID_HEARTBEAT, self))
        for msg_id, interval in self._intervals_s.items():
            if wall_s >= self._next_due.get(msg_id, 0.0):
                self._next_due[msg_id] = wall_s + interval
                built = telemetry.build(msg_id, self)
                out += built if isinstance(built, list) else ([] if built is None else [built])
        return out

    def _fly(self, dt: float) -> list:
        return (self.flight.advance(dt) if self.payload is None else
                self.payload.fly(self.flight, dt, self.store.items(mavlink.MAV_MISSION_TYPE_MISSION)))

    def _on_store_change(self, mission_type: int) -> None:
        if mission_type == mavlink.MAV_MISSION_TYPE_FENCE:
            self.fence.load(self.store.items(mavlink.MAV_MISSION_TYPE_FENCE))

    def _advance(self, dt: float) -> list:
        """The flight advanced ``dt`` simulated seconds; with a fence stored, in pieces of at most
        ``CHECK_S`` with the fence checked after each (sitl/fence.py): a breach brakes and returns to launch."""
        if not self.fence.active or self.flight.landed:
            return self._fly(dt)
        events: list = []
        while dt > 1e-12:
            piece = min(dt, CHECK_S)
            dt -= piece
            events += self._fly(piece)
            if self.mode != "RTL" and not self.flight.landed and self.armed:
                why = self.fence.breach(self.flight.lat_deg, self.flight.lon_deg)
                if why is not None:
                    self.fence.breached = why
                    self._log(f"fence breach ({why}) at t={self.flight.time_s:.3f} s: RTL")
                    self._text(mavlink.MAV_SEVERITY_CRITICAL, f"Fence breach: {why}, RTL")
                    self.mode, self.custom_mode = "RTL", self._custom_for("RTL")
                    self.flight.return_to_launch(brake=True)
                    self.announce()
        return events

    def _battery_watch(self) -> None:
        """The battery failsafe (sitl.battery): RTL at the reserve, land at empty; a full pack once the vehicle has
        stood landed and disarmed for ``battery_swap_s`` after using some (the operator swapped it between
        sorties), announced by STATUSTEXT ``battery swapped`` and a SYS_STATUS / BATTERY_STATUS at once."""
        b = self.battery
        if b is None:
            return
        down = self.flight.landed and not self.armed
        if not down:
            self._down_since_s = None
        elif self._down_since_s is None:
            self._down_since_s = self.flight.time_s
        elif b.used_j > 0 and self.flight.time_s - self._down_since_s >= self.config.battery_swap_s:
            b.used_j, self._battery_state = 0.0, "ok"
            self._text(mavlink.MAV_SEVERITY_INFO, f"battery swapped: {b.model.battery_wh:g} Wh")
            for msg_id in (mavlink.MAVLINK_MSG_ID_SYS_STATUS, mavlink.MAVLINK_MSG_ID_BATTERY_STATUS):
                self._next_due[msg_id] = 0.0
        if self.flight.landed:
            return
        if b.empty and self._battery_state != "empty":
            self._battery_state = "empty"
            self._text(mavlink.MAV_SEVERITY_EMERGENCY, f"battery failsafe: empty, landing ({b.used_wh:.1f} Wh)")
            self._set_mode("LAND", self._custom_for("LAND"))
        elif b.low and self._battery_state == "ok":
            self._battery_state = "low"
            self._text(mavlink.MAV_SEVERITY_CRITICAL, f"battery failsafe: RTL at {b.remaining:.0%} ({b.used_wh:.1f} Wh)")
            self._set_mode("RTL", self._custom_for("RTL"))

    def announce(self) -> None:
        """Send a HEARTBEAT at the next step (a new ground station appeared, the armed state or mode changed)."""
        self._next_heartbeat_s = 0.0

    def next_wakeup_s(self, wall_s: float) -> float:
        """Latest wall time by which ``step`` should run again (the loop may run it earlier)."""
        times = [self._next_heartbeat_s, *self._next_due.values(), *(t for t, _ in self._delayed)]
        poll = self.store.next_poll_s()
        if poll is not None:
            times.append(poll)
        return min(times, default=wall_s + 0.05)

    def _on_event(self, event: Event, wall_s: float) -> list:
        f = self.flight
        if event.kind == "current":
            if event.seq != self.last_current:
                self.last_current = event.seq
                return [telemetry.mission_current(self)]
        elif event.kind == "reached":
            self._log(f"reached item {event.seq} at t={event.time_s:.3f} s")
            return [mavlink.MAVLink_mission_item_reached_message(event.seq)]
        elif event.kind == "mission_start":
            self._log(f"mission start t={event.time_s:.3f} s")
            self._mission_text(f"mission start t={event.time_s:.3f} s", wall_s)
        elif event.kind == "mission_home":
            elapsed = f.mission_home_s - (f.mission_start_s or 0.0)
            self._log(f"mission home t={f.mission_home_s:.3f} s, mission time {elapsed:.3f} s")
            self._mission_text(f"mission home t={f.mission_home_s:.3f} s", wall_s)
            self._mission_text(f"mission time {elapsed:.3f} s", wall_s)
        elif event.kind == "mission_end":
            self._text(mavlink.MAV_SEVERITY_INFO, f"mission complete at item {event.seq}")
            self.mission_complete = True
            return [telemetry.mission_current(self)]
        elif event.kind == "landed":
            self._text(mavlink.MAV_SEVERITY_INFO, "landed")
            self._next_due[mavlink.MAVLINK_MSG_ID_BATTERY_STATUS] = 0.0  # the energy used, as of touchdown
            if self.battery is not None:
                self._log(f"battery: {self.battery.used_wh:.3f} Wh used, {self.battery.remaining:.1%} left")
            if f.mission_landed_s is not None and f.mission_landed_s == event.time_s:
                self._log(f"mission landed t={f.mission_landed_s:.3f} s")
                self._mission_text(f"mission landed t={f.mission_landed_s:.3f} s", wall_s)
            self._disarm()
            if self._flying_mission:  # landed by the mission's RTL/LAND: it is over; the next start rewinds
                self.mission_complete, self._flying_mission = True, False
                self.flight.current_seq = 0
            return [telemetry.mission_current(self)]
        return []

    def _text(self, severity: int, text: str, wall_s: float | None = None) -> None:
        self._delayed.append((wall_s or 0.0, mavlink.MAVLink_statustext_message(severity, text.encode()[:50])))

    def _mission_text(self, text: str, wall_s: float) -> None:
        for delay in _TEXT_REPEATS_S:
            self._text(mavlink.MAV_SEVERITY_INFO, text, wall_s + delay)
