"""Two ground stations writing one vehicle's mission at once: one is refused, never two successes.

Before gcs.vehicle.claim both MAVSDK instances were system 245, component 190: the vehicle took the second's
MISSION_COUNT as the first's retry, and two overlapping `gcs upload`s on `gcs sitl` both reported
"uploaded and verified" after 12 transfers each, one of the two missions lost.
"""

from __future__ import annotations

import threading
import time

import pytest

from gcs.vehicle.claim import GCS_SYSTEM_IDS, VehicleBusyError, claim_ground_id, claim_vehicle, connection_key
from gcs.vehicle.upload import upload_all
from tests.gcs.vehicle.test_upload import bounded, make_folder, plan_items, stored
from tests.mavlink_mock import Faults, MockVehicle


@pytest.fixture(autouse=True)
def _own_lock_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("GCS_LOCK_DIR", str(tmp_path / "locks"))


def test_a_second_claim_of_one_vehicle_is_refused_naming_it_and_freed_after():
    with claim_vehicle("udpout://127.0.0.1:14601", 2):
        with pytest.raises(VehicleBusyError, match=r"^vehicle 2: gcs process \d+ is uploading .*14601"):
            with claim_vehicle("udpout://localhost:14601", 2):
                pass
        with claim_vehicle("udpout://127.0.0.1:14601", 3):  # another vehicle on the same link is free
            pass
    with claim_vehicle("udpout://127.0.0.1:14601", 2):  # released
        pass


def test_connection_keys_name_the_vehicle_end():
    assert connection_key("udpout://localhost:14601") == connection_key("udpout://127.0.0.1:14601")
    assert connection_key("udpin://0.0.0.0:14540") == connection_key("udpin://127.0.0.1:14540")
    assert connection_key("udpin://0.0.0.0:14540") != connection_key("udpin://0.0.0.0:14550")


def test_each_live_ground_station_gets_its_own_system_id():
    first, a = claim_ground_id()
    second, b = claim_ground_id()
    assert (first, second) == GCS_SYSTEM_IDS[:2]
    a.close()
    third, c = claim_ground_id()
    assert third == first  # freed with its lock
    b.close(), c.close()


def _overlapping_uploads(tmp_path, url_a, url_b, mock):
    folder_a = make_folder(tmp_path / "a", "px4", n_points=(10,))
    folder_b = make_folder(tmp_path / "b", "px4", n_points=(4,), seed=7)
    out = {}
    first = threading.Thread(target=lambda: out.__setitem__("a", upload_all(folder_a, connection=url_a,
                                                                            timeout_s=20)), daemon=True)
    first.start()
    assert mock.wait_for(lambda: mock.received("MISSION_REQUEST_LIST") or len(mock.received("MISSION_ITEM_INT")) >= 2,
                         timeout_s=15)
    out["b"] = bounded(lambda: upload_all(folder_b, connection=url_b, timeout_s=20), 40)
    first.join(40)
    return folder_a, out["a"], out["b"]


def test_an_upload_through_the_same_connection_while_another_runs_is_refused_at_once(tmp_path):
    with MockVehicle((1,), firmware="px4", faults=Faults(latency_s=0.05)) as mock:
        folder_a, a, b = _overlapping_uploads(tmp_path, mock.url, mock.url, mock)
        assert a.ok, [str(f) for f in a.failures]
        assert not b.ok and "is uploading a mission to it" in str(b.failures[0])
        assert stored(mock, 1) == plan_items(folder_a, 1, "px4")


def test_an_upload_through_another_connection_is_denied_by_the_vehicle_and_the_first_verifies(tmp_path):
    with MockVehicle((1,), firmware="px4", faults=Faults(latency_s=0.05), client_port=_free_port()) as mock:
        other = f"udpout://127.0.0.1:{mock.port}"  # the same vehicle, reached the other way
        folder_a, a, b = _overlapping_uploads(tmp_path, mock.url, other, mock)
        assert a.ok, [str(f) for f in a.failures]
        assert not b.ok and "MAV_MISSION_DENIED (another ground station" in str(b.failures[0])
        assert stored(mock, 1) == plan_items(folder_a, 1, "px4")


def _free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
