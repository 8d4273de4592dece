"""gcs upload through the real MAVSDK (mission_raw) to in-process mock vehicles with fault injection.

Every MAVSDK interaction runs in a worker thread joined with a hard limit (``bounded``), so a hang fails the
test instead of stalling CI.
"""

from __future__ import annotations

import json
import threading

import pytest
from click.testing import CliRunner

from gcs.cli import main
from gcs.mission.items import build_mission
from gcs.mission.plan_file import write_plan
from gcs.mission.templates import load_template
from gcs.vehicle.upload import UploadError, first_difference, upload_all, upload_mission
from gcs.vehicle.link import VehicleNotFoundError, connect
from gcs.vehicle.transfer import ACK_WAIT_S, UPLOAD_WAIT_S
from tests.mavlink_mock import Faults, MockVehicle

HOME = (47.397742, 8.545594)
TEMPLATES = {"ardupilot": "ardupilot-copter", "px4": "px4-multicopter"}
MAV_MISSION_INVALID_SEQUENCE = 13


def bounded(fn, limit_s: float = 40.0):
    """Run ``fn()`` in a thread; fail (not hang) if it takes longer than ``limit_s``."""
    box = {}

    def run():
        try:
            box["value"] = fn()
        except BaseException as exc:  # re-raised in the test thread
            box["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(limit_s)
    if thread.is_alive():
        pytest.fail(f"did not finish within {limit_s} s (hang)")
    if "error" in box:
        raise box["error"]
    return box.get("value")


def make_folder(path, firmware="ardupilot", n_points=(5,), sys_ids=None, seed=0):
    """A gcs-plan-like folder: uav-<i>.plan with ``n_points[i-1]`` hover points each, and plan.json."""
    template = load_template(TEMPLATES[firmware])
    path.mkdir(parents=True, exist_ok=True)
    uavs = []
    for i, n in enumerate(n_points, start=1):
        points = [(HOME[0] + 1e-4 * (k + 1) * i, HOME[1] + 7e-5 * (k + seed + 1), float(k % 3) * 4.0)
                  for k in range(n)]
        mission = build_mission(template, HOME[0], HOME[1], points, altitude_m=30.0, speed_mps=8.0)
        write_plan(path / f"uav-{i}.plan", mission, template)
        uavs.append({"id": i, "sys_id": (sys_ids or {}).get(i, i), "completion_time_s": 100.0})
    (path / "plan.json").write_text(json.dumps({"uavs": uavs}))
    return path


def plan_items(folder, uav=1, firmware="ardupilot"):
    """The items a vehicle should store for drone ``uav``: (command, x, y, param1) per item."""
    from gcs.mission.plan_file import read_plan

    mission = read_plan(folder / f"uav-{uav}.plan", TEMPLATES[firmware])
    return [(it.command, it.x, it.y, round(it.param1, 3)) for it in mission.upload_items()]


def stored(mock, sys_id):
    return [(it.command, it.x, it.y, round(it.param1, 3)) for it in mock.mission(sys_id)]


def skip_home(items, firmware):
    # The plan's home (seq 0 on ArduPilot) is replaced by the vehicle; compare the rest.
    return items[1:] if firmware == "ardupilot" else items


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_clean_upload_verifies_and_the_vehicle_holds_the_plan(tmp_path, firmware):
    folder = make_folder(tmp_path / "m", firmware, n_points=(12,))
    with MockVehicle((1,), firmware=firmware) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5))
        assert summary.ok, summary.failures
        (result,) = summary.results
        assert result.sys_id == 1 and result.items == len(plan_items(folder, 1, firmware))
        assert skip_home(stored(mock, 1), firmware) == skip_home(plan_items(folder, 1, firmware), firmware)


