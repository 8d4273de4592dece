"""The vehicle side of the mission protocol, driven message by message (no sockets)."""

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mission_store import MissionItem, MissionStore

GCS = (255, 190)


def _gcs(src=GCS):
    return mavlink.MAVLink(None, srcSystem=src[0], srcComponent=src[1])


def _msg(kind, *args, src=GCS):
    """A message as it arrives from a ground station (header filled in by packing it)."""
    enc = _gcs(src)
    msg = getattr(enc, f"{kind}_encode")(*args)
    msg.pack(enc)
    return msg


def _item_msg(seq, target=1, src=GCS, lat_e7=473977420, command=mavlink.MAV_CMD_NAV_WAYPOINT):
    return _msg("mission_item_int", target, 1, seq, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, command, 0, 1,
                float(seq), 0.0, 0.0, 0.0, lat_e7 + seq, 85455940, 30.0, 0, src=src)


def _types(replies):
    return [(r.get_type(), getattr(r, "seq", getattr(r, "type", None))) for r in replies]


def upload(store, n, target=1, t=0.0, lat_e7=473977420):
    replies = store.handle(_msg("mission_count", target, 1, n, 0), t)
    log = list(replies)
    while replies and replies[-1].get_type() == "MISSION_REQUEST_INT":
        replies = store.handle(_item_msg(replies[-1].seq, target, lat_e7=lat_e7), t)
        log += replies
    return log


def test_upload_requests_each_item_in_order_and_acknowledges():
    store = MissionStore(1)
    log = upload(store, 3)
    assert _types(log) == [("MISSION_REQUEST_INT", 0), ("MISSION_REQUEST_INT", 1), ("MISSION_REQUEST_INT", 2),
                           ("MISSION_ACK", mavlink.MAV_MISSION_ACCEPTED)]
    assert all((r.target_system, r.target_component) == GCS for r in log)
    assert [i.seq for i in store.items()] == [0, 1, 2]
    assert store.items()[2] == MissionItem(2, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_CMD_NAV_WAYPOINT,
                                           0, 1, 2.0, 0.0, 0.0, 0.0, 473977422, 85455940, 30.0, 0)


def test_download_returns_what_was_uploaded():
    store = MissionStore(1)
    upload(store, 4)
    (count,) = store.handle(_msg("mission_request_list", 1, 1, 0), 0.0)
    assert (count.get_type(), count.count) == ("MISSION_COUNT", 4)
    got = [store.handle(_msg("mission_request_int", 1, 1, seq, 0), 0.0)[0] for seq in range(4)]
    assert [MissionItem.from_msg(m) for m in got] == list(store.items())
    (ack,) = store.handle(_msg("mission_request_int", 1, 1, 4, 0), 0.0)
    assert ack.type == mavlink.MAV_MISSION_INVALID_SEQUENCE


def test_ardupilot_reports_home_at_seq0_on_download():
    store = MissionStore(1, home_at_seq0=True, home=lambda: (470000000, 80000000, 500.0))
    upload(store, 3)
    (item0,) = store.handle(_msg("mission_request_int", 1, 1, 0, 0), 0.0)
    assert (item0.x, item0.y, item0.z, item0.frame) == (470000000, 80000000, 500.0, mavlink.MAV_FRAME_GLOBAL)
    assert store.items()[0].x == 473977420  # stored as uploaded
    (item1,) = store.handle(_msg("mission_request_int", 1, 1, 1, 0), 0.0)
    assert item1.x == 473977421


def test_clear_all_and_count_zero_clear():
    store = MissionStore(1)
    upload(store, 3)
    (ack,) = store.handle(_msg("mission_clear_all", 1, 1, 0), 0.0)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED and store.items() == ()
    upload(store, 3)
    (ack,) = store.handle(_msg("mission_count", 1, 1, 0, 0), 0.0)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED and store.items() == ()


