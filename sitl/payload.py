"""A simulated drone's payload receiver: which sensor it listens to, when, and what arrives.

``Payload.fly(flight, dt_s, items)`` advances the flight in sub-steps of ``step_s`` (0.1 s simulated) and
integrates the radio (``sitl.radio``) over each: the drone's position is interpolated within a sub-step and
the sub-step is cut at flight events (arrival, next item) and at slot boundaries, so TDMA slots are kept to
the millisecond. One sensor per drone at a time (one active slot); one drone per sensor at a time
(``SensorField.claim``). A sensor transmits only while it has data left.

Policies:
- ``schedule`` (``gcs sitl --plan DIR``): the drone's slots from plan.json. Mission items are matched to the
  plan's waypoints by position (``sitl.item_map``; a battery sortie holds a run of them); a "current" event for
  the item of waypoint w starts leg w, its "reached" event starts hover w; RTL / LAND starts the return leg.
  Leg slots are by distance from the leg's start, hover slots by time since arrival.
- ``greedy`` (no schedule): in each sub-step, the sensor with data left, in range, not held by another drone,
  with the best instantaneous rate (its fading gain at the start of the sub-step).
- ``adaptive`` (``--adaptive``): the schedule, plus holds, as a companion computer pausing the mission with
  MAV_CMD_DO_PAUSE_CONTINUE would (``Flight.hold``, then ``start_mission`` of the item to resume), at the
  decision points of ``sitl.schedule.Slot``: until the sensor lacks no more than its later slots will bring
  at the rate seen so far (nothing, at this drone's last slot of it), or ``cap_s``. The hold time is reported.

A later battery sortie (its mission starts past the route's first waypoint) continues the drone's flight:
``got_bits``, ``S<i>``, ``RX_MBIT`` add up over all its sorties, ``D<i>`` is on its first sortie's clock.
Reports (``sitl.payload_reports``; ``gcs fly`` reads them): NAMED_VALUE_FLOAT ``RX_MBIT``, ``RX_PLAN``,
``RX_XTRA_S``, ``S<i>`` (Mbit from sensor i, its index in plan.json's ``collection.sensors``), ``D<i>`` (the
mission time its last bit arrived); STATUSTEXT ``rx <id> complete t=<s> s`` and ``hold <s> s for <n> sensor(s)
at <where>``.
"""

from __future__ import annotations

import logging
import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pyproj import Geod

from sitl.item_map import map_items
from sitl.payload_reports import Reports
from sitl.radio import SensorField, coherence_time_s
from sitl.schedule import DroneSchedule, Slot

__all__ = ["Payload", "DEFAULT_CAP_S", "POLICIES"]

log = logging.getLogger(__name__)
_GEOD = Geod(ellps="WGS84")

POLICIES = ("schedule", "greedy", "adaptive")
#: Default longest adaptive hold at one place (simulated seconds); see README for why it suffices.
DEFAULT_CAP_S = 300.0


