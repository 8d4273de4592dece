"""A pymavlink ground station against running sitl vehicles over loopback UDP."""

import math
import re

import pytest

from sitl.firmware import KINEMATICS
from tests.firmware_times import _inside_s
from tests.sitl.test_flight import _stop_to_stop_s
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pyproj import Geod

from sitl.fleet import Fleet, make_fleet
from sitl.link import UdpLink
from sitl.vehicle import SimClock, Vehicle, VehicleConfig
from tests.sitl.mavlink_client import Client

GEOD = Geod(ellps="WGS84")
HOME = (47.397742, 8.545594)
REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT


def _e7(deg):
    return round(deg * 1e7)


def _point(azimuth_deg, dist_m):
    lon, lat, _ = GEOD.fwd(HOME[1], HOME[0], azimuth_deg, dist_m)
    return lat, lon


def _items(points, speed_mps, hover_s, seq0_home):
    items = []
    if seq0_home:
        items.append((mavlink.MAV_CMD_NAV_WAYPOINT, 0, 0, _e7(HOME[0]), _e7(HOME[1]), 0.0))
    items.append((mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 40.0))
    items.append((mavlink.MAV_CMD_DO_CHANGE_SPEED, 1, speed_mps, 0, 0, 0.0))
    for (lat, lon), hover in zip(points, hover_s):
        items.append((mavlink.MAV_CMD_NAV_LOITER_TIME, hover, 0, _e7(lat), _e7(lon), 40.0))
    items.append((mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0.0))
    return items


def _upload(client, sys_id, items):
    client.send(mavlink.MAVLink_mission_count_message(sys_id, 1, len(items), 0))
    while True:
        m = client.recv({"MISSION_REQUEST_INT", "MISSION_ACK"}, where=lambda m: m.get_srcSystem() == sys_id)
        assert m is not None, "vehicle stopped answering"
        if m.get_type() == "MISSION_ACK":
            return m.type
        cmd, p1, p2, x, y, z = items[m.seq]
        client.send(mavlink.MAVLink_mission_item_int_message(sys_id, 1, m.seq, REL, cmd, int(m.seq == 0), 1,
                                                             p1, p2, 0, 0, x, y, z, 0))


def _command(client, sys_id, command, *params):
    p = list(params) + [0.0] * (7 - len(params))
    client.send(mavlink.MAVLink_command_long_message(sys_id, 1, command, 0, *p))
    return client.recv({"COMMAND_ACK"}, where=lambda m: m.command == command and m.get_srcSystem() == sys_id)


