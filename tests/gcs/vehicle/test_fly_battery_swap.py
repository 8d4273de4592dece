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
    """Sortie 1 after its landing: started at vehicle time 1000 s, landed at 1175 s; the vehicle clock already past
    sortie 2's arming time (measured at a high rate), so nothing waits on a wall clock."""

    def __init__(self, target, landed_v: float = 1175.0):
        self.target, self.markers = target, {"start": 1000.0, "landed": landed_v}
        self.vclock = VehicleClock()
        now = time.monotonic()
        self.vclock.sample(landed_v + 1.0, wall_s=now - 1.0)
        self.vclock.sample(1400.0, wall_s=now)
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


def _fly_second(tmp_path, monkeypatch, charge_pct, landed_v: float = 1175.0, recheck=None, folder_check=None):
    """Sortie 2 of drone 1 (vehicle 7) after the swap, the vehicle reporting ``charge_pct``; returns the run and
    what was commanded."""
    commanded = []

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
                    _Landed(chain[0], landed_v), swap_s=120.0, max_late_s=10.0, upload_timeout_s=1.0,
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
