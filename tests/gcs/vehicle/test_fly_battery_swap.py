"""gcs fly checks the battery swap before arming a later sortie (gcs.vehicle.battery_check): a vehicle that reports
less charge than plan.json says the sortie needs above its reserve does not fly it, with one line naming the drone
and the sortie. Tested on SortieRun with a fake vehicle (no MAVLink, no sitl flight)."""

from __future__ import annotations

import threading
import time

import pytest

from gcs.vehicle import sortie_run as sortie_run_module
from gcs.vehicle import upload as upload_module
from gcs.vehicle.battery_check import BatteryNeed, battery_need
from gcs.vehicle.fly_report import DroneResult
from gcs.vehicle.sortie_clock import VehicleClock
from gcs.vehicle.sortie_run import SortieRun
from gcs.vehicle.targets import MissionTarget

#: plan.json of the 25 Wh test field (tests/gcs/vehicle/test_fly_sorties.py): sortie 2 needs 21.123 Wh
NEED = battery_need({"params": {"battery_wh": 25.0, "reserve_fraction": 0.15, "battery_swap_s": 120.0}})


def test_the_charge_a_sortie_needs_is_its_energy_above_the_reserve():
    assert NEED == BatteryNeed(25.0, 0.15)
    assert NEED.needed_pct(21.123) == pytest.approx(99.49, abs=0.01)
    assert battery_need(None) is None and battery_need({"params": {"battery_wh": None}}) is None


class _Energy:
    failsafe = None


class _Landed:
    """Sortie 1 after its landing: started at vehicle time 1000 s, landed at ``landed_v``; the vehicle clock reads
    ``now_v`` now and runs at ``rate`` (default: already past sortie 2's arming time, so nothing waits on a wall
    clock)."""

    def __init__(self, target, landed_v: float = 1175.0, now_v: float = 1400.0, rate: float | None = None):
        self.target, self.markers = target, {"start": 1000.0, "landed": landed_v}
        self.vclock = VehicleClock()
        now = time.monotonic()
        rate = now_v - landed_v - 1.0 if rate is None else rate
        self.vclock.sample(now_v - rate, wall_s=now - 1.0)
        self.vclock.sample(now_v, wall_s=now)
        self.lost = self.error = None
        self.landed, self.energy = True, _Energy()

    def finished(self) -> bool:
        return True

    def close(self) -> None:
        pass

    def result(self):
        return DroneResult(1, 7, 140.0, 140.0, 1000.0, True, True, landed_s=175.0)


class _System:
    def get_system_id(self) -> int:
        return 7


def _fly_second(tmp_path, monkeypatch, charge_pct, landed_v: float = 1175.0, recheck=None, folder_check=None,
                past_start_s: float = -0.1, rate: float = 1.0):
    """Sortie 2 of drone 1 (vehicle 7) after the swap, the vehicle reporting ``charge_pct``; returns the run and
    what was commanded. The vehicle clock reads, at the landing's judgement, ``past_start_s`` after the start judged
    then (just before it by default, with an arming lead of 0.05 s, so the start is given on time) and runs at
    ``rate``: a clock already past the start is a slow upload or arming."""
    commanded = []
    monkeypatch.setattr(sortie_run_module, "ARM_LEAD_S", 0.05)
    monkeypatch.setattr(sortie_run_module, "disarm", lambda systems: commanded.append("disarm"))
    at = max(298.0, landed_v - 1000.0 + 120.0)

    class _Next:  # the second sortie's telemetry: the battery reading the check reads
        def __init__(self, system, target, items, vclock=None, fresh_pack=False):
            self.target, self.vclock, self.markers = target, vclock, {}
            self.battery_pct, self.error, self.commanded, self.lost = charge_pct, None, False, None

        def finished(self) -> bool:
            return self.error is not None

        def close(self) -> None:
            pass

    monkeypatch.setattr(upload_module, "upload_target", lambda *a, **kw: commanded.append("upload"))
    monkeypatch.setattr(sortie_run_module, "DroneWatch", _Next)
    monkeypatch.setattr(sortie_run_module, "plan_items", lambda system, target: [])
    monkeypatch.setattr(sortie_run_module, "start_drone", lambda *a, **kw: commanded.append("arm"))
    monkeypatch.setattr(sortie_run_module, "begin_mission", lambda *a, **kw: commanded.append("start"))
    monkeypatch.setattr("gcs.vehicle.battery_check.READING_WAIT_S", 0.2)
    chain = [MissionTarget(1, 7, tmp_path / "uav-1.plan", 140.0, predicted_wh=10.9, sortie=1, start_s=0.0,
                           end_s=178.0),
             MissionTarget(1, 7, tmp_path / "uav-1-2.plan", 327.0, predicted_wh=21.123, sortie=2, start_s=298.0,
                           end_s=662.0)]
    run = SortieRun(_System(), type("L", (), {"sdk_timeout": None, "retry_timeout_s": 0.5})(), chain,
                    _Landed(chain[0], landed_v, 1000.0 + at + past_start_s, rate), swap_s=120.0, max_late_s=10.0,
                    upload_timeout_s=1.0,
                    halt=threading.Event(), battery=NEED, recheck=recheck, folder_check=folder_check)
    run.poll()
    run.join(5.0)
    return run, commanded