def test_twenty_percent_loss_both_ways_still_completes_and_verifies(tmp_path):
    folder = make_folder(tmp_path / "m", "ardupilot", n_points=(12,))
    with MockVehicle((1,), firmware="ardupilot", faults=Faults(drop_in=0.2, drop_out=0.2, seed=3)) as mock:
        # A shorter MAVSDK retry timeout recovers each loss sooner on this fast (loopback) link.
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=20, retry_timeout_s=0.2), 60)
        assert summary.ok, [str(f) for f in summary.failures]
        assert stored(mock, 1)[1:] == plan_items(folder)[1:]


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_a_lost_final_ack_is_settled_by_the_download_without_mavsdks_long_wait(tmp_path, firmware):
    folder = make_folder(tmp_path / "m", firmware, n_points=(6,))
    with MockVehicle((1,), firmware=firmware, faults=Faults(lose_upload_ack=True)) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=30))
        assert summary.ok, [str(f) for f in summary.failures]
        (result,) = summary.results
        # MAVSDK alone waits for the ACK through 5 x UPLOAD_WAIT_S = 12.5 s, then reports TIMEOUT
        assert result.uploads == 1 and result.upload_s < ACK_WAIT_S + 5.0 < 5 * UPLOAD_WAIT_S
        assert skip_home(stored(mock, 1), firmware) == skip_home(plan_items(folder, 1, firmware), firmware)


def test_no_space_is_reported_with_the_mission_ack_name(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(15,))
    with MockVehicle((1,), firmware="px4", capacity=10) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5))
        assert not summary.ok and not summary.results
        (err,) = summary.failures
        assert "MAV_MISSION_NO_SPACE" in str(err) and "vehicle 1" in str(err)
        assert mock.mission(1) == ()


def test_no_space_is_named_even_when_the_ack_itself_is_missed(tmp_path, monkeypatch):
    import gcs.vehicle.transfer

    # MAVSDK may drop subscription callbacks under load; its own result still names the cause.
    monkeypatch.setattr(gcs.vehicle.transfer.AckWatch, "_on_ack", lambda self, message, user_data: None)
    folder = make_folder(tmp_path / "m", "px4", n_points=(15,))
    with MockVehicle((1,), firmware="px4", capacity=10) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5))
        assert [str(f).split(" (")[0] for f in summary.failures] == [
            "vehicle 1: vehicle rejected the mission: MISSION_ACK MAV_MISSION_NO_SPACE"]


def test_invalid_sequence_is_reported_with_the_mission_ack_name(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(10,))
    faults = Faults(ack_error=(5, MAV_MISSION_INVALID_SEQUENCE))
    with MockVehicle((1,), firmware="px4", faults=faults) as mock:
        result = CliRunner().invoke(main, ["upload", str(folder), "--sys-id", "1", "--connection", mock.url,
                                           "--timeout", "5"])
        assert result.exit_code == 1
        assert "MAV_MISSION_INVALID_SEQUENCE" in result.output
        assert "uploaded and verified" not in result.output


@pytest.mark.parametrize("silent_all", [False, True])
def test_a_vehicle_that_goes_silent_ends_in_a_timeout_error(tmp_path, silent_all):
    folder = make_folder(tmp_path / "m", "ardupilot", n_points=(10,))
    faults = Faults(silent_after_item=3, silent_all=silent_all)
    with MockVehicle((1,), firmware="ardupilot", faults=faults) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=6, retry_timeout_s=0.2), 30)
        assert mock.silenced(1)
        assert not summary.ok and not summary.results
        assert "timed out" in str(summary.failures[0])


def test_a_vehicle_that_goes_silent_is_named_at_the_link_timeout_not_at_the_overall_timeout(tmp_path):
    """A vehicle that dies mid-upload (nothing at all heard any more) used to end only at --timeout (600 s by
    default) as an unexplained 'timed out'; now its silence ends the transfer and is said."""
    import time

    folder = make_folder(tmp_path / "m", "ardupilot", n_points=(10,))
    faults = Faults(silent_after_item=3, silent_all=True)
    with MockVehicle((1,), firmware="ardupilot", faults=faults) as mock:
        t0 = time.monotonic()
        result = bounded(lambda: CliRunner().invoke(main, [
            "upload", str(folder), "--sys-id", "1", "--connection", mock.url, "--timeout", "60",
            "--link-timeout", "1.5"]), 40)
        took = time.monotonic() - t0
        assert mock.silenced(1)
    assert result.exit_code == 1, result.output
    assert "vehicle 1: went silent during the mission" in result.output
    assert "(--link-timeout 1.5 s" in result.output and "uploaded and verified" not in result.output
    assert took < 15, took


