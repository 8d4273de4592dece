"""An in-process MAVLink vehicle (or several) on loopback UDP for tests, with fault injection.

It runs ``sitl``'s own vehicles (mission protocol, commands, telemetry, flight on a simulated clock) in a
background thread of the test process; only the link in between is faulty on request.

Usage::

    from tests.mavlink_mock import Faults, MockVehicle

    with MockVehicle(sys_ids=(1, 2, 3), firmware="px4") as mock:      # three vehicles, one UDP port
        url = mock.url                  # "udpout://127.0.0.1:<port>": what a MAVSDK client connects to
        ...                             # upload through MAVSDK (mission_raw) to system id 2
        assert [i.command for i in mock.mission(2)] == [...]            # sitl.mission_store.MissionItem
        assert mock.mission(1) == ()    # the others are untouched

    MockVehicle(faults=Faults(drop_in=0.2, drop_out=0.2, seed=1))           # 20 % loss both ways
    MockVehicle(faults=Faults(latency_s=0.1, jitter_s=0.125))               # slow link: 0.2-0.45 s round trip
    MockVehicle(faults=Faults(duplicate=0.3, duplicate_delay_s=0.3))        # late duplicates
    MockVehicle(faults=Faults(jitter_s=0.05))                               # random delay -> reordering
    MockVehicle(faults=Faults(ack_error=(5, MAV_MISSION_INVALID_SEQUENCE))) # error ACK when item 5 arrives
    MockVehicle(capacity=10)                                                # MAV_MISSION_NO_SPACE above 10
    MockVehicle(faults=Faults(silent_after_item=3))        # stops answering the mission protocol after item 3
    MockVehicle(faults=Faults(silent_after_item=3, silent_all=True))        # ... and stops all telemetry

Constructor: ``MockVehicle(sys_ids=(1,), *, firmware="px4"|"ardupilot", capacity=500, faults=Faults(),
speedup=100.0, home=(lat_deg, lon_deg, alt_amsl_m), client_port=None, faults_for=None)``.
``faults_for`` (a set of system ids) limits ``ack_error`` and ``silent_after_item`` to those vehicles (the
link faults always apply to the whole link). With ``client_port`` the mock also sends to
127.0.0.1:client_port and ``url`` becomes ``udpin://127.0.0.1:client_port`` (what ``gcs upload`` uses by
default); without it the client must speak first (MAVSDK's ``udpout`` does: it sends heartbeats).

Attributes and methods (thread-safe enough for assertions: stored missions are immutable tuples):

- ``port``: the UDP port the vehicles listen on; ``url``: the MAVSDK connection URL; ``sys_ids``.
- ``mission(sys_id=None, mission_type=0)``: the stored items (tuple of ``MissionItem``), as uploaded
  (an ArduPilot-type vehicle stores seq 0 as uploaded but reports home there on download, and keeps the
  hold/loiter time param1 of NAV_WAYPOINT and NAV_LOITER_TIME in whole seconds, truncated, as ArduPilot does).
- ``set_mission(items, sys_id=None)``: preload a mission (``MissionItem`` tuples).
- ``vehicle(sys_id=None)``: the ``sitl.vehicle.Vehicle`` (``.armed``, ``.mode``, ``.flight``...).
- ``received(kind=None, sys_id=None)``: the messages that reached a vehicle after the faults (pymavlink
  objects), e.g. ``len(mock.received("MISSION_COUNT", 2))``.
- ``silenced(sys_id=None)``: True once ``silent_after_item`` has struck.
- ``wait_for(predicate, timeout_s=5.0)``: poll a condition (e.g. a flight state) without sleeping blindly.
``sys_id=None`` means the first vehicle.

The vehicles behave as ``gcs sitl``'s (see ``sitl.mission_store`` for the protocol): an unanswered item
request is repeated as the firmware does (``UPLOAD_TIMING``: PX4 every 250 ms up to 5 s, ArduPilot every
1 s up to 8 s) or after twice the measured round trip, whichever is longer;
a duplicate of the last item is ignored; an older item makes the vehicle continue from there (MAVSDK goes
back after a late duplicate request); an item ahead of the request is answered MAV_MISSION_INVALID_SEQUENCE.
"""

from __future__ import annotations

