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