def test_a_sortie_whose_pack_was_not_swapped_is_not_flown(tmp_path, monkeypatch):
    run, commanded = _fly_second(tmp_path, monkeypatch, charge_pct=57.0)  # the pack sortie 1 drained
    assert commanded == ["upload"]  # uploaded during the swap, never armed
    why = run.stopped
    assert why.startswith("vehicle 7 (drone 1) sortie 2: battery at 57 %, the sortie needs 99.5 %")
    assert "not flown" in why and "\n" not in why
    assert run.finished()
    second = run.results()[1]
    assert second.start_s is None and second.error == why
    assert run.combined().error == why  # the drone's result is an error: gcs fly exits 1 and prints it


def test_a_sortie_on_a_swapped_pack_is_armed_and_started(tmp_path, monkeypatch):
    run, commanded = _fly_second(tmp_path, monkeypatch, charge_pct=100.0)
    assert commanded == ["upload", "arm", "start"] and run.stopped is None


def test_a_fresh_pack_that_reads_a_few_points_low_still_flies(tmp_path, monkeypatch):
    # a voltage-based estimate of a full pack reads below 100 %: within a quarter of the 15 % reserve (3.75
    # points) of the 99.5 % the sortie needs it flies, a point further it does not
    assert NEED.tolerance_pct == pytest.approx(3.75)
    assert BatteryNeed(25.0, 0.2).tolerance_pct == pytest.approx(5.0)
    run, commanded = _fly_second(tmp_path, monkeypatch, charge_pct=96.0)
    assert commanded == ["upload", "arm", "start"] and run.stopped is None
    run, commanded = _fly_second(tmp_path, monkeypatch, charge_pct=95.0)
    assert commanded == ["upload"] and "battery at 95 %, the sortie needs 99.5 %" in run.stopped


def test_a_vehicle_that_reports_no_charge_is_not_trusted_with_the_sortie(tmp_path, monkeypatch):
    run, commanded = _fly_second(tmp_path, monkeypatch, charge_pct=None)
    assert commanded == ["upload"]
    assert "sortie 2: no battery charge reported" in run.stopped


def test_a_swap_after_the_touchdown_does_not_erase_the_sortie_s_energy():
    from gcs.vehicle.energy_watch import EnergyWatch

    e = EnergyWatch()
    e.sample({"energy_consumed": 500}, commanded=False)  # the old pack on the pad, before the arming
    e.sample({"energy_consumed": 0}, commanded=True)  # it was swapped before the arming: a fresh pack
    e.sample({"energy_consumed": 392}, commanded=True)  # landed
    assert e.used_wh == pytest.approx(392 * 100 / 3600)
    e.sample({"energy_consumed": 0}, commanded=True)  # gcs sitl swaps the pack on the pad after the touchdown
    assert e.used_wh == pytest.approx(392 * 100 / 3600)


def test_a_start_given_later_than_max_late_after_a_slow_upload_is_not_flown(tmp_path, monkeypatch):
    # judged on time at the landing, but upload, charge check and arming took 30 s of vehicle time (a simulator at
    # a high speed-up): the start is judged again as it is given, and refused; the armed drone is disarmed
    run, commanded = _fly_second(tmp_path, monkeypatch, charge_pct=100.0, past_start_s=30.0)
    assert commanded == ["upload", "arm", "disarm"]
    assert run.stopped.startswith("vehicle 7 (drone 1) sortie 2 would start 30.")
    assert "after its upload and arming: not flown" in run.stopped and "--max-late 10 s" in run.stopped
    second = run.results()[1]
    assert second.start_s is None and second.error == run.stopped and run.finished()


def test_a_start_a_little_late_after_arming_is_re_checked_for_separation(tmp_path, monkeypatch):
    calls = []

    def recheck(uav_id, sortie, earliest_s, latest_s):
        calls.append((uav_id, sortie, round(earliest_s), latest_s))
        return type("Check", (), {"start_s": None, "conflict": "at a start of t = 303 s it comes within 80 m of drone 2",
                                  "held_s": 0.0})()

    run, commanded = _fly_second(tmp_path, monkeypatch, charge_pct=100.0, past_start_s=5.0, recheck=recheck)
    assert calls == [(1, 2, 303, 308.0)]  # on time at the landing (no re-check then); 5 s late at the start
    assert commanded == ["upload", "arm", "disarm"] and "lose separation" in run.stopped
    assert run.results()[1].error == run.stopped
