"""``plan.geojson``: sensors, home, hover points (with their communication radius) and routes, for any map viewer.

RFC 7946: positions are [lon, lat]; a route that crosses the antimeridian is cut there into a MultiLineString
(section 3.1.9) so that viewers do not draw it the long way round. Every feature has a ``kind`` property
("home", "sensor", "hover", "waypoint" (a route point with no hover), "route") for styling.
"""

from __future__ import annotations

import json

import numpy as np

__all__ = ["plan_geojson", "plan_geojson_text", "split_antimeridian"]


def _on_their_side(lonlat: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """A point exactly on the antimeridian is at +180 and -180 alike: write it with the sign of the points
    around it (the one before, else the one after; a line all on it takes its first point's), so that the line
    is cut only where it crosses. A pad at
    longitude 180 (written -180 after wrapping) otherwise made a zero-length piece [-180, -180] beside a
    neighbour at 179.99, which RFC 7946 readers (shapely, GDAL) refuse as an invalid LineString."""
    lons = [lon for lon, _ in lonlat]
    out = list(lonlat)
    for i, (lon, lat) in enumerate(lonlat):
        if abs(lon) != 180.0:
            continue
        near = [x for x in lons[i - 1::-1] if abs(x) != 180.0] if i else []
        near = near or [x for x in lons[i + 1:] if abs(x) != 180.0]
        side = near[0] if near else lons[0]  # a line all on the antimeridian keeps its first point's sign
        out[i] = (180.0 if side > 0 else -180.0, lat)
    return out


def split_antimeridian(lonlat: list[tuple[float, float]]) -> list[list[tuple[float, float]]]:
    """Cut a [lon, lat] polyline wherever a segment crosses +-180 degrees (a jump of more than 180)."""
    lonlat = _on_their_side(lonlat)
    parts = [[lonlat[0]]]
    for (lon1, lat1), (lon2, lat2) in zip(lonlat, lonlat[1:]):
        if abs(lon2 - lon1) > 180.0:
            edge = 180.0 if lon1 > 0 else -180.0
            lon2u = lon2 + 360.0 if lon1 > 0 else lon2 - 360.0  # lon2 on lon1's side, continuous
            f = (edge - lon1) / (lon2u - lon1)
            lat_x = lat1 + f * (lat2 - lat1)
            parts[-1].append((edge, lat_x))
            parts.append([(-edge, lat_x)])
        parts[-1].append((lon2, lat2))
    return parts


def _point(lon, lat, props):
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": [round(float(lon), 8),
                                                                             round(float(lat), 8)]},
            "properties": props}


def plan_geojson(planned) -> dict:
    """The FeatureCollection for a geodetic plan (see the module docstring)."""
    scenario, plan = planned.scenario, planned.plan
    sensors = scenario.sensors
    radius = float(planned.settings.params.radius)
    home_lat, home_lon = scenario.home
    served_by = {}
    for i, route in enumerate(plan.routes, 1):
        for s in route.stops:
            for j in s.sensors:
                served_by.setdefault(j, i)
        for c in route.collections:
            served_by.setdefault(c.sensor, i)

    feats = [_point(home_lon, home_lat, {"kind": "home"})]
    for j in range(sensors.n):
        bits = float(scenario.problem.data_bits[j])
        feats.append(_point(sensors.lon[j], sensors.lat[j], {
            "kind": "sensor", "id": sensors.ids[j], "data_mbit": round(bits / 1e6, 6), "uav": served_by.get(j)}))
    for i, (route, sys_id, drone) in enumerate(zip(plan.routes, planned.settings.sys_ids,
                                                     planned.flight_plan.drones), 1):
        if not route.stops:
            continue
        # Positions exactly as the mission items carry them (the flight plan is the one source).
        from gcs.mission.items import HOVER_COMMANDS

        points = [it for it in drone.mission.items if it.command in HOVER_COMMANDS]
        lat, lon = np.array([it.lat for it in points]), np.array([it.lon for it in points])
        home_lat, home_lon = drone.pad
        for n, (a, b, s) in enumerate(zip(lat, lon, route.stops), 1):
            props = {"kind": "hover" if s.hover_s > 0 else "waypoint", "uav": i, "sys_id": sys_id, "index": n,
                     "hover_s": round(s.hover_s, 3), "sensors": [sensors.ids[j] for j in s.sensors]}
            if s.hover_s > 0:
                props["radius_m"] = round(radius, 3)
            feats.append(_point(b, a, props))
        line = [(home_lon, home_lat)] + [(float(b), float(a)) for a, b in zip(lat, lon)] + [(home_lon, home_lat)]
        parts = [[[round(x, 8), round(y, 8)] for x, y in part] for part in split_antimeridian(line)]
        geom = {"type": "LineString", "coordinates": parts[0]} if len(parts) == 1 else \
            {"type": "MultiLineString", "coordinates": parts}
        feats.append({"type": "Feature", "geometry": geom, "properties": {
            "kind": "route", "uav": i, "sys_id": sys_id, "length_m": round(route.length_m, 3),
            "completion_time_s": round(drone.completion_time_s, 3)}})
    return {"type": "FeatureCollection", "features": feats}


def plan_geojson_text(planned) -> str:
    return json.dumps(plan_geojson(planned), ensure_ascii=False) + "\n"