import heapq
import random
import threading
import time
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.fleet import Fleet
from sitl.link import UdpLink
from sitl.mission_store import FENCE_CAPACITY, UPLOAD_TIMING, MissionItem, MissionStore, addressed_to
from sitl.vehicle import SimClock, Vehicle, VehicleConfig

__all__ = ["Faults", "MockVehicle", "MissionItem"]


@dataclass(frozen=True)
class Faults:
    """What goes wrong. Fractions are per datagram (one MAVLink message each); times in wall seconds."""

    drop_in: float = 0.0  # datagrams from the ground station lost
    drop_out: float = 0.0  # datagrams to the ground station lost
    duplicate: float = 0.0  # datagrams (either way) delivered a second time ...
    duplicate_delay_s: float = 0.0  # ... this much later
    latency_s: float = 0.0  # one-way delay added to every datagram
    jitter_s: float = 0.0  # plus a uniform random 0..jitter_s (so datagrams overtake each other)
    ack_error: tuple[int, int] | None = None  # (seq, MAV_MISSION_RESULT) answered when item seq arrives
    silent_after_item: int | None = None  # after storing this item the mission protocol goes quiet
    silent_all: bool = False  # ... and then the vehicle sends nothing at all
    lose_upload_ack: bool = False  # every MISSION_ACK(ACCEPTED) ending an upload is lost (the mission is stored)
    seed: int = 0  # inbound and outbound faults draw from two generators seeded from it


