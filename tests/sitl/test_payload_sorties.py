"""A drone's battery sorties are one flight for its payload: what it brings home adds up over all of them, the
sensors keep what earlier sorties left, and each sortie's mission executes its part of plan.json's schedule.

The 8-sensor test field on ``px4-multicopter`` with 25 Wh packs: drone 1 flies 2 sorties (its route cut at a
waypoint), drone 2 one. Flown in-process by ``sitl.offline`` (each later sortie started at plan.json's
``start_s``), no MAVLink, about a second of flying.
"""

from __future__ import annotations

import dataclasses

import pytest

from gcs.bench.fading import sitl_missions
from gcs.mission.planning import PlanOptions, plan_mission
from sitl.item_map import map_items
from sitl.offline import fly_offline
from sitl.schedule import parse_plan
from tests.test_end_to_end import HOME, SENSORS_CSV


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    path = tmp_path_factory.mktemp("field") / "sensors.csv"
    path.write_text(SENSORS_CSV)
    return plan_mission(path, None, PlanOptions(uavs=2, home=HOME, template="px4-multicopter", battery_wh=25.0))


def _items(mission):
    from sitl.mission_store import MissionItem

    return [MissionItem(i.seq, i.frame, i.command, i.current, i.autocontinue, i.param1, i.param2, i.param3,
                        i.param4, i.x, i.y, i.z) for i in mission.upload_items()]


def _fly(planned, **kw):
    doc = planned.document
    later = {}
    for (drone, j), mission in sorted(planned.sortie_missions.items()):
        uav = doc["uavs"][drone - 1]
        if j > 1:
            later.setdefault(uav["sys_id"], []).append((uav["sorties"][j - 1]["start_s"], _items(mission)))
    two = {sid for sid, s in later.items() if s}
    assert two, "the field must give one drone two sorties"
    missions = sitl_missions(planned)
    for drone, j in planned.sortie_missions:  # sortie 1 of a drone that flies several: its own file
        sid = doc["uavs"][drone - 1]["sys_id"]
        if j == 1 and sid in two:
            missions[sid] = _items(planned.sortie_missions[(drone, 1)])
    return fly_offline(missions, parse_plan(doc), later=later, ardupilot=False, **kw), two


def test_every_sortie_of_a_drone_maps_onto_its_run_of_the_plan_waypoints(planned):
    doc = planned.document
    plan = parse_plan(doc)
    drone = next(i for i, u in enumerate(doc["uavs"], 1) if len(u["sorties"]) == 2)
    sched = plan.for_sys_id(doc["uavs"][drone - 1]["sys_id"])
    assert sched.sorties == 2
    first = map_items(_items(planned.sortie_missions[(drone, 1)]), sched.waypoints, sched.sorties)
    second = map_items(_items(planned.sortie_missions[(drone, 2)]), sched.waypoints, sched.sorties)
    assert first.mismatch is None and second.mismatch is None
    assert first.first == 0 and second.first > 0
    covered = sorted(w for m in (first, second) for kind, w in m.seqs.values() if kind != "home")
    assert set(covered) == set(range(len(sched.waypoints)))  # together the sorties hold the whole route
    # a drone planned for one sortie that holds only part of its route is not the plan's mission
    assert map_items(_items(planned.sortie_missions[(drone, 2)]), sched.waypoints, 1).mismatch


