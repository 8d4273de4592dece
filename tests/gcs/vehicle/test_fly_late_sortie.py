"""A sortie started late, within --max-late, is re-checked for separation against the other drones' flights as
they now fly (gcs.mission.sortie_recheck): held on its pad until a start that keeps it, or not flown, with one
line. The check itself on a written folder; gcs fly's side on SortieRun with a fake vehicle and recheck."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from gcs.cli import main
from gcs.mission.sortie_recheck import LateCheck, clear_start, folder_flights
from gcs.mission.sortie_separation import timeline_at
from planner.model.separation import separation
from tests.gcs.vehicle.test_fly_battery_swap import _fly_second
from tests.test_end_to_end import HOME, SENSORS_CSV


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    # 25 Wh packs on px4-multicopter: drone 1 flies two sorties (the second planned at 475.5 s with S-curve
    # ramps, MPC_JERK_AUTO; 298.4 s before jerk limits), drone 2 one
    tmp = tmp_path_factory.mktemp("late")
    (tmp / "sensors.csv").write_text(SENSORS_CSV)
    r = CliRunner().invoke(main, ["plan", str(tmp / "sensors.csv"), "--uavs", "2", "--home", f"{HOME[0]},{HOME[1]}",
                                  "--template", "px4-multicopter", "--battery-wh", "25", "--out", str(tmp / "m")])
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp / "m" / "plan.json").read_text())
    assert [len(u["sorties"]) for u in doc["uavs"]] == [2, 1]
    return tmp / "m", doc


def _separated(ff, starts):
    lines = [timeline_at([(f, at) for f, at in zip(ff.flights[u], starts[u]) if at is not None]) for u in sorted(ff.flights)]
    return separation(lines, ff.d_min_m, ff.d_min_vertical_m)


def test_at_the_planned_starts_the_rebuilt_flights_keep_the_plans_separation(folder):
    path, doc = folder
    ff = folder_flights(path)
    planned = doc["uavs"][0]["sorties"][1]["start_s"]
    assert ff.planned == {1: (0.0, planned), 2: (0.0,)}
    assert clear_start(ff, 1, 2, planned, planned + 10.0, {}) == LateCheck(planned, None, 0.0)
    assert _separated(ff, ff.planned).min_horizontal_m == pytest.approx(doc["separation"]["min_horizontal_m"], abs=0.05)


def test_a_late_start_that_meets_another_drone_is_held_until_clear_or_refused(folder):
    path, doc = folder
    ff = folder_flights(path)
    planned = doc["uavs"][0]["sorties"][1]["start_s"]
    late = planned + 1.5  # drone 1 landed late; drone 2 had started 200 s late (its own lateness, planted)
    check = clear_start(ff, 1, 2, late, planned + 10.0, {2: [200.0]})
    assert check.conflict.startswith(f"at a start of t = {late:.1f} s it comes within ")
    assert "of drone 2 at t = " in check.conflict and "(d_min 100 m, d_min_vertical 10 m)" in check.conflict
    assert check.start_s is not None and check.held_s >= 1.0 and check.start_s == pytest.approx(late + check.held_s)
    # the independent check agrees: the late start loses separation, the held one keeps it
    assert not _separated(ff, {1: [0.0, late], 2: [200.0]}).ok
    assert _separated(ff, {1: [0.0, check.start_s], 2: [200.0]}).ok
    # drone 2 208 s late: no start within --max-late 10 s clears it
    refused = clear_start(ff, 1, 2, late, planned + 10.0, {2: [208.0]})
    assert refused.start_s is None and "of drone 2" in refused.conflict
    # a drone that will not fly is no conflict
    assert clear_start(ff, 1, 2, late, planned + 10.0, {2: [None]}).conflict is None


def _recheck(result, calls):
    def recheck(uav_id, sortie, earliest_s, latest_s):
        calls.append((uav_id, sortie, round(earliest_s, 3), round(latest_s, 3)))
        return result
    return recheck


def test_gcs_fly_holds_a_late_sortie_on_its_pad_until_its_clear_start(tmp_path, monkeypatch):
    calls = []
    # landed at 185 s: with the 120 s swap it starts at 305 s, 7 s after its planned 298 s
    run, commanded = _fly_second(tmp_path, monkeypatch, 100.0, landed_v=1185.0, rate=4.0,
                                 recheck=_recheck(LateCheck(309.0, "at a start of t = 305.0 s it comes within 80.0 m "
                                                                   "of drone 2", 4.0), calls))
    assert calls == [(1, 2, 305.0, 308.0)]  # re-checked from its late start up to planned + --max-late
    assert commanded == ["upload", "arm", "start"] and run.stopped is None
    assert run.starts_s == [0.0, 309.0]  # what the other drones' re-checks now see
    second = run.results()[1]
    assert second.held_s == 4.0 and "within 80.0 m of drone 2" in second.hold


def test_gcs_fly_refuses_a_late_sortie_no_start_within_max_late_separates(tmp_path, monkeypatch):
    calls = []
    run, commanded = _fly_second(tmp_path, monkeypatch, 100.0, landed_v=1185.0,
                                 recheck=_recheck(LateCheck(None, "at a start of t = 305.0 s it comes within 80.0 m "
                                                                  "of drone 2", 0.0), calls))
    assert commanded == [] and run.finished()  # neither uploaded nor armed
    assert run.stopped == ("vehicle 7 (drone 1) sortie 2 would start 7.0 s late and lose separation: at a start of "
                           "t = 305.0 s it comes within 80.0 m of drone 2; no start within --max-late 10 s keeps it: "
                           "not flown")
    assert run.starts_s == [0.0, None]
    assert run.results()[1].error == run.stopped


def test_an_on_time_sortie_is_not_rechecked(tmp_path, monkeypatch):
    calls = []
    run, commanded = _fly_second(tmp_path, monkeypatch, 100.0, recheck=_recheck(None, calls))
    assert calls == [] and commanded == ["upload", "arm", "start"]


def test_the_report_says_how_long_a_sortie_was_held_and_why():
    from gcs.cli.fly_sorties import sortie_lines, sorties_json
    from gcs.vehicle.fly_report import DroneResult
    from gcs.vehicle.sortie_run import SortieResult

    flown = DroneResult(1, 7, 327.0, 327.5, 1000.0, True, True, landed_s=360.0)
    s = SortieResult(2, "uav-1-2.plan", 298.0, 309.0, 662.0, 669.0, flown, None, 4.0, "at a start of t = 305.0 s ...")
    d = DroneResult(1, 7, 625.0, 636.5, 2000.0, True, True, sorties=(s,))
    (line,) = sortie_lines([d])
    assert line == ("drone 1 sortie 2 (uav-1-2.plan): start 309.0 s (planned 298.0 s, +11.0 s late), landed 669.0 s "
                    "(planned 662.0 s); held 4.0 s on its pad for separation: at a start of t = 305.0 s ...")
    (row,) = sorties_json(d)["sorties"]
    assert row["held_s"] == 4.0 and row["hold"].startswith("at a start of t = 305.0 s") and row["late_s"] == 11.0