class _FaultyLink(UdpLink):
    def __init__(self, faults: Faults, targets, is_silent_all):
        super().__init__(("127.0.0.1", 0), targets)
        self.faults = faults
        # one generator per direction: what happens to the test's own messages must not depend on how much
        # telemetry the vehicle happened to send in between
        self._rng_in = random.Random(faults.seed)
        self._rng_out = random.Random(faults.seed + 1_000_003)
        self._inbox: list[tuple[float, int, bytes]] = []
        self._outbox: list[tuple[float, int, bytes]] = []
        self._counter = 0
        self._is_silent_all = is_silent_all

    def _schedule(self, box, data: bytes, now_s: float, drop: float, rng: random.Random) -> None:
        f = self.faults
        if drop and rng.random() < drop:
            return
        delay = f.latency_s + (rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        copies = [delay]
        if f.duplicate and rng.random() < f.duplicate:
            copies.append(delay + f.duplicate_delay_s)
        for d in copies:
            self._counter += 1
            heapq.heappush(box, (now_s + d, self._counter, data))

    @staticmethod
    def _due(box, now_s: float) -> list[bytes]:
        out = []
        while box and box[0][0] <= now_s:
            out.append(heapq.heappop(box)[2])
        return out

    def received_datagrams(self, now_s: float) -> list[bytes]:
        for data in super().received_datagrams(now_s):
            self._schedule(self._inbox, data, now_s, self.faults.drop_in, self._rng_in)
        return self._due(self._inbox, now_s)

    def send_datagram(self, data: bytes, now_s: float) -> None:
        if self._is_silent_all():
            return
        self._schedule(self._outbox, data, now_s, self.faults.drop_out, self._rng_out)
        self.flush(now_s)

    def flush(self, now_s: float) -> None:
        for data in self._due(self._outbox, now_s):
            super().send_datagram(data, now_s)

    def next_flush_s(self) -> float | None:
        times = [box[0][0] for box in (self._inbox, self._outbox) if box]
        return min(times) if times else None


class _FaultyStore(MissionStore):
    def __init__(self, *args, faults: Faults, **kwargs):
        super().__init__(*args, **kwargs)
        self.faults = faults
        self.silenced = False

    def check_item(self, item: MissionItem, upload_count: int) -> int:
        error = self.faults.ack_error
        if error is not None and item.seq == error[0]:
            return error[1]
        return mavlink.MAV_MISSION_ACCEPTED

    def handle(self, msg, now_s: float) -> list:
        if self.silenced:
            return []
        replies = super().handle(msg, now_s)
        if self.faults.lose_upload_ack and msg.get_type() in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            replies = [r for r in replies
                       if not (r.get_type() == "MISSION_ACK" and r.type == mavlink.MAV_MISSION_ACCEPTED)]
        n = self.faults.silent_after_item
        if n is not None and msg.get_type() in ("MISSION_ITEM_INT", "MISSION_ITEM") and msg.seq == n \
                and self._accepted_through(n):
            self.silenced = True
            return []
        return replies

    def _accepted_through(self, seq: int) -> bool:
        up = self._upload
        return (up is not None and up.next_seq > seq) or len(self.items()) > seq

    def poll(self, now_s: float) -> list:
        return [] if self.silenced else super().poll(now_s)


class _RecordingVehicle(Vehicle):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.log_lock = threading.Lock()
        self.inbox: list = []

    def handle(self, msg, wall_s: float) -> list:
        if msg.get_srcSystem() != self.sys_id and addressed_to(msg, self.sys_id, self.config.comp_id):
            with self.log_lock:
                self.inbox.append(msg)
        return super().handle(msg, wall_s)


class MockVehicle:
    """One or several vehicles sharing one loopback UDP port; see the module docstring."""

    def __init__(self, sys_ids=(1,), *, firmware: str = "px4", capacity: int = 500, faults: Faults = Faults(),
                 speedup: float = 100.0, home: tuple[float, float, float] = (47.397742, 8.545594, 488.0),
                 client_port: int | None = None, faults_for=None):
        self.sys_ids = tuple(sys_ids)
        self.faults = faults
        self.client_port = client_port
        clock = SimClock(speedup)
        base = VehicleConfig(firmware=firmware, home_lat_deg=home[0], home_lon_deg=home[1],
                             home_alt_amsl_m=home[2], capacity=capacity)
        self._vehicles: dict[int, _RecordingVehicle] = {}
        for sys_id in self.sys_ids:
            config = replace(base, sys_id=sys_id)
            store_faults = faults if faults_for is None or sys_id in faults_for else Faults()
            retry_s, retries = UPLOAD_TIMING[firmware]
            store = _FaultyStore(sys_id, config.comp_id, capacity=capacity, atomic=firmware != "ardupilot",
                                 home_at_seq0=firmware == "ardupilot", whole_seconds=firmware == "ardupilot",
                                 request_timeout_s=retry_s, max_retries=retries, faults=store_faults,
                                 fence_capacity=FENCE_CAPACITY[firmware])
            self._vehicles[sys_id] = _RecordingVehicle(config, clock, store)
        targets = [("127.0.0.1", client_port)] if client_port else []
        self.link = _FaultyLink(faults, targets, self._silent_all)
        self.fleet = Fleet([(self.link, list(self._vehicles.values()))])
        self._started = False

    def _silent_all(self) -> bool:
        return any(v.store.silenced and v.store.faults.silent_all for v in self._vehicles.values())

    # --- lifecycle ---------------------------------------------------------------------------------
    def start(self) -> "MockVehicle":
        if not self._started:
            self.fleet.start()
            self._started = True
        return self

    def close(self) -> None:
        if self._started:
            self.fleet.stop()
            self._started = False
        else:
            self.link.close()

    def __enter__(self) -> "MockVehicle":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    # --- addressing --------------------------------------------------------------------------------
    @property
    def port(self) -> int:
        return self.link.port

    @property
    def url(self) -> str:
        if self.client_port:
            return f"udpin://127.0.0.1:{self.client_port}"
        return f"udpout://127.0.0.1:{self.port}"

    # --- inspection --------------------------------------------------------------------------------
    def vehicle(self, sys_id: int | None = None) -> Vehicle:
        return self._vehicles[self.sys_ids[0] if sys_id is None else sys_id]

    def mission(self, sys_id: int | None = None,
                mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION) -> tuple[MissionItem, ...]:
        return self.vehicle(sys_id).store.items(mission_type)

    def set_mission(self, items, sys_id: int | None = None) -> None:
        store = self.vehicle(sys_id).store
        store.load(items)

    def received(self, kind: str | None = None, sys_id: int | None = None) -> list:
        vehicle = self.vehicle(sys_id)
        with vehicle.log_lock:
            return [m for m in vehicle.inbox if kind is None or m.get_type() == kind]

    def silenced(self, sys_id: int | None = None) -> bool:
        return self.vehicle(sys_id).store.silenced

    def wait_for(self, predicate, timeout_s: float = 5.0) -> bool:
        """Poll ``predicate()`` until true or timeout; returns its last value (for flight tests)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate():
                return True
            time.sleep(0.01)
        return bool(predicate())
