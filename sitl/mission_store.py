"""Vehicle side of the MAVLink mission protocol, as a transport-agnostic state machine.

``MissionStore.handle(msg, now_s)`` takes one decoded pymavlink message and returns the replies to send;
``MissionStore.poll(now_s)`` returns the re-requests due after a timeout. Nothing here touches a socket or a
clock: ``now_s`` is any monotonic wall time, so the same code runs in ``gcs sitl``, in the test mock and in
unit tests that feed messages by hand.

Protocol (https://mavlink.io/en/services/mission.html), vehicle side:

- Upload: MISSION_COUNT(n) -> MISSION_REQUEST_INT(0) ... each MISSION_ITEM_INT(seq) accepted in order ->
  MISSION_REQUEST_INT(seq + 1) ... -> MISSION_ACK(ACCEPTED) after the last item. ``n`` above the capacity
  (``capacity`` for the mission, ``fence_capacity`` for the fence: ``FENCE_CAPACITY``) -> MISSION_ACK(NO_SPACE); ``n`` = 0 clears and acknowledges. A duplicate of the item just stored is
  ignored; an older item means the ground station went back (MAVSDK does after a late duplicate request),
  so the transfer continues from that item; an item beyond the one requested ->
  MISSION_ACK(INVALID_SEQUENCE), which ends the transfer. A request that stays unanswered is repeated at most
  ``max_retries`` times, then the transfer is abandoned (the old mission stays in the atomic mode). The
  repeat interval is ``request_timeout_s`` (250 ms, the spec's value) or twice the smoothed round trip measured
  on earlier items if that is longer: on a slow link a fixed 250 ms re-request duplicates every request, and
  MAVSDK, when a duplicate request overtakes a newer one, goes back and then rejects the final ACK
  (PROTOCOL_ERROR).
  The last item arriving again after the upload was acknowledged means the ACK was lost: it is
  acknowledged again (any other late item is ignored).
  A MISSION_COUNT from the ground station of the transfer in progress starts it again from item 0 (as
  ArduPilot does: that is how a ground station retries a failed upload, and how a lost request 0 is
  recovered); one from another ground station while a transfer is in progress gets MAV_MISSION_DENIED.
- Download: MISSION_REQUEST_LIST -> MISSION_COUNT(n); MISSION_REQUEST_INT(seq) -> MISSION_ITEM_INT(seq)
  (MISSION_REQUEST -> float MISSION_ITEM for old ground stations); a seq out of range ->
  MISSION_ACK(INVALID_SEQUENCE). The ground station's final MISSION_ACK needs no answer.
- MISSION_CLEAR_ALL -> clear that mission type, MISSION_ACK(ACCEPTED).
- Every message carrying target_system/target_component is ignored unless it is addressed to this vehicle
  (or broadcast, 0): several vehicles may share one link.

Firmware differences kept on purpose:

- ``atomic=True`` (PX4): the stored mission changes only when an upload completes.
  ``atomic=False`` (ArduPilot): each accepted item overwrites the stored one at once and a completed upload
  truncates to the new count, so an interrupted upload leaves a mix of new and old items, as ArduPilot does.
- ``whole_seconds=True`` (ArduPilot): NAV_WAYPOINT's hold time and NAV_LOITER_TIME's time (param1) are
  stored as whole seconds (truncated), as ArduPilot's uint16 field does; a download shows the difference.
- ``home_at_seq0=True`` (ArduPilot): seq 0 of the mission is home; on download it is reported as the vehicle's
  home (MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, absolute altitude) whatever was uploaded there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = [
    "MissionItem",
    "MissionStore",
    "addressed_to",
    "MISSION_TYPES",
    "UPLOAD_TIMING",
    "FENCE_CAPACITY",
]

#: (re-request interval s, re-requests before giving up) of the vehicle side of an upload, as the firmware does:
#: ArduPilot's MissionItemProtocol re-requests every 1 s and cancels after 8 s without an item; PX4's
#: MavlinkMissionManager re-requests every 250 ms (_retry_timeout) and gives up after 5 s (_action_timeout).
UPLOAD_TIMING = {"ardupilot": (1.0, 8), "px4": (0.25, 20)}

#: Fence items a vehicle stores (None: not limited here). PX4's dataman keeps DM_KEY_FENCE_POINTS_MAX =
#: GEOFENCE_MAX_VERTICES = 64 fence items (every polygon vertex is one) on flight hardware and in SITL; ArduPilot's
#: fence storage depends on the board (its per-polygon 8-bit vertex count is the ground station's business).
FENCE_CAPACITY = {"px4": 64, "ardupilot": None}

MISSION_TYPES = (
    mavlink.MAV_MISSION_TYPE_MISSION,
    mavlink.MAV_MISSION_TYPE_FENCE,
    mavlink.MAV_MISSION_TYPE_RALLY,
)


_TIMED_COMMANDS = (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TIME)


def addressed_to(msg, sys_id: int, comp_id: int) -> bool:
    """True if ``msg`` has no target, or targets this system (or all, 0) and this component (or all, 0)."""
    target_system = getattr(msg, "target_system", 0)
    if target_system not in (0, sys_id):
        return False
    target_component = getattr(msg, "target_component", 0)
    return target_component in (0, comp_id)


@dataclass(frozen=True)
class MissionItem:
    """One stored item, exactly the fields of MISSION_ITEM_INT (x/y: latitude/longitude in degrees x 1e7).

    Deliberately not ``gcs.mission.items.MissionItem``: the simulated vehicle is the other end of the protocol, and
    sharing the ground station's item type (its float32 rounding and validation) would let one bug pass both
    sides of the upload tests unseen."""

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION

    @classmethod
    def from_msg(cls, msg) -> "MissionItem":
        """From MISSION_ITEM_INT, or from the float MISSION_ITEM (degrees converted to 1e-7 degree)."""
        if msg.get_type() == "MISSION_ITEM":
            x, y = round(msg.x * 1e7), round(msg.y * 1e7)
        else:
            x, y = msg.x, msg.y
        return cls(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.param1, msg.param2,
                   msg.param3, msg.param4, x, y, msg.z, getattr(msg, "mission_type", 0))

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7

    def to_msg(self, target_system: int, target_component: int):
        return mavlink.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z,
            self.mission_type)

    def to_float_msg(self, target_system: int, target_component: int):
        return mavlink.MAVLink_mission_item_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, self.x * 1e-7,
            self.y * 1e-7, self.z, self.mission_type)


@dataclass
class _Upload:
    partner: tuple[int, int]
    mission_type: int
    count: int
    next_seq: int = 0
    items: list[MissionItem] = field(default_factory=list)
    sent_s: float = 0.0
    first_sent_s: float = 0.0
    retries: int = 0


class MissionStore:
    """Missions of one vehicle (mission, fence, rally) and the transfer in progress.

    ``home`` returns ``(lat_e7, lon_e7, alt_amsl_m)`` for the ArduPilot seq-0 home item.
    ``on_change(mission_type)`` is called whenever a stored list changes.
    """

    def __init__(self, sys_id: int, comp_id: int = mavlink.MAV_COMP_ID_AUTOPILOT1, *, capacity: int = 500,
                 atomic: bool = True, home_at_seq0: bool = False, whole_seconds: bool = False,
                 home: Callable[[], tuple[int, int, float]] = lambda: (0, 0, 0.0),
                 request_timeout_s: float = 0.25, max_retries: int = 5, fence_capacity: int | None = None,
                 on_change: Callable[[int], None] | None = None, log: Callable[[str], None] | None = None):
        self.sys_id = sys_id
        self.comp_id = comp_id
        self.capacity = capacity
        self.fence_capacity = fence_capacity
        self.atomic = atomic
        self.home_at_seq0 = home_at_seq0
        self.whole_seconds = whole_seconds
        self.home = home
        self.request_timeout_s = request_timeout_s
        self.max_retries = max_retries
        self.on_change = on_change or (lambda mission_type: None)
        self.log = log or (lambda text: None)
        self._lists: dict[int, tuple[MissionItem, ...]] = {t: () for t in MISSION_TYPES}
        self._upload: _Upload | None = None
        self._completed: tuple | None = None  # (partner, mission_type, count) of the last upload acknowledged
        self._rtt_s: float | None = None  # smoothed request -> item round trip (like TCP's SRTT)

    # --- queries -------------------------------------------------------------------------------------
    def items(self, mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION) -> tuple[MissionItem, ...]:
        """The stored items as uploaded (for ArduPilot seq 0 is whatever was uploaded there)."""
        return self._lists[mission_type]

    def load(self, items, mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION) -> None:
        """Replace a stored list directly (a vehicle that boots with a mission; tests)."""
        self._set(mission_type, tuple(items))

    @property
    def uploading(self) -> bool:
        return self._upload is not None

    def download_item(self, seq: int, mission_type: int) -> MissionItem:
        """The item as a download reports it (ArduPilot: seq 0 is the vehicle's home)."""
        item = self._lists[mission_type][seq]
        if self.home_at_seq0 and mission_type == mavlink.MAV_MISSION_TYPE_MISSION and seq == 0:
            lat_e7, lon_e7, alt_m = self.home()
            item = MissionItem(0, mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1,
                               0.0, 0.0, 0.0, 0.0, lat_e7, lon_e7, alt_m, mission_type)
        return item

    # --- hooks a test double may override ----------------------------------------------------------
    def check_item(self, item: MissionItem, upload_count: int) -> int:
        """MAV_MISSION_RESULT for an in-sequence item: ACCEPTED to store it, anything else ends the upload."""
        return mavlink.MAV_MISSION_ACCEPTED

    # --- protocol ------------------------------------------------------------------------------------
    def handle(self, msg, now_s: float) -> list:
        """Replies to one incoming message (empty if it is not for this vehicle or not a mission message)."""
        kind = msg.get_type()
        handler = self._HANDLERS.get(kind)
        if handler is None or not addressed_to(msg, self.sys_id, self.comp_id):
            return []
        return handler(self, msg, now_s)

    @property
    def retry_interval_s(self) -> float:
        """How long an item request waits before it is repeated."""
        if self._rtt_s is None:
            return self.request_timeout_s
        return max(self.request_timeout_s, 2.0 * self._rtt_s)

    def poll(self, now_s: float) -> list:
        """Re-send the pending request after a timeout; abandon the upload after ``max_retries``."""
        up = self._upload
        if up is None or now_s - up.sent_s < self.retry_interval_s:
            return []
        if up.retries >= self.max_retries:
            self.log(f"upload abandoned at item {up.next_seq}/{up.count}: no answer")
            self._upload = None
            return []
        up.retries += 1
        up.sent_s = now_s
        return [self._request(up)]

    def next_poll_s(self) -> float | None:
        """Wall time at which ``poll`` has something to do, or None."""
        return None if self._upload is None else self._upload.sent_s + self.retry_interval_s

    def _ack(self, partner, result: int, mission_type: int):
        return mavlink.MAVLink_mission_ack_message(partner[0], partner[1], result, mission_type)

    def _request(self, up: _Upload):
        return mavlink.MAVLink_mission_request_int_message(up.partner[0], up.partner[1], up.next_seq,
                                                           up.mission_type)

    def _set(self, mission_type: int, items: tuple[MissionItem, ...]) -> None:
        self._lists[mission_type] = items
        self.on_change(mission_type)

    def _on_count(self, msg, now_s):
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in self._lists:
            return [self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)]
        up = self._upload
        if up is not None and up.partner != partner:
            return [self._ack(partner, mavlink.MAV_MISSION_DENIED, mission_type)]  # someone else is uploading
        # The same ground station may start again at any time (ArduPilot frees the upload and restarts): after
        # a failed attempt that is how it retries, and a repeated count before item 0 is the same thing.
        self.log(f"MISSION_COUNT {msg.count} (type {mission_type}) from {partner[0]}/{partner[1]}")
        room = self.fence_capacity if mission_type == mavlink.MAV_MISSION_TYPE_FENCE else self.capacity
        if room is not None and msg.count > room:
            self._upload = None
            self.log(f"rejected: {msg.count} items > capacity {room}")
            return [self._ack(partner, mavlink.MAV_MISSION_NO_SPACE, mission_type)]
        if msg.count == 0:
            self._upload = None
            self._set(mission_type, ())
            return [self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mission_type)]
        self._completed = None
        self._upload = _Upload(partner, mission_type, msg.count, sent_s=now_s, first_sent_s=now_s)
        return [self._request(self._upload)]

    def _on_item(self, msg, now_s):
        up = self._upload
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if up is None or up.partner != partner or up.mission_type != mission_type:
            if self._completed == (partner, mission_type, msg.seq + 1):
                # the last item again: our MISSION_ACK was lost, so say it again (ArduPilot and PX4 do)
                return [self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mission_type)]
            return []  # no transfer with this partner: a late duplicate, ignore
        if msg.seq == up.next_seq - 1:
            return []  # duplicate of the item just stored; the pending request stays on its retry timer
        if msg.seq < up.next_seq:
            # The ground station went back (MAVSDK does when a late duplicate request reaches it, and then
            # ignores requests ahead of it): go back with it, or both sides wait for each other until timeout.
            self.log(f"item {msg.seq} again (expected {up.next_seq}): continuing from there")
            del up.items[msg.seq:]
            up.next_seq = msg.seq
        if msg.seq > up.next_seq:
            self.log(f"item {msg.seq} out of sequence (expected {up.next_seq}): INVALID_SEQUENCE")
            self._upload = None
            return [self._ack(partner, mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)]
        item = MissionItem.from_msg(msg)
        if self.whole_seconds and item.command in _TIMED_COMMANDS:
            # ArduPilot keeps a waypoint's hold time and LOITER_TIME's time in a uint16 of seconds
            seconds = int(item.param1) if math.isfinite(item.param1) else 0
            item = replace(item, param1=float(min(max(seconds, 0), 65535)))
        self.log(f"item {item.seq}/{up.count}: command {item.command} frame {item.frame} "
                 f"p1-4 {item.param1:g} {item.param2:g} {item.param3:g} {item.param4:g} "
                 f"lat {item.lat_deg:.7f} lon {item.lon_deg:.7f} z {item.z:g}")
        result = self.check_item(item, up.count)
        if result != mavlink.MAV_MISSION_ACCEPTED:
            self.log(f"item {msg.seq} rejected with MAV_MISSION_RESULT {result}")
            self._upload = None
            return [self._ack(partner, result, mission_type)]
        # measured from the last send of this request: a lost exchange must not inflate the estimate (the
        # interval would grow with every loss and the ground station time out first); on a link slower than
        # the interval the answer to an earlier send arrives later still, so the estimate still grows to it
        sample = now_s - up.sent_s
        self._rtt_s = sample if self._rtt_s is None else 0.875 * self._rtt_s + 0.125 * sample
        up.items.append(item)
        if not self.atomic:
            old = self._lists[mission_type]
            self._set(mission_type, old[:item.seq] + (item,) + old[item.seq + 1:])
        up.next_seq += 1
        if up.next_seq == up.count:
            self._upload = None
            self._completed = (partner, mission_type, up.count)
            self._set(mission_type, tuple(up.items))
            self.log(f"mission type {mission_type} stored: {up.count} items")
            return [self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mission_type)]
        up.sent_s = up.first_sent_s = now_s
        up.retries = 0
        return [self._request(up)]

    def _on_request_list(self, msg, now_s):
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in self._lists:
            return [self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)]
        count = len(self._lists[mission_type])
        self.log(f"MISSION_REQUEST_LIST (type {mission_type}) from {partner[0]}/{partner[1]}: {count} items")
        return [mavlink.MAVLink_mission_count_message(partner[0], partner[1], count, mission_type)]

    def _on_request(self, msg, now_s):
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in self._lists:
            return [self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)]
        if not 0 <= msg.seq < len(self._lists[mission_type]):
            return [self._ack(partner, mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)]
        item = self.download_item(msg.seq, mission_type)
        if msg.get_type() == "MISSION_REQUEST":
            return [item.to_float_msg(*partner)]
        return [item.to_msg(*partner)]

    def _on_clear(self, msg, now_s):
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type == mavlink.MAV_MISSION_TYPE_ALL:
            types = MISSION_TYPES
        elif mission_type in self._lists:
            types = (mission_type,)
        else:
            return [self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)]
        self.log(f"MISSION_CLEAR_ALL (type {mission_type}) from {partner[0]}/{partner[1]}")
        if self._upload is not None and self._upload.mission_type in types:
            self._upload = None
        for t in types:
            self._set(t, ())
        return [self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mission_type)]

    def _on_ack(self, msg, now_s):
        return []  # the ground station's ACK ending a download needs no answer

    _HANDLERS = {
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item,
        "MISSION_ITEM": _on_item,
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request,
        "MISSION_REQUEST": _on_request,
        "MISSION_CLEAR_ALL": _on_clear,
        "MISSION_ACK": _on_ack,
    }

