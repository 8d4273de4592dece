"""What a mission item makes the simulated vehicle do, as a list of steps for ``sitl.flight.Flight``.

Steps (tuples): ("climb", alt) vertical move at rest; ("leg", lat, lon, alt, stop[, cruise, radius, ahead]) a
straight leg (``stop``: stand still at its end; ``cruise``: speed instead of the current one; ``radius``:
the item counts as reached that far before the point; ``ahead``: not a stop, the (lat, lon, stop) of the points
flown after it up to the next stop, whose corners and stop limit the speed at its end, ``sitl.corners``);
("brake",) stop where it is; ("hover", s) hold time
counted from the moment the item was reached; ("wait", s) wait that long; ("hold",) hover until told
otherwise; ("land",) the landing descent; ("reached", seq) MISSION_ITEM_REACHED.

Mission items flown (MISSION_ITEM_INT semantics, altitudes relative to home unless the frame is absolute):

- NAV_TAKEOFF (22): vertical climb to z (PX4: at MPC_TKO_SPEED below MPC_LAND_ALT1, ``sitl.firmware``). On
  the ground, any other first navigation item climbs to its altitude first.
- NAV_WAYPOINT (16) with hold param1 > 0 and NAV_LOITER_TIME (19): leg to x/y/z ending in a stop, then hover
  param1 s counted from the moment the item is reached (ArduCopter: standing at the point; PX4: inside
  NAV_ACC_RAD). NAV_WAYPOINT without hold: passed at speed when the next navigation item is a waypoint or
  LOITER_TIME, else a stop; passed no faster than the firmware's corner speed for its turn and than lets the
  vehicle brake at its acceleration for every corner and the stop beyond it (``ahead``, ``sitl.corners``). NAV_LOITER_UNLIM (17): leg, stop, hover until told otherwise. Lat/lon 0 = here.
- NAV_DELAY (93): wait param1 s where the vehicle is (on the ground it stays there, armed: a delayed
  take-off); param1 -1 waits for the UTC time of day param2:param3:param4 (h, min, s) on the vehicle clock.
- DO_CHANGE_SPEED (178): param2 m/s becomes the cruise speed (values <= 0 keep it).
- NAV_RETURN_TO_LAUNCH (20) and RTL mode: as the firmware does (see ``sitl.firmware``), then land.
- NAV_LAND (21): leg to x/y (if given) at the current altitude, stop, land. Other items take no time.
  With ``skip_seq0`` (ArduPilot) seq 0 is home and not flown. After the last item the vehicle lands if it is
  over home, else it holds.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mission_store import MissionItem

__all__ = ["item_steps", "rtl_steps", "stops_at", "path_ahead"]

_ABSOLUTE_FRAMES = (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT)
_NAV_LAST = 95  # MAV_CMD below this are navigation commands
_PASS_ON_TO = (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TIME)
_NOT_POSITIONAL = (mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
                   mavlink.MAV_CMD_NAV_DELAY)


def rtl_steps(alt_m: float, config) -> list[tuple]:
    """Return to launch as the firmware does: at least RTL altitude (PX4 stops and climbs there first,
    ArduCopter climbs on the way), at the cruise-speed parameter, hover the RTL loiter time, land."""
    k = config.kinematics
    alt = max(alt_m, k.rtl_alt_m)
    climb = [("brake",), ("climb", alt)] if k.rtl_climb_first and alt > alt_m else []
    leg = ("leg", config.home_lat_deg, config.home_lon_deg, None if climb else alt, True, config.cruise_mps)
    return [*climb, leg, ("wait", k.rtl_loiter_s), ("land",)]


def stops_at(items, index: int) -> bool:
    """A plain waypoint is passed at speed only when the next navigation item is another waypoint with a
    position (both autopilots stop where the next leg is not known: before RTL, LAND, a delay, the end)."""
    for item in items[index + 1:]:
        if item.command < _NAV_LAST:
            return item.command not in _PASS_ON_TO or (item.x == 0 and item.y == 0)
    return True


def path_ahead(items, index: int) -> tuple[tuple[float, float, bool], ...]:
    """For a waypoint passed at speed (``stops_at`` False): (lat, lon, stop) of the navigation points flown after
    it, up to and including the next one the vehicle stops at. A real vehicle cannot brake harder than its
    acceleration after it, nor pass those corners faster than its corner rule, so they limit its speed here."""
    out = []
    for k in range(index + 1, len(items)):
        item = items[k]
        if item.command >= _NAV_LAST:
            continue  # DO_ commands take no room
        stop = item.command != mavlink.MAV_CMD_NAV_WAYPOINT or item.param1 > 0 or stops_at(items, k)
        out.append((item.lat_deg, item.lon_deg, stop))
        if stop:
            break
    return tuple(out)


def _alt_m(item: MissionItem, config) -> float:
    return item.z - config.home_alt_amsl_m if item.frame in _ABSOLUTE_FRAMES else item.z


def _delay_s(item: MissionItem, now_s: float, config) -> float:
    """NAV_DELAY: param1 seconds, or (param1 -1) until the UTC time of day param2:param3:param4."""
    if item.param1 >= 0:
        return item.param1
    now = config.start_unix_s + now_s
    target = (item.param2 % 24) * 3600 + (item.param3 % 60) * 60 + item.param4
    return (target - now % 86400) % 86400


def item_steps(items, index: int, landed: bool, alt_m: float, now_s: float, config) -> list[tuple]:
    """The steps of ``items[index]`` for a vehicle that is ``landed`` (or at ``alt_m``) at ``now_s``."""
    item = items[index]
    cmd, k = item.command, config.kinematics
    pos = (None, None) if item.x == 0 and item.y == 0 else (item.lat_deg, item.lon_deg)
    steps: list[tuple] = []
    if landed and cmd < _NAV_LAST and cmd not in _NOT_POSITIONAL:
        steps.append(("climb", _alt_m(item, config)))
    radius = k.acceptance_m if k.hold_from_radius else 0.0
    if cmd == mavlink.MAV_CMD_NAV_TAKEOFF:
        steps += [("climb", _alt_m(item, config)), ("reached", item.seq)]
    elif cmd == mavlink.MAV_CMD_NAV_LOITER_TIME or (cmd == mavlink.MAV_CMD_NAV_WAYPOINT and item.param1 > 0):
        steps += [("leg", *pos, _alt_m(item, config), True, None, radius), ("reached", item.seq),
                  ("hover", item.param1)]
    elif cmd == mavlink.MAV_CMD_NAV_LOITER_UNLIM:
        steps += [("leg", *pos, _alt_m(item, config), True), ("reached", item.seq), ("hold",)]
    elif cmd == mavlink.MAV_CMD_NAV_DELAY:
        steps += [("brake",), ("wait", _delay_s(item, now_s, config)), ("reached", item.seq)]
    elif cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        if not landed:
            steps += [*rtl_steps(alt_m, config)[:-1], ("reached", item.seq), ("land",)]
    elif cmd == mavlink.MAV_CMD_NAV_LAND:
        if not landed:
            steps += [("leg", *pos, None, True), ("reached", item.seq), ("land",)]
    elif cmd < _NAV_LAST:
        stop = stops_at(items, index)
        steps += [("leg", *pos, _alt_m(item, config), stop, None, 0.0, None if stop else path_ahead(items, index)),
                  ("reached", item.seq)]
    return steps