def test_item_ahead_of_the_request_is_invalid_sequence_and_keeps_the_old_mission():
    store = MissionStore(1, atomic=True)
    upload(store, 2, lat_e7=10)
    old = store.items()
    store.handle(_msg("mission_count", 1, 1, 3, 0), 0.0)
    store.handle(_item_msg(0), 0.0)
    (ack,) = store.handle(_item_msg(2), 0.0)
    assert ack.get_type() == "MISSION_ACK" and ack.type == mavlink.MAV_MISSION_INVALID_SEQUENCE
    assert store.items() == old and not store.uploading
    assert store.handle(_item_msg(1), 0.0) == []  # the transfer is over


def test_too_many_items_is_no_space():
    store = MissionStore(1, capacity=10)
    (ack,) = store.handle(_msg("mission_count", 1, 1, 11, 0), 0.0)
    assert ack.type == mavlink.MAV_MISSION_NO_SPACE and not store.uploading
    assert _types(upload(store, 10))[-1] == ("MISSION_ACK", mavlink.MAV_MISSION_ACCEPTED)


def test_messages_for_other_systems_or_components_are_ignored():
    store = MissionStore(1)
    assert store.handle(_msg("mission_count", 2, 1, 3, 0), 0.0) == []
    assert store.handle(_msg("mission_count", 1, 5, 3, 0), 0.0) == []
    assert store.handle(_msg("mission_request_list", 2, 0, 0), 0.0) == []
    assert store.handle(_msg("mission_clear_all", 3, 1, 0), 0.0) == []
    assert not store.uploading
    # broadcast (0) reaches everyone
    assert _types(store.handle(_msg("mission_count", 0, 0, 1, 0), 0.0)) == [("MISSION_REQUEST_INT", 0)]
    # an item for vehicle 2 in the middle of our transfer does not count as ours
    assert store.handle(_item_msg(0, target=2), 0.0) == [] and store.uploading


def test_two_partners_do_not_mix():
    store = MissionStore(1)
    store.handle(_msg("mission_count", 1, 1, 2, 0), 0.0)
    assert store.handle(_item_msg(0, src=(254, 190)), 0.0) == []  # not the partner of this transfer
    assert _types(store.handle(_item_msg(0), 0.0)) == [("MISSION_REQUEST_INT", 1)]


def test_duplicates_retries_and_going_back():
    store = MissionStore(1, request_timeout_s=0.25, max_retries=2)
    store.handle(_msg("mission_count", 1, 1, 4, 0), 0.0)
    assert _types(store.handle(_msg("mission_count", 1, 1, 4, 0), 0.1)) == [("MISSION_REQUEST_INT", 0)]
    store.handle(_item_msg(0), 0.1)
    # the same ground station starting again (its retry of a failed upload): from item 0
    assert _types(store.handle(_msg("mission_count", 1, 1, 4, 0), 0.15)) == [("MISSION_REQUEST_INT", 0)]
    other = _msg("mission_count", 1, 1, 4, 0)
    other.get_srcSystem = lambda: 77  # another ground station meanwhile: denied, the transfer goes on
    assert [m.type for m in store.handle(other, 0.15)] == [mavlink.MAV_MISSION_DENIED]
    store.handle(_item_msg(0), 0.15)
    store.handle(_item_msg(1), 0.2)
    store.handle(_item_msg(2), 0.2)
    assert store.handle(_item_msg(2), 0.2) == []  # duplicate of the item just stored
    assert _types(store.handle(_item_msg(0), 0.2)) == [("MISSION_REQUEST_INT", 1)]  # the GCS went back
    assert store.poll(0.3) == []
    assert _types(store.poll(0.46)) == [("MISSION_REQUEST_INT", 1)]
    assert _types(store.poll(0.72)) == [("MISSION_REQUEST_INT", 1)]
    assert store.poll(0.98) == [] and not store.uploading  # abandoned after max_retries


