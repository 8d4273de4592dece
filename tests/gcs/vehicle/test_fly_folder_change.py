"""gcs fly reads plan.json once; a later sortie's file is read when it is uploaded. A folder planned again (or
edited) in between is detected before that upload and the sortie is not flown (gcs.vehicle.targets.folder_changed)."""

from __future__ import annotations

import json

from gcs.mission.output import sha256_hex
from gcs.vehicle.targets import folder_changed, folder_seal
from tests.gcs.vehicle.test_fly_battery_swap import _fly_second


def _folder(path, mission_text="mission v1"):
    path.mkdir(exist_ok=True)
    (path / "uav-1-2.plan").write_text(mission_text)
    (path / "plan.json").write_text(json.dumps({"uavs": [], "files": [
        {"name": "uav-1-2.plan", "sha256": sha256_hex(mission_text.encode())}]}))
    return path


def test_a_folder_is_the_one_the_flight_started_with_until_a_file_changes(tmp_path):
    folder = _folder(tmp_path / "m")
    seal = folder_seal(folder)
    assert folder_changed(folder, seal) is None
    (folder / "uav-1-2.plan").write_text("mission edited")  # plan.json kept, a listed file changed
    assert "uav-1-2.plan: does not match plan.json" in folder_changed(folder, seal)
    _folder(folder, "mission v2")  # planned again: a new plan.json with its own checksums
    why = folder_changed(folder, seal)
    assert why == f"{folder / 'plan.json'} changed since gcs fly started (planned again?)"
    assert folder_seal(tmp_path / "none") is None and folder_changed(tmp_path / "none", None) is None


def test_a_later_sortie_of_a_changed_folder_is_neither_uploaded_nor_flown(tmp_path, monkeypatch):
    run, commanded = _fly_second(tmp_path, monkeypatch, 100.0, folder_check=lambda: "m/plan.json changed since gcs "
                                                                                     "fly started (planned again?)")
    assert commanded == []
    assert run.stopped == "vehicle 7 (drone 1) sortie 2: m/plan.json changed since gcs fly started (planned again?): " \
                          "not flown"
    assert run.results()[1].error == run.stopped and run.finished()