def _paper_folder(path):
    """A generic-autopilot (paper template) plan whose hovers are fractions of a second."""
    template = load_template("paper")
    path.mkdir(parents=True, exist_ok=True)
    points = [(HOME[0] + 1e-4 * (k + 1), HOME[1] + 7e-5 * (k + 1), 2.5 + k) for k in range(3)]
    mission = build_mission(template, HOME[0], HOME[1], points, altitude_m=30.0, speed_mps=8.0)
    write_plan(path / "uav-1.plan", mission, template)
    (path / "plan.json").write_text(json.dumps({"uavs": [{"id": 1, "sys_id": 1, "completion_time_s": 100.0}]}))
    return path


def test_a_vehicle_that_changes_what_it_accepted_ends_with_the_item_not_at_the_timeout(tmp_path):
    """ArduPilot keeps hold times in whole seconds: a generic plan's 2.5 s hover is accepted and stored as 2 s.
    No upload can change that; it used to be uploaded again and again until --timeout."""
    import time

    folder = _paper_folder(tmp_path / "m")
    with MockVehicle((1,), firmware="ardupilot") as mock:
        t0 = time.monotonic()
        # --force: a generic plan is refused before sending otherwise (test_a_generic_plan_...)
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=30, force=True), 40)
        took = time.monotonic() - t0
    assert not summary.ok and not summary.results
    message = str(summary.failures[0])
    assert message.startswith("vehicle 1: the vehicle accepts the mission but holds it changed: item ")
    assert "param1 is 2.0 on the vehicle, 2.5 in the plan (the same after two accepted uploads, 2 in all;" in message
    assert took < 10, took


@pytest.mark.parametrize("vehicle", ["ardupilot", "px4"])
def test_a_generic_paper_plan_is_refused_on_either_firmware_before_anything_is_sent(tmp_path, vehicle):
    """The paper template's exact short hovers and instant 50 m/s flight cannot be flown as planned: ArduPilot's
    verification used to fail on the first fractional hover, PX4 took the plan silently."""
    folder = _paper_folder(tmp_path / "m")
    with MockVehicle((1,), firmware=vehicle) as mock:
        result = bounded(lambda: CliRunner().invoke(
            main, ["upload", str(folder), "--sys-id", "1", "--connection", mock.url, "--timeout", "10"]))
        assert result.exit_code == 1
        # one error line (other stderr lines, e.g. log records another test routed there, are not ours)
        (line,) = [x for x in result.stderr.splitlines() if x.startswith("gcs: error:")]
        assert line.startswith("gcs: error: vehicle 1: uav-1.plan was planned with a generic template "
                               "(firmwareType 0, e.g. paper")
        assert f"plan again with --template {TEMPLATES[vehicle]} (or --force)" in line
        assert not mock.received("MISSION_COUNT", 1) and mock.mission(1) == ()


@pytest.mark.parametrize("planned, vehicle", [("px4", "ardupilot"), ("ardupilot", "px4")])
def test_a_plan_for_another_firmware_is_refused_before_anything_is_sent_unless_forced(tmp_path, planned, vehicle):
    folder = make_folder(tmp_path / "m", planned, n_points=(3,))
    names = {"px4": "PX4", "ardupilot": "ArduPilot"}
    with MockVehicle((1,), firmware=vehicle) as mock:
        result = bounded(lambda: CliRunner().invoke(
            main, ["upload", str(folder), "--sys-id", "1", "--connection", mock.url, "--timeout", "10"]))
        assert result.exit_code == 1
        assert (f"gcs: error: vehicle 1: uav-1.plan was planned for {names[planned]} (firmwareType "
                f"{ {'px4': 12, 'ardupilot': 3}[planned]}) but the vehicle is {names[vehicle]}: plan again with "
                f"--template {TEMPLATES[vehicle]}") in result.output
        assert not mock.received("MISSION_COUNT", 1) and mock.mission(1) == ()
        forced = bounded(lambda: CliRunner().invoke(
            main, ["upload", str(folder), "--sys-id", "1", "--connection", mock.url, "--timeout", "10", "--force"]))
        assert forced.exit_code == 0, forced.output


