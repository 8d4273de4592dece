"""--speed auto makes a whole plan per candidate speed (tens of seconds on the bundled example): the search
reports each one, which the CLI draws as a progress bar on a terminal."""

from types import SimpleNamespace

import gcs.mission.endurance as endurance
from gcs.mission.planning import PlanOptions
from gcs.mission.templates import load_template
from gcs.mission.energy_block import energy_with_overrides


def _fake_plans(monkeypatch):
    """try_plan without planning: T falls with speed up to 12 m/s, and 7 m/s does not fit."""
    def fake(sensors_path, options):
        v = options.speed_mps
        if abs(v - 7.0) < 0.5:
            return None, "short"
        return SimpleNamespace(energy_plan=SimpleNamespace(completion_time_s=1000.0 + abs(v - 12.0))), None
    monkeypatch.setattr(endurance, "try_plan", fake)


def test_speed_auto_reports_every_candidate_once_in_order(monkeypatch):
    _fake_plans(monkeypatch)
    template = load_template("ardupilot-copter")
    speeds = endurance.speed_candidates(template, energy_with_overrides(template.energy, None, None))
    calls = []
    v, _ = endurance.auto_speed("field.csv", PlanOptions(uavs=1), progress=lambda done, total: calls.append((done, total)))
    assert calls == [(i, len(speeds)) for i in range(1, len(speeds) + 1)]
    assert v == min(speeds, key=lambda s: abs(s - 12.0))


def test_plan_auto_passes_progress_through_for_speed_auto(monkeypatch):
    _fake_plans(monkeypatch)
    calls = []
    endurance.plan_auto("field.csv", PlanOptions(uavs=1, speed_mps="auto"), progress=lambda d, t: calls.append(d))
    assert calls and calls == list(range(1, len(calls) + 1))


def _fleet_plans(monkeypatch, fits_from: int):
    """try_plan without planning: k drones on one battery each fit from ``fits_from`` on."""
    def fake(sensors_path, options):
        if options.uavs < fits_from:
            return None, "short"
        return SimpleNamespace(energy_plan=None), None
    monkeypatch.setattr(endurance, "try_plan", fake)


def test_uavs_auto_reports_each_fleet_size_tried_and_closes_at_the_end(monkeypatch):
    _fleet_plans(monkeypatch, fits_from=3)
    calls = []
    k, _ = endurance.auto_uavs("field.csv", PlanOptions(uavs=1), max_uavs=6, progress=lambda d, t: calls.append((d, t)))
    assert k == 3
    done = [d for d, _ in calls]
    assert {t for _, t in calls} == {6} and done == sorted(done) and done[-1] == 6  # the bar ends full
    assert 3 <= len(calls) - 1 <= 6 and max(done[:-1]) < 6  # one call per fleet size tried, then the close


def test_uavs_auto_closes_its_progress_when_no_fleet_fits(monkeypatch):
    import pytest
    from gcs.errors import GcsEnergyError

    _fleet_plans(monkeypatch, fits_from=99)
    calls = []
    with pytest.raises(GcsEnergyError):
        endurance.auto_uavs("field.csv", PlanOptions(uavs=1), max_uavs=3, progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (3, 3)


def test_plan_auto_passes_progress_through_for_uavs_auto(monkeypatch):
    _fleet_plans(monkeypatch, fits_from=2)
    monkeypatch.setattr(endurance, "_cruise_too_slow", lambda *a: None)
    calls = []
    endurance.plan_auto("field.csv", PlanOptions(uavs="auto", max_uavs=4), progress=lambda d, t: calls.append((d, t)))
    assert calls and calls[-1] == (4, 4)
