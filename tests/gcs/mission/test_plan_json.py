"""plan.json agrees with the mission files it sits next to, and with plan.geojson."""

import json
import math
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given, settings, strategies as st

from gcs.cli import main
from gcs.mission.geojson_out import split_antimeridian

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "sensors.csv"

LOITER_TIME, WAYPOINT, TAKEOFF, CHANGE_SPEED = 19, 16, 22, 178


def _plan(tmp_path, sensors, *args):
    out = tmp_path / "m"
    result = CliRunner().invoke(main, ["plan", str(sensors), "--out", str(out), *map(str, args)])
    assert result.exit_code == 0, result.output
    return json.loads((out / "plan.json").read_text()), out


@pytest.fixture(scope="module")
def ardupilot(tmp_path_factory):
    return _plan(tmp_path_factory.mktemp("ap"), EXAMPLE, "--uavs", 3)


def _route_items(plan_file: Path):
    qgc = json.loads(plan_file.read_text())
    return qgc, [it for it in qgc["mission"]["items"] if it["command"] in (LOITER_TIME, WAYPOINT)]


def test_loiter_totals_equal_the_rounded_hover_totals(ardupilot):
    doc, out = ardupilot
    for u in doc["uavs"]:
        _, items = _route_items(out / u["plan_file"])
        loiter = sum(it["params"][0] for it in items if it["command"] == LOITER_TIME)
        assert loiter == u["hover_time_s"]  # ArduPilot: whole seconds both sides, so exactly
        assert all(float(w["hover_s"]).is_integer() for w in u["waypoints"])
        assert sum(w["hover_s"] for w in u["waypoints"]) == pytest.approx(u["hover_time_s"], abs=1e-6)


def test_waypoints_match_the_plan_files_item_by_item(ardupilot):
    doc, out = ardupilot
    for u in doc["uavs"]:
        qgc, items = _route_items(out / u["plan_file"])
        assert len(items) == len(u["waypoints"])
        for it, w in zip(items, u["waypoints"]):
            assert it["params"][4] == pytest.approx(w["lat"], abs=1e-7)
            assert it["params"][5] == pytest.approx(w["lon"], abs=1e-7)
            assert it["params"][6] == pytest.approx(w["alt_m"])
            assert it["frame"] == 3
            assert (it["command"] == LOITER_TIME) == (w["hover_s"] > 0)
            if it["command"] == LOITER_TIME:
                assert it["params"][0] == w["hover_s"]
        home = qgc["mission"]["plannedHomePosition"]
        assert home[:2] == pytest.approx([u["pad"]["lat"], u["pad"]["lon"]], abs=1e-7)  # its own launch pad
        speeds = [it["params"][1] for it in qgc["mission"]["items"] if it["command"] == CHANGE_SPEED]
        assert speeds == [doc["params"]["speed_mps"]]
        takeoff = [it for it in qgc["mission"]["items"] if it["command"] == TAKEOFF]
        assert len(takeoff) == 1 and takeoff[0]["params"][6] == pytest.approx(u["altitude_m"])  # its own layer


def test_times_are_the_timed_flights(ardupilot):
    """completion = moving (climb, accelerations) + hovers + wait; the paper's Eq. (18) time is ideal_time_s;
    the climb alone makes the flight at least altitude / climb_mps longer than the ideal."""
    doc, _ = ardupilot
    v = doc["params"]["speed_mps"]
    climb = doc["kinematics"]["climb_mps"]
    for u in doc["uavs"]:
        assert u["ideal_time_s"] == pytest.approx(u["length_m"] / v + u["hover_time_s"], abs=2e-3)
        assert u["completion_time_s"] == pytest.approx(u["flight_time_s"] + u["hover_time_s"] + u["start_delay_s"],
                                                       abs=2e-3)
        assert u["completion_time_s"] >= u["ideal_time_s"] + u["altitude_m"] / climb - 1e-3
        assert u["landed_s"] > u["completion_time_s"]
    assert doc["completion_time_s"] == max(u["completion_time_s"] for u in doc["uavs"])
    assert doc["ratio_to_bound"] == pytest.approx(doc["completion_time_s"] / doc["lower_bound_s"], rel=1e-3)
    assert doc["ratio_to_bound"] >= 1.0


def test_every_sensor_appears_once_per_service_and_ids_are_the_users(ardupilot):
    doc, _ = ardupilot
    ids = {w_id for u in doc["uavs"] for w in u["waypoints"] for w_id in w["sensors"]}
    ids |= {s for u in doc["uavs"] for s in u["collected_in_flight"]}
    assert ids == {f"S{i:03d}" for i in range(1, 121)}


