"""Fit a fleet's vehicles with payload radios over one shared sensor field (``gcs sitl --plan/--sensors``)."""

from __future__ import annotations

from sitl.payload import DEFAULT_CAP_S, Payload
from sitl.radio import SensorField
from sitl.schedule import ScheduleError, load_plan, load_sensors_csv

__all__ = ["equip", "ScheduleError"]


def equip(vehicles, *, plan_dir=None, sensors_csv=None, greedy: bool = False, adaptive: bool = False,
          cap_s: float = DEFAULT_CAP_S, coherence_s: float | None = None, seed: int = 0,
          shadowing_db: float = 0.0) -> SensorField | None:
    """Give every vehicle a ``Payload``; None (and no radio) when neither a plan nor a sensor file is given.

    With ``plan_dir`` each vehicle executes the schedule plan.json gives its system id (``greedy`` ignores
    it; ``adaptive`` adds the hold); a vehicle the plan has no drone for listens greedily. ``sensors_csv``
    alone: every vehicle is greedy over those sensors. Raises ``ScheduleError`` naming the file.
    """
    if plan_dir is None and sensors_csv is None:
        return None
    if greedy and adaptive:
        raise ScheduleError("--adaptive holds for a schedule; it cannot be combined with --greedy")
    plan = load_plan(plan_dir) if plan_dir is not None else None
    rows = load_sensors_csv(sensors_csv) if sensors_csv is not None else plan.sensors
    if plan is None and adaptive:
        raise ScheduleError("--adaptive needs the schedule of --plan DIR")
    field = SensorField(rows, shadowing_db=shadowing_db, seed=seed)
    policy = "greedy" if greedy else "adaptive" if adaptive else "schedule"
    for v in vehicles:
        # --greedy keeps the schedule only to tell a drone's later battery sorties (sitl.item_map), not to follow it
        schedule = None if plan is None else plan.for_sys_id(v.sys_id)
        pad = plan.pad_of(v.sys_id) if plan else None
        v.payload = Payload(field, v.sys_id, schedule, pad, policy=policy, cap_s=cap_s, coherence_s=coherence_s)
    return field
