"""What data a flight actually collected: per drone and per sensor, from the payload's MAVLink reports.

A vehicle with a payload radio (``gcs sitl --plan DIR``; any payload that speaks the same messages) reports,
on its own clock (see ``sitl.payload``):

- NAMED_VALUE_FLOAT ``S<i>``: Mbit this drone has received from sensor i (index into plan.json's
  ``collection.sensors``), monotone within a flight, so the largest value heard is the latest. A flight is all
  the drone's battery sorties: the payload counts what it carries home over every one (``gcs sitl`` does);
- NAMED_VALUE_FLOAT ``D<i>``: the drone's mission time when sensor i's last bit arrived, from its first sortie's
  start (the common clock of ``gcs fly``);
- NAMED_VALUE_FLOAT ``RX_MBIT`` / ``RX_PLAN`` / ``RX_XTRA_S``: the drone's total, planned total, and
  adaptive hold seconds.

A flight in which no drone sent a payload report at all (no ``RX_*``, ``S<i>`` or ``D<i>``: a vehicle without a
payload radio, e.g. ``gcs sitl`` without ``--plan``) has no data accounting: nothing was measured, so no sensor
is called short (``fly_with_data`` returns None for it).

Only values stamped (``time_boot_ms``) at or after the first ``mission start t=`` marker this watch hears from
the drone (its first sortie's start) count, so a vehicle's reports from an earlier flight are not mixed in and
a sensor completed in an earlier sortie keeps its report. A sensor's collected data is the sum over drones;
it is complete when that reaches what plan.json says it holds (or a drone reported its completion).
"""

from __future__ import annotations

import json
import re
import threading
from dataclasses import dataclass
from pathlib import Path

__all__ = ["SensorResult", "DataReport", "DataWatch", "load_collection", "fly_with_data"]

_START = re.compile(r"mission start t=([0-9]+(?:\.[0-9]*)?) s")
_NAME = re.compile(r"^(S|D)(\d+)$")
#: the payload's summary values (``sitl.payload_reports`` sends them every wall second, zero or not)
_SUMMARY = ("RX_MBIT", "RX_PLAN", "RX_XTRA_S")
#: float32 carries about 7 digits: a 100 Mbit sensor reads back within 1e-5 Mbit.
_TOL_MBIT = 1e-4


@dataclass(frozen=True)
class SensorResult:
    id: object
    required_mbit: float
    collected_mbit: float
    complete: bool
    complete_s: float | None
    lat: float | None = None
    lon: float | None = None

    @property
    def short_mbit(self) -> float:
        return max(0.0, self.required_mbit - self.collected_mbit)


@dataclass(frozen=True)
class DataReport:
    sensors: tuple[SensorResult, ...]
    collected_mbit: dict  # sys_id -> Mbit
    planned_mbit: dict  # sys_id -> Mbit
    extra_s: dict  # sys_id -> adaptive hold seconds
    home: dict | None

    @property
    def shortfalls(self) -> tuple[SensorResult, ...]:
        return tuple(s for s in self.sensors if not s.complete)

    def sensors_json(self) -> list[dict]:
        return [{"id": s.id, "required_mbit": round(s.required_mbit, 6), "collected_mbit": round(s.collected_mbit, 6),
                 "complete": s.complete, "complete_s": None if s.complete_s is None else round(s.complete_s, 3),
                 "lat": s.lat, "lon": s.lon} for s in self.sensors]


def load_collection(plan_dir) -> dict | None:
    """plan.json's ``collection`` (with ``home``), or None for a plan without one."""
    try:
        doc = json.loads((Path(plan_dir) / "plan.json").read_text())
    except (OSError, ValueError):
        return None
    coll = doc.get("collection")
    if not isinstance(coll, dict):
        return None
    return {**coll, "home": doc.get("home")}


