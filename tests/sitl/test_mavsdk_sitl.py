"""The real MAVSDK (4.x native binding) discovers sitl vehicles, moves missions and flies one."""

import threading
import time

import pytest

from gcs.bench.link import free_udp_port
from tests.sitl.test_flight import _stop_to_stop_s

mavsdk = pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.plugins.action import Action  # noqa: E402
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw  # noqa: E402
from mavsdk.plugins.telemetry import Telemetry  # noqa: E402

from sitl.fleet import make_fleet  # noqa: E402
from sitl.vehicle import VehicleConfig  # noqa: E402

HOME_E7 = (473977420, 85455940)


def _mission(firmware, n_waypoints=3, offset_e7=3000):
    items = []
    if firmware == "ardupilot":  # seq 0 is home on ArduPilot
        items.append(MissionItem(0, 0, 16, 0, 1, 0, 0, 0, 0, *HOME_E7, 488.0, 0))
    items.append(MissionItem(len(items), 3, 22, 0, 1, 0, 0, 0, 0, 0, 0, 20.0, 0))
    items.append(MissionItem(len(items), 3, 178, 0, 1, 1, 10.0, -1, 0, 0, 0, 0.0, 0))
    for k in range(n_waypoints):
        items.append(MissionItem(len(items), 3, 19, 0, 1, 2.0, 0, 0, 0, HOME_E7[0] + offset_e7 * (k + 1),
                                 HOME_E7[1], 20.0, 0))
    items.append(MissionItem(len(items), 3, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0.0, 0))
    items[0].current = 1
    return items


def _fields(item):
    return (item.seq, item.frame, item.command, item.param1, item.param2, item.x, item.y, item.z)


@pytest.fixture
def sitl_and_mavsdk():
    port = free_udp_port()
    made = []

    def make(firmware, sys_ids=(1, 2), speedup=50.0):
        fleet = make_fleet(sys_ids, VehicleConfig(firmware=firmware), speedup, targets=[("127.0.0.1", port)],
                           bind_host="127.0.0.1").start()
        drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        drone.add_any_connection(f"udpin://127.0.0.1:{port}")
        made.append((fleet, drone))
        end = time.monotonic() + 5.0
        while time.monotonic() < end and len([s for s in drone.get_systems() if s.is_connected()]) < len(sys_ids):
            time.sleep(0.05)
        return fleet, {s.get_system_id(): s for s in drone.get_systems()}

    yield make
    for fleet, drone in made:
        drone.destroy()
        fleet.stop()


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_mavsdk_discovers_uploads_and_downloads(sitl_and_mavsdk, firmware):
    fleet, systems = sitl_and_mavsdk(firmware)
    assert sorted(systems) == [1, 2]
    items = _mission(firmware, n_waypoints=200)
    MissionRaw(systems[2]).upload_mission(items)
    assert len(fleet.vehicle(2).store.items()) == len(items) and fleet.vehicle(1).store.items() == ()
    down = MissionRaw(systems[2]).download_mission()
    first = 1 if firmware == "ardupilot" else 0  # ArduPilot reports its home at seq 0
    assert [_fields(d) for d in down[first:]] == [_fields(i) for i in items[first:]]
    if firmware == "ardupilot":
        assert (down[0].x, down[0].y, down[0].frame) == (*HOME_E7, 0)


def test_mavsdk_arms_starts_and_sees_the_mission_time(sitl_and_mavsdk):
    fleet, systems = sitl_and_mavsdk("px4", sys_ids=(1,))
    system = systems[1]
    telemetry, texts, in_air = Telemetry(system), [], []
    done = threading.Event()

    def on_text(status, *_):
        texts.append(status.text)
        if status.text.startswith("mission time"):
            done.set()

    telemetry.subscribe_status_text(on_text)
    telemetry.subscribe_in_air(lambda value, *_: in_air.append(value))
    MissionRaw(system).upload_mission(_mission("px4", n_waypoints=2))
    Action(system).arm()
    MissionRaw(system).start_mission()
    assert done.wait(10.0), texts
    # PX4 rules: take-off climb 10 m at MPC_TKO_SPEED 1.5 m/s, 10 m more at 3 m/s; 2 x 33.4 m out (3000e-7 degree north each) at 10 m/s braking to a stop,
    # the 2 s holds already over while braking inside NAV_ACC_RAD; RTL climbs to 60 m, returns at 5 m/s
    measured = float(next(t for t in texts if t.startswith("mission time")).split()[2])
    leg = 3000e-7 * 111_200
    expected = (10 / 1.5 + 10 / 3 + 2 * _stop_to_stop_s(leg, 10.0, 3.0, 4.0) + 40 / 3
                + _stop_to_stop_s(2 * leg, 5.0, 3.0, 4.0))  # MPC_JERK_AUTO 4 m/s^3
    assert abs(measured - expected) / expected < 0.02
    assert True in in_air