def test_sys_id_reaches_the_right_one_of_three_vehicles_on_one_link(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(4, 6, 8))
    old = make_folder(tmp_path / "old", "px4", n_points=(3, 3, 3), seed=5)
    with MockVehicle((1, 2, 3), firmware="px4") as mock:
        # Give 1 and 3 a mission first, then replace only 2's.
        first = bounded(lambda: upload_all(old, connection=mock.url, timeout_s=5))
        assert first.ok, first.failures
        before = {i: mock.mission(i) for i in (1, 3)}
        result = bounded(lambda: CliRunner().invoke(
            main, ["upload", str(folder), "--sys-id", "2", "--connection", mock.url, "--timeout", "5", "--json"]))
        assert result.exit_code == 0, result.output
        doc = json.loads(result.stdout)
        assert doc["ok"] and [u["sys_id"] for u in doc["uavs"]] == [2]
        assert sorted(doc["seen_sys_ids"]) == [1, 2, 3]
        assert stored(mock, 2) == plan_items(folder, 2, "px4")
        assert {i: mock.mission(i) for i in (1, 3)} == before
        assert len(mock.received("MISSION_COUNT", 1)) == len(mock.received("MISSION_COUNT", 3)) == 1


def test_all_uploads_every_drone_to_its_own_system_id_in_parallel(tmp_path):
    folder = make_folder(tmp_path / "m", "ardupilot", n_points=(30, 40, 50), sys_ids={1: 7, 2: 8, 3: 9})
    with MockVehicle((7, 8, 9), firmware="ardupilot") as mock:
        result = bounded(lambda: CliRunner().invoke(
            main, ["upload", str(folder), "--all", "--connection", mock.url, "--timeout", "5"]))
        assert result.exit_code == 0, result.output
        for uav, sys_id in ((1, 7), (2, 8), (3, 9)):
            assert stored(mock, sys_id)[1:] == plan_items(folder, uav)[1:]
            assert f"vehicle {sys_id}: drone {uav}'s" in result.output


def test_slow_link_with_round_trips_near_mavsdks_timeout_completes(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(2,))
    # 0.44 s round trips against MAVSDK's 0.5 s retry timeout (and the vehicle re-requesting after 0.25 s).
    with MockVehicle((1,), firmware="px4", faults=Faults(latency_s=0.22, seed=2)) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=30), 90)
        assert summary.ok, [str(f) for f in summary.failures]
        assert stored(mock, 1) == plan_items(folder, 1, "px4")


def test_slow_jittery_link_that_reorders_messages_completes(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(3,))
    # 0.2-0.45 s round trips with reordering (latency plus random jitter each way).
    with MockVehicle((1,), firmware="px4", faults=Faults(latency_s=0.1, jitter_s=0.125, seed=2)) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=30), 90)
        assert summary.ok, [str(f) for f in summary.failures]
        assert stored(mock, 1) == plan_items(folder, 1, "px4")


def test_slow_link_with_round_trips_beyond_the_timeout_completes_with_a_longer_retry_timeout(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(1,))
    with MockVehicle((1,), firmware="px4", faults=Faults(latency_s=0.3, seed=2)) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=30, retry_timeout_s=1.5), 90)
        assert summary.ok, [str(f) for f in summary.failures]
        assert stored(mock, 1) == plan_items(folder, 1, "px4")


def test_late_duplicates_never_turn_a_partial_upload_into_a_success(tmp_path):
    """Duplicates arriving after MAVSDK's retry (PX4#28738): whatever the link does, success means the
    vehicle holds exactly the plan, and a vehicle that went quiet part-way is never a success."""
    folder = make_folder(tmp_path / "m", "ardupilot", n_points=(12,))
    faults = Faults(duplicate=0.5, duplicate_delay_s=0.6, seed=4)
    with MockVehicle((1,), firmware="ardupilot", faults=faults) as mock:
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=15), 60)
        assert summary.ok, [str(f) for f in summary.failures]
        assert stored(mock, 1)[1:] == plan_items(folder)[1:]
    old = make_folder(tmp_path / "old", "ardupilot", n_points=(12,), seed=9)
    faults = Faults(duplicate=0.5, duplicate_delay_s=0.6, silent_after_item=6, seed=4)
    with MockVehicle((1,), firmware="ardupilot", faults=faults) as mock:
        mock.set_mission(tuple(_mock_items(old)))
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=6), 30)
        assert not summary.ok and not summary.results
        # ArduPilot stores items as they come: the vehicle now holds a mix, and that was not called a success.
        assert stored(mock, 1)[1:] != plan_items(folder)[1:]


