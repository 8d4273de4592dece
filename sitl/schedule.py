"""The collection schedule a simulated payload executes, read from a mission folder's plan.json.

plan.json's ``collection`` (written by ``gcs plan``; format in its README section) lists the sensors and, per
drone, transmission slots: at a hover waypoint, sensor j transmits for ``duration_s`` from ``offset_s`` after
arrival; on a leg, sensor j transmits while the drone is ``from_m``..``to_m`` metres from the leg's start.
This module only reads that file (json, the standard library) into plain values; the simulator never asks
the planner anything.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

__all__ = ["Slot", "DroneSchedule", "PlanSchedule", "ScheduleError", "load_plan", "parse_plan", "load_sensors_csv"]


@dataclass(frozen=True)
class Slot:
    """One transmission slot. ``kind`` "hover": ``key`` is the waypoint, [lo, hi) seconds after arrival;
    "leg": ``key`` is the leg, [lo, hi) metres from the leg's start.

    For the adaptive hold: ``later_bits`` is what the whole plan (every drone) still schedules for the sensor
    after this slot, ``total_bits`` all it schedules, and ``decide`` marks the places where a drone may wait
    for the sensor: each of its hover slots, the leg slot of this drone nearest to it, and this drone's last
    slot of it (``own_last``: there the drone waits until the sensor is done, as no later slot of its own
    will come; other drones' later slots may already have been flown, the drones' timing drifts apart)."""

    kind: str
    key: int
    lo: float
    hi: float
    sensor: int
    start_s: float
    planned_bits: float
    dist_m: float = 0.0
    later_bits: float = 0.0
    total_bits: float = 0.0
    decide: bool = False
    own_last: bool = False  # this drone's last slot of the sensor: an adaptive drone waits there until done


@dataclass(frozen=True)
class DroneSchedule:
    sys_id: int
    waypoints: tuple[tuple[float, float], ...]  # (lat, lon) of each waypoint, in order
    slots: tuple[Slot, ...]
    #: battery sorties the drone flies (plan.json uavs[].sorties): each one's mission holds a run of the waypoints
    sorties: int = 1

    @property
    def planned_bits(self) -> float:
        return sum(s.planned_bits for s in self.slots)

    def leg_start(self, leg: int, home: tuple[float, float]) -> tuple[float, float]:
        return home if leg == 0 else self.waypoints[leg - 1]

    @cached_property
    def _by_place(self) -> dict:
        out: dict = {}
        for s in self.slots:
            out.setdefault((s.kind, s.key), []).append(s)
        return out

    def slots_of(self, kind: str, key: int) -> list[Slot]:
        return self._by_place.get((kind, key), [])


@dataclass(frozen=True)
class PlanSchedule:
    home: tuple[float, float]
    sensors: tuple[tuple, ...]  # (id, lat, lon, data_bits)
    drones: dict  # sys_id -> DroneSchedule
    pads: dict = None  # sys_id -> (lat, lon): each drone's own launch pad (plan.json uavs[].pad)

    def for_sys_id(self, sys_id: int) -> DroneSchedule | None:
        return self.drones.get(int(sys_id))

    def pad_of(self, sys_id: int) -> tuple[float, float]:
        """Where drone ``sys_id`` takes off and lands: its pad, or the plan's home when plan.json has none."""
        return (self.pads or {}).get(int(sys_id), self.home)


class ScheduleError(ValueError):
    pass


def load_plan(folder) -> PlanSchedule:
    """Read ``folder/plan.json`` (or the file itself); raises ``ScheduleError`` naming the file and field."""
    path = Path(folder)
    path = path / "plan.json" if path.is_dir() else path
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ScheduleError(f"{path}: cannot read plan.json: {exc}") from None
    return parse_plan(doc, str(path))


