"""Which drones of a mission folder get a mission (gcs.vehicle.targets)."""

import json

import pytest
from click.testing import CliRunner

from gcs.cli import main
from gcs.mission.plan_file import PlanFileError
from gcs.vehicle.targets import mission_targets
from tests.gcs.vehicle.test_upload import make_folder


def test_a_drone_with_nothing_to_do_is_not_a_target(tmp_path):
    # gcs plan writes no mission for an idle drone and says so in plan.json (plan_file null): upload and fly
    # must fly the others, not ask for uav-2.plan
    make_folder(tmp_path, "px4", n_points=(3,))
    doc = {"uavs": [{"id": 1, "sys_id": 1, "plan_file": "uav-1.plan", "completion_time_s": 10.0},
                    {"id": 2, "sys_id": 2, "plan_file": None, "completion_time_s": 0.0, "sorties": []}]}
    (tmp_path / "plan.json").write_text(json.dumps(doc))
    assert [t.uav_id for t in mission_targets(tmp_path)] == [1]


def _break(path, how):
    if how == "garbage":
        path.write_text("garbage{\n")
    else:
        doc = json.loads(path.read_text())
        doc["mission"]["items"][1]["params"] = [1, 2]
        path.write_text(json.dumps(doc))


@pytest.mark.parametrize("how, why", [("garbage", r"uav-2\.plan:1: not valid JSON"),
                                      ("params", r"uav-2\.plan: field 'mission\.items\[1\]\.params'")])
@pytest.mark.parametrize("with_meta", [True, False])
def test_a_broken_plan_in_a_folder_without_checksums_is_an_input_error_naming_it(tmp_path, how, why, with_meta):
    folder = make_folder(tmp_path / "m", "px4", n_points=(3, 4))
    if not with_meta:
        (folder / "plan.json").unlink()
    _break(folder / "uav-2.plan", how)
    with pytest.raises(PlanFileError, match=why):
        mission_targets(folder)


def test_gcs_upload_refuses_a_broken_plan_with_exit_2_before_looking_for_vehicles(tmp_path):
    # before: MAVSDK's importer found it once the vehicle answered, exit 1 (or "no vehicle" without one)
    folder = make_folder(tmp_path / "m", "px4", n_points=(3, 4))
    _break(folder / "uav-2.plan", "garbage")
    result = CliRunner().invoke(main, ["upload", str(folder), "--all", "--connection", "udpout://127.0.0.1:9",
                                       "--discovery-timeout", "30"])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [f"gcs: error: {folder / 'uav-2.plan'}:1: not valid JSON: "
                                                  "Expecting value"]


def test_a_broken_later_sortie_file_is_refused_too(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(3,))
    (folder / "uav-1-2.plan").write_text((folder / "uav-1.plan").read_text())
    doc = json.loads((folder / "plan.json").read_text())
    doc["uavs"][0]["sorties"] = [{"file": "uav-1.plan"}, {"file": "uav-1-2.plan"}]
    (folder / "plan.json").write_text(json.dumps(doc))
    assert len(mission_targets(folder)) == 1
    _break(folder / "uav-1-2.plan", "garbage")
    with pytest.raises(PlanFileError, match=r"uav-1-2\.plan:1"):
        mission_targets(folder)
