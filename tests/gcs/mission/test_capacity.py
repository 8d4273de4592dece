"""The autopilot's storage at plan time (gcs.mission.capacity) and at upload (MAV_MISSION_NO_SPACE), with the
simulated PX4 enforcing its own 64-item fence storage (sitl.mission_store.FENCE_CAPACITY)."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

from click.testing import CliRunner

from gcs.cli import main
from gcs.mission.capacity import storage_findings
from gcs.mission.geofence import FencePolygon
from gcs.mission.templates import load_template
from gcs.vehicle.upload import upload_all
from tests.gcs.vehicle.test_fence_flight import HOME, SENSORS
from tests.gcs.vehicle.test_upload import bounded
from tests.mavlink_mock import MockVehicle


def _mission(n):
    return SimpleNamespace(upload_items=lambda: tuple(range(n)))


def _polygon(n):
    return FencePolygon(False, tuple((HOME[0] + 1e-4 * math.sin(k), HOME[1] + 1e-4 * math.cos(k)) for k in range(n)))


def test_px4_refuses_a_fence_over_its_64_items_and_warns_of_a_mission_over_500():
    px4 = load_template("px4-multicopter")
    assert storage_findings(px4, [("uav-1", _mission(500))], [_polygon(30), _polygon(34)]) == ([], [])
    refusals, warnings = storage_findings(px4, [("uav-2", _mission(501))], [_polygon(30), _polygon(35)])
    assert len(refusals) == 1 and "65 vertices in 2 polygon(s), more than PX4 stores (64" in refusals[0]
    assert len(warnings) == 1 and warnings[0].startswith("uav-2.plan has 501 mission items, more than PX4 stores (500")


def test_ardupilot_refuses_a_polygon_of_more_than_255_vertices_and_warns_over_700_items():
    ap = load_template("ardupilot-copter")
    assert storage_findings(ap, [("uav-1", _mission(700))], [_polygon(255)]) == ([], [])
    refusals, warnings = storage_findings(ap, [("uav-1", _mission(701))], [_polygon(20), _polygon(256)])
    assert refusals == [refusals[0]] and refusals[0].startswith("fence polygon 2 has 256 vertices")
    assert len(warnings) == 1 and "uav-1.plan has 701" in warnings[0]
    assert storage_findings(load_template("paper"), [("uav-1", _mission(10 ** 5))], [_polygon(999)]) == ([], [])


def _zone(path, n):
    ring = [[HOME[1] + 0.004 + 2e-4 * math.cos(2 * math.pi * k / n), HOME[0] - 0.004 + 2e-4 * math.sin(2 * math.pi * k / n)]
            for k in range(n)]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
                                "geometry": {"type": "Polygon", "coordinates": [ring + [ring[0]]]}}]}))
    return path


def _plan(tmp_path, *extra):
    s = tmp_path / "s.csv"
    s.write_text(SENSORS)
    return CliRunner().invoke(main, ["plan", str(s), "-k", "1", "--home", f"{HOME[0]},{HOME[1]}", "--radius", "80",
                                     "--template", "px4-multicopter", "--no-fly", str(_zone(tmp_path / "z.geojson", 70)),
                                     "--out", str(tmp_path / "m"), *extra])


def test_gcs_plan_refuses_a_fence_px4_cannot_store_and_the_vehicle_says_no_space_when_forced(tmp_path):
    refused = _plan(tmp_path)
    assert refused.exit_code == 3 and not (tmp_path / "m").exists()
    assert "storage: the fence (--fence and --no-fly, in every .plan) has 70 vertices" in refused.stderr
    forced = _plan(tmp_path, "--force")
    assert forced.exit_code == 0, forced.output
    assert "more than PX4 stores (64" in forced.stderr
    with MockVehicle((1,), firmware="px4") as mock:  # PX4's own 64-item fence storage
        summary = bounded(lambda: upload_all(tmp_path / "m", connection=mock.url, timeout_s=10))
        assert not summary.ok
        (err,) = summary.failures
        assert str(err).startswith("vehicle 1: fence: vehicle rejected the fence: MISSION_ACK MAV_MISSION_NO_SPACE "
                                   "(the vehicle's storage holds fewer items")
        assert "\n" not in str(err)
        assert mock.vehicle(1).store.items(1) == ()