def test_geojson_agrees_with_plan_json(ardupilot):
    doc, out = ardupilot
    gj = json.loads((out / "plan.geojson").read_text())
    assert gj["type"] == "FeatureCollection"
    kinds = [f["properties"]["kind"] for f in gj["features"]]
    assert kinds.count("sensor") == 120 and kinds.count("home") == 1
    routes = [f for f in gj["features"] if f["properties"]["kind"] == "route"]
    assert len(routes) == len(doc["uavs"])
    for f, u in zip(routes, doc["uavs"]):
        line = f["geometry"]["coordinates"]
        assert line[0] == line[-1] == pytest.approx([u["pad"]["lon"], u["pad"]["lat"]])
        flat = [c for p in line[1:-1] for c in p]
        assert flat == pytest.approx([c for w in u["waypoints"] for c in (w["lon"], w["lat"])], abs=1e-8)
    hovers = [f for f in gj["features"] if f["properties"]["kind"] == "hover"]
    assert {f["properties"]["radius_m"] for f in hovers} == {doc["params"]["radius_used_m"]}
    assert all(f["properties"]["hover_s"] > 0 for f in hovers)
    through = [f for f in gj["features"] if f["properties"]["kind"] == "waypoint"]
    assert all(f["properties"]["hover_s"] == 0 for f in through)
    assert len(hovers) == sum(u["hover_points"] for u in doc["uavs"])
    assert len(hovers) + len(through) == sum(len(u["waypoints"]) for u in doc["uavs"])


def test_px4_hovers_agree_to_float32(tmp_path):
    doc, out = _plan(tmp_path, EXAMPLE, "--uavs", 2, "--template", "px4-multicopter", "--algorithm", "FHF",
                     "--battery-wh", 150)  # 74 Wh does not reach the field's far end and back at 5 m/s
    for u in doc["uavs"]:
        assert u["sorties"][0]["file"] == u["plan_file"]
        loiter = 0.0
        for sortie in u["sorties"]:  # a hover may be flown in parts over several sorties
            _, items = _route_items(out / sortie["file"])
            loiter += sum(it["params"][0] for it in items if it["command"] == LOITER_TIME)
        assert loiter >= u["hover_time_s"] - 1e-3  # never shorter than planned
        if len(u["sorties"]) == 1:
            assert loiter == pytest.approx(sum(w["hover_s"] for w in u["waypoints"]), abs=1e-3 * len(u["waypoints"]))
        # PX4 starts the timer inside NAV_ACC_RAD: each item is longer than the time held over its point
        held = [w["held_s"] for w in u["waypoints"] if w["hover_s"] > 0]
        assert all(w["hover_s"] > w["held_s"] for w in u["waypoints"] if w["hover_s"] > 0)
        assert sum(held) == pytest.approx(u["hover_time_s"], abs=1e-3 * len(held))


def test_across_the_antimeridian(tmp_path):
    p = tmp_path / "fiji.csv"
    p.write_text("id,lat,lon,data_mbit\n1,-16.80,179.97,20\n2,-16.81,-179.98,30\n3,-16.79,179.99,10\n"
                 "4,-16.82,-179.96,25\n")
    doc, out = _plan(tmp_path, p, "--uavs", 2, "--algorithm", "FHF")
    assert abs(abs(doc["home"]["lon"]) - 180) < 0.05  # the short way round, not near 0
    for u in doc["uavs"]:
        for w in u["waypoints"]:
            assert -180 <= w["lon"] <= 180 and abs(abs(w["lon"]) - 180) < 0.05
        # Legs are short (a few km), as they must be near the dateline.
        assert u["length_m"] < 20_000
    gj = json.loads((out / "plan.geojson").read_text())
    for f in gj["features"]:
        if f["properties"]["kind"] == "route":
            parts = f["geometry"]["coordinates"] if f["geometry"]["type"] == "MultiLineString" else \
                [f["geometry"]["coordinates"]]
            for part in parts:
                for a, b in zip(part, part[1:]):
                    assert abs(a[0] - b[0]) < 1  # no segment drawn the long way round


