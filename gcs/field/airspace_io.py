"""Reading keep-out zones (``--no-fly``) and the operating area (``--fence``) from GeoJSON into the local frame.

Accepted: a FeatureCollection, a single Feature or a bare geometry. Zones are Polygon or MultiPolygon features
(an optional ``name`` property names them in messages and in QGroundControl; default ``features[i]``); the
fence is one Polygon. Coordinates are [lon, lat] degrees (RFC 7946), or x/y metres when the sensors are x/y.
Either ring winding is accepted (RFC 7946 asks for counter-clockwise exteriors, many tools write the other).

Refused, with one line naming the file and the feature: unreadable or non-JSON files, points and lines,
rings that are not closed or have fewer than four positions, non-finite or out-of-range coordinates,
self-intersecting or otherwise invalid polygons (shapely's explanation says where), an empty file, a legacy
``crs`` member that names a system other than WGS84 degrees.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from shapely.geometry import MultiPolygon, Polygon
from shapely.validation import explain_validity

from gcs.errors import GcsInputError
from gcs.field.geojson_crs import check_crs

__all__ = ["ZoneSource", "AirspaceInput", "read_zones", "read_fence", "read_airspace", "check_home"]


@dataclass(frozen=True)
class ZoneSource:
    """One polygon as the user gave it: its file, feature location and name, and its rings in the file's
    coordinates ([lon, lat] or [x, y]), exterior first, each closed."""

    file: str
    where: str
    name: str
    polygons: tuple  # tuple of polygons, each a tuple of rings, each an (n, 2) array


@dataclass(frozen=True, eq=False)
class AirspaceInput:
    """Everything read from ``--no-fly`` and ``--fence``, in file coordinates, before projection."""

    zones: tuple[ZoneSource, ...] = ()
    fence: ZoneSource | None = None

    @property
    def empty(self) -> bool:
        return not self.zones and self.fence is None


def _load(path) -> tuple[str, object]:
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise GcsInputError(f"cannot read: {exc.strerror or exc}", file=name) from None
    except UnicodeDecodeError:
        raise GcsInputError("not UTF-8 text (expected GeoJSON)", file=name) from None
    try:
        return name, json.loads(text)
    except json.JSONDecodeError as exc:
        raise GcsInputError(f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}", file=name) from None


def _features(name: str, doc) -> list[tuple[str, dict, dict]]:
    """(location, geometry, properties) of every feature."""
    if not isinstance(doc, dict):
        raise GcsInputError("expected a GeoJSON object", file=name)
    kind = doc.get("type")
    if kind == "FeatureCollection":
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise GcsInputError("a FeatureCollection needs a 'features' list", file=name)
        out = []
        for i, f in enumerate(feats):
            if not isinstance(f, dict) or f.get("type") != "Feature":
                raise GcsInputError("not a GeoJSON Feature", file=name, line=f"features[{i}]")
            out.append((f"features[{i}]", f.get("geometry"), f.get("properties") or {}))
        return out
    if kind == "Feature":
        return [("feature", doc.get("geometry"), doc.get("properties") or {})]
    return [("geometry", doc, {})]


def _ring(name, where, label, ring, geodetic: bool) -> np.ndarray:
    try:
        pts = np.array(ring, dtype=float)
    except (TypeError, ValueError):
        raise GcsInputError("a ring must be a list of [lon, lat] positions", file=name, line=where, field=label) from None
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise GcsInputError("a ring must be a list of [lon, lat] positions", file=name, line=where, field=label)
    pts = pts[:, :2]
    if not np.all(np.isfinite(pts)):
        raise GcsInputError("a coordinate is not a finite number", file=name, line=where, field=label)
    if geodetic:
        bad = np.flatnonzero((np.abs(pts[:, 1]) > 90) | (np.abs(pts[:, 0]) > 180))
        if len(bad):
            lon, lat = pts[bad[0]]
            raise GcsInputError(f"position {int(bad[0])} [{lon:g}, {lat:g}] is not a [lon, lat] in degrees",
                                file=name, line=where, field=label)
    if len(pts) < 4:
        raise GcsInputError(f"a ring needs at least 4 positions (first repeated last), not {len(pts)}",
                            file=name, line=where, field=label)
    if not np.array_equal(pts[0], pts[-1]):
        raise GcsInputError("the ring is not closed: its last position must repeat its first",
                            file=name, line=where, field=label)
    return pts


def _polygon(name, where, label, rings, geodetic) -> tuple:
    if not isinstance(rings, list) or not rings:
        raise GcsInputError("a Polygon needs at least one ring", file=name, line=where, field=label)
    out = tuple(_ring(name, where, f"{label} ring {i}", r, geodetic) for i, r in enumerate(rings))
    poly = Polygon(out[0], out[1:])
    if not poly.is_valid:
        raise GcsInputError(f"invalid polygon: {explain_validity(poly)}", file=name, line=where, field=label)
    if poly.area <= 0:
        raise GcsInputError("the polygon has no area", file=name, line=where, field=label)
    return out


_check_crs = check_crs  # the one crs rule, shared with the sensor reader (gcs.field.geojson_crs)


def _sources(path, geodetic: bool, allow_multi: bool) -> list[ZoneSource]:
    name, doc = _load(path)
    if geodetic:
        _check_crs(name, doc)
    out = []
    for where, geom, props in _features(name, doc):
        label = str(props.get("name")) if props.get("name") not in (None, "") else where
        if not isinstance(geom, dict):
            raise GcsInputError("feature has no geometry", file=name, line=where)
        kind = geom.get("type")
        coords = geom.get("coordinates")
        if kind == "Polygon":
            polys = (_polygon(name, where, label, coords, geodetic),)
        elif kind == "MultiPolygon" and allow_multi:
            if not isinstance(coords, list) or not coords:
                raise GcsInputError("a MultiPolygon needs at least one polygon", file=name, line=where, field=label)
            polys = tuple(_polygon(name, where, f"{label} polygon {i}", p, geodetic) for i, p in enumerate(coords))
            merged = MultiPolygon([Polygon(p[0], p[1:]) for p in polys])
            if not merged.is_valid:
                raise GcsInputError(f"invalid MultiPolygon: {explain_validity(merged)}", file=name, line=where,
                                    field=label)
        else:
            want = "a Polygon or MultiPolygon" if allow_multi else "one Polygon"
            raise GcsInputError(f"is a {kind}, expected {want}", file=name, line=where, field=label)
        out.append(ZoneSource(name, where, label, polys))
    if not out:
        raise GcsInputError("holds no polygon", file=name)
    return out


def read_zones(paths, geodetic: bool = True) -> tuple[ZoneSource, ...]:
    """Every keep-out zone of every ``--no-fly`` file, in order."""
    return tuple(z for p in paths for z in _sources(p, geodetic, allow_multi=True))


def read_fence(path, geodetic: bool = True) -> ZoneSource:
    """The one Polygon of a ``--fence`` file."""
    got = _sources(path, geodetic, allow_multi=False)
    if len(got) != 1:
        raise GcsInputError(f"a fence is one Polygon; this file holds {len(got)}", file=got[0].file, field="--fence")
    return got[0]


def read_airspace(no_fly=(), fence=None, geodetic: bool = True) -> AirspaceInput:
    return AirspaceInput(read_zones(no_fly, geodetic), None if fence is None else read_fence(fence, geodetic))


def to_shape(src: ZoneSource, project, holes: bool = True):
    """The source's polygons in the local frame: ``project((n, 2) file coordinates) -> (n, 2) metres``;
    ``holes=False`` fills them (a vehicle's exclusion fence cannot express a hole)."""
    polys = [Polygon(project(p[0]), [project(r) for r in p[1:]] if holes else []) for p in src.polygons]
    return polys[0] if len(polys) == 1 else MultiPolygon(polys)


#: Said when a home is refused for a buffer's mitred corner (the airspace's ``kept_from``), beyond its distance.
_MITRED = "; its corners are mitred, so the buffer reaches up to twice as far there"


def check_home(airspace_in: AirspaceInput, airspace, home_xy, home_text: str) -> None:
    """Refuse a home inside a zone, outside the fence, or inside the buffer kept from either (mitred corners
    included: they reach further than the buffer's distance); the message names the file and the feature."""
    from shapely.geometry import Point

    p = Point(*home_xy)
    kept = airspace.buffer_m + airspace.margin_m
    for src, zone in zip(airspace_in.zones, airspace.zones):
        d = zone.shape.distance(p)
        if zone.shape.covers(p):
            raise GcsInputError(f"home {home_text} is inside keep-out zone {src.name!r}", file=src.file,
                                line=src.where, field="--home")
        corner = d >= kept and airspace.kept_from(zone.shape).covers(p)
        if d < kept or corner:
            raise GcsInputError(
                f"home {home_text} is {d:.0f} m from keep-out zone {src.name!r}, inside the {airspace.buffer_m:g} m "
                f"--zone-buffer (plus {airspace.margin_m:g} m margin{_MITRED if corner else ''}); move home or lower "
                "--zone-buffer", file=src.file, line=src.where, field="--home")
    if airspace.fence is not None:
        src = airspace_in.fence
        if not airspace.fence.covers(p):
            raise GcsInputError(f"home {home_text} is outside the fence {src.name!r}", file=src.file, line=src.where,
                                field="--home")
        d = airspace.fence.exterior.distance(p)
        corner = d >= kept and not airspace.kept_from(airspace.fence, inward=True).covers(p)
        if d < kept or corner:
            raise GcsInputError(
                f"home {home_text} is {d:.0f} m from the edge of fence {src.name!r}, inside the "
                f"{airspace.buffer_m:g} m --zone-buffer (plus {airspace.margin_m:g} m margin"
                f"{_MITRED if corner else ''})", file=src.file, line=src.where, field="--home")
    if airspace.reachable(home_xy).is_empty:
        raise GcsInputError(f"home {home_text} is not in the allowed airspace", field="--home")
