"""Fly a whole fleet's missions with their payload radios, without MAVLink or a wall clock.

The same ``Flight`` and ``Payload`` as ``gcs sitl`` uses, stepped in lockstep on one simulated clock (each
drone in turn over the same interval, so one-drone-per-sensor is enforced exactly as in the fleet loop),
as fast as the machine runs. For tests and ``gcs bench fading``; the MAVLink path is the same code behind
``Vehicle.step``.
"""

from __future__ import annotations

from dataclasses import dataclass

from sitl.flight import Flight, FlightConfig
from sitl.mission_store import MissionItem
from sitl.payload import DEFAULT_CAP_S, Payload
from sitl.radio import SensorField
from sitl.schedule import PlanSchedule

__all__ = ["DroneRun", "FleetRun", "fly_offline"]


@dataclass(frozen=True)
class DroneRun:
    sys_id: int
    #: completion time as plan.json defines it: from the (first sortie's) start to the last sortie back over home
    mission_s: float | None
    extra_s: float  # adaptive hold time
    got_bits: tuple[float, ...]
    executed: tuple[tuple, ...]
    payload: Payload


@dataclass(frozen=True)
class FleetRun:
    drones: tuple[DroneRun, ...]
    field: SensorField

    def collected_bits(self) -> list[float]:
        return [s.data_bits - s.left_bits for s in self.field.sensors]


def fly_offline(missions: dict, plan: PlanSchedule | None, sensors=None, *, policy: str = "schedule",
                seed: int = 0, shadowing_db: float = 0.0, coherence_s: float | None = None,
                cap_s: float = DEFAULT_CAP_S, ardupilot: bool = True, step_s: float = 0.1,
                chunk_s: float = 1.0, max_s: float = 86400.0, data_scale: float = 1.0,
                later: dict | None = None) -> FleetRun:
    """``missions``: sys_id -> list of ``sitl.mission_store.MissionItem`` as uploaded (ArduPilot: home at
    seq 0). ``plan`` gives the sensors and schedules (``sensors`` rows instead, for the greedy policy).
    ``data_scale``: the sensors hold that many times their data (> 1: no sensor runs dry, every slot is
    used to its end). ``later``: sys_id -> [(start_s, items), ...], a drone's later battery sorties in order,
    each started at its ``start_s`` (simulated s from the common start) or at the previous one's landing if
    later, as ``gcs fly`` starts them (the battery swap is not simulated here)."""
    rows = [(i, a, b, c * data_scale) for i, a, b, c in (plan.sensors if plan is not None else sensors)]
    field = SensorField(rows, shadowing_db=shadowing_db, seed=seed)
    drones = []
    for sys_id, items in missions.items():
        items = [it if isinstance(it, MissionItem) else MissionItem(*it) for it in items]
        home = (items[0].lat_deg, items[0].lon_deg) if ardupilot else (plan.home if plan else (0.0, 0.0))
        if plan is not None:
            home = plan.pad_of(sys_id)
        flying = [items]  # the mission the vehicle holds now (a later sortie replaces it)
        flight = Flight(FlightConfig(home[0], home[1], skip_seq0=ardupilot), lambda flying=flying: flying[0])
        schedule = plan.for_sys_id(sys_id) if plan is not None else None
        payload = Payload(field, sys_id, schedule, home, policy=policy, cap_s=cap_s, coherence_s=coherence_s,
                          step_s=step_s)
        flight.start_mission(0)
        queue = [(float(at), [it if isinstance(it, MissionItem) else MissionItem(*it) for it in sortie])
                 for at, sortie in (later or {}).get(sys_id, ())]
        drones.append((sys_id, flying, flight, payload, queue))
    t = 0.0
    # A drone still in its mission flies on, also while it waits on its pad (a NAV_DELAY before take-off).
    while t < max_s and any(not f.landed or f.in_mission or f.time_s == 0.0 or q for _, _, f, _, q in drones):
        for _, flying, flight, payload, queue in drones:
            if queue and flight.landed and not flight.in_mission and flight.time_s > 0.0 \
                    and flight.time_s >= queue[0][0] - 1e-9:
                flying[0] = queue.pop(0)[1]
                flight.start_mission(0)
            if not flight.landed or flight.in_mission or flight.time_s == 0.0 or queue:
                payload.fly(flight, min(chunk_s, queue[0][0] - flight.time_s) if queue and flight.landed
                            and queue[0][0] > flight.time_s else chunk_s, flying[0])
        t += chunk_s
    out = []
    for sys_id, _, flight, payload, _ in drones:
        t0, t1 = payload.mission_start_s, flight.mission_home_s
        out.append(DroneRun(sys_id, None if t0 is None or t1 is None else t1 - t0, payload.extra_s,
                            tuple(payload.got_bits), tuple(payload.executed), payload))
    return FleetRun(tuple(out), field)
