"""plan.json's collection: the sensors and a TDMA schedule that delivers every sensor's data as planned."""

import math

import pytest

from gcs.errors import GcsInputError
from gcs.mission.planning import PlanOptions, plan_mission
from tests.test_end_to_end import HOME
from tests.test_end_to_end import SENSORS_CSV as E2E_SENSORS

# the end-to-end field, with one integer id (ids keep their type in plan.json)
SENSORS_CSV = E2E_SENSORS.replace("\nG,", "\n7,")


@pytest.fixture(scope="module")
def sensors(tmp_path_factory):
    path = tmp_path_factory.mktemp("field") / "sensors.csv"
    path.write_text(SENSORS_CSV)
    return path


def _plan(sensors, **kw):
    return plan_mission(sensors, None, PlanOptions(uavs=2, home=HOME, **kw))


def test_collection_lists_every_sensor_with_position_and_data(sensors):
    doc = _plan(sensors).document
    coll = doc["collection"]
    assert doc["sensors"] == 8  # the integer count stays
    assert [s["id"] for s in coll["sensors"]] == ["A", "B", "C", "D", "E", "F", 7, "H"]
    assert coll["sensors"][1] == {"id": "B", "lat": 41.9555, "lon": -93.66, "data_mbit": 80.0}
    assert [u["sys_id"] for u in coll["uavs"]] == [1, 2]


def test_schedule_is_tdma_within_hovers_and_legs_and_delivers_the_data(sensors):
    planned = _plan(sensors)
    doc = planned.document
    per_sensor = {}
    for uav, coll in zip(doc["uavs"], doc["collection"]["uavs"]):
        sched = coll["schedule"]
        assert coll["planned_mbit"] == pytest.approx(sum(e["planned_mbit"] for e in sched), abs=1e-3)
        spans = sorted((e["start_s"], e["end_s"]) for e in sched)
        assert all(b <= a2 + 1e-3 for (_, b), (a2, _) in zip(spans, spans[1:]))  # one sensor at a time
        assert all(b <= uav["completion_time_s"] + 1e-3 for _, b in spans)
        for e in sched:
            if e["kind"] == "hover":
                assert e["end_s"] - e["start_s"] == pytest.approx(e["duration_s"], abs=2e-3)
                wp = uav["waypoints"][e["waypoint"]]
                assert e["offset_s"] + e["duration_s"] <= wp["hover_s"] + 1e-3
                assert e["sensor"] in wp["sensors"]
            else:  # the share is seconds at cruise speed; the stretch takes longer where the drone is slower
                assert 0 <= e["from_m"] < e["to_m"] or e["duration_s"] < 1e-3
                assert e["end_s"] - e["start_s"] >= e["duration_s"] - 2e-3
            per_sensor[e["sensor"]] = per_sensor.get(e["sensor"], 0.0) + e["planned_mbit"]
    for s in doc["collection"]["sensors"]:
        assert per_sensor[s["id"]] >= s["data_mbit"] * (1 - 1e-4)


def test_margin_plans_more_data_and_costs_time(sensors):
    plain, margin = _plan(sensors), _plan(sensors, margin=0.5)
    assert margin.document["collection"]["margin"] == 0.5
    assert [s["data_mbit"] for s in margin.document["collection"]["sensors"]] == \
        [s["data_mbit"] for s in plain.document["collection"]["sensors"]]  # the requirement itself
    planned = sum(u["planned_mbit"] for u in margin.document["collection"]["uavs"])
    need = sum(s["data_mbit"] for s in margin.document["collection"]["sensors"])
    assert planned >= 1.5 * need * (1 - 1e-4)
    assert margin.completion_time_s > plain.completion_time_s


@pytest.mark.parametrize("bad", [-0.1, math.nan, 11.0])
def test_a_bad_margin_is_refused(sensors, bad):
    with pytest.raises(GcsInputError, match="--margin"):
        _plan(sensors, margin=bad)


@pytest.mark.parametrize("radius, warned", [(900.0, True), (495.0, False), (None, False)])
def test_a_radius_beyond_the_link_budget_is_warned_about(tmp_path, radius, warned):
    """--radius above Eq. (12)'s ground range plans hovers the payload radio cannot hear (gcs sitl's gate is
    the same budget): say so rather than promise data that will not arrive."""
    from gcs.mission.planning import build_scenario, resolve_settings

    path = tmp_path / "s.csv"
    path.write_text("id,lat,lon,data_mbit\na,-33.86,151.20,5\nb,-33.87,151.21,5\n")
    options = PlanOptions(uavs=1, radius_m=radius)
    scenario = build_scenario(path, options, resolve_settings(options))
    said = [w for w in scenario.warnings if "--radius" in w]
    assert bool(said) == warned
    if warned:
        assert "495.7 m ground range" in said[0]
