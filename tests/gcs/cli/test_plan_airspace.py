"""``gcs plan --no-fly/--fence``: the written .plan files checked with shapely, legs included; sensors inside
zones served from outside or refused by name; bad input refused with nothing written."""

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from shapely.geometry import LineString, Point, Polygon, shape

from gcs.cli import main
from gcs.field.geodesy import LocalFrame

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"
NAV_COMMANDS = {16, 19}  # NAV_WAYPOINT, NAV_LOITER_TIME: the points the drone flies through


def run(args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _local(frame, geometry):
    g = shape(geometry)
    polys = list(getattr(g, "geoms", [g]))
    return [Polygon(frame.to_local(np.asarray(p.exterior.coords)[:, 1], np.asarray(p.exterior.coords)[:, 0]))
            for p in polys]


def _flown_polylines(out: Path, frame):
    """Per .plan file: home -> every NAV point -> home, in the local frame, from the file alone."""
    lines = []
    for f in sorted(out.glob("uav-*.plan")):
        d = json.loads(f.read_text())
        home = d["mission"]["plannedHomePosition"]
        pts = [(home[0], home[1])] + [(it["params"][4], it["params"][5]) for it in d["mission"]["items"]
                                      if it["command"] in NAV_COMMANDS] + [(home[0], home[1])]
        lat, lon = np.array(pts).T
        lines.append(frame.to_local(lat, lon))
    return lines


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    out = tmp_path_factory.mktemp("airspace") / "mission"
    result = run(["plan", EXAMPLES / "sensors.csv", "--uavs", 3, "--no-fly", EXAMPLES / "zones.geojson",
                  "--fence", EXAMPLES / "fence.geojson", "--zone-buffer", 25, "--plot", "--out", out])
    return result, out


def test_every_leg_of_every_written_plan_is_clear(example):
    result, out = example
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "plan.json").read_text())
    frame = LocalFrame(doc["home"]["lat"], doc["home"]["lon"])
    zones = [p for f in json.loads((EXAMPLES / "zones.geojson").read_text())["features"]
             for p in _local(frame, f["geometry"])]
    fence = _local(frame, json.loads((EXAMPLES / "fence.geojson").read_text())["features"][0]["geometry"])[0]
    keep_out = [z.buffer(25) for z in zones]  # round buffers, as a user would draw them
    inside = fence.buffer(-25)
    lines = _flown_polylines(out, frame)
    assert len(lines) == 3
    crossing_if_straight = 0
    for pts in lines:
        for a, b in zip(pts[:-1], pts[1:]):
            leg = LineString([a, b])
            assert not any(leg.intersects(z) for z in keep_out)
            assert inside.covers(leg)
        hover = pts[1:-1]
        crossing_if_straight += sum(LineString([a, b]).intersects(z) for z in zones
                                    for a, b in zip(hover[:-1], hover[1:]))
    assert doc["airspace"]["ok"] and doc["airspace"]["buffer_m"] == 25
    assert (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(doc["airspace"]["zones"]) == 10 and doc["airspace"]["fence"]["name"] == "Permitted area"
    assert sum(doc["airspace"]["detour_m"]) > 0
    # every sensor served, those inside zones included
    assert doc["sensors_served"]["ok"] and doc["sensors_served"]["served"] == 120
    plan = json.loads((out / "uav-1.plan").read_text())
    assert len(plan["geoFence"]["polygons"]) == 11
    assert plan["geoFence"]["polygons"][0]["inclusion"] is True
    assert all(p["inclusion"] is False and p["version"] == 1 for p in plan["geoFence"]["polygons"][1:])


def test_the_example_has_sensors_inside_zones_and_zones_in_the_way():
    frame_doc = json.loads((EXAMPLES / "zones.geojson").read_text())
    import csv

    rows = list(csv.DictReader(open(EXAMPLES / "sensors.csv")))
    lat = np.array([float(r["lat"]) for r in rows])
    lon = np.array([float(r["lon"]) for r in rows])
    frame = LocalFrame(float(np.mean([lat.min(), lat.max()])), float(np.mean([lon.min(), lon.max()])))
    zones = [p for f in frame_doc["features"] for p in _local(frame, f["geometry"])]
    xy = frame.to_local(lat, lon)
    assert sum(any(z.contains(Point(*p)) for z in zones) for p in xy) >= 5


def _field(tmp_path, zone_ring, sensors=None):
    s = tmp_path / "s.csv"
    s.write_text(sensors or "id,lat,lon,data_mbit\nA,47.600,9.400,20\nB,47.601,9.402,20\nC,47.605,9.405,20\n")
    z = tmp_path / "z.geojson"
    z.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "lake"}, "geometry": {"type": "Polygon", "coordinates": [zone_ring]}}]}))
    return s, z


