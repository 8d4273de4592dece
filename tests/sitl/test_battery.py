"""The simulated battery: its own power formula, drained by the flown motion, and the RTL failsafe."""

import json
import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.battery import Battery, BatteryModel
from sitl.vehicle import SimClock, Vehicle, VehicleConfig

REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
ZENG = {"battery_wh": 74.0, "reserve_fraction": 0.2, "battery_swap_s": 120.0, "weight_n": 20.0, "P0_w": 79.86,
        "Pi_w": 88.63, "tip_speed_mps": 120.0, "v0_mps": 4.03, "d0": 0.6, "rho_kgm3": 1.225, "solidity": 0.05,
        "rotor_area_m2": 0.503}


def _model(tmp_path, **over):
    p = tmp_path / "airframe.json"
    p.write_text(json.dumps({"name": "x", "energy": {**ZENG, **over}}))
    return BatteryModel.from_template(p)


def test_power_is_zengs_formula(tmp_path):
    m = _model(tmp_path)
    assert m.power_w(0.0) == pytest.approx(168.49)
    v = 18.0  # Eq. (12) written out by hand at 18 m/s
    want = (79.86 * (1 + 3 * v * v / 120 ** 2) + 88.63 * math.sqrt(math.sqrt(1 + v ** 4 / (4 * 4.03 ** 4))
                                                                    - v * v / (2 * 4.03 ** 2))
            + 0.5 * 0.6 * 1.225 * 0.05 * 0.503 * v ** 3)
    assert m.power_w(v) == pytest.approx(want, rel=1e-12)
    assert m.power_w(0.0, 2.5) == pytest.approx(168.49 + 50.0)
    assert m.power_w(0.0, -1.5) == pytest.approx(168.49)


def test_drain_integrates_a_ramp_and_nothing_on_the_ground(tmp_path):
    b = Battery(_model(tmp_path))
    b.drain(4.0, 0.0, 10.0, 0.0, True)  # 0 -> 10 m/s in 4 s
    fine = sum(b.model.power_w(10.0 * (i + 0.5) / 4000) for i in range(4000)) * 4.0 / 4000
    assert b.used_j == pytest.approx(fine, rel=1e-6)
    before = b.used_j
    b.drain(100.0, 0.0, 0.0, 0.0, False)
    assert b.used_j == before
    assert b.remaining == pytest.approx(1 - before / 3600 / 74.0)


def test_missing_or_bad_energy_block_is_named(tmp_path):
    p = tmp_path / "t.json"
    p.write_text(json.dumps({"name": "x"}))
    with pytest.raises(ValueError, match="no 'energy' block"):
        BatteryModel.from_template(p)
    with pytest.raises(ValueError, match="energy.P0_w"):
        _model(tmp_path, P0_w="many")


def _from_gcs(msg):
    msg.pack(mavlink.MAVLink(None, srcSystem=255, srcComponent=190))
    return msg


def _upload(vehicle, items):
    replies = vehicle.handle(_from_gcs(mavlink.MAVLink_mission_count_message(1, 1, len(items), 0)), 0.0)
    while replies and replies[-1].get_type() == "MISSION_REQUEST_INT":
        frame, cmd, p1, lat, lon, z = items[replies[-1].seq]
        replies = vehicle.handle(_from_gcs(mavlink.MAVLink_mission_item_int_message(
            1, 1, replies[-1].seq, frame, cmd, 0, 1, p1, 0, 0, 0, lat, lon, z, 0)), 0.0)
    assert replies[-1].type == mavlink.MAV_MISSION_ACCEPTED


def test_failsafe_rtl_at_the_reserve_and_telemetry(tmp_path):
    # 10 Wh with a 40 % reserve: 6 Wh usable, about 2 min of hover; the mission hovers 600 s 200 m away
    model = _model(tmp_path, battery_wh=10.0, reserve_fraction=0.4)
    v = Vehicle(VehicleConfig(firmware="px4", battery=model), SimClock(1.0, start_wall_s=0.0))
    lat, lon = round(v.config.home_lat_deg * 1e7), round(v.config.home_lon_deg * 1e7)
    _upload(v, [(REL, mavlink.MAV_CMD_NAV_TAKEOFF, 0, lat, lon, 20.0),
                (REL, mavlink.MAV_CMD_NAV_LOITER_TIME, 600, lat + 1800, lon, 20.0),
                (REL, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0.0)])
    v.handle(_from_gcs(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)), 0.0)
    v.handle(_from_gcs(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_MISSION_START, 0,
                                                            0, 0, 0, 0, 0, 0, 0)), 0.0)
    texts, statuses = [], []
    t = 0.0
    while t < 900 and not (v.flight.landed and t > 5):
        t += 0.5
        for m in v.step(t):
            if m.get_type() == "STATUSTEXT":
                texts.append(m.text)
            elif m.get_type() == "BATTERY_STATUS":
                statuses.append(m)
    fs = [x for x in texts if x.startswith("battery failsafe: RTL")]
    assert fs, texts
    assert v.mode == "RTL" and v.flight.landed
    assert v.flight.time_s < 400  # home long before the 600 s hover would have ended
    assert 0 < v.battery.remaining < 0.4  # the reserve brought it home
    last = statuses[-1]
    assert last.energy_consumed == round(v.battery.used_j / 100)  # hJ
    assert last.battery_remaining == math.floor(v.battery.remaining * 100)


def _swap_run(tmp_path, swap_s: float, arm_at_s: float | None = None):
    """A vehicle whose pack lost 3 Wh, landed and disarmed at t = 0; stepped for 200 s (armed at ``arm_at_s``)."""
    model = _model(tmp_path, battery_wh=10.0, reserve_fraction=0.2)
    v = Vehicle(VehicleConfig(firmware="px4", battery=model, battery_swap_s=swap_s), SimClock(1.0, start_wall_s=0.0))
    v.battery.used_j = 3.0 * 3600
    texts, remaining, t = [], [], 0.0
    while t < 200.0:
        t += 0.5
        if arm_at_s is not None and abs(t - arm_at_s) < 1e-9:
            v.handle(_from_gcs(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)), t)
        for m in v.step(t):
            if m.get_type() == "STATUSTEXT":
                texts.append((t, m.text))
            elif m.get_type() == "SYS_STATUS":
                remaining.append((t, m.battery_remaining))
    return v, texts, remaining


def test_the_pack_is_swapped_after_standing_landed_and_disarmed_for_the_swap_time(tmp_path):
    v, texts, remaining = _swap_run(tmp_path, swap_s=60.0)
    assert v.battery.used_j == 0.0
    when = [t for t, x in texts if x.startswith("battery swapped")]
    assert len(when) == 1 and 60.0 <= when[0] <= 61.0
    assert [p for t, p in remaining if t < 60.0] and all(p == 70 for t, p in remaining if t < 60.0)
    assert (when[0], 100) in remaining  # reported at once, not at the next 1 s tick
    # a vehicle armed again before the swap time keeps its used pack (nobody swapped it); and inf: never
    v, texts, _ = _swap_run(tmp_path, swap_s=60.0, arm_at_s=30.0)
    assert v.battery.used_j == 3.0 * 3600 and not [x for _, x in texts if x.startswith("battery swapped")]
    v, _, _ = _swap_run(tmp_path, swap_s=math.inf)
    assert v.battery.used_j == 3.0 * 3600