def _mock_items(folder):
    from gcs.mission.plan_file import read_plan
    from tests.mavlink_mock import MissionItem

    mission = read_plan(folder / "uav-1.plan", TEMPLATES["ardupilot"])
    return [MissionItem(seq=it.seq, frame=it.frame, command=it.command, current=it.current,
                        autocontinue=it.autocontinue, param1=it.param1, param2=it.param2, param3=it.param3,
                        param4=it.param4, x=it.x, y=it.y, z=it.z, mission_type=0)
            for it in mission.upload_items()]


def test_three_uploads_in_a_row_leave_exactly_the_last_mission(tmp_path):
    folders = [make_folder(tmp_path / f"m{k}", "ardupilot", n_points=(n,), seed=k)
               for k, n in enumerate((25, 8, 15))]
    with MockVehicle((1,), firmware="ardupilot") as mock:
        with connect(mock.url) as link:
            for folder in folders:
                summary = bounded(lambda: upload_all(folder, link=link, timeout_s=5))
                assert summary.ok, summary.failures
        assert stored(mock, 1)[1:] == plan_items(folders[-1])[1:]
        assert len(mock.mission(1)) == len(plan_items(folders[-1]))


def test_missing_vehicle_is_named_with_the_ids_that_were_seen(tmp_path):
    folder = make_folder(tmp_path / "m", "px4", n_points=(3, 3))
    with MockVehicle((1, 3), firmware="px4") as mock:
        with pytest.raises(VehicleNotFoundError) as err:
            bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=1.5))
        assert err.value.missing == [2] and err.value.seen == [1, 3]
        assert "system ids seen: 1, 3" in str(err.value)
        assert mock.mission(1) == ()  # nothing uploaded when one of the fleet is missing
        result = bounded(lambda: CliRunner().invoke(
            main, ["upload", str(folder), "--sys-id", "2", "--connection", mock.url, "--discovery-timeout", "1"]))
        assert result.exit_code == 1
        assert "no vehicle with system id 2 within 1 s (system ids seen: 1, 3)" in result.output
        # --json: the outcome is a document on stdout too, for gcs upload and gcs fly alike
        for command in ("upload", "fly"):
            result = bounded(lambda: CliRunner().invoke(main, [command, str(folder), "--sys-id", "2", "--connection",
                                                                mock.url, "--discovery-timeout", "1", "--json"]))
            assert result.exit_code == 1, (command, result.output)
            doc = json.loads(result.stdout)
            assert doc["ok"] is False and doc["uavs"] == [] and doc["seen_sys_ids"] == [1, 3], command
            assert doc["error"] == "no vehicle with system id 2 within 1 s (system ids seen: 1, 3)"


def test_refuses_to_replace_the_mission_of_a_flying_vehicle_unless_forced(tmp_path):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission_raw import MissionRaw

    folder = make_folder(tmp_path / "m", "px4", n_points=(4,))
    with MockVehicle((1,), firmware="px4", speedup=20.0) as mock:
        with connect(mock.url) as link:
            assert bounded(lambda: upload_all(folder, link=link, timeout_s=5)).ok
            system = link.wait_for([1], 5)[1]

            def take_off():
                action, mission = Action(system), MissionRaw(system)
                action.arm()
                mission.start_mission()
                action.destroy()
                mission.destroy()

            bounded(take_off)
            assert mock.wait_for(lambda: mock.vehicle(1).flight.alt_m > 5.0, 10.0)
            with pytest.raises(UploadError, match="armed and flying"):
                bounded(lambda: upload_mission(system, folder / "uav-1.plan", timeout_s=5))
            result = bounded(lambda: upload_mission(system, folder / "uav-1.plan", timeout_s=5, force=True))
            assert result.items == len(plan_items(folder, 1, "px4"))


def test_default_udpin_connection_url_works_when_the_vehicle_sends_first(tmp_path):
    import socket

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()
    folder = make_folder(tmp_path / "m", "px4", n_points=(3,))
    with MockVehicle((1,), firmware="px4", client_port=port) as mock:
        assert mock.url == f"udpin://127.0.0.1:{port}"
        summary = bounded(lambda: upload_all(folder, connection=mock.url, timeout_s=5))
        assert summary.ok and summary.discovery_s < 5


