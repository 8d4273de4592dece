"""gcs.mission.airspace_stage: zones far beyond any flight (a national no-fly file) are left out of planning
but kept for the vehicles' fence; a zone that does cover home is still refused."""

import json

import pytest

from gcs.errors import GcsInputError
from gcs.field.geodesy import LocalFrame
from gcs.mission.airspace_stage import load_airspace

HOME = (-45.5, -70.2)  # Patagonia: (lat, lon)


def _square(lon, lat, d):
    return [[lon - d, lat - d], [lon + d, lat - d], [lon + d, lat + d], [lon - d, lat + d], [lon - d, lat - d]]


def _zones(tmp_path, *squares):
    path = tmp_path / "zones.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": f"z{i}"}, "geometry": {"type": "Polygon", "coordinates": [s]}}
        for i, s in enumerate(squares)]}))
    return path


def _load(path):
    return load_airspace([path], None, None, LocalFrame(*HOME), (0.0, 0.0), "home")


@pytest.mark.parametrize("where", [(10.0, 10.0, 0.5),  # 9000 km off: beyond the box built round the zones
                                   (109.8, 45.5, 0.5)])  # the antipode: the projection folds it round home
def test_a_zone_thousands_of_km_away_does_not_block_home(tmp_path, where):
    sa = _load(_zones(tmp_path, _square(*where)))
    assert sa.out_of_reach == ("z0",)
    assert sa.airspace.zones == () and not sa.airspace.reachable((0.0, 0.0)).is_empty
    assert len(sa.source.zones) == 1  # still written to the fence and plan.json


def test_near_zones_stay_and_a_far_part_of_a_multipolygon_goes(tmp_path):
    path = tmp_path / "z.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {"name": "mixed"}, "geometry": {
        "type": "MultiPolygon", "coordinates": [[_square(-70.19, -45.49, 0.002)], [_square(10.0, 10.0, 0.5)]]}}))
    sa = _load(path)
    assert sa.out_of_reach == ("mixed",)
    assert len(sa.airspace.zones) == 1 and sa.airspace.zones[0].shape.geom_type == "Polygon"
    assert sa.airspace.zones[0].shape.distance(__import__("shapely").Point(0, 0)) < 2000


def test_a_huge_zone_round_home_is_still_refused(tmp_path):
    with pytest.raises(GcsInputError, match="inside keep-out zone 'z0'"):
        _load(_zones(tmp_path, _square(-70.2, -45.5, 12.0)))  # vertices > 1000 km away, home inside


def test_a_sensor_outside_the_fence_is_blamed_on_the_fence_and_one_in_a_zone_on_the_zone(tmp_path):
    """The refusal names the option that keeps the sensor out (it used to say --no-fly for a fence-only run)."""
    from click.testing import CliRunner

    from gcs.cli import main

    lat, lon = HOME

    def plan(rows, *args):
        sensors = tmp_path / f"s{len(args)}.csv"
        sensors.write_text("id,lat,lon,data_mbit\n" + "".join(f"{n},{a},{b},5\n" for n, a, b in rows))
        out = tmp_path / f"out{len(args)}"
        got = CliRunner().invoke(main, ["plan", str(sensors), "--uavs", "1", "--home", f"{lat},{lon}",
                                        "--radius", "100", "--out", str(out), *map(str, args)])
        assert got.exit_code == 2 and not out.exists(), got.output
        return got.output

    fence = tmp_path / "fence.geojson"
    fence.write_text(json.dumps({"type": "Polygon", "coordinates": [_square(lon, lat, 0.01)]}))
    said = plan([("in", lat, lon + 0.002), ("out", lat, lon + 0.05)], "--fence", fence)
    assert "--fence: sensor 'out' (outside the fence)" in said
    zones = _zones(tmp_path, _square(lon, lat + 0.01, 0.005))
    said = plan([("in", lat, lon + 0.002), ("zoned", lat + 0.007, lon)], "--no-fly", zones, "--fence", fence)
    assert "--no-fly: sensor 'zoned' (inside keep-out zone 'z0')" in said


def test_zones_no_route_comes_near_leave_the_plan_as_without_them(tmp_path):
    """A file of far zones (30-60 km off) is left out of planning: the plan is the zone-free one (the airspace
    fit used to re-plan it: 430.2 s became 428.7 s here, 507.2 s became 573.6 s on another field, and 300 such
    zones took 1.2 GB and minutes), the zones still go to the fence."""
    from gcs.mission.planning import PlanOptions, plan_mission

    lat, lon = HOME
    sensors = tmp_path / "s.csv"
    sensors.write_text("id,lat,lon,data_mbit\n" + "".join(
        f"s{i},{lat + 0.006 * ((i * 7) % 5 - 2)},{lon + 0.008 * ((i * 3) % 5 - 2)},{2 + i}\n" for i in range(10)))
    zones = _zones(tmp_path, *[_square(lon + 0.4 * (i + 1), lat, 0.01) for i in range(2)])
    base = PlanOptions(uavs=2, home=HOME)
    with_zones = plan_mission(sensors, None, PlanOptions(uavs=2, home=HOME, no_fly=(str(zones),)))
    without = plan_mission(sensors, None, base)
    assert with_zones.document["airspace"]["zones_planned"] == 0 and len(with_zones.document["airspace"]["zones"]) == 2
    assert with_zones.document["completion_time_s"] == without.document["completion_time_s"]