class DataWatch:
    """Collects the payload reports of every drone of one flight (MAVSDK ``mavlink_direct`` callbacks)."""

    def __init__(self, collection: dict):
        self.collection = collection
        self.sensors = collection["sensors"]
        self.planned = {int(u["sys_id"]): float(u["planned_mbit"]) for u in collection["uavs"]}
        self._lock = threading.Lock()
        self._values: dict[int, list] = {}  # sys_id -> [(time_ms, name, value)]
        self._start_ms: dict[int, float] = {}
        self._plugins = []

    def attach(self, system, sys_id: int) -> None:
        from mavsdk.plugins.mavlink_direct import MavlinkDirect

        from gcs.vehicle.link import message_fields

        plugin = MavlinkDirect(system)

        def on_message(message, _user):
            f = message_fields(message, sys_id)
            if f is not None:
                self.feed(sys_id, message.message_name, f)

        handles = [plugin.subscribe_message(n, on_message) for n in ("NAMED_VALUE_FLOAT", "STATUSTEXT")]
        self._plugins.append((plugin, handles))

    def close(self) -> None:
        for plugin, handles in self._plugins:
            for h in handles:
                plugin.unsubscribe_message(h)
            plugin.destroy()
        self._plugins = []

    def feed(self, sys_id: int, name: str, fields: dict) -> None:
        """One decoded message (also the entry point for tests)."""
        with self._lock:
            if name == "STATUSTEXT":
                m = _START.search(str(fields.get("text", "")))
                if m:
                    # the flight's first start: a later sortie's start must not hide what earlier ones reported
                    self._start_ms.setdefault(sys_id, float(m.group(1)) * 1000)
            elif name == "NAMED_VALUE_FLOAT":
                key = str(fields.get("name", "")).rstrip("\x00")
                self._values.setdefault(sys_id, []).append(
                    (float(fields.get("time_boot_ms", 0)), key, float(fields.get("value", 0.0))))

    def heard_payload(self) -> bool:
        """True once any drone sent a payload report (the vehicle's own NAMED_VALUE_FLOATs, such as gcs sitl's
        MIS_T0_S or DIST_M, do not count)."""
        with self._lock:
            return any(key in _SUMMARY or _NAME.match(key) for values in self._values.values() for _, key, _ in values)

    def _latest(self, sys_id: int) -> dict:
        """name -> value for this flight: the largest S/RX value, the smallest D."""
        start = self._start_ms.get(sys_id)
        out: dict = {}
        for t, key, value in self._values.get(sys_id, ()):
            if start is None or t < start - 1:
                continue
            if key.startswith("D"):
                out[key] = min(value, out.get(key, value))
            else:
                out[key] = max(value, out.get(key, value))
        return out

    def live(self, sys_id: int) -> str:
        with self._lock:
            got = self._latest(sys_id)
        rx = got.get("RX_MBIT")  # none yet: nothing measured (no payload radio), not 0 collected
        return f"  data {'-' if rx is None else f'{rx:.1f}':>8} of {self.planned.get(sys_id, 0.0):.1f} Mbit"

    def report(self) -> DataReport:
        with self._lock:
            per = {sid: self._latest(sid) for sid in set(self._values) | set(self.planned)}
        rows = []
        for i, s in enumerate(self.sensors):
            got = sum(v.get(f"S{i}", 0.0) for v in per.values())
            done = [v[f"D{i}"] for v in per.values() if f"D{i}" in v]
            need = float(s["data_mbit"])
            complete = bool(done) or got >= need * (1 - 1e-6) - _TOL_MBIT
            rows.append(SensorResult(s["id"], need, min(got, need) if complete else got, complete,
                                     min(done) if done else None, s.get("lat"), s.get("lon")))
        collected = {sid: sum(x for k, x in v.items() if _NAME.match(k) and k[0] == "S") for sid, v in per.items()}
        return DataReport(tuple(rows), collected, dict(self.planned),
                          {sid: v.get("RX_XTRA_S", 0.0) for sid, v in per.items()}, self.collection.get("home"))


def fly_with_data(plan_dir, *, connection, sys_ids, discovery_timeout_s: float, retry_timeout_s: float, **fly_kw):
    """``gcs fly`` with data accounting: (FlyReport, DataReport or None when plan.json has no collection or no
    drone sent a payload report).

    The link is opened here so the payload reports are heard from the moment the drones are found."""
    import time

    from gcs.vehicle.fly import fly_missions
    from gcs.vehicle.link import connect

    collection = load_collection(plan_dir)
    link = connect(connection, retry_timeout_s=retry_timeout_s)
    watch = DataWatch(collection) if collection is not None else None
    try:
        if watch is not None:
            systems = link.wait_for(list(sys_ids), discovery_timeout_s)
            for sid, system in systems.items():
                watch.attach(system, sid)
            status = fly_kw.pop("status", None)
            if status is not None:
                fly_kw["status"] = lambda s: status(s, watch.live(s.sys_id))
        report = fly_missions(plan_dir, connection=connection, sys_ids=sys_ids, link=link,
                              discovery_timeout_s=discovery_timeout_s, retry_timeout_s=retry_timeout_s, **fly_kw)
        if watch is not None:
            time.sleep(0.7)  # the landing's final reports are repeated over 0.6 s (wall)
        return report, None if watch is None or not watch.heard_payload() else watch.report()
    finally:
        if watch is not None:
            watch.close()
        link.close()