def test_bad_folder_and_flag_combinations_exit_2_without_touching_a_vehicle(tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, ["upload", str(tmp_path / "none"), "--all"])
    assert result.exit_code == 2 and "no such mission folder" in result.output
    folder = make_folder(tmp_path / "m", "px4", n_points=(3, 3))
    result = runner.invoke(main, ["upload", str(folder)])
    assert result.exit_code == 2 and "--sys-id N or --all" in result.output
    result = runner.invoke(main, ["upload", str(folder), "--sys-id", "5"])
    assert result.exit_code == 2 and "no drone with system id 5" in result.output
    result = bounded(lambda: runner.invoke(main, ["upload", str(folder), "--all", "--connection", "bogus://x"]))
    assert result.exit_code == 2 and "not a MAVSDK connection URL" in result.output


def test_a_port_in_use_is_one_clear_line(tmp_path):
    import socket

    folder = make_folder(tmp_path / "m", "px4", n_points=(3,))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        url = f"udpin://127.0.0.1:{sock.getsockname()[1]}"
        result = bounded(lambda: CliRunner().invoke(main, ["upload", str(folder), "--all", "--connection", url]))
    assert result.exit_code == 1
    assert result.output.strip() == f"gcs: error: cannot open connection {url}: the port is in use " \
                                    "(another gcs upload/fly or ground station?)"


class _Item:
    def __init__(self, **kw):
        base = dict(command=16, frame=3, autocontinue=1, param1=0.0, param2=0.0, param3=0.0,
                    param4=float("nan"), x=473977420, y=85455940, z=30.0)
        base.update(kw)
        self.__dict__.update(base)


def test_first_difference_names_item_and_field_and_is_lenient_only_about_ardupilot_home():
    sent = [_Item(), _Item(command=19, param1=20.0), _Item(x=473977421)]
    assert first_difference(sent, [_Item(), _Item(command=19, param1=20.0), _Item(x=473977421)],
                            home_at_seq0=False) is None
    # 1e-7 degree is one unit of x: a difference there is caught.
    got = [_Item(), _Item(command=19, param1=20.0), _Item(x=473977420)]
    assert first_difference(sent, got, home_at_seq0=False) == (
        "item 2: x is 473977420 on the vehicle, 473977421 in the plan")
    assert "item 1: param1" in first_difference(sent, [_Item(), _Item(command=19, param1=19.0), _Item()],
                                                home_at_seq0=False)
    assert "holds 2 items, 3 were sent" in first_difference(sent, sent[:2], home_at_seq0=False)
    home = [_Item(frame=0, z=488.0, x=1, y=2)] + sent[1:]
    assert first_difference(sent, home, home_at_seq0=True) is None
    assert first_difference(sent, home, home_at_seq0=False).startswith("item 0:")


def test_the_verifying_download_waits_three_measured_round_trips_within_bounds(monkeypatch):
    from types import SimpleNamespace

    import gcs.vehicle.transfer_watch as transfer

    clock = [100.0]
    monkeypatch.setattr(transfer.time, "monotonic", lambda: clock[0])
    watch = transfer.UploadWatch(40, lambda *_: None)
    assert watch.download_wait(0.25) == 0.25  # nothing measured yet: the ceiling (--retry-timeout)
    # 20 round trips of 30 ms, 6 lost exchanges costing PX4's 250 ms re-request: the median is the round trip
    for step, gap in enumerate([0.03] * 20 + [0.25] * 6, 1):
        clock[0] += gap
        watch.on_next(SimpleNamespace(progress=step / 41))
    assert watch.download_wait(0.25) == pytest.approx(0.09)
    assert watch.download_wait(0.06) == 0.06  # never longer than asked
    fast = transfer.UploadWatch(40, lambda *_: None)
    for step in range(1, 30):
        clock[0] += 0.001
        fast.on_next(SimpleNamespace(progress=step / 41))
    assert fast.download_wait(0.25) == transfer.MIN_DOWNLOAD_WAIT_S
    assert not fast.stalled()
    clock[0] += transfer.ACK_WAIT_S + 0.1
    assert not fast.stalled()  # the last item (progress 40/41) has not gone out yet
    fast.on_next(SimpleNamespace(progress=40 / 41))
    clock[0] += transfer.ACK_WAIT_S + 0.1
    assert fast.stalled()