class Payload:
    def __init__(self, field: SensorField, drone: int, schedule: DroneSchedule | None = None,
                 home: tuple[float, float] | None = None, policy: str = "schedule", cap_s: float = DEFAULT_CAP_S,
                 coherence_s: float | None = None, step_s: float = 0.1):
        if policy not in POLICIES:
            raise ValueError(f"policy must be one of {POLICIES}, not {policy!r}")
        self.field, self.drone, self.schedule, self.home = field, int(drone), schedule, home
        self.base_policy = policy if schedule is not None else "greedy"
        self.policy = self.base_policy  # "greedy" while the stored mission does not match the schedule
        self.cap_s, self.coherence_s, self.step_s = float(cap_s), coherence_s, float(step_s)
        self._seq_map: dict[int, tuple] = {}
        self._items_ref = None
        self._mismatch: str | None = None
        self._first_wp = 0
        self._reset()
        self.reports = Reports()

    def _reset(self) -> None:
        """A new flight from the ground (a mission, or a drone's first battery sortie): nothing received yet."""
        self.fading = self.field.fading(self.drone)
        self.got_bits = [0.0] * len(self.field)  # from each sensor, by this drone, over all its sorties
        self.executed: list[tuple] = []  # (sensor, kind, key, t0, t1): what was actually received, merged
        self.extra_s = 0.0
        self.mission_start_s: float | None = None  # the flight's (its first sortie's) start
        self._reset_mission()

    def _reset_mission(self) -> None:
        """A mission (one sortie) from the ground: where in the schedule the drone is."""
        self._phase: tuple = ("idle", -1)
        self._arrive_s = 0.0
        self._hold: dict | None = None  # {"targets": {sensor: bits}, "t0": s, "where": text}
        self._held: set = set()  # decision points passed (each is used once)
        self._pending: tuple | None = None  # (targets, where) of decision points passed in this step
        self._item_seq = 0  # the mission item last made current
        self._resume_seq = 0
        self._last_sensor: int | None = None

    # --- mission items -> plan waypoints -------------------------------------------------------------
    def _map_items(self, items) -> None:
        if items is self._items_ref:
            return
        self._items_ref, self._seq_map, self._first_wp = items, {}, 0
        if self.schedule is None:
            return
        self.policy = self.base_policy
        m = map_items(items, self.schedule.waypoints, self.schedule.sorties)  # (also while an upload is in progress)
        self._mismatch, self._first_wp = m.mismatch, m.first
        if m.mismatch:
            self.policy = "greedy"
        else:
            self._seq_map = m.seqs

    def _on_event(self, event) -> None:
        kind = event.kind
        target = self._seq_map.get(event.seq)
        place = target[0] if target else None
        if kind == "mission_start":
            # a later battery sortie of the plan (it starts past the route's first waypoint) goes on with the
            # drone's flight: what it brings home adds to what the earlier sorties did, the sensors keep theirs
            later = self.schedule is not None and not self._mismatch and self._first_wp > 0 \
                and self.mission_start_s is not None
            self.field.begin(self.drone, later_sortie=later)
            self._reset_mission() if later else self._reset()
            if self.schedule is not None and self._mismatch and self.base_policy != "greedy":
                log.warning("drone %d: %s; its payload listens greedily", self.drone, self._mismatch)
                self._text("payload: mission is not the plan's; greedy")
            if not later:
                self.mission_start_s = event.time_s
        elif kind == "current":
            self._item_seq = event.seq
            greedy = self.policy == "greedy" and self.mission_start_s is not None  # listens the whole mission
            self._phase = (("fly", event.seq) if greedy else ("leg", target[1]) if place in ("wp", "leave", "home")
                           else ("idle", -1))
        elif kind == "reached" and self._phase[0] == "leg" and self.policy == "adaptive" and place in ("wp", "leave"):
            self._pass_leg(self._phase[1], math.inf)  # the leg's end: its decision points are all behind
        if kind == "reached" and place in ("wp", "enter"):
            self._phase, self._arrive_s = ("hover", target[1]), event.time_s
        elif kind == "reached" and place in ("leave", "enter_leave") and self.policy != "greedy":
            self._phase = ("idle", -1)  # the next sortie hovers here; this one turns home
        elif kind in ("landed", "mission_home"):
            self._phase = ("idle", -1)
            self._report_all()
            if kind == "landed":
                self.field.end(self.drone)

    # --- time ----------------------------------------------------------------------------------------
    def fly(self, flight, dt_s: float, items=()) -> list:
        """Advance ``flight`` by ``dt_s`` simulated seconds with the radio; returns the flight's events."""
        self._map_items(items)
        events, left = [], dt_s
        while left > 1e-12:
            step = min(left, self.step_s)
            t0, p0 = flight.time_s, (flight.lat_deg, flight.lon_deg, flight.alt_m)
            if self._hold is not None:
                if self._hold_over(t0):
                    flight.start_mission(self._resume_seq)  # DO_PAUSE_CONTINUE(1): on with the mission
                else:  # paused (DO_PAUSE_CONTINUE(0)): the vehicle brakes and stands where it is
                    step = min(step, self._hold["t0"] + self.cap_s - t0)
                    new = flight.advance(step)
                    p1 = (flight.lat_deg, flight.lon_deg, flight.alt_m)
                    self.extra_s += step
                    self._listen_hold(t0, step, _lerp(p0, p1, 0.0, 1.0, 0.5))
                    for e in new:
                        self._on_event(e)
                    events += new
                    left -= step
                    continue
            if self.policy == "adaptive" and self._phase[0] == "hover" and flight.state == "hover" \
                    and 1e-9 < flight.hover_left_s <= step:
                step = flight.hover_left_s  # end exactly where the hover ends: a hold may follow
            elif self.policy == "adaptive" and self._phase[0] == "leg":
                step = min(step, self._time_to_decision(flight))  # end where a leg's decision point is
            new = flight.advance(step)
            p1 = (flight.lat_deg, flight.lon_deg, flight.alt_m)
            # Where the drone was at each event: a "reached" is at its item's position, anything else where
            # the drone already was; in between it moved in a straight line (or not at all).
            anchors = [(t0, p0)]
            for e in new:
                anchors.append((e.time_s, self._event_pos(e, anchors[-1][1], items, p1[2])))
            anchors.append((t0 + step, p1))
            for (ta, pa), (tb, pb), event in zip(anchors, anchors[1:], new + [None]):
                if tb > ta + 1e-12:
                    self._receive(ta, tb, pa, pb, flight)
                if event is not None:
                    self._on_event(event)
            events += new
            left -= step
            if self.policy == "adaptive":
                self._maybe_hold(flight)
        return events

    def _event_pos(self, event, before, items, alt):
        if event.kind == "reached" and 0 <= event.seq < len(items):
            it = items[event.seq]
            if it.command in (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_NAV_LAND) and self.home:
                return (self.home[0], self.home[1], before[2])
            if it.x or it.y:
                return (it.lat_deg, it.lon_deg, alt)
        return before

    def _receive(self, ta, tb, pa, pb, flight) -> None:
        if self._phase[0] == "idle":
            return self._idle()
        if self.policy == "greedy":
            return self._greedy(ta, tb, pa, pb, flight)
        kind, key = self._phase
        if kind == "hover":
            sa, sb = ta - self._arrive_s, tb - self._arrive_s
        else:
            start = self.schedule.leg_start(key, self.home)
            sa, sb = (_GEOD.inv(start[1], start[0], p[1], p[0])[2] for p in (pa, pb))
        slots = self.schedule.slots_of(kind, key)
        busy = False
        for slot in slots:
            lo, hi = max(sa, slot.lo), min(sb, slot.hi)
            if hi <= lo or sb <= sa:
                continue
            f0, f1 = (lo - sa) / (sb - sa), (hi - sa) / (sb - sa)
            t0, t1 = ta + f0 * (tb - ta), ta + f1 * (tb - ta)
            mid = _lerp(pa, pb, ta, tb - ta, (t0 + t1) / 2)
            self._transmit(slot.sensor, kind, key, t0, t1, mid, flight)
            busy = True
        if not busy:
            self._idle()
        if kind == "leg" and self.policy == "adaptive":
            self._pass_leg(key, sb + self._brake_m(flight))

    def _greedy(self, ta, tb, pa, pb, flight) -> None:
        mid = _lerp(pa, pb, ta, tb - ta, (ta + tb) / 2)
        best, best_rate = None, 0.0
        tc = self._tc(flight)
        for j, d in self.field.in_range(mid):
            if self.field.sensors[j].left_bits <= 0 or not self.field.free(j, self.drone, ta, tb):
                continue
            rate = self.field.snr(j, d) * self.fading.gain(j, ta, tc)
            if rate > best_rate:
                best, best_rate = j, rate
        if best is None:
            return self._idle()
        self._transmit(best, self._phase[0], self._phase[1], ta, tb, mid, flight)

    def _tc(self, flight) -> float:
        if self.coherence_s is not None:
            return self.coherence_s
        vn, ve, vd = flight.velocity_mps()
        return coherence_time_s(math.sqrt(vn * vn + ve * ve + vd * vd), self.field.budget.carrier_hz)

    def _transmit(self, j, kind, key, t0, t1, p, flight) -> None:
        f, s = self.field, self.field.sensors[j]
        if self._last_sensor is not None and self._last_sensor != j:
            self._report(self._last_sensor)
        self._last_sensor = j
        if s.left_bits <= 0:
            return
        d = f.distance(j, p)
        if not f.budget.in_range(d) or not f.claim(j, self.drone, t0, t1, scheduled=kind != "hold"):
            return
        bits = self.fading.bits(j, f.snr(j, d), t0, t1 - t0, self._tc(flight))
        before = s.left_bits
        got = f.take(j, bits, self.drone, t1)
        if s.complete_s is not None and s.completed_by == self.drone and before > 0 and s.left_bits == 0:
            s.complete_s = t0 + (t1 - t0) * (before / bits if bits > 0 else 1.0)
            self._completed(j, s.complete_s)
        self.got_bits[j] += got
        last = self.executed[-1] if self.executed else None
        if last and last[0] == j and last[1] == kind and last[2] == key and abs(last[4] - t0) < 1e-6:
            self.executed[-1] = (j, kind, key, last[3], t1)
        else:
            self.executed.append((j, kind, key, t0, t1))

    def _idle(self) -> None:
        if self._last_sensor is not None:
            self._report(self._last_sensor)
            self._last_sensor = None

    # --- adaptive hold -------------------------------------------------------------------------------
    def _maybe_hold(self, flight) -> None:
        """After a step: hold if a decision point (see ``sitl.schedule.Slot``) passed in it left a sensor
        behind. Leg points are noted as the drone passes them (``_pass_leg``); a hover's at its end."""
        kind, key = self._phase
        hovering = kind == "hover" and not self._hover_over(flight, key)
        if kind == "hover" and not hovering and ("hover", key) not in self._held:
            self._held.add(("hover", key))
            self._note([s for s in self.schedule.slots_of("hover", key) if s.decide], f"waypoint {key}")
        if self._pending and not hovering:  # a hover runs to its end first
            targets, where = self._pending
            self._pending = None
            self._hold = {"targets": targets, "t0": flight.time_s, "where": where}
            # resume with the item after the hover, or with the leg's own item (it re-flies to the point)
            self._resume_seq = self._item_seq + (1 if kind == "hover" else 0)
            flight.hold()

    def _brake_m(self, flight) -> float:
        """Distance the vehicle needs to stop from its speed: a hold commanded this far before a decision
        point stands the drone at the point (the firmware's acceleration, as a companion computer knows it)."""
        vn, ve, _ = flight.velocity_mps()
        accel = getattr(getattr(flight, "kin", None), "accel_mps2", 0.0) or math.inf
        return (vn * vn + ve * ve) / (2 * accel)

    def _time_to_decision(self, flight) -> float:
        key = self._phase[1]
        start = self.schedule.leg_start(key, self.home)
        u = _GEOD.inv(start[1], start[0], flight.lon_deg, flight.lat_deg)[2] + self._brake_m(flight)
        ahead = [s.hi - u for s in self.schedule.slots_of("leg", key)
                 if s.decide and s.hi > u + 1e-3 and ("leg", key, s.hi) not in self._held]
        if not ahead:
            return math.inf
        vn, ve, _ = flight.velocity_mps()
        return max(min(ahead) / max(math.hypot(vn, ve), 0.5), 1e-3)

    def _hover_over(self, flight, key: int) -> bool:
        """The hover at waypoint ``key`` has ended: no hold time left and past its last slot."""
        last = max((s.hi for s in self.schedule.slots_of("hover", key)), default=0.0)
        return flight.hover_left_s <= 1e-6 and flight.time_s - self._arrive_s >= last - 0.05

    def _pass_leg(self, key: int, u: float) -> None:
        passed = [s for s in self.schedule.slots_of("leg", key)
                  if s.decide and s.hi <= u + 1e-6 and ("leg", key, s.hi) not in self._held]
        self._held.update(("leg", key, s.hi) for s in passed)
        self._note(passed, f"leg {key} at {u:.0f} m")

    def _note(self, slots, where: str) -> None:
        targets = self._pending[0] if self._pending else {}
        for slot in slots:
            target = self._target_bits(slot)
            if self.field.sensors[slot.sensor].left_bits > target + 1e-6:
                targets[slot.sensor] = min(target, targets.get(slot.sensor, math.inf))
        if targets:
            self._pending = (targets, self._pending[1] if self._pending else where)

    def _target_bits(self, slot: Slot) -> float:
        """Bits the sensor may still lack here: what the later slots will bring at the rate seen so far
        (never counted above plan)."""
        s = self.field.sensors[slot.sensor]
        if slot.own_last:
            return 0.0
        through = slot.total_bits - slot.later_bits
        ratio = min(1.0, (s.data_bits - s.left_bits) / through) if through > 0 else 0.0
        return slot.later_bits * ratio

    def _hold_waiting(self) -> list[int]:
        return [j for j, target in self._hold["targets"].items() if self.field.sensors[j].left_bits > target + 1e-6]

    def _hold_over(self, t: float) -> bool:
        """End the hold (True) when its sensors have caught up or the cap is reached."""
        h = self._hold
        if self._hold_waiting() and t - h["t0"] < self.cap_s - 1e-9:
            return False
        self._hold = None
        self._idle()
        self._text(f"hold {t - h['t0']:.1f} s for {len(h['targets'])} sensor(s) at {h['where']}")
        return True

    def _listen_hold(self, t0, step, p) -> None:
        tc = self._tc(_STILL)
        free = []
        for j in self._hold_waiting():
            if self.field.free(j, self.drone, t0, t0 + step) and not self.field.wanted_by_other(j, self.drone, t0):
                free.append(j)
            else:  # another drone is receiving it or is scheduled to: it is served, no need to wait here
                del self._hold["targets"][j]
        if not free:
            return self._idle()
        best = max(free, key=lambda j: self.field.snr(j, self.field.distance(j, p)) * self.fading.gain(j, t0, tc))
        self._transmit(best, "hold", -1, t0, t0 + step, p, _STILL)

    # --- reports -------------------------------------------------------------------------------------
    def _mission_time(self, t: float) -> float:
        return t - (self.mission_start_s or 0.0)

    def _completed(self, j: int, t: float) -> None:
        s = self.field.sensors[j]
        self._value(f"D{j}", self._mission_time(t))
        self._text(f"rx {s.ident} complete t={self._mission_time(t):.1f} s")

    def _report(self, j: int) -> None:
        self._value(f"S{j}", self.got_bits[j] / 1e6)

    def _report_all(self) -> None:
        for j, bits in enumerate(self.got_bits):
            if bits > 0:
                self._report(j)

    def _value(self, name: str, value: float) -> None:
        self.reports.value(name, value)

    def _text(self, text: str) -> None:
        log.info("drone %d: %s", self.drone, text)
        self.reports.text(text)

    def messages(self, sim_s: float, wall_s: float) -> list:
        """MAVLink messages due now (NAMED_VALUE_FLOAT and STATUSTEXT, see the module docstring)."""
        planned = self.schedule.planned_bits if self.schedule is not None else 0.0
        return self.reports.due(sim_s, wall_s, self.got_bits, planned, self.extra_s)


class _Still:  # the flight as the radio sees it during a hold: not moving (for the coherence time)
    velocity_mps = staticmethod(lambda: (0.0, 0.0, 0.0))


_STILL = _Still()


def _lerp(p0, p1, t0: float, dt: float, t: float):
    if dt <= 0:
        return p1
    f = min(max((t - t0) / dt, 0.0), 1.0)
    return tuple(a + (b - a) * f for a, b in zip(p0, p1))
