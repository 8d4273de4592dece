"""Separation across battery sorties on the common clock (gcs.mission.sortie_separation)."""

import json
from dataclasses import replace

import numpy as np
import pytest

from gcs.field.geodesy import LocalFrame
from gcs.mission.sortie_separation import separate_sorties, sortie_separation, timeline
from gcs.mission.sorties import DroneEnergy, EnergyPlan, Sortie
from gcs.mission.templates import load_template
from planner.model.kinematics import FlightSpec, Limits, Point, timed_flight
from planner.model.separation import separation
from planner.model.trajectory import Phase

from tests.gcs.mission.test_sorties import _field, _run

COPTER = Limits(10.0, 2.5, 2.5, 1.5, 0.5, 10.0)
ENERGY = load_template("ardupilot-copter").energy


def _sortie(drone, index, pad, alt, points, start_s=0.0, delay_s=0.0):
    spec = FlightSpec(pad, alt, tuple(Point(x, y, alt, h) for x, y, h in points), delay_s)
    return Sortie(drone, index, None, timed_flight(COPTER, spec), start_s, 0.0)


def _plan(*drones):
    return EnergyPlan(ENERGY, tuple(DroneEnergy(i, tuple(ss)) for i, ss in enumerate(drones, 1)), None)


def _retime(sortie, extra_s, wait_s):
    """What gcs.mission.sorties.with_waits does, on the spec alone: more ground wait, a hover over the pad."""
    spec = sortie.flight.spec
    points = spec.points + ((Point(*spec.pad, spec.altitude_m, wait_s),) if wait_s > 0 else ())
    spec = replace(spec, points=points, start_delay_s=spec.start_delay_s + extra_s)
    return replace(sortie, flight=timed_flight(COPTER, spec))


def test_a_drones_sorties_are_one_flight_on_the_common_clock_on_the_ground_between():
    first = _sortie(1, 1, (0.0, 0.0), 50.0, [(300.0, 0.0, 10.0)])
    second = _sortie(1, 2, (0.0, 0.0), 50.0, [(0.0, 300.0, 10.0)], start_s=first.end_s + 120.0)
    t = timeline([first, second])
    assert t.start_s == 0.0 and t.end_s == pytest.approx(second.end_s)
    on_ground = (t.phase == int(Phase.GROUND)) & (t.t0 >= first.end_s - 1e-9)
    assert t.dur[on_ground].sum() == pytest.approx(120.0)
    assert np.allclose(t.position([first.end_s + 60.0]), [[0.0, 0.0, 0.0]])
    assert t.position([second.start_s + 20.0 + 10.0])[0][1] > 0  # the second sortie heads north


def test_a_later_sortie_that_meets_another_drone_waits_on_its_pad():
    # Drone 2 holds 120 s over (0, 300) at drone 1's altitude; drone 1's second sortie, started after its
    # swap, would fly straight through it. Its one-flight route never met drone 2 at all.
    d1 = [_sortie(1, 1, (0.0, 0.0), 50.0, [(-300.0, 0.0, 5.0)])]
    d1.append(_sortie(1, 2, (0.0, 0.0), 50.0, [(0.0, 600.0, 5.0)], start_s=d1[0].end_s + 120.0))
    d2 = [_sortie(2, 1, (150.0, 0.0), 50.0, [(0.0, 300.0, 400.0)])]
    plan = _plan(d1, d2)
    assert not sortie_separation(plan, 100.0, 10.0).ok
    calls = []

    def rebuild(s, extra, wait):
        calls.append((s.drone, s.index, extra, wait))
        return _retime(s, extra, wait)

    fixed = separate_sorties(plan, rebuild, 100.0, 10.0)
    assert sortie_separation(fixed, 100.0, 10.0).ok
    (drone, index, extra, wait), = calls
    assert (drone, index) == (1, 2) and extra > 0 and wait == 0.0  # a free ground wait, in the mission
    assert fixed.drones[1].sorties[0] is d2[0]  # the drone flying one sortie keeps its mission
    # a wait the battery cannot take is not written: the conflict stays, for the check to refuse the plan
    kept = separate_sorties(plan, lambda s, e, w: None, 100.0, 10.0)
    assert not sortie_separation(kept, 100.0, 10.0).ok


def test_plan_with_sorties_is_separated_over_every_written_sortie(tmp_path):
    """Independent re-check from the written files: each sortie's .plan flies from the drone's pad at its own
    layer; decoded, timed and put on the common clock at plan.json's start_s, every sortie of every drone keeps
    d_min or d_min_vertical, take-off to landing."""
    from gcs.mission.flight_plan import decode_mission
    from gcs.mission.plan_file import read_plan

    out = tmp_path / "m"
    r = _run("plan", _field(tmp_path), "--uavs", 2, "--battery-wh", 45, "--out", out)
    assert r.exit_code == 0, r.output
    assert "separation is checked on the route flown as one flight only" not in r.output
    doc = json.loads((out / "plan.json").read_text())
    assert doc["energy"]["swaps"] >= 1 and doc["checks"]["ok"] and doc["separation"]["ok"]
    frame = LocalFrame(doc["home"]["lat"], doc["home"]["lon"])
    t = load_template(doc["template"])
    flights = []
    for u in doc["uavs"]:
        pad = frame.to_local(np.array([u["pad"]["lat"]]), np.array([u["pad"]["lon"]]))[0]
        sorties = []
        for s in u["sorties"]:
            mission = read_plan(out / s["file"], t)
            spec, speed = decode_mission(mission, frame, pad)
            assert spec.altitude_m == pytest.approx(u["altitude_m"], abs=1e-3)
            sorties.append(Sortie(u["id"], 0, None, timed_flight(t.limits(speed), spec), s["start_s"], 0.0))
        flights.append(timeline(sorties))
    sep = separation(flights, doc["separation"]["d_min_m"], doc["separation"]["d_min_vertical_m"])
    assert sep.ok, sep.conflicts
    assert sep.min_horizontal_m == pytest.approx(doc["separation"]["min_horizontal_m"], abs=0.05)


def test_pad_failures_are_told_apart_by_kind_not_by_their_wording():
    """The sortie check keeps the pads' failures and replaces the conflicts in the air: it reads Failure.kind,
    which check_separation sets, not the message's first words."""
    from types import SimpleNamespace

    from gcs.mission.checks import CheckContext, CheckReport, Failure, check_separation
    from gcs.mission.sortie_separation import failures_on_the_ground
    from planner.model.trajectory import Trajectory

    def on_pad(x):  # standing on its pad: the ground does not count as a conflict
        return SimpleNamespace(drone=int(x) + 1, pad_xy=(x, 0.0), trajectory=Trajectory(
            np.array([0.0]), np.array([10.0]), np.array([[x, 0.0, 0.0]]), np.zeros((1, 3)), np.zeros((1, 3)),
            np.array([int(Phase.GROUND)])))

    ctx = CheckContext(SimpleNamespace(params=SimpleNamespace(d_min_m=100.0, d_min_vertical_m=10.0)),
                       SimpleNamespace(flying=lambda: [on_pad(0.0), on_pad(30.0)]))
    (pads,) = check_separation(ctx)
    assert pads.kind == "pads" and "30.0 m apart" in pads.message
    reworded = replace(pads, message="drone pads 1 and 2 too close")  # any wording: still the pads
    air = Failure("separation", "the pads' drones 1 and 2 are 5.0 m apart", kind="conflict")
    other = Failure("data", "sensor 3 short")
    assert failures_on_the_ground(CheckReport((reworded, air, other))) == (reworded, other)