def test_an_unreachable_sensor_is_refused_by_name_and_skipped_on_request(tmp_path):
    big = [[9.390, 47.6025], [9.420, 47.6025], [9.420, 47.620], [9.390, 47.620], [9.390, 47.6025]]
    s, z = _field(tmp_path, big)
    out = tmp_path / "m"
    r = run(["plan", s, "--uavs", 1, "--home", "47.598,9.400", "--radius", 150, "--no-fly", z, "--out", out])
    assert r.exit_code == 2 and not out.exists()
    assert "sensor 'C'" in r.output and "nearest allowed point is" in r.output and "--skip-unreachable" in r.output
    r = run(["plan", s, "--uavs", 1, "--home", "47.598,9.400", "--radius", 150, "--no-fly", z, "--skip-unreachable", "--out", out])
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "plan.json").read_text())
    assert [k["id"] for k in doc["airspace"]["skipped"]] == ["C"]
    assert doc["airspace"]["skipped"][0]["distance_to_allowed_m"] > 100
    assert doc["sensors_served"]["ok"] and doc["sensors_served"]["total"] == 2


@pytest.mark.parametrize("home, why", [("47.6035,9.4035", "inside keep-out zone 'lake'"),
                                       ("47.60288,9.4035", "inside the 20 m --zone-buffer"),
                                       # 26 m off the corner, inside the mitred buffer only (round: 22 m)
                                       ("47.604168,9.404249", "corners are mitred")])
def test_a_home_in_a_zone_or_its_buffer_is_refused(tmp_path, home, why):
    ring = [[9.403, 47.603], [9.404, 47.603], [9.404, 47.604], [9.403, 47.604], [9.403, 47.603]]
    s, z = _field(tmp_path, ring)
    out = tmp_path / "m"
    r = run(["plan", s, "--home", home, "--no-fly", z, "--out", out])
    assert r.exit_code == 2 and why in r.output and str(z) in r.output and not out.exists()


def test_a_home_outside_the_fence_is_refused(tmp_path):
    ring = [[9.399, 47.599], [9.406, 47.599], [9.406, 47.606], [9.399, 47.606], [9.399, 47.599]]
    s, z = _field(tmp_path, ring)
    out = tmp_path / "m"
    r = run(["plan", s, "--home", "47.590,9.400", "--fence", z, "--out", out])
    assert r.exit_code == 2 and "outside the fence 'lake'" in r.output and not out.exists()


def test_a_bad_zone_file_writes_nothing(tmp_path):
    s, z = _field(tmp_path, [[9.40, 47.60], [9.41, 47.61], [9.41, 47.60], [9.40, 47.61], [9.40, 47.60]])
    out = tmp_path / "m"
    r = run(["plan", s, "--no-fly", z, "--out", out])
    assert r.exit_code == 2 and "features[0]" in r.output and "Self-intersection" in r.output and not out.exists()
    assert len(r.output.strip().splitlines()) == 1


def test_battery_sorties_fly_their_pad_legs_round_the_zones(tmp_path):
    """At 100 Wh the drones fly several sorties; the legs the cut adds to and from the pad once ran straight
    across zones and the plan was refused (exit 3). Every sortie file's legs are now clear, checked with shapely."""
    out = tmp_path / "m"
    r = run(["plan", EXAMPLES / "sensors.csv", "-k", 3, "--no-fly", EXAMPLES / "zones.geojson",
             "--fence", EXAMPLES / "fence.geojson", "--battery-wh", 100, "--out", out])
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "plan.json").read_text())
    assert doc["checks"]["ok"] and doc["airspace"]["ok"] and doc["energy"]["swaps"] >= 1
    frame = LocalFrame(doc["home"]["lat"], doc["home"]["lon"])
    keep_out = [p.buffer(20) for f in json.loads((EXAMPLES / "zones.geojson").read_text())["features"]
                for p in _local(frame, f["geometry"])]
    inside = _local(frame, json.loads((EXAMPLES / "fence.geojson").read_text())["features"][0]["geometry"])[0] \
        .buffer(-20)
    sorties = [Path(s["file"]).name for u in doc["uavs"] for s in u["sorties"]]
    assert any("-2.plan" in f for f in sorties)
    lines = _flown_polylines(out, frame)
    assert len(lines) == len(sorties) == len(list(out.glob("uav-*.plan")))
    for pts in lines:
        for a, b in zip(pts[:-1], pts[1:]):
            leg = LineString([a, b])
            assert not any(leg.intersects(z) for z in keep_out) and inside.covers(leg)


def test_the_airspace_check_refuses_a_plan_that_was_not_fitted_and_force_writes_it(tmp_path, monkeypatch):
    import gcs.mission.airspace_stage as stage

    monkeypatch.setattr(stage, "fit_plan", lambda sa, problem, plan, reroute: (plan, sa))  # skip the stage
    args = ["plan", EXAMPLES / "sensors.csv", "-k", 3, "--no-fly", EXAMPLES / "zones.geojson",
            "--fence", EXAMPLES / "fence.geojson"]
    out = tmp_path / "m"
    r = run(args + ["--out", out])
    assert r.exit_code == 3 and "airspace: drone" in r.output and "buffer" in r.output and not out.exists()
    r = run(args + ["--out", out, "--force"])
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "plan.json").read_text())
    assert doc["checks"]["ok"] is False and doc["airspace"]["ok"] is False
    assert any(f.startswith("airspace: drone") for f in doc["checks"]["failures"])
