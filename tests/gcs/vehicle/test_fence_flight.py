"""Fences on the vehicle: ``gcs upload`` puts a plan's geoFence on a ``gcs sitl`` vehicle and reads it back
equal; a mission that keeps clear flies normally; one edited to cross a zone makes the vehicle stop and
return, and ``gcs fly`` says so."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from gcs.cli import main
from gcs.mission.geofence import FencePolygon, polygons_from_items, read_geofence
from gcs.mission.output import sha256_hex
from gcs.vehicle.fly import fly_missions
from gcs.vehicle.upload import upload_all
from tests.gcs.vehicle.test_upload import bounded
from gcs.vehicle.fence_upload import upload_fence
from gcs.vehicle.link import connect
from tests.mavlink_mock import Faults, MockVehicle

HOME = (47.397742, 8.545594)
FENCE_TYPE = 1
SENSORS = "id,lat,lon,data_mbit\nN1,47.4065,8.5456,5\nN2,47.4070,8.5475,5\nN3,47.4060,8.5440,5\n"
# a wall across the way north, 300 m long; the sensors lie beyond it
WALL = [[8.5425, 47.4010], [8.5490, 47.4010], [8.5490, 47.4030], [8.5425, 47.4030], [8.5425, 47.4010]]
AREA = [[8.535, 47.392], [8.560, 47.392], [8.560, 47.412], [8.535, 47.412], [8.535, 47.392]]


def _geojson(path, ring, name):
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": name}, "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
    return path


TEMPLATES = {"ardupilot": "ardupilot-copter", "px4": "px4-multicopter"}


@pytest.fixture
def planned(tmp_path, request):
    """The field planned for the test's ``firmware`` (ArduPilot if it names none): gcs upload refuses a plan
    made for another firmware than the vehicle's."""
    template = TEMPLATES[request.node.callspec.params.get("firmware", "ardupilot")
                         if hasattr(request.node, "callspec") else "ardupilot"]
    s = tmp_path / "s.csv"
    s.write_text(SENSORS)
    out = tmp_path / "m"
    r = CliRunner().invoke(main, ["plan", str(s), "-k", "1", "--home", f"{HOME[0]},{HOME[1]}", "--radius", "80",
                                  "--template", template,
                                  "--no-fly", str(_geojson(tmp_path / "z.geojson", WALL, "wall")),
                                  "--fence", str(_geojson(tmp_path / "f.geojson", AREA, "area")), "--out", str(out)])
    assert r.exit_code == 0, r.output
    return out


def _fence_of(mock):
    return polygons_from_items([(i.command, i.param1, i.x, i.y) for i in mock.vehicle(1).store.items(FENCE_TYPE)])


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_upload_puts_the_fence_on_the_vehicle_and_reads_it_back_equal(planned, firmware):
    with MockVehicle((1,), firmware=firmware, home=(HOME[0], HOME[1], 488.0)) as mock:
        summary = bounded(lambda: upload_all(planned, connection=mock.url, timeout_s=5))
        assert summary.ok, summary.failures
        assert summary.results[0].fence_polygons == 2
        expected = read_geofence(json.loads((planned / "uav-1.plan").read_text()))
        stored = _fence_of(mock)
        assert [p.inclusion for p in stored] == [True, False]
        assert [[(round(a, 7), round(b, 7)) for a, b in p.vertices] for p in stored] == \
               [[(round(a, 7), round(b, 7)) for a, b in p.vertices] for p in expected]


def test_the_fence_travels_the_verified_transfer_and_reads_back_equal_at_20_percent_loss():
    area = FencePolygon(True, ((47.392, 8.535), (47.392, 8.560), (47.402, 8.5612345), (47.412, 8.560),
                               (47.412, 8.535), (47.402, 8.5301234)))
    zone = FencePolygon(False, ((47.401, 8.5425), (47.401, 8.549), (47.403, 8.549), (47.403, 8.5425), (47.402, 8.541)))
    faults = Faults(drop_in=0.2, drop_out=0.2, seed=5)
    with MockVehicle((1,), firmware="px4", home=(HOME[0], HOME[1], 488.0), faults=faults) as mock, \
            connect(mock.url, retry_timeout_s=0.2) as link:
        system = link.wait_for([1], 10.0)[1]
        vertices = bounded(lambda: upload_fence(system, (area, zone), timeout_s=40.0, sdk_timeout=link.sdk_timeout,
                                                download_wait_s=0.2), 60)
        assert vertices == 11
        stored = _fence_of(mock)
        assert stored == (FencePolygon(True, tuple((round(a, 7), round(b, 7)) for a, b in area.vertices)),
                          FencePolygon(False, tuple((round(a, 7), round(b, 7)) for a, b in zone.vertices)))


def test_a_clear_mission_flies_and_one_edited_across_the_zone_stops_and_returns(planned):
    with MockVehicle((1,), firmware="ardupilot", home=(HOME[0], HOME[1], 488.0), speedup=100.0) as mock:
        assert bounded(lambda: upload_all(planned, connection=mock.url, timeout_s=5)).ok
        report = bounded(lambda: fly_missions(planned, connection=mock.url, timeout_s=60), 90)
        assert report.ok, report
        assert report.drones[0].fence_breach is None and mock.vehicle(1).fence.breached is None

        # edit the mission: drop the detour's pass-through waypoints, so the first leg runs across the wall
        plan = json.loads((planned / "uav-1.plan").read_text())
        items = plan["mission"]["items"]
        first_hover = next(i for i, it in enumerate(items) if it["command"] == 19)
        kept = [it for i, it in enumerate(items) if not (it["command"] == 16 and i < first_hover)]
        assert len(kept) < len(items)
        for n, it in enumerate(kept, 1):
            it["doJumpId"] = n
        plan["mission"]["items"] = kept
        (planned / "uav-1.plan").write_text(json.dumps(plan))
        # a deliberate edit: record it in plan.json, or upload/fly refuse the folder (gcs.mission.output)
        meta = json.loads((planned / "plan.json").read_text())
        for f in meta["files"]:
            if f["name"] == "uav-1.plan":
                f["sha256"] = sha256_hex((planned / "uav-1.plan").read_bytes())
        (planned / "plan.json").write_text(json.dumps(meta))
        assert bounded(lambda: upload_all(planned, connection=mock.url, timeout_s=5, force=True)).ok
        result = bounded(lambda: CliRunner().invoke(
            main, ["fly", str(planned), "--connection", mock.url, "--timeout", "60", "--json"]), 90)
        assert result.exit_code != 0
        doc = json.loads(result.stdout)
        (uav,) = doc["uavs"]
        assert uav["fence_breach"].startswith("Fence breach") and "returned to launch" in uav["error"]
        assert uav["landed"] and uav["measured_s"] is None
        # the mock carries no payload radio: no sensor is called short of data nobody measured
        assert "sensors" not in doc and "shortfalls" not in doc and "collected_mbit" not in uav
        assert "gcs: data not measured: no vehicle sent payload reports" in result.output
        assert "shortfall" not in result.output
        vehicle = mock.vehicle(1)
        assert vehicle.fence.breached == "exclusion polygon 1" and vehicle.mode == "RTL"
        assert vehicle.flight.landed
