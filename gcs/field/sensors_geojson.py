"""Sensors from GeoJSON: a FeatureCollection of Point features (coordinates [lon, lat]), as QGIS and
geojson.io export them. Properties as in the CSV (``id``, ``data_mbit`` or ``data_bits``, ``hover_s``), their
names case-insensitive like CSV headers; ``id`` may also be the feature's own ``id``. Locations in messages are
``features[i]``, 0-based.

What exporters write besides plain Points: a MultiPoint of one position (QGIS writes its point layers as
MultiPoint) is that Point; a MultiPoint of several positions is refused, since whether each position holds the
feature's data or shares it is not said, and gcs would have to invent the ids. A feature with a null geometry
(RFC 7946's "unlocated" feature) is refused: it cannot be planned, and leaving it out would report every
sensor served when one was not. A legacy ``crs`` member must name WGS84 (``gcs.field.geojson_crs``).
"""

from __future__ import annotations

import json
import math

from gcs.errors import GcsInputError
from gcs.field.geojson_crs import check_crs
from gcs.field.sensor_values import (DATA_BITS, DATA_MBIT, BITS_PER_MBIT, SensorSet, build, check_data_columns,
                                     check_lat_lon, looks_numeric, non_negative, number)

__all__ = ["read_geojson"]


def _position(file: str, loc: str, geom):
    """The feature's one [lon, lat(, alt)] position."""
    if geom is None:
        raise GcsInputError("expected a Point, got null: the feature has no position (a sensor needs one)",
                            file=file, line=loc, field="geometry")
    kind = geom.get("type") if isinstance(geom, dict) else geom
    pos = geom.get("coordinates") if isinstance(geom, dict) else None
    if kind == "MultiPoint":
        if not isinstance(pos, list) or len(pos) != 1:
            count = len(pos) if isinstance(pos, list) else 0
            raise GcsInputError(
                f"expected a Point, got a MultiPoint of {count} positions: give one Point feature per sensor "
                "(QGIS: Vector > Geometry Tools > Multipart to Singleparts)", file=file, line=loc, field="geometry")
        pos = pos[0]
    elif kind != "Point":
        raise GcsInputError(f"expected a Point, got {kind!r}", file=file, line=loc, field="geometry")
    if not isinstance(pos, list) or len(pos) not in (2, 3):
        raise GcsInputError("a Point needs [lon, lat] coordinates", file=file, line=loc, field="coordinates")
    return pos


def _properties(file: str, loc: str, feat: dict) -> dict:
    """The feature's properties with lower-cased names (two names that differ only in case are refused)."""
    props = feat.get("properties") or {}
    if not isinstance(props, dict):
        raise GcsInputError("properties must be an object", file=file, line=loc, field="properties")
    out: dict = {}
    for key, value in props.items():
        low = str(key).strip().lower()
        if low in out:
            raise GcsInputError(f"two properties named {low!r} (names are case-insensitive)", file=file, line=loc,
                                field=str(key))
        out[low] = value
    check_data_columns(out, file=file, line=loc, holds_numbers=lambda name: looks_numeric(out[name]))
    return out


def _ident(file: str, loc: str, value):
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, bool) or not isinstance(value, (int, str)) or value == "":
        raise GcsInputError(f"id must be a string or an integer, got {json.dumps(value)}", file=file, line=loc,
                            field="id")
    return value


def read_geojson(file: str, text: str) -> SensorSet:
    """Read and validate a GeoJSON sensor file's text; ``file`` names it in messages."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GcsInputError(f"not valid JSON: {exc.msg} (column {exc.colno})", file=file, line=exc.lineno) from None
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        got = doc.get("type") if isinstance(doc, dict) else type(doc).__name__
        raise GcsInputError(f"expected a GeoJSON FeatureCollection, got {got!r}", file=file, field="type")
    check_crs(file, doc)
    features = doc.get("features")
    if not isinstance(features, list):
        raise GcsInputError("a FeatureCollection needs a 'features' list", file=file, field="features")
    if not features:
        raise GcsInputError("no sensors: the collection has no features", file=file, field="features")

    ids, coords, data, locs = [], [], [], []
    all_props = []
    for i, feat in enumerate(features):
        loc = f"features[{i}]"
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            raise GcsInputError("not a GeoJSON Feature", file=file, line=loc, field="type")
        pos = _position(file, loc, feat.get("geometry"))
        lon = number(pos[0], file=file, line=loc, field="lon", strict=True)
        lat = number(pos[1], file=file, line=loc, field="lat", strict=True)
        check_lat_lon(lat, lon, file=file, line=loc, lat_field="lat", lon_field="lon")
        props = _properties(file, loc, feat)
        all_props.append(props)
        ids.append(_ident(file, loc, props.get("id", feat.get("id", i + 1))))
        if props.get(DATA_MBIT) is not None:
            mbit = number(props[DATA_MBIT], file=file, line=loc, field=DATA_MBIT)
            data.append(non_negative(mbit, "data", file=file, line=loc, field=DATA_MBIT) * BITS_PER_MBIT)
        elif props.get(DATA_BITS) is not None:
            bits = number(props[DATA_BITS], file=file, line=loc, field=DATA_BITS)
            data.append(non_negative(bits, "data", file=file, line=loc, field=DATA_BITS))
        else:
            data.append(math.nan)
        coords.append((lat, lon))
        locs.append(loc)
    hover = None
    if any("hover_s" in p for p in all_props):
        hover = []
        for loc, props in zip(locs, all_props):
            if "hover_s" not in props:
                raise GcsInputError("missing (other features give hover_s)", file=file, line=loc, field="hover_s")
            h = number(props["hover_s"], file=file, line=loc, field="hover_s")
            hover.append(non_negative(h, "hover time", file=file, line=loc, field="hover_s"))
    return build(file, "geodetic", ids, coords, data, hover, locs)
