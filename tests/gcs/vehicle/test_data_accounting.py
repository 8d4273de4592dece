"""gcs fly's data accounting from the payload's MAVLink reports (DataWatch fed by hand)."""

import pytest

from gcs.vehicle.data_accounting import DataWatch

COLLECTION = {
    "sensors": [{"id": "A", "lat": 1.0, "lon": 2.0, "data_mbit": 10.0},
                {"id": 7, "lat": 1.1, "lon": 2.1, "data_mbit": 4.0},
                {"id": "C", "lat": 1.2, "lon": 2.2, "data_mbit": 5.0}],
    "uavs": [{"id": 1, "sys_id": 1, "planned_mbit": 12.0}, {"id": 2, "sys_id": 2, "planned_mbit": 8.0}],
    "home": {"lat": 1.0, "lon": 2.0},
}


def _value(watch, sys_id, t_s, name, value):
    watch.feed(sys_id, "NAMED_VALUE_FLOAT", {"time_boot_ms": int(t_s * 1000), "name": name, "value": value})


def test_sums_drones_takes_latest_values_and_names_shortfalls():
    w = DataWatch(COLLECTION)
    _value(w, 1, 5.0, "S0", 9.0)  # an earlier flight: before this flight's start marker
    w.feed(1, "STATUSTEXT", {"text": "mission start t=10.000 s"})
    w.feed(2, "STATUSTEXT", {"text": "mission start t=10.500 s"})
    _value(w, 1, 20.0, "S0", 3.0)
    _value(w, 1, 30.0, "S0", 6.0)
    _value(w, 1, 25.0, "S0", 5.0)  # a late repeat of an older value
    _value(w, 2, 40.0, "S0", 4.0)
    _value(w, 2, 41.0, "D0", 30.5)
    _value(w, 2, 42.0, "D0", 30.5)
    _value(w, 1, 50.0, "S1", 2.5)
    _value(w, 2, 60.0, "S2", 5.0)
    _value(w, 2, 61.0, "RX_MBIT", 9.0)
    report = w.report()
    by_id = {s.id: s for s in report.sensors}
    assert by_id["A"].collected_mbit == pytest.approx(10.0) and by_id["A"].complete
    assert by_id["A"].complete_s == pytest.approx(30.5)
    assert by_id[7].collected_mbit == pytest.approx(2.5) and not by_id[7].complete
    assert by_id["C"].complete and by_id["C"].complete_s is None  # its D value was lost: still complete
    assert [s.id for s in report.shortfalls] == [7]
    assert report.collected_mbit == {1: pytest.approx(8.5), 2: pytest.approx(9.0)}
    assert report.planned_mbit == {1: 12.0, 2: 8.0}
    assert "9.0 of 8.0 Mbit" in w.live(2)
    assert w.live(1).split() == ["data", "-", "of", "12.0", "Mbit"]  # no RX_MBIT heard: not "0.0 collected"
    rows = report.sensors_json()
    assert rows[1] == {"id": 7, "required_mbit": 4.0, "collected_mbit": 2.5, "complete": False, "complete_s": None,
                       "lat": 1.1, "lon": 2.1}


def test_a_drone_s_battery_sorties_count_as_one_flight():
    """The payload's S<i> add up over a drone's sorties (gcs sitl): what an earlier sortie reported (a sensor it
    completed, D<i>) is not hidden by a later sortie's start marker."""
    w = DataWatch(COLLECTION)
    w.feed(1, "STATUSTEXT", {"text": "mission start t=10.000 s"})  # sortie 1
    _value(w, 1, 40.0, "S1", 4.0)
    _value(w, 1, 41.0, "D1", 31.0)  # sensor 7 done in sortie 1, 31 s after the common start
    _value(w, 1, 60.0, "S0", 2.0)
    w.feed(1, "STATUSTEXT", {"text": "mission start t=300.000 s"})  # sortie 2, after the swap
    w.feed(1, "STATUSTEXT", {"text": "mission start t=300.000 s"})  # (texts are repeated)
    _value(w, 1, 350.0, "S0", 10.0)  # the whole flight's: 2 Mbit before the swap, 8 after
    report = w.report()
    by_id = {s.id: s for s in report.sensors}
    assert by_id[7].complete and by_id[7].collected_mbit == pytest.approx(4.0)
    assert by_id[7].complete_s == pytest.approx(31.0)
    assert by_id["A"].complete and by_id["A"].collected_mbit == pytest.approx(10.0)
    assert report.collected_mbit[1] == pytest.approx(14.0)



def test_only_payload_reports_count_as_heard():
    w = DataWatch(COLLECTION)
    w.feed(1, "STATUSTEXT", {"text": "mission start t=1.0 s"})
    w.feed(1, "NAMED_VALUE_FLOAT", {"name": "MIS_T0_S", "value": 1.0, "time_boot_ms": 1000})
    w.feed(1, "NAMED_VALUE_FLOAT", {"name": "DIST_M", "value": 50.0, "time_boot_ms": 2000})
    assert not w.heard_payload()  # gcs sitl without --plan: the vehicle's own values, no payload
    w.feed(2, "NAMED_VALUE_FLOAT", {"name": "RX_MBIT", "value": 0.0, "time_boot_ms": 3000})
    assert w.heard_payload()  # a payload that has received nothing yet still reports
