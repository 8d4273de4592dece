"""gcs fly: the completion-time measurement (pure) and, through MAVSDK, flights against the SITL vehicles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.vehicle.fly import MissionClock
from gcs.field.geodesy import LocalFrame

HOME = (47.397742, 8.545594)


def _track(path_xy, speed_mps, hovers_s, climb_s, sample_s, offset_s):
    """Vehicle-clock samples (t, lat, lon, alt, speed) of a drone that climbs at home for ``climb_s``, flies
    the closed polyline ``path_xy`` (local metres, starting and ending at home) at ``speed_mps``, hovering
    ``hovers_s[i]`` at vertex i+1, then lands. Returns samples and the true mission time."""
    segments = []  # (t0, t1, p0, p1)
    t = climb_s
    for i in range(len(path_xy) - 1):
        p0, p1 = np.asarray(path_xy[i], float), np.asarray(path_xy[i + 1], float)
        dur = float(np.linalg.norm(p1 - p0)) / speed_mps
        segments.append((t, t + dur, p0, p1, speed_mps))
        t += dur
        if i < len(hovers_s) and hovers_s[i] > 0:
            segments.append((t, t + hovers_s[i], p1, p1, 0.0))
            t += hovers_s[i]
    end = t
    frame = LocalFrame(*HOME)
    samples = []
    s = offset_s
    while s < end + 20.0:
        if s < climb_s:
            xy, alt, v = np.zeros(2), 30.0 * s / climb_s, 0.0
        elif s >= end:
            xy, alt, v = np.zeros(2), max(0.0, 30.0 - 1.5 * (s - end)), 0.0
        else:
            t0, t1, p0, p1, v = next(seg for seg in segments if seg[0] <= s < seg[1])
            f = (s - t0) / (t1 - t0)
            xy, alt = p0 + f * (p1 - p0), 30.0
        lat, lon = frame.to_geodetic(xy)
        # MAVLink carries degrees x 1e7 as integers.
        samples.append((s, round(lat[0] * 1e7) / 1e7, round(lon[0] * 1e7) / 1e7, alt, v))
        s += sample_s
    return samples, end - climb_s


@pytest.mark.parametrize("sample_s,offset_s", [(0.1, 0.0), (3.7, 0.4), (9.3, 2.2)])
def test_clock_measures_departure_to_return_exactly_at_any_sample_rate(sample_s, offset_s):
    path = [(0, 0), (300, 0), (300, 400), (0, 0)]
    samples, truth = _track(path, 5.0, hovers_s=[20.0, 35.0], climb_s=12.0, sample_s=sample_s, offset_s=offset_s)
    clock = MissionClock(HOME, mission_alt_m=30.0)
    for sample in samples:
        clock.add(*sample)
    assert clock.measured_s == pytest.approx(truth, abs=0.02)
    # Distance flown is only for display: chords of the samples, at most the path length.
    assert clock.distance_m <= 1200.0 + 0.5
    assert clock.distance_m > 1200.0 * 0.9


def test_clock_ignores_reordered_samples_and_needs_a_return():
    samples, truth = _track([(0, 0), (200, 0), (0, 0)], 8.0, hovers_s=[10.0], climb_s=5.0, sample_s=1.0, offset_s=0.0)
    clock = MissionClock(HOME, mission_alt_m=30.0)
    half = len(samples) // 2
    for sample in samples[:half]:
        clock.add(*sample)
    clock.add(*samples[3])  # a late, reordered sample must not move the clock
    assert clock.start_s is not None and clock.measured_s is None
    for sample in samples[half:]:
        clock.add(*sample)
    assert clock.measured_s == pytest.approx(truth, abs=0.02)


def test_clock_does_not_start_below_mission_altitude():
    clock = MissionClock(HOME, mission_alt_m=30.0)
    frame = LocalFrame(*HOME)
    lat, lon = frame.to_geodetic([(50.0, 0.0)])
    clock.add(1.0, HOME[0], HOME[1], 10.0, 0.0)
    clock.add(2.0, float(lat[0]), float(lon[0]), 10.0, 5.0)  # drifting sideways while still climbing
    assert clock.start_s is None
    assert math.isclose(clock.distance_m, 0.0)


# ------------------------------------------------------------------- flights through MAVSDK to the mock

import json  # noqa: E402
import threading  # noqa: E402

from click.testing import CliRunner  # noqa: E402

from gcs.cli import main  # noqa: E402
from gcs.vehicle.fly import fly_missions  # noqa: E402
from gcs.field.geodesy import geodesic_distance_m  # noqa: E402
from gcs.mission.items import build_mission  # noqa: E402
from gcs.mission.plan_file import write_plan  # noqa: E402
from gcs.mission.templates import load_template  # noqa: E402
from gcs.vehicle.upload import upload_all  # noqa: E402
from gcs.vehicle.link import VehicleNotFoundError  # noqa: E402
from tests.gcs.vehicle.test_upload import bounded  # noqa: E402
from tests.mavlink_mock import MockVehicle  # noqa: E402
from tests.firmware_times import completion_s  # noqa: E402

SPEED_MPS = 8.0


def _flight_folder(path, firmware="ardupilot", routes=None):
    """Missions with known legs and hovers, and plan.json predicting their exact completion time."""
    template = load_template({"ardupilot": "ardupilot-copter", "px4": "px4-multicopter"}[firmware])
    routes = routes or {1: [(4e-3, 0.0, 90.0), (4e-3, 5e-3, 70.0)]}
    path.mkdir(parents=True, exist_ok=True)
    uavs = []
    for uav, offsets in routes.items():
        points = [(HOME[0] + dlat, HOME[1] + dlon, hover) for dlat, dlon, hover in offsets]
        write_plan(path / f"uav-{uav}.plan", build_mission(template, HOME[0], HOME[1], points, 30.0, SPEED_MPS),
                   template)
        predicted = completion_s(path / f"uav-{uav}.plan", firmware)
        uavs.append({"id": uav, "sys_id": uav, "completion_time_s": predicted})
    (path / "plan.json").write_text(json.dumps({"uavs": uavs, "kinematics": {"accel_mps2": template.accel_mps2}}))
    return path, {u["id"]: u["completion_time_s"] for u in uavs}


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_flight_is_timed_on_the_vehicle_clock_like_the_plan_predicts(tmp_path, firmware):
    folder, predicted = _flight_folder(tmp_path / "m", firmware)
    with MockVehicle((1,), firmware=firmware, home=(HOME[0], HOME[1], 488.0), speedup=100.0) as mock:
        assert bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5)).ok
        seen = []
        report = bounded(lambda: fly_missions(folder, connection=mock.url, timeout_s=60, status=seen.append), 90)
        assert report.ok, report
        (drone,) = report.drones
        assert drone.returned and drone.predicted_s == pytest.approx(predicted[1])
        assert drone.measured_s == pytest.approx(predicted[1], rel=1e-3)
        # The position-only measurement (what real autopilots get) agrees with the vehicle's own markers
        # (its arrival is extrapolated from samples while braking, its start from the command's time).
        assert drone.position_measured_s == pytest.approx(drone.measured_s, rel=5e-3)
        phases = {s.phase for s in seen}
        assert {"takeoff", "flying", "hover"} <= phases
        assert 0 < max(s.hover_remaining_s for s in seen) <= 90.0
        stops = [HOME, (HOME[0] + 4e-3, HOME[1]), (HOME[0] + 4e-3, HOME[1] + 5e-3), HOME]
        route_m = sum(float(geodesic_distance_m(*a, *b)) for a, b in zip(stops, stops[1:]))
        assert drone.distance_m == pytest.approx(route_m, rel=0.01)


def test_fly_cli_json_reports_every_drone_of_a_shared_link(tmp_path):
    routes = {1: [(3e-3, 0.0, 5.0)], 2: [(0.0, 4e-3, 9.0)], 3: [(-2e-3, -2e-3, 0.0), (-3e-3, 1e-3, 3.0)]}
    folder, predicted = _flight_folder(tmp_path / "m", "ardupilot", routes)
    with MockVehicle((1, 2, 3), firmware="ardupilot", home=(HOME[0], HOME[1], 488.0), speedup=100.0) as mock:
        assert bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5)).ok
        result = bounded(lambda: CliRunner().invoke(
            main, ["fly", str(folder), "--connection", mock.url, "--timeout", "60", "--json"]), 90)
        assert result.exit_code == 0, result.output
        doc = json.loads(result.stdout)
        assert doc["ok"] and [u["sys_id"] for u in doc["uavs"]] == [1, 2, 3]
        for u in doc["uavs"]:
            assert set(u) >= {"id", "sys_id", "predicted_s", "measured_s"}
            assert u["measured_s"] == pytest.approx(predicted[u["id"]], rel=1e-3)
            # vehicle-clock stamps are milliseconds: no float noise such as 265.29499999999996 in the document
            assert round(u["measured_s"], 3) == u["measured_s"] and round(u["landed_s"], 3) == u["landed_s"]


def test_stop_commands_return_to_launch_and_reports_interrupted(tmp_path):
    folder, _ = _flight_folder(tmp_path / "m", "px4", {1: [(2e-2, 0.0, 30.0)]})
    with MockVehicle((1,), firmware="px4", home=(HOME[0], HOME[1], 488.0), speedup=20.0) as mock:
        assert bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5)).ok
        stop = threading.Event()

        def on_status(s):
            if s.phase == "flying" and s.distance_m > 50.0:
                stop.set()

        report = bounded(lambda: fly_missions(folder, connection=mock.url, timeout_s=60, status=on_status,
                                              stop=stop), 60)
        assert report.interrupted and not report.ok
        assert not report.drones[0].returned
        assert mock.wait_for(lambda: mock.vehicle(1).mode == "RTL", 5.0)


def test_timeout_sends_the_drones_home_and_fails(tmp_path):
    folder, _ = _flight_folder(tmp_path / "m", "ardupilot", {1: [(3e-2, 0.0, 60.0)]})
    with MockVehicle((1,), firmware="ardupilot", home=(HOME[0], HOME[1], 488.0), speedup=5.0) as mock:
        assert bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5)).ok
        result = bounded(lambda: CliRunner().invoke(
            main, ["fly", str(folder), "--connection", mock.url, "--timeout", "3"]), 60)
        assert result.exit_code == 1
        assert "timed out after 3 s" in result.output
        assert mock.wait_for(lambda: mock.vehicle(1).mode == "RTL", 5.0)


def test_fly_names_a_missing_vehicle(tmp_path):
    folder, _ = _flight_folder(tmp_path / "m", "px4", {1: [(1e-3, 0.0, 1.0)], 2: [(0.0, 1e-3, 1.0)]})
    with MockVehicle((1,), firmware="px4") as mock:
        with pytest.raises(VehicleNotFoundError, match=r"system id 2 .*seen: 1\)"):
            bounded(lambda: fly_missions(folder, connection=mock.url, discovery_timeout_s=2))
        assert not mock.vehicle(1).armed


def test_a_drone_far_from_its_planned_home_is_not_armed(tmp_path):
    folder, _ = _flight_folder(tmp_path / "m", "px4", {1: [(1e-3, 0.0, 1.0)]})
    with MockVehicle((1,), firmware="px4", home=(HOME[0] + 0.01, HOME[1], 488.0)) as mock:
        assert bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5)).ok
        result = bounded(lambda: CliRunner().invoke(main, ["fly", str(folder), "--connection", mock.url,
                                                           "--timeout", "20"]), 40)
        assert result.exit_code == 1
        assert "vehicle 1 stands 1.1 km from its mission's home" in result.output
        assert f"--home {HOME[0]:.7f},{HOME[1]:.7f}" in result.output
        assert not mock.vehicle(1).armed


def test_a_drone_without_the_planned_mission_is_not_armed(tmp_path):
    folder, _ = _flight_folder(tmp_path / "m", "px4", {1: [(1e-3, 0.0, 1.0)], 2: [(0.0, 1e-3, 1.0)]})
    other, _ = _flight_folder(tmp_path / "other", "px4", {1: [(2e-3, 0.0, 1.0)], 2: [(0.0, 1e-3, 1.0)]})
    with MockVehicle((1, 2), firmware="px4", home=(HOME[0], HOME[1], 488.0)) as mock:
        assert bounded(lambda: upload_all(other, connection=mock.url, sys_ids=[1], timeout_s=5)).ok
        report = bounded(lambda: fly_missions(folder, connection=mock.url, timeout_s=20), 40)
        assert not report.ok
        errors = {d.sys_id: d.error for d in report.drones}
        assert "vehicle 1 does not hold uav-1.plan (item 2: x is" in errors[1]
        assert "vehicle 2 does not hold uav-2.plan" in errors[2] and "run gcs upload first" in errors[2]
        assert not mock.vehicle(1).armed and not mock.vehicle(2).armed


@pytest.mark.parametrize("sample_s", [0.1, 2.9])
def test_clock_times_a_route_that_passes_over_home_to_its_last_arrival(sample_s):
    path = [(0, 0), (200, 0), (-200, 0), (0, 300), (0, 0)]  # the second leg flies straight over home
    samples, truth = _track(path, 5.0, hovers_s=[10.0, 10.0, 10.0], climb_s=8.0, sample_s=sample_s, offset_s=0.3)
    clock = MissionClock(HOME, mission_alt_m=30.0)
    for sample in samples:
        clock.add(*sample)
    assert clock.measured_s == pytest.approx(truth, abs=0.02)
