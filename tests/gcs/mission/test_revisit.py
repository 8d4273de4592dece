"""gcs plan --revisit FLY.json: a second pass for exactly the sensors a flight left short."""

import json

import pytest
from click.testing import CliRunner

from gcs.cli import main

HOME = {"lat": 41.9466, "lon": -93.6632}


def _fly_json(tmp_path, rows):
    doc = {"ok": True, "uavs": [], "home": HOME, "sensors": [
        {"id": i, "lat": lat, "lon": lon, "required_mbit": need, "collected_mbit": got, "complete": got >= need,
         "complete_s": None} for i, lat, lon, need, got in rows]}
    path = tmp_path / "fly.json"
    path.write_text(json.dumps(doc))
    return path


def test_revisit_plans_the_short_sensors_for_what_they_still_hold(tmp_path):
    fly = _fly_json(tmp_path, [("A", 41.9530, -93.6700, 40.0, 40.0), ("B", 41.9555, -93.6600, 80.0, 55.5),
                               (7, 41.9480, -93.6520, 20.0, 0.0)])
    out = tmp_path / "second"
    result = CliRunner().invoke(main, ["plan", "--revisit", str(fly), "--uavs", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    plan = json.loads((out / "plan.json").read_text())
    assert plan["revisit"]["sensors"] == ["B", 7]
    assert plan["revisit"]["missing_mbit"] == pytest.approx(44.5)
    assert [(s["id"], s["data_mbit"]) for s in plan["collection"]["sensors"]] == [("B", 24.5), (7, 20.0)]
    assert plan["home"] == HOME  # the flight's home
    assert (out / "revisit-sensors.csv").read_text().splitlines()[0] == "id,lat,lon,data_mbit"
    assert (out / "uav-1.plan").exists()


@pytest.mark.parametrize("content,why", [
    ("{}", "no 'sensors' list"),
    ("not json", "not JSON"),
    ('{"ok": true, "uavs": [{"id": 1, "measured_s": 100.0}]}', "that flight measured no data"),  # no payload
])
def test_a_bad_fly_json_is_one_line(tmp_path, content, why):
    path = tmp_path / "fly.json"
    path.write_text(content)
    result = CliRunner().invoke(main, ["plan", "--revisit", str(path), "--out", str(tmp_path / "m")])
    assert result.exit_code == 2
    assert result.output.strip().splitlines()[-1].startswith("gcs: error: ") and why in result.output
    assert not (tmp_path / "m").exists()


def test_nothing_to_revisit_and_both_inputs_are_refused(tmp_path):
    fly = _fly_json(tmp_path, [("A", 41.9530, -93.6700, 40.0, 40.0)])
    result = CliRunner().invoke(main, ["plan", "--revisit", str(fly), "--out", str(tmp_path / "m")])
    assert result.exit_code == 2 and "every sensor is complete" in result.output
    result = CliRunner().invoke(main, ["plan", "examples/sensors.csv", "--revisit", str(fly),
                                       "--out", str(tmp_path / "m")])
    assert result.exit_code == 2 and "not both" in result.output
    assert not (tmp_path / "m").exists()


@pytest.mark.parametrize("row, why", [
    (("A", 91.0, -93.67, 40.0, 10.0), "sensors[1] ('A'): latitude 91 is outside"),
    (("A", 41.95, -193.67, 40.0, 10.0), "sensors[1] ('A'): longitude -193.67 is outside"),
    (("A", 41.95, -93.67, float("nan"), 10.0), "sensors[1] ('A'): required_mbit nan"),  # not 'every sensor complete'
])
def test_a_bad_sensor_in_fly_json_is_named_by_its_index_in_that_file(tmp_path, row, why):
    fly = _fly_json(tmp_path, [("ok", 41.9530, -93.6700, 4.0, 1.0), row])
    out = tmp_path / "second"
    result = CliRunner().invoke(main, ["plan", "--revisit", str(fly), "--uavs", "1", "--out", str(out)])
    assert result.exit_code == 2 and why in result.output and "fly.json" in result.output, result.output
    assert "revisit-sensors.csv" not in result.output and not out.exists()


def test_an_unreachable_revisit_sensor_is_named_in_fly_json_not_in_a_temporary_file(tmp_path):
    fly = _fly_json(tmp_path, [("done", 41.9530, -93.6700, 4.0, 4.0), ("deep", 41.9530, -93.6632, 9.0, 1.0)])
    zones = tmp_path / "zones.geojson"
    d = 0.02  # about 1.7 km round the sensor: no point within the radio range is allowed
    zones.write_text(json.dumps({"type": "Polygon", "coordinates": [[[-93.6632 - d, 41.953 - d / 4],
        [-93.6632 + d, 41.953 - d / 4], [-93.6632 + d, 41.953 + d], [-93.6632 - d, 41.953 + d],
        [-93.6632 - d, 41.953 - d / 4]]]}))
    out = tmp_path / "second"
    result = CliRunner().invoke(main, ["plan", "--revisit", str(fly), "--uavs", "1", "--no-fly", str(zones),
                                       "--out", str(out)])
    assert result.exit_code == 2 and "fly.json:sensors[1]: --no-fly: sensor 'deep'" in result.output, result.output
    assert not out.exists()
