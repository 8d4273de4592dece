"""Which stored mission items are which of plan.json's waypoints (a payload's schedule is by waypoint).

A drone that flies one sortie holds all its plan waypoints in order. One that flies several battery sorties
holds a run ``waypoints[a:b]`` in each: sortie 1 from a = 0, each later one from where the previous one turned
home (the planner cuts a route at a waypoint, and a hover longer than one battery is flown in parts at the same
point in consecutive sorties). Items between plan waypoints that match none (pass-through or layer points) are
skipped, as before sorties existed.

``map_items`` gives seq -> place:

- ``("wp", w)``: waypoint w of the plan's route; its "current" starts the plan's leg w, its "reached" hover w;
- ``("enter", w)``: the first waypoint of a later sortie, flown to from the pad: no leg of the plan (idle), then
  the plan's hover w;
- ``("leave", w)``: the last waypoint of a sortie that turns home before the route's end, without a hover of its
  own (NAV_WAYPOINT, no hold): the plan's leg w, then no hover (the next sortie hovers there);
- ``("home", n)``: the RTL / LAND after the plan's last waypoint (the plan's way home, leg n).
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pyproj import Geod

__all__ = ["ItemMap", "map_items", "MATCH_M"]

_GEOD = Geod(ellps="WGS84")
MATCH_M = 2.0  # a mission item within this distance of a plan waypoint is that waypoint
_NAV = (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TIME)
_HOME = (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_NAV_LAND)


@dataclass(frozen=True)
class ItemMap:
    seqs: dict  # seq -> (kind, waypoint index)
    first: int  # the first plan waypoint the mission holds: 0 for sortie 1, > 0 for a later battery sortie
    mismatch: str | None  # why the mission is not (a sortie of) the plan's route, or None


def _at(item, wp) -> bool:
    return _GEOD.inv(item.lon_deg, item.lat_deg, wp[1], wp[0])[2] <= MATCH_M


def map_items(items, waypoints, sorties: int = 1) -> ItemMap:
    """The places of ``items`` on the route ``waypoints`` ((lat, lon) each) of a drone flying ``sorties``
    battery sorties; a mission that holds only part of the route is a mismatch unless the drone flies several."""
    nav = [it for it in items if it.command in _NAV and (it.x or it.y)]
    first = next((k for it in nav for k, wp in enumerate(waypoints) if _at(it, wp)), None)
    if first is None:
        return ItemMap({}, 0, f"the mission matches none of the plan's {len(waypoints)} waypoints")
    seqs, w = {}, first
    for it in items:
        if it.command in _NAV and (it.x or it.y) and w < len(waypoints) and _at(it, waypoints[w]):
            seqs[it.seq] = ("wp", w)
            w += 1
        elif it.command in _HOME and w == len(waypoints):
            seqs[it.seq] = ("home", w)
    matched = w - first
    if (first > 0 or w < len(waypoints)) and sorties <= 1:
        return ItemMap({}, first, f"the mission matches only {matched} of the plan's {len(waypoints)} waypoints")
    by_wp = {v[1]: seq for seq, v in seqs.items() if v[0] == "wp"}
    if first > 0:
        seqs[by_wp[first]] = ("enter", first)
    last = by_wp[w - 1]
    item = next(it for it in items if it.seq == last)
    if w < len(waypoints) and item.command == mavlink.MAV_CMD_NAV_WAYPOINT and not item.param1:
        seqs[last] = ("leave", w - 1) if seqs[last][0] == "wp" else ("enter_leave", w - 1)
    return ItemMap(seqs, first, None)
