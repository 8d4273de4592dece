"""The airspace in ``gcs plan``: read ``--no-fly``/``--fence`` into the local frame, refuse what cannot be
flown, fit the planner's plan to the airspace, and say so in plan.json.

Between the reading (``gcs.field.airspace_io``), the geometry (``planner.model.airspace``) and the fitting
stage (``planner.airspace_fit``) this module only converts: file coordinates to metres, sensor indices to the
user's ids, metres to plan.json.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gcs.errors import GcsInputError

__all__ = ["ScenarioAirspace", "load_airspace", "narrow", "refuse_unreachable", "fit_plan", "airspace_document"]


@dataclass(frozen=True, eq=False)
class ScenarioAirspace:
    """The airspace of one scenario: the user's sources, the local-frame ``Airspace``, the skipped sensors
    ((id, distance m) in file order) and, once planned, the per-drone detour metres."""

    source: object  # gcs.field.airspace_io.AirspaceInput (shapely is imported only when there is an airspace)
    airspace: object  # planner.model.airspace.Airspace
    skipped: tuple = ()
    detour_m: tuple = ()
    moved: int = 0
    out_of_reach: tuple = ()  # names of the zones left out of planning (_out_of_reach)
    unused: int = 0  # zones no route can come near (``narrow``), left out of planning


#: A zone part whose every vertex is this far from home plays no part in planning (``_out_of_reach``).
OUT_OF_REACH_M = 1_000_000.0


def _out_of_reach(part_lonlat, projected, home_lonlat) -> bool:
    """Is this zone part (one polygon's rings in [lon, lat]) beyond any flight: every vertex more than
    ``OUT_OF_REACH_M`` from home, home not inside it, and its projection folded or nowhere near home? Such
    parts are left out of planning: a national no-fly file holds zones thousands of km away, where the
    home-centred azimuthal projection distorts them, and near the antipode folds a small zone into a ring round
    the whole field (which made a far zone "cover" home). They still go to the vehicles' fence and to plan.json
    as the user gave them."""
    from shapely.geometry import Point, Polygon

    if float(np.min(np.hypot(*np.asarray(projected[0], float).T))) <= OUT_OF_REACH_M:
        return False
    if Polygon(part_lonlat[0], part_lonlat[1:]).covers(Point(*home_lonlat)):
        return False
    shape = Polygon(projected[0])
    home = Point(0.0, 0.0)
    # invalid or "covering" home when the lon/lat polygon does not: the projection folded it
    return not shape.is_valid or shape.covers(home) or shape.distance(home) > OUT_OF_REACH_M / 2


def load_airspace(no_fly, fence, buffer_m, frame, home_xy, home_text: str) -> ScenarioAirspace | None:
    """Read and project the zones and the fence; refuse a bad file or a home that cannot take off. None when
    neither ``--no-fly`` nor ``--fence`` was given."""
    if not no_fly and fence is None:
        return None  # shapely (about 0.1 s to import) is not needed
    from planner.model.airspace import DEFAULT_BUFFER_M, Airspace, Zone

    from gcs.field.airspace_io import check_home, read_airspace, to_shape

    buffer_m = DEFAULT_BUFFER_M if buffer_m is None else float(buffer_m)
    if not (np.isfinite(buffer_m) and buffer_m >= 0):
        raise GcsInputError(f"must be a number of metres >= 0, not {buffer_m:g}", field="--zone-buffer")
    src = read_airspace(tuple(no_fly), fence, geodetic=frame is not None)

    def project(pts):
        pts = np.asarray(pts, float)
        return frame.to_local(pts[:, 1], pts[:, 0]) if frame is not None else pts

    near, far = src.zones, ()
    if frame is not None:  # home is the frame's origin
        home_lonlat = (frame.lon0, frame.lat0)
        near, far = [], []
        for z in src.zones:
            parts = tuple(p for p in z.polygons if not _out_of_reach(p, [project(p[0])], home_lonlat))
            if len(parts) < len(z.polygons):
                far.append(z.name)
            if parts:
                near.append(replace(z, polygons=parts))
        near, far = tuple(near), tuple(far)
    zones = tuple(Zone(z.name, to_shape(z, project, holes=False)) for z in near)
    area = None if src.fence is None else to_shape(src.fence, project)
    airspace = Airspace(zones, area, buffer_m)
    check_home(replace(src, zones=near), airspace, home_xy, home_text)
    return ScenarioAirspace(src, airspace, out_of_reach=far)


def narrow(sa: ScenarioAirspace, sensors_xy, home_xy, reach_m: float, d_min_m: float) -> ScenarioAirspace:
    """``sa`` planning with only the zones a route can come near (planner.model.zone_relevance): routes start
    and end at pads (within ``MAX_RINGS`` pad spacings of home) and stop within ``reach_m`` of a sensor. The
    left-out zones still go to the vehicles' fence and plan.json; ``unused`` counts them."""
    import shapely

    from planner.model.airspace import Airspace
    from planner.model.deconflict import MAX_RINGS
    from planner.model.layout import pad_spacing_m
    from planner.model.zone_relevance import relevant_zones

    a = sa.airspace
    if not a.zones:
        return sa
    pads_m = MAX_RINGS * pad_spacing_m(d_min_m)
    seeds = shapely.union_all([shapely.MultiPoint(np.asarray(sensors_xy, float).reshape(-1, 2)).buffer(reach_m + 1.0),
                               shapely.Point(*np.asarray(home_xy, float)).buffer(pads_m + 1.0)])
    keep = relevant_zones(a.zones, a.fence, seeds, a.buffer_m, a.margin_m)
    if len(keep) == len(a.zones):
        return sa
    return replace(sa, airspace=Airspace(tuple(a.zones[i] for i in keep), a.fence, a.buffer_m, a.margin_m),
                   unused=len(a.zones) - len(keep))


def _blamed(sa: ScenarioAirspace, xy) -> tuple[str, str]:
    """The option that keeps a sensor out of reach, and where the sensor lies: ``--fence`` for a sensor
    outside the operating area (or inside it but cut off by its buffer alone), else ``--no-fly``."""
    from shapely.geometry import Point

    p = Point(*np.asarray(xy, float))
    a = sa.airspace
    if a.fence is not None and not a.fence.covers(p):
        return "--fence", " (outside the fence)"
    inside = [z.name for z in a.zones if z.shape.covers(p)]
    if inside:
        return "--no-fly", f" (inside keep-out zone {inside[0]!r})"
    near = min(((z.shape.distance(p), z.name) for z in a.zones), default=None)
    if near is not None and near[0] < a.buffer_m + a.margin_m:  # kept: a visit-all sensor just off a zone
        return "--no-fly", (f" ({near[0]:.1f} m from keep-out zone {near[1]!r}, within the {a.buffer_m:g} m "
                            f"--zone-buffer plus the planner's {a.margin_m:g} m margin)")
    return ("--no-fly", "") if a.zones else ("--fence", "")


def refuse_unreachable(sa: ScenarioAirspace, sensors, sensors_xy, radius_m: float, home_xy, skip: bool):
    """Indices of the sensors to plan for, and ``sa`` with the skipped ones recorded. Without ``skip`` an
    unreachable sensor refuses the plan with one line naming it and its distance to the nearest allowed point."""
    bad = sa.airspace.unreachable(sensors_xy, radius_m, home_xy)
    if not bad:
        return np.arange(len(sensors_xy)), sa
    if not skip:
        first = bad[0]
        more = f" (and {len(bad) - 1} more: " + ", ".join(repr(sensors.ids[u.sensor]) for u in bad[1:4]) + \
            (", ..." if len(bad) > 4 else "") + ")" if len(bad) > 1 else ""
        reach = f"beyond the {radius_m:.0f} m radio range" if radius_m > 0 else \
            "and --visit-all must fly to it"
        option, where = _blamed(sa, sensors_xy[first.sensor])
        raise GcsInputError(
            f"sensor {sensors.ids[first.sensor]!r}{where} cannot be served: the nearest allowed point is "
            f"{first.distance_m:.0f} m away, {reach}{more}; give --skip-unreachable to plan the rest",
            file=sensors.path, line=sensors.locations[first.sensor], field=option)
    gone = {u.sensor for u in bad}
    keep = np.array([j for j in range(len(sensors_xy)) if j not in gone], int)
    if len(keep) == 0:
        raise GcsInputError("no sensor can be served from the allowed airspace", file=sensors.path, field="--no-fly")
    skipped = tuple((sensors.ids[u.sensor], u.distance_m) for u in bad)
    return keep, replace(sa, skipped=skipped)


def fit_plan(sa: ScenarioAirspace, problem, plan, reroute: bool):
    """The plan fitted to the airspace and ``sa`` with the detours recorded."""
    from planner.airspace_fit import fit_to_airspace

    fit = fit_to_airspace(problem, plan, sa.airspace, reroute=reroute)
    return fit.plan, replace(sa, detour_m=fit.detour_m, moved=fit.moved)


def _ring_json(pts, geodetic: bool) -> list:
    return [[round(float(a), 8), round(float(b), 8)] for a, b in np.asarray(pts)] if geodetic else \
        [[round(float(a), 3), round(float(b), 3)] for a, b in np.asarray(pts)]


def _sortie_violations(sa: ScenarioAirspace, plan, energy_plan) -> list[str]:
    """Legs of battery sorties (gcs.mission.sorties) that cross: a sortie's new legs to and from the pad."""
    from types import SimpleNamespace

    from planner.model.airspace import clear_legs

    out = []
    for d in getattr(energy_plan, "drones", ()) or ():
        if len(d.sorties) < 2:
            continue  # one sortie is the drone's own checked route
        for j, s in enumerate(d.sorties, 1):
            fake = SimpleNamespace(depot_xy=tuple(s.flight.spec.pad), routes=(s.route,))  # flown from its pad
            out += [f"drone {d.drone} sortie {j} leg {m}" for _, m in clear_legs(sa.airspace, fake)]
    return out


def airspace_document(sa: ScenarioAirspace | None, flight, geodetic: bool, energy_plan=None) -> dict:
    """plan.json's ``airspace``: {zones, fence, buffer_m, ok, ...}. ``ok``: every leg of every drone as sent
    (pad -> decoded items -> pad: the ``airspace`` check of gcs.mission.checks) and of every battery sortie
    stays inside the fence and out of every buffered zone. ``violations`` names the sortie legs that do not;
    the caller adds them to the checks, which refuse the plan (exit 3) unless --force."""
    if sa is None:
        return {"zones": [], "fence": None, "buffer_m": None, "ok": True, "violations": [], "skipped": [],
                "out_of_reach": [], "zones_planned": 0, "detour_m": []}
    from gcs.mission.checks import CheckContext, check_airspace

    own = check_airspace(CheckContext(None, flight, airspace=sa.airspace))
    bad = [f"{v} crosses a zone or leaves the fence: no clear way joins it to the pad (gcs.mission.sortie_airspace)"
           for v in _sortie_violations(sa, flight.plan, energy_plan)]
    zones = [{"name": z.name, "file": z.file, "feature": z.where,
              "polygons": [[_ring_json(r, geodetic) for r in p] for p in z.polygons]} for z in sa.source.zones]
    fence = None if sa.source.fence is None else {
        "name": sa.source.fence.name, "file": sa.source.fence.file, "feature": sa.source.fence.where,
        "polygon": [_ring_json(r, geodetic) for r in sa.source.fence.polygons[0]]}
    return {
        "zones": zones,
        "fence": fence,
        "buffer_m": sa.airspace.buffer_m,
        "margin_m": sa.airspace.margin_m,
        "ok": not bad and not own,
        "violations": bad,
        "skipped": [{"id": sid, "distance_to_allowed_m": round(float(d), 1)} for sid, d in sa.skipped],
        "hover_points_moved": sa.moved,
        "out_of_reach": list(sa.out_of_reach),
        "zones_planned": len(sa.airspace.zones),
        "detour_m": [round(float(d), 1) for d in sa.detour_m],
    }