def test_the_data_a_drone_brings_home_adds_up_over_its_sorties(planned):
    run, two = _fly(planned, seed=3, step_s=0.5)
    by_sys = {d.sys_id: d for d in run.drones}
    # every bit the sensors gave is in some drone's account: none lost with an earlier sortie
    assert sum(sum(d.got_bits) for d in run.drones) == pytest.approx(sum(run.collected_bits()), rel=1e-9)
    # the plan's promise, kept over both sorties: every sensor gave all it holds
    assert run.collected_bits() == pytest.approx([s.data_bits for s in run.field.sensors], rel=1e-6)
    for sid in two:
        d = by_sys[sid]
        assert d.payload.policy == "schedule"  # each sortie executed the plan's slots, none fell to greedy
        # data from both sorties: some received before the swap, some after it
        swap = next(u["sorties"][1]["start_s"] for u in planned.document["uavs"] if u["sys_id"] == sid)
        before = sum(b - a for _, _, _, a, b in d.executed if b <= swap)
        after = sum(b - a for _, _, _, a, b in d.executed if a >= swap)
        assert before > 0 and after > 0
        # the summary the vehicle sends (RX_MBIT) counts the whole flight
        msgs = d.payload.messages(1e6, 1e6)
        rx = next(m.value for m in msgs if m.get_type() == "NAMED_VALUE_FLOAT" and m.name == "RX_MBIT")
        assert rx == pytest.approx(sum(d.got_bits) / 1e6, rel=1e-6)


def test_sensors_are_not_refilled_while_every_drone_is_down_for_a_swap(planned):
    # only the two-sortie drone flies: during its swap no drone is in the air, which used to start a new
    # flight of the field (full buffers again, a new shadowing draw)
    doc = planned.document
    drone = next(i for i, u in enumerate(doc["uavs"], 1) if len(u["sorties"]) == 2)
    sid = doc["uavs"][drone - 1]["sys_id"]
    plan = parse_plan(doc)
    plan = dataclasses.replace(plan, drones={sid: plan.drones[sid]})
    later = {sid: [(doc["uavs"][drone - 1]["sorties"][1]["start_s"], _items(planned.sortie_missions[(drone, 2)]))]}
    run = fly_offline({sid: _items(planned.sortie_missions[(drone, 1)])}, plan, later=later, ardupilot=False,
                      seed=1, step_s=0.5)
    assert run.field.flight == 0  # one flight of the field over both sorties
    (d,) = run.drones
    assert sum(d.got_bits) == pytest.approx(sum(run.collected_bits()), rel=1e-9)
    assert all(got <= s.data_bits + 1e-6 for s, got in zip(run.field.sensors, d.got_bits))


def test_greedy_payloads_tell_a_later_sortie_and_listen_all_through_it(planned, tmp_path):
    """gcs sitl --greedy keeps the schedule only to tell a later sortie (so its data adds up too), and listens the
    whole of every sortie, also on the leg from the pad to a later sortie's first waypoint (no leg of the plan)."""
    import json
    from types import SimpleNamespace

    from sitl.equip import equip
    from sitl.flight import Event

    doc = planned.document
    (tmp_path / "plan.json").write_text(json.dumps(doc))
    drone = next(i for i, u in enumerate(doc["uavs"], 1) if len(u["sorties"]) == 2)
    sid = doc["uavs"][drone - 1]["sys_id"]
    vehicles = [SimpleNamespace(sys_id=u["sys_id"], payload=None) for u in doc["uavs"]]
    equip(vehicles, plan_dir=tmp_path, greedy=True)
    payload = next(v.payload for v in vehicles if v.sys_id == sid)
    assert payload.policy == "greedy" and payload.schedule is not None
    first, second = (_items(planned.sortie_missions[(drone, j)]) for j in (1, 2))
    for items, t in ((first, 0.0), (second, 300.0)):
        payload._map_items(items)
        payload._on_event(Event("mission_start", t))
        enter = next((seq for seq, (kind, _) in payload._seq_map.items() if kind == "enter"), None)
        for it in items:
            payload._on_event(Event("current", t + 1.0, it.seq))
            assert payload._phase[0] != "idle", (it.seq, enter)
    assert payload.mission_start_s == 0.0  # the second sortie went on with the first one's flight

    run, two = _fly(planned, policy="greedy", seed=2, step_s=0.5)
    assert run.field.flight == 0
    assert sum(sum(d.got_bits) for d in run.drones) == pytest.approx(sum(run.collected_bits()), rel=1e-9)