@pytest.fixture
def fleet():
    fleets = []

    def make(sys_ids=(1,), firmware="ardupilot", speedup=1000.0):
        f = make_fleet(sys_ids, VehicleConfig(firmware=firmware, home_lat_deg=HOME[0], home_lon_deg=HOME[1]),
                       speedup, targets=(), bind_host="127.0.0.1")
        fleets.append(f.start())
        return f

    yield make
    for f in fleets:
        f.stop()


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_upload_and_fly_measures_length_over_speed_plus_hover(fleet, firmware):
    f = fleet(firmware=firmware)
    client = Client(f.members[0][0].port)
    try:
        hb = client.recv({"HEARTBEAT"})
        assert hb.type == mavlink.MAV_TYPE_QUADROTOR and hb.autopilot == (
            mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA if firmware == "ardupilot" else mavlink.MAV_AUTOPILOT_PX4)
        points = [_point(20, 1500), _point(110, 2000), _point(230, 900)]
        hover = [25.0, 40.0, 10.0]
        speed = 15.0
        assert _upload(client, 1, _items(points, speed, hover, firmware == "ardupilot")) == 0
        assert _command(client, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        assert _command(client, 1, mavlink.MAV_CMD_MISSION_START).result == 0
        texts = {}
        pattern = re.compile(r"^mission (start|home) t=([0-9.]+) s$|^mission time ([0-9.]+) s$")
        while "time" not in texts:
            m = client.recv({"STATUSTEXT"}, timeout_s=10.0, where=lambda m: pattern.match(m.text))
            assert m is not None, "no mission time reported"
            g = pattern.match(m.text).groups()
            texts[g[0] or "time"] = float(g[1] or g[2])
        kin = KINEMATICS[firmware]
        path = [HOME, *points]
        legs = [GEOD.inv(a[1], a[0], b[1], b[0])[2] for a, b in zip(path, path[1:])]
        back = GEOD.inv(points[-1][1], points[-1][0], HOME[1], HOME[0])[2]
        inside = _inside_s(kin.acceptance_m, speed, kin.accel_mps2, kin.jerk_mps3) if kin.hold_from_radius else 0.0
        slow = min(40.0, kin.takeoff_slow_alt_m) if kin.takeoff_mps else 0.0  # PX4: MPC_TKO_SPEED near the ground
        takeoff_s = slow / (kin.takeoff_mps or kin.climb_mps) + (40.0 - slow) / kin.climb_mps
        predicted = takeoff_s + sum(_stop_to_stop_s(d, speed, kin.accel_mps2, kin.jerk_mps3) for d in legs)
        predicted += sum(hover) - len(hover) * inside + _stop_to_stop_s(back, kin.cruise_mps, kin.accel_mps2,
                                                                        kin.jerk_mps3)
        predicted += max(0.0, kin.rtl_alt_m - 40.0) / kin.climb_mps if kin.rtl_climb_first else 0.0
        assert abs(texts["time"] - predicted) / predicted < 1e-4
        assert math.isclose(texts["time"], texts["home"] - texts["start"], abs_tol=0.002)
        assert texts["start"] >= 0.0  # simulated time since boot when the mission started
        nv = client.recv({"NAMED_VALUE_FLOAT"}, where=lambda m: m.name == "MIS_TIME_S")
        assert math.isclose(nv.value, texts["time"], abs_tol=0.01)
        # it lands and disarms; the landed state and the clock are on the simulated time line
        state = client.recv({"EXTENDED_SYS_STATE"}, where=lambda m: m.landed_state == 1)
        hb = client.recv({"HEARTBEAT"}, where=lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        clock = client.recv({"SYSTEM_TIME"})
        assert state is not None and hb is not None
        assert clock.time_boot_ms / 1000 > texts["home"]
        reached = {m.seq for m in client.seen if m.get_type() == "MISSION_ITEM_REACHED"}
        first_nav = 1 if firmware == "ardupilot" else 0
        assert {first_nav, first_nav + 2, first_nav + 3, first_nav + 4} <= reached
    finally:
        client.close()


def test_commands_answered_and_filtered_by_target(fleet):
    f = fleet(firmware="px4")
    client = Client(f.members[0][0].port)
    try:
        client.recv({"HEARTBEAT"})
        version = _command(client, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        assert version.result == mavlink.MAV_RESULT_ACCEPTED
        assert client.recv({"AUTOPILOT_VERSION"}).capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
        assert _command(client, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 9999).result == mavlink.MAV_RESULT_UNSUPPORTED
        assert _command(client, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                        mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 100000).result == 0
        assert _command(client, 1, mavlink.MAV_CMD_DO_FLIP if hasattr(mavlink, "MAV_CMD_DO_FLIP") else 40001
                        ).result == mavlink.MAV_RESULT_UNSUPPORTED
        # PX4 AUTO.LOITER through DO_SET_MODE, reported back in HEARTBEAT custom_mode
        assert _command(client, 1, mavlink.MAV_CMD_DO_SET_MODE, 1, 4, 3).result == 0
        hb = client.recv({"HEARTBEAT"}, where=lambda m: m.custom_mode == (4 << 16 | 3 << 24))
        assert hb is not None
        # a command for system 7 gets no answer from system 1
        client.send(mavlink.MAVLink_command_long_message(7, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                         1, 0, 0, 0, 0, 0, 0))
        assert client.recv({"COMMAND_ACK"}, timeout_s=0.5) is None
        assert not f.vehicle(1).armed
        # disarming in the air is refused
        assert _command(client, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        assert _command(client, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 30).result == 0
        client.recv({"EXTENDED_SYS_STATE"}, where=lambda m: m.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR)
        assert _command(client, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == \
            mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    finally:
        client.close()


def test_several_vehicles_on_one_link_keep_their_own_missions():
    clock = SimClock(100.0)
    vehicles = [Vehicle(VehicleConfig(sys_id=i, firmware="px4"), clock) for i in (1, 2, 3)]
    link = UdpLink(("127.0.0.1", 0), targets=())
    with Fleet([(link, vehicles)]):
        client = Client(link.port)
        try:
            ids = set()
            while len(ids) < 3:
                ids.add(client.recv({"HEARTBEAT"}).get_srcSystem())
            items = _items([_point(0, 100)], 5.0, [1.0], False)
            assert _upload(client, 2, items) == 0
            assert [len(v.store.items()) for v in vehicles] == [0, len(items), 0]
        finally:
            client.close()


def test_a_failing_vehicle_does_not_stop_the_others(fleet, caplog, monkeypatch):
    f = fleet(sys_ids=(1, 2))
    broken = f.vehicle(1)
    monkeypatch.setattr(broken, "handle", lambda msg, wall_s: 1 / 0)
    client = Client(f.members[1][0].port)
    try:
        assert _command(client, 2, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        bad = Client(f.members[0][0].port)
        bad.send(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
        assert bad.recv({"HEARTBEAT"}) is not None  # still alive
        bad.close()
        assert f.error is None and "vehicle 1: <lambda> failed" in caplog.text
    finally:
        client.close()
