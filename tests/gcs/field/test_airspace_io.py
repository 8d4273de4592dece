"""Reading --no-fly and --fence GeoJSON: both windings, and every bad geometry refused naming file and feature."""

import json

import pytest

from gcs.errors import GcsInputError
from gcs.field.airspace_io import read_fence, read_zones

SQUARE = [[9.40, 47.60], [9.41, 47.60], [9.41, 47.61], [9.40, 47.61], [9.40, 47.60]]


def _write(tmp_path, geometries, names=None, name="zones.geojson"):
    feats = [{"type": "Feature", "properties": {"name": n} if n else {}, "geometry": g}
             for g, n in zip(geometries, names or [None] * len(geometries))]
    p = tmp_path / name
    p.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return p


def test_either_winding_and_multipolygons_are_read(tmp_path):
    p = _write(tmp_path, [{"type": "Polygon", "coordinates": [SQUARE]},
                          {"type": "Polygon", "coordinates": [SQUARE[::-1]]},
                          {"type": "MultiPolygon", "coordinates": [[SQUARE], [[[x + 0.1, y] for x, y in SQUARE]]]}],
               ["a", None, "m"])
    zones = read_zones([p])
    assert [z.name for z in zones] == ["a", "features[1]", "m"]
    assert len(zones[2].polygons) == 2


@pytest.mark.parametrize("geometry, why", [
    ({"type": "Polygon", "coordinates": [[[9.40, 47.60], [9.41, 47.61], [9.41, 47.60], [9.40, 47.61], [9.40, 47.60]]]},
     "Self-intersection"),
    ({"type": "Polygon", "coordinates": [SQUARE[:-1]]}, "not closed"),
    ({"type": "Polygon", "coordinates": [SQUARE[:2] + SQUARE[:1]]}, "at least 4 positions"),
    ({"type": "Point", "coordinates": [9.4, 47.6]}, "is a Point"),
    ({"type": "LineString", "coordinates": SQUARE}, "is a LineString"),
    ({"type": "Polygon", "coordinates": [[[9.4, 97.6], [9.41, 47.6], [9.41, 47.61], [9.4, 97.6]]]}, "not a [lon, lat]"),
])
def test_bad_geometry_is_one_line_naming_file_and_feature(tmp_path, geometry, why):
    good = {"type": "Polygon", "coordinates": [SQUARE]}
    p = _write(tmp_path, [good, geometry], ["fine", "bad one"])
    with pytest.raises(GcsInputError) as err:
        read_zones([p])
    text = str(err.value)
    assert "\n" not in text and str(p) in text and "features[1]" in text and "bad one" in text and why in text


def test_a_fence_is_one_polygon(tmp_path):
    good = {"type": "Polygon", "coordinates": [SQUARE]}
    assert read_fence(_write(tmp_path, [good], ["area"])).name == "area"
    with pytest.raises(GcsInputError, match="one Polygon; this file holds 2"):
        read_fence(_write(tmp_path, [good, good]))
    with pytest.raises(GcsInputError, match="is a MultiPolygon, expected one Polygon"):
        read_fence(_write(tmp_path, [{"type": "MultiPolygon", "coordinates": [[SQUARE]]}]))


def test_unreadable_and_non_json_files_are_refused(tmp_path):
    with pytest.raises(GcsInputError, match="cannot read"):
        read_zones([tmp_path / "missing.geojson"])
    bad = tmp_path / "bad.geojson"
    bad.write_text("{not json")
    with pytest.raises(GcsInputError, match="not valid JSON"):
        read_zones([bad])


@pytest.mark.parametrize("crs, ok", [("urn:ogc:def:crs:OGC:1.3:CRS84", True), ("EPSG:4326", True),
                                     ("urn:ogc:def:crs:EPSG::4326", True), ("EPSG:3857", False),
                                     ("urn:ogc:def:crs:EPSG::32632", False)])
def test_a_crs_member_other_than_wgs84_is_refused(tmp_path, crs, ok):
    """GeoJSON 2008's ``crs``: a projected system's file would be read as degrees; WGS84 names are read."""
    p = tmp_path / "zones.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": crs}},
                             "features": [{"type": "Feature", "properties": {},
                                           "geometry": {"type": "Polygon", "coordinates": [SQUARE]}}]}))
    if ok:
        assert len(read_zones([p])) == 1
        return
    with pytest.raises(GcsInputError) as err:
        read_zones([p])
    assert "zones.geojson" in str(err.value) and crs in str(err.value) and "\n" not in str(err.value)
    assert len(read_zones([p], geodetic=False)) == 1  # x/y metres: the file's own business


def test_an_unnamed_feature_is_named_once_in_the_message(tmp_path):
    p = _write(tmp_path, [{"type": "Point", "coordinates": [9.4, 47.6]}], name="fence.geojson")
    with pytest.raises(GcsInputError) as err:
        read_fence(p)
    assert str(err.value) == f"{p}:features[0]: is a Point, expected one Polygon"