def parse_plan(doc: dict, path: str = "plan.json") -> PlanSchedule:
    """The schedule of a plan.json document already read."""
    coll = doc.get("collection")
    if not isinstance(coll, dict):
        raise ScheduleError(f"{path}: no 'collection' object (plan it again with a gcs that writes one)")
    try:
        home = (float(doc["home"]["lat"]), float(doc["home"]["lon"]))
        sensors = tuple((s["id"], float(s["lat"]), float(s["lon"]), float(s["data_mbit"]) * 1e6)
                        for s in coll["sensors"])
        raw, pads, sorties = {}, {}, {}
        for uav, coll_uav in zip(doc["uavs"], coll["uavs"]):
            wps = tuple((float(w["lat"]), float(w["lon"])) for w in uav["waypoints"])
            raw[int(coll_uav["sys_id"])] = (wps, coll_uav["schedule"])
            sorties[int(coll_uav["sys_id"])] = max(1, len(uav.get("sorties") or []))
            if isinstance(uav.get("pad"), dict):
                pads[int(coll_uav["sys_id"])] = (float(uav["pad"]["lat"]), float(uav["pad"]["lon"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise ScheduleError(f"{path}: collection: missing or bad field {exc} (a geodetic plan is needed)") from None
    flat = [(sys_id, n, e) for sys_id, (_, entries) in raw.items() for n, e in enumerate(entries)]
    by_sensor: dict[int, list] = {}
    for sys_id, n, e in flat:
        by_sensor.setdefault(int(e["sensor_index"]), []).append((float(e["end_s"]), sys_id, n, e))
    extra = {}
    for j, rows in by_sensor.items():
        rows.sort(key=lambda r: r[:3])
        total = sum(float(r[3]["planned_mbit"]) for r in rows) * 1e6
        nearest = {}
        for r in rows:
            if r[3]["kind"] == "leg":
                best = nearest.get(r[1])
                if best is None or float(r[3].get("distance_m", 0)) < float(best[3].get("distance_m", 0)):
                    nearest[r[1]] = r
        own_last = {r[1]: r for r in rows}  # rows are in time order: the last one per drone wins
        later = total
        for r in rows:
            later -= float(r[3]["planned_mbit"]) * 1e6
            mine = own_last[r[1]] is r
            decide = r[3]["kind"] == "hover" or mine or nearest.get(r[1]) is r
            extra[(r[1], r[2])] = (max(later, 0.0), total, decide, mine)
    drones = {}
    for sys_id, (wps, entries) in raw.items():
        slots = []
        for n, e in enumerate(entries):
            j = int(e["sensor_index"])
            later, total, decide, mine = extra[(sys_id, n)]
            common = dict(sensor=j, start_s=float(e["start_s"]), planned_bits=float(e["planned_mbit"]) * 1e6,
                          dist_m=float(e.get("distance_m", 0.0)), later_bits=later, total_bits=total, decide=decide,
                          own_last=mine)
            if e["kind"] == "hover":
                lo = float(e["offset_s"])
                slots.append(Slot("hover", int(e["waypoint"]), lo, lo + float(e["duration_s"]), **common))
            else:
                slots.append(Slot("leg", int(e["leg"]), float(e["from_m"]), float(e["to_m"]), **common))
        drones[sys_id] = DroneSchedule(sys_id, wps, tuple(slots), sorties[sys_id])
    return PlanSchedule(home, sensors, drones, pads)


def load_sensors_csv(path) -> tuple[tuple, ...]:
    """A plain sensor file for the greedy policy: columns ``id``, ``lat``, ``lon``, ``data_mbit``."""
    rows = []
    try:
        with open(path, newline="") as fh:
            for n, row in enumerate(csv.DictReader(r for r in fh if r.strip() and not r.startswith("#")), 2):
                low = {k.strip().lower(): v for k, v in row.items() if k}
                try:
                    rows.append((low.get("id", str(n - 1)).strip(), float(low["lat"]), float(low["lon"]),
                                 float(low.get("data_mbit") or 2.0) * 1e6))
                except (KeyError, ValueError) as exc:
                    raise ScheduleError(f"{path}:{n}: needs numeric lat, lon (and data_mbit): {exc}") from None
    except OSError as exc:
        raise ScheduleError(f"{path}: {exc}") from None
    if not rows:
        raise ScheduleError(f"{path}: no sensors")
    return tuple(rows)