def test_split_antimeridian():
    parts = split_antimeridian([(179.0, 0.0), (-179.0, 2.0), (-178.0, 2.0)])
    assert parts == [[(179.0, 0.0), (180.0, 1.0)], [(-180.0, 1.0), (-179.0, 2.0), (-178.0, 2.0)]]
    assert split_antimeridian([(1.0, 1.0), (2.0, 2.0)]) == [[(1.0, 1.0), (2.0, 2.0)]]
    back = split_antimeridian([(-179.5, 5.0), (179.5, 7.0)])
    assert back[0][-1] == (-180.0, pytest.approx(6.0)) and back[1][0] == (180.0, pytest.approx(6.0))
    assert all(math.isfinite(c) for part in back for pt in part for c in pt)


def test_a_pad_on_the_antimeridian_makes_no_zero_length_piece():
    # home given as longitude 180 is written -180: the route home -> 179.997 ... -> home used to start and end
    # with a [-180, -180] piece, an invalid LineString for shapely/GDAL
    route = [(-180.0, -16.8), (179.997, -16.798), (179.99, -16.79), (-179.99, -16.79), (-180.0, -16.8)]
    parts = split_antimeridian(route)
    assert all(len(set(part)) >= 2 for part in parts)
    assert parts == [[(180.0, -16.8), (179.997, -16.798), (179.99, -16.79), (180.0, -16.79)],
                     [(-180.0, -16.79), (-179.99, -16.79), (-180.0, -16.8)]]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([-180.0, 180.0, 179.99, -179.99, 179.5, -179.5, 0.0]),
                          st.floats(-80, 80)), min_size=2, max_size=8))
def test_antimeridian_pieces_are_valid_lines(points):
    import shapely.geometry as sg

    parts = split_antimeridian(points)
    for part in parts:
        assert len(part) >= 2
        assert all(abs(b[0] - a[0]) <= 180.0 for a, b in zip(part, part[1:]))  # never the long way round
        if len(set(part)) >= 2:
            assert sg.LineString(part).is_valid
    # a piece of one point repeated only where the input itself stood still
    assert all(len(set(part)) >= 2 for part in parts) or len({(abs(x), y) for x, y in points}) < len(points)


def test_waypoints_files_load_in_mavwp_with_the_same_hovers(ardupilot):
    from pymavlink import mavwp

    doc, out = ardupilot
    for u in doc["uavs"]:
        loader = mavwp.MAVWPLoader()
        loader.load(str(out / u["waypoints_file"]))
        items = [loader.wp(i) for i in range(loader.count())]
        loiter = [it for it in items if it.command == LOITER_TIME]
        assert sum(it.param1 for it in loiter) == u["hover_time_s"]
        route = [it for it in items[1:] if it.command in (LOITER_TIME, WAYPOINT)]  # line 0 is home
        for it, w in zip(route, u["waypoints"]):
            assert it.x == pytest.approx(w["lat"], abs=1e-7) and it.y == pytest.approx(w["lon"], abs=1e-7)
        assert len(route) == len(u["waypoints"])


def test_dumps_is_the_same_json_with_a_row_per_slot():
    """A heavy-data plan has thousands of collection slots; indent=2 spread each over 14 lines (5.6 MB for
    50 Mbit, n = 120, --template paper). Now each slot, waypoint or pair is one line of the same JSON value."""
    import json
    import math

    from gcs.mission.plan_json import dumps

    slot = {"kind": "leg", "leg": 1, "to_waypoint": None, "from_m": 0.0, "to_m": 6.136, "sensor": "s8é",
            "sensor_index": 8, "start_s": 28.693, "end_s": 28.815, "duration_s": 0.123, "distance_m": 493.5,
            "planned_mbit": 0.110253}
    doc = {"completion_time_s": 1.5, "home": {"lat": -41.29, "lon": 174.78}, "warnings": [], "checks": {},
           "drones": [1, 2], "nan": math.nan, "keys": {1: "int key", True: "bool key", None: "none key"},
           "uavs": [{"id": 1, "waypoints": [{"lat": 1.0, "sensors": ["a", 3]}, {}],
                     "sorties": [[1, 2], [{"deep": [1]}]]}],
           "collection": {"uavs": [{"id": 1, "schedule": [dict(slot, leg=i) for i in range(1000)]}]}}
    text = dumps(doc)
    assert text.endswith("}\n")
    assert json.dumps(json.loads(text)) == json.dumps(json.loads(json.dumps(doc, indent=2, ensure_ascii=False)))
    lines = text.splitlines()
    assert len(lines) < 1000 + 60  # one line per slot (indent=2: over 14,000)
    assert '      {"kind": "leg", "leg": 7, "to_waypoint": null,' in text and "s8é" in text
    assert len(text) < 0.7 * len(json.dumps(doc, indent=2, ensure_ascii=False))
