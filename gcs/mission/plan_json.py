"""``plan.json``: the machine-readable summary of a planned mission folder.

Required by the issue: ``completion_time_s``, ``algorithm``, ``home`` {lat, lon}, ``uavs`` [{``id``, ``sys_id``,
``completion_time_s``, ``flight_time_s``, ``hover_time_s``, ``length_m``, ``waypoints`` [{``lat``, ``lon``,
``alt_m``, ``hover_s``, ``sensors`` [ids]}]}]; x/y input carries ``x``, ``y`` instead of ``lat``, ``lon`` (in
``home`` too). Also: ``lower_bound_s``, ``ratio_to_bound``, ``plan_time_s``, ``seed``, ``template``,
``params``, ``separation``, ``sensors_served``, ``warnings``.

Times are the flight plan's (gcs.mission.flight_plan), decoded from the mission items and timed with the
template's kinematics. Per drone ``completion_time_s`` runs from the common start t = 0 (every mission started)
to the arrival back over its pad at mission altitude: waiting, the take-off climb and every acceleration count,
the final descent does not (``landed_s`` is when it is down). ``flight_time_s`` is that time less the hovers
and the wait; ``ideal_time_s`` is the paper's Eq. (18) for the same route (length / v + hovers). Per drone
also ``altitude_m``, ``start_delay_s``, ``pad`` {lat, lon} (x, y for x/y input), ``landed_s``. ``checks``
{``ok``, ``failures``} says whether the flight plan passed gcs.mission.checks (a folder is written with
``ok`` false only under ``--force``); ``files`` [{``name``, ``sha256``}] lists every other file of the folder.
Hover times are as written in the missions (rounded once, by the template). Sensor ids are the user's own,
strings or integers as in the input file.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict

__all__ = ["plan_document", "dumps", "SCHEMA_VERSION"]

SCHEMA_VERSION = 1

_CONTAINERS = (dict, list, tuple)


def _r(value: float, digits: int = 3):
    value = float(value)
    return round(value, digits) if math.isfinite(value) else None


def _ids(sensors, indices) -> list:
    return [sensors.ids[int(j)] for j in indices]


def _pad(drone, geodetic: bool, home) -> dict:
    a, b = home if drone is None else drone.pad
    return {"lat": _r(a, 8), "lon": _r(b, 8)} if geodetic else {"x": _r(a), "y": _r(b)}


def plan_document(scenario, settings, flight, separation, served: dict, checks, warnings) -> dict:
    """plan.json as a dict (see the module docstring); ``flight`` is the FlightPlan, ``checks`` its report."""
    sensors = scenario.sensors
    geodetic = scenario.frame is not None
    plan = flight.plan
    settings_map = dict(plan.settings)

    uavs = []
    for i, (route, sys_id, drone) in enumerate(zip(plan.routes, settings.sys_ids, flight.drones), 1):
        alt = settings.params.altitude_m if drone is None else drone.altitude_m
        if drone is not None and drone.mission is not None:  # positions exactly as the items carry them
            from gcs.mission.items import HOVER_COMMANDS

            pos = [{"lat": _r(it.lat, 8), "lon": _r(it.lon, 8)} for it in drone.mission.items
                   if it.command in HOVER_COMMANDS]
        else:
            pos = [{"x": _r(s.x), "y": _r(s.y)} for s in route.stops]
        zs = [alt] * len(route.stops) if drone is None else [p.z for p in drone.spec.points]
        items_s = [s.hover_s for s in route.stops] if drone is None else [p.hover_s for p in drone.spec.points]
        waypoints = [  # hover_s as the item says it; held_s the time over the point (PX4: less the brake-in)
            {**p, "alt_m": _r(z), "hover_s": _r(h), "held_s": _r(s.hover_s), "sensors": _ids(sensors, s.sensors)}
            for p, z, h, s in zip(pos, zs, items_s, route.stops)
        ]
        in_flight = list(dict.fromkeys(c.sensor for c in route.collections if c.seconds > 0))
        has_files = geodetic and bool(route.stops)
        done = 0.0 if drone is None else drone.completion_time_s
        delay = 0.0 if drone is None else drone.start_delay_s
        uavs.append({
            "id": i,
            "sys_id": sys_id,
            "completion_time_s": _r(done),
            "flight_time_s": _r(max(0.0, done - route.hover_time_s - delay)),
            "hover_time_s": _r(route.hover_time_s),
            "ideal_time_s": _r(route.completion_time_s),
            "landed_s": _r(0.0 if drone is None else drone.landed_s),
            "altitude_m": _r(alt),
            "start_delay_s": _r(delay),
            "pad": _pad(drone, geodetic, scenario.home),
            "speed_mps": _r(settings.params.speed_mps if drone is None else drone.speed_mps, 6),
            "length_m": _r(route.length_m),
            "hover_points": sum(1 for s in route.stops if s.hover_s > 0),
            "waypoints": waypoints,
            "collected_in_flight": _ids(sensors, in_flight),
            "plan_file": f"uav-{i}.plan" if has_files else None,
            "waypoints_file": f"uav-{i}.waypoints" if has_files else None,
        })

    home = {"lat": _r(scenario.home[0], 8), "lon": _r(scenario.home[1], 8)} if geodetic else \
        {"x": _r(scenario.home[0]), "y": _r(scenario.home[1])}
    params = asdict(settings.params)
    params["radius_used_m"] = _r(settings.params.radius)
    sep = separation_json(separation)
    return {
        "schema_version": SCHEMA_VERSION,
        "completion_time_s": _r(flight.completion_time_s),
        "ideal_completion_time_s": _r(plan.completion_time_s),
        "algorithm": plan.algorithm,
        "home": home,
        "home_source": "bounding-box centre" if scenario.home_defaulted else "given",
        "frame": scenario.frame.proj4 if geodetic else "local x/y metres (input)",
        "lower_bound_s": _r(plan.lower_bound_s),
        "ratio_to_bound": _r(flight.completion_time_s / plan.lower_bound_s if plan.lower_bound_s > 0 else math.inf, 4),
        "plan_time_s": _r(settings_map.get("plan_time_s", math.nan), 4),
        "seed": settings_map.get("seed"),
        "template": settings.template.name,
        "visit_all": bool(scenario.problem.visit_all),
        "sensors": sensors.n,
        "sensors_served": served,
        "separation": sep,
        "checks": checks.as_json(),
        "kinematics": {f: getattr(settings.template, f) for f in ("accel_mps2", "climb_mps", "descent_mps",
                                                                    "land_mps", "land_alt_m", "takeoff_mps",
                                                                    "takeoff_alt_m")},
        "warnings": list(warnings),
        "params": params,
        "input": str(sensors.path),
        "uavs": uavs,
        "files": [],
    }


def dumps(doc: dict) -> str:
    """plan.json's text: indented by two spaces like ``json.dumps(indent=2)``, except that an array of scalars,
    and an object of scalars (or arrays of them) that is an array's element, stand on one line: a collection
    slot, a waypoint, a separation pair, a file's hash. The same JSON value; written that way because heavy
    data makes the schedule long (50 Mbit, n = 120, --template paper: 14,156 slots of 12 fields, which
    indent=2 spread over 200,000 lines and 5.6 MB, 3.2 MB of them indentation, written in 1.6 s by the
    standard library's pure-Python indenting encoder; one line per slot takes it to 3.2 MB in 0.1 s)."""
    return _text(doc, "", json.JSONEncoder(ensure_ascii=False).encode) + "\n"


def _scalar(value) -> bool:
    return not isinstance(value, _CONTAINERS)


def _flat(value) -> bool:
    return _scalar(value) or (isinstance(value, (list, tuple)) and all(map(_scalar, value)))


def _text(value, pad: str, encode, element: bool = False) -> str:
    if _flat(value) or (element and isinstance(value, dict) and all(map(_flat, value.values()))):
        return encode(value)
    inner = pad + "  "
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = (f"{inner}{encode({k: 0})[1:-4]}: {_text(v, inner, encode)}"
                 for k, v in value.items())  # a key as json writes it (a non-string key becomes its JSON text)
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    return "[\n" + ",\n".join(inner + _text(v, inner, encode, True) for v in value) + "\n" + pad + "]"


def separation_json(separation) -> dict:
    """plan.json ``separation``: the verdict, the thresholds, the closest pair (by horizontal distance at a
    moment the two are less than d_min_vertical apart in height), the overall minima and every pair's."""
    closest = separation.closest

    def pair(p) -> dict:
        return {"drones": [p.a, p.b], "min_distance_m": _r(p.min_horizontal_m), "time_s": _r(p.time_s),
                "min_horizontal_m": _r(p.min_horizontal_m), "vertical_m": _r(p.vertical_m),
                "min_vertical_m": _r(p.min_vertical_m), "vertical_time_s": _r(p.vertical_time_s)}

    return {
        "ok": separation.ok,
        "d_min_m": separation.d_min_m,
        "d_min_vertical_m": separation.d_min_vertical_m,
        "min_horizontal_m": _r(separation.min_horizontal_m),
        "min_vertical_m": _r(separation.min_vertical_m),
        "min_distance_m": None if closest is None else _r(closest.min_horizontal_m),
        "drones": None if closest is None else [closest.a, closest.b],
        "time_s": None if closest is None else _r(closest.time_s),
        "vertical_m": None if closest is None else _r(closest.vertical_m),
        "rule": "every pair of airborne drones at least d_min_m apart horizontally or d_min_vertical_m "
                "vertically, at every moment from take-off to landing",
        "excluded": "drones on the ground (waiting on the pad before take-off, after landing); pads are at least "
                    "d_min_m apart",
        "pairs": [pair(p) for p in separation.pairs],
    }