def test_interrupted_upload_on_ardupilot_leaves_a_mix_of_old_and_new():
    store = MissionStore(1, atomic=False)
    upload(store, 4, lat_e7=100)
    store.handle(_msg("mission_count", 1, 1, 4, 0), 0.0)
    store.handle(_item_msg(0, lat_e7=900), 0.0)
    store.handle(_item_msg(1, lat_e7=900), 0.0)
    assert [i.x for i in store.items()] == [900, 901, 102, 103]
    upload(store, 2, lat_e7=500)
    assert [i.x for i in store.items()] == [500, 501]  # a completed upload truncates


def test_float_mission_item_is_converted_to_1e7_degrees():
    store = MissionStore(1)
    store.handle(_msg("mission_count", 1, 1, 1, 0), 0.0)
    (ack,) = store.handle(_msg("mission_item", 1, 1, 0, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, 47.3977420,
                               8.5455940, 30.0, 0), 0.0)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert (store.items()[0].x, store.items()[0].y) == (473977420, 85455940)


def test_re_requests_wait_longer_on_a_slow_link():
    store = MissionStore(1, request_timeout_s=0.25)
    assert store.retry_interval_s == 0.25
    store.handle(_msg("mission_count", 1, 1, 10, 0), 0.0)
    t = 0.0
    for seq in range(5):  # every item answers 0.4 s after its request
        t += 0.4
        store.handle(_item_msg(seq), t)
    assert store.retry_interval_s >= 0.8
    assert store.poll(t + 0.5) == []  # a fixed 250 ms would have duplicated the request by now
    assert _types(store.poll(t + store.retry_interval_s + 1e-6)) == [("MISSION_REQUEST_INT", 5)]


def test_ardupilot_keeps_hold_times_in_whole_seconds():
    store = MissionStore(1, whole_seconds=True)
    store.handle(_msg("mission_count", 1, 1, 2, 0), 0.0)
    store.handle(_msg("mission_item_int", 1, 1, 0, 3, mavlink.MAV_CMD_NAV_LOITER_TIME, 0, 1, 12.7, 0, 0, 0,
                      1, 1, 30.0, 0), 0.0)
    store.handle(_msg("mission_item_int", 1, 1, 1, 3, mavlink.MAV_CMD_DO_CHANGE_SPEED, 0, 1, 1.5, 7.5, -1, 0,
                      0, 0, 0.0, 0), 0.0)
    assert [(i.param1, i.param2) for i in store.items()] == [(12.0, 0.0), (1.5, 7.5)]
    store.handle(_msg("mission_count", 1, 1, 1, 0), 0.0)
    store.handle(_msg("mission_item_int", 1, 1, 0, 3, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, float("nan"), 0, 0,
                      0, 1, 1, 30.0, 0), 0.0)
    assert store.items()[0].param1 == 0.0  # NaN ("unset") is no hold


def test_a_fence_over_the_stores_fence_capacity_gets_no_space_and_a_mission_is_not_limited_by_it():
    from sitl.mission_store import FENCE_CAPACITY

    assert FENCE_CAPACITY["px4"] == 64
    store = MissionStore(1, capacity=500, fence_capacity=64)
    (ack,) = store.handle(_msg("mission_count", 1, 1, 65, mavlink.MAV_MISSION_TYPE_FENCE), 0.0)
    assert ack.get_type() == "MISSION_ACK" and ack.type == mavlink.MAV_MISSION_NO_SPACE and ack.mission_type == 1
    (req,) = store.handle(_msg("mission_count", 1, 1, 64, mavlink.MAV_MISSION_TYPE_FENCE), 0.1)
    assert req.get_type() == "MISSION_REQUEST_INT"
    other = MissionStore(1, capacity=500, fence_capacity=64)
    (req,) = other.handle(_msg("mission_count", 1, 1, 400, mavlink.MAV_MISSION_TYPE_MISSION), 0.0)
    assert req.get_type() == "MISSION_REQUEST_INT"
