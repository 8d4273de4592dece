"""Missions within the battery: sorties with swaps, their files and plan.json fields, refusals, --uavs auto."""

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from gcs.cli import main
from gcs.errors import GcsEnergyError
from gcs.mission.planning import PlanOptions, plan_mission
from gcs.mission.flight_plan import decode_mission
from planner.model.kinematics import timed_flight
from gcs.mission.templates import TEMPLATE_NAMES, load_template
from planner.model.energy import trajectory_energy_wh

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "sensors.csv"


def _field(tmp_path, n=12, km=3.0, mbit=40.0, seed=1):
    rng = np.random.default_rng(seed)
    lat = 47.0 + rng.uniform(-0.5, 0.5, n) * km / 111.1
    lon = 8.0 + rng.uniform(-0.5, 0.5, n) * km / 75.8
    p = tmp_path / "field.csv"
    p.write_text("id,lat,lon,data_mbit\n" + "".join(f"s{i},{a:.6f},{b:.6f},{mbit}\n" for i, (a, b) in
                                                   enumerate(zip(lat, lon))))
    return p


def _run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _recheck(planned):
    """Every sortie's energy, recomputed from its written items (decoded and timed again), within the usable
    battery."""
    t = planned.settings.template
    e = planned.settings.energy
    pads = {d.drone: d.pad_xy for d in planned.flight_plan.flying()}
    for d in planned.energy_plan.drones:
        for s in d.sorties:
            mission = planned.sortie_missions[(d.drone, s.index)]
            # every sortie flies from the drone's own pad (the flight plan's layout)
            origin = pads.get(d.drone, planned.plan.depot_xy)
            spec, speed = decode_mission(mission, planned.scenario.frame, origin)
            wh = trajectory_energy_wh(timed_flight(t.limits(speed), spec).trajectory, e)
            assert wh == pytest.approx(s.energy_wh, rel=1e-6)
            assert wh <= e.usable_wh * (1 + 1e-9)


@pytest.mark.parametrize("template", TEMPLATE_NAMES)
def test_no_shipped_template_plans_a_sortie_over_its_battery(template):
    try:
        planned = plan_mission(EXAMPLE, None, PlanOptions(uavs=3, template=template, algorithm="FHF"))
    except GcsEnergyError as exc:  # refused, nothing planned over the battery
        assert "Wh more than its usable" in str(exc)
        return
    _recheck(planned)
    assert planned.document["energy"]["ok"]


def test_sorties_files_times_and_fields(tmp_path):
    field = _field(tmp_path)
    out = tmp_path / "m"
    r = _run("plan", field, "--uavs", 2, "--battery-wh", 45, "--out", out, "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "plan.json").read_text())
    swap = doc["energy"]["params"]["battery_swap_s"]
    assert doc["energy"]["swaps"] >= 1 and doc["energy"]["ok"]
    for u in doc["uavs"]:
        files = [s["file"] for s in u["sorties"]]
        assert files[0] == f"uav-{u['id']}.plan"
        assert files[1:] == [f"uav-{u['id']}-{j}.plan" for j in range(2, len(files) + 1)]
        for s in files:
            assert (out / s).is_file() and (out / s.replace(".plan", ".waypoints")).is_file()
        for a, b in zip(u["sorties"], u["sorties"][1:]):
            assert b["start_s"] == pytest.approx(a["end_s"] + swap, abs=2e-3)
        assert u["energy_wh"] == pytest.approx(sum(s["energy_wh"] for s in u["sorties"]), abs=0.01)
        assert u["battery_wh"] == 45.0
        usable = 45.0 * (1 - doc["energy"]["params"]["reserve_fraction"])
        assert u["energy_margin"] == pytest.approx(1 - max(s["energy_wh"] for s in u["sorties"]) / usable, abs=1e-3)
    # a later plan with one sortie each removes the sortie files
    r = _run("plan", field, "--uavs", 2, "--out", out)
    assert r.exit_code == 0, r.output
    assert not list(out.glob("uav-*-*.plan"))


def test_max_sorties_refusal_names_the_missing_energy_and_the_drones(tmp_path):
    field = _field(tmp_path)
    out = tmp_path / "m"
    r = _run("plan", field, "--uavs", 1, "--battery-wh", 45, "--max-sorties", 1, "--out", out)
    assert r.exit_code == 3
    line = r.output.strip()
    assert len(line.splitlines()) == 1 and line.startswith("gcs: error: drone 1 needs ")
    assert "Wh more than its usable 36.0 Wh battery within 1 sortie" in line
    assert "drones would do it (--uavs " in line
    assert not out.exists()
    k = int(line.rsplit("--uavs ", 1)[1].rstrip(")"))
    r = _run("plan", field, "--uavs", k, "--battery-wh", 45, "--max-sorties", 1, "--out", out)
    assert r.exit_code == 0, r.output


def test_uavs_auto_returns_k_that_fits_while_k_minus_1_does_not(tmp_path):
    field = _field(tmp_path)
    out = tmp_path / "m"
    r = _run("plan", field, "--uavs", "auto", "--battery-wh", 45, "--out", out)
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "plan.json").read_text())
    k = len(doc["uavs"])
    assert k >= 2 and "--uavs auto: " in r.output
    assert all(len(u["sorties"]) == 1 for u in doc["uavs"])
    r = _run("plan", field, "--uavs", k - 1, "--battery-wh", 45, "--max-sorties", 1, "--out", tmp_path / "n")
    assert r.exit_code == 3 and "Wh more than" in r.output
    r = _run("plan", field, "--uavs", "auto", "--max-uavs", k - 1, "--battery-wh", 45, "--out", tmp_path / "o")
    assert r.exit_code == 3 and f"even {k - 1} drones" in r.output and "Wh more" in r.output


def test_a_hover_longer_than_a_battery_is_flown_in_parts(tmp_path):
    p = tmp_path / "one.csv"
    p.write_text("id,lat,lon,data_mbit\nbig,47.001,8.001,200000\n")
    planned = plan_mission(p, tmp_path / "m", PlanOptions(uavs=1))
    sorties = planned.energy_plan.drones[0].sorties
    assert len(sorties) >= 2
    xy = {(round(s.route.stops[0].x, 3), round(s.route.stops[0].y, 3)) for s in sorties}
    assert len(xy) == 1  # the same point every time
    assert sum(s.route.hover_time_s for s in sorties) >= planned.plan.routes[0].hover_time_s - 1e-6
    _recheck(planned)


def test_force_writes_an_over_battery_mission_and_says_so(tmp_path):
    field = _field(tmp_path)
    out = tmp_path / "m"
    r = _run("plan", field, "--uavs", 1, "--battery-wh", 45, "--max-sorties", 1, "--force", "--out", out)
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "plan.json").read_text())
    assert doc["energy"]["ok"] is False and doc["uavs"][0]["energy_margin"] < 0
    assert "--force" in r.output and "battery failsafe" in r.output


def test_speed_auto_picks_the_fastest_completion_within_the_battery(tmp_path):
    field = _field(tmp_path, n=6)
    r = _run("plan", field, "--uavs", 1, "--speed", "auto", "--out", tmp_path / "m", "--algorithm", "FHF")
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "m" / "plan.json").read_text())
    chosen = doc["params"]["speed_mps"]
    assert "--speed auto: " in r.output
    for v in (5.0, load_template("ardupilot-copter").max_speed_mps):
        other = plan_mission(field, None, PlanOptions(uavs=1, speed_mps=v, algorithm="FHF"))
        assert doc["energy"]["completion_time_s"] <= other.energy_plan.completion_time_s + 1e-3 or chosen == v


def test_the_plot_draws_each_sortie(tmp_path):
    pytest.importorskip("matplotlib")
    from gcs.mission.plot import plot_plan

    planned = plan_mission(_field(tmp_path), None, PlanOptions(uavs=2, battery_wh=45.0))
    ax = plot_plan(planned)
    n = sum(len(d.sorties) for d in planned.energy_plan.drones)
    assert n > 2
    styles = [line.get_linestyle() for line in ax.lines if line.get_color() != "k"]
    assert len(styles) >= n and "--" in styles
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("sorties" in x for x in labels)


def test_a_far_hover_is_cut_into_parts_that_fit_after_rounding_to_whole_seconds():
    """A stop the battery barely reaches leaves room for 1.5 s of hover per sortie. ArduPilot rounds each part up
    to whole seconds, so parts sized to the room (10 s / 7 = 1.43 s -> 2 s) never fit and the split found no
    plan ('needs ... Wh more'); parts of whole seconds that fit (10 x 1 s) do."""
    from gcs.mission.sorties import _chunk_hovers, _costs
    from planner.model.energy import climb_and_landing, power_w, rest_to_rest_legs
    from planner.model.plan import Stop, make_route
    from planner.routing.sorties import split_sorties

    t = load_template("ardupilot-copter")
    assert t.hover_step_s == 1.0
    e, limits, alt, x = t.energy, t.limits(10.0), 50.0, 1500.0
    route = make_route((0.0, 0.0), [Stop(x, 0.0, 10.0, (0,), (10.0,))], 10.0)
    _, trip = rest_to_rest_legs(e, limits, [x])
    per_s = power_w(e, 0.0) / 3600.0
    cap = climb_and_landing(e, limits, alt)[2] + 2 * float(trip[0]) + 1.5 * per_s
    stops, cols, (short, _) = _chunk_hovers(route, (0.0, 0.0), cap, e, limits, alt, 1.0)
    assert short == 0 and sum(s.hover_s for s in stops) == pytest.approx(10.0)
    assert all(s.hover_s == 1.0 for s in stops)  # whole seconds, as the autopilot flies them
    split = split_sorties(_costs(stops, cols, (0.0, 0.0), e, limits, alt, cap, 0.0))
    assert len(split.bounds) == 10 and max(split.energies_wh) <= cap
    # room for less than one second of hover beside the trip: refused as out of reach, not as a failed split
    _, _, (short, far) = _chunk_hovers(route, (0.0, 0.0), cap - 0.6 * per_s, e, limits, alt, 1.0)
    assert short > 0 and far == pytest.approx(x)


@pytest.mark.parametrize("max_sorties, advice", [(None, "carry a bigger battery"), (2, "allow more sorties")])
def test_the_refusal_advises_more_sorties_only_when_they_are_limited(monkeypatch, max_sorties, advice):
    """With sorties unlimited (no --max-sorties) 'allow more sorties (--max-sorties)' was no advice at all."""
    import gcs.mission.endurance as endurance
    from gcs.mission.sorties import EnergyShortfall

    short = EnergyShortfall(1, 1.5, max_sorties, 24.0)
    monkeypatch.setattr(endurance, "try_plan", lambda path, options: (None, short))
    err = endurance.refusal("field.csv", PlanOptions(uavs=2, max_sorties=max_sorties), short, max_uavs=4)
    assert advice in str(err) and "not even 4 drones" in str(err)
    assert ("--max-sorties" in str(err)) == (max_sorties is not None)


def test_pass_through_waypoints_do_not_split_a_route_one_battery_flies():
    """A straight route cut by 60 pass-through waypoints (the circle crossings of light-data plans) flies as one
    sortie whenever the same route without them does: priced rest to rest, each waypoint cost a stop and a start
    and the split asked for batteries the flight does not need."""
    from gcs.mission.sorties import _costs
    from planner.model.energy import climb_and_landing, power_w, rest_to_rest_legs
    from planner.model.plan import Stop
    from planner.routing.sorties import split_sorties

    t = load_template("px4-multicopter")
    e, limits, alt = t.energy, t.limits(12.0), 50.0
    far = Stop(3000.0, 0.0, 5.0, (0,), (5.0,))
    bare = [Stop(600.0, 0.0, 5.0, (1,), (5.0,)), far]
    cut = [bare[0]] + [Stop(600.0 + 2400.0 * i / 61, 0.0, 0.0) for i in range(1, 61)] + [far]
    one_leg = rest_to_rest_legs(e, limits, [600.0, 2400.0, 3000.0])[1].sum()
    cap = climb_and_landing(e, limits, alt)[2] + one_leg + 10.0 * power_w(e, 0.0) / 3600.0 + 0.5
    assert len(split_sorties(_costs(bare, (), (0.0, 0.0), e, limits, alt, cap, 0.0)).bounds) == 1
    split = split_sorties(_costs(cut, (), (0.0, 0.0), e, limits, alt, cap, 0.0))
    assert len(split.bounds) == 1 and max(split.energies_wh) <= cap


def test_px4_sortie_hover_items_are_the_flight_plans_items_not_lengthened_twice():
    """The sortie stage was fed the flight plan's held hover times, which build_mission then lengthened by the
    PX4 brake-in margin (hold_lead_s + 1 ms) a second time: uav-1.plan hovered 3.3232 s where plan.json said
    3.322 (examples/sensors.csv, --uavs 2, px4-multicopter, two sorties for drone 1)."""
    planned = plan_mission(EXAMPLE, None, PlanOptions(uavs=2, template="px4-multicopter"))
    assert any(len(d.sorties) > 1 for d in planned.energy_plan.drones)
    checked = 0
    for d in planned.energy_plan.drones:
        own = {(it.x, it.y): it.param1 for it in planned.flight_plan.drones[d.drone - 1].mission.items
               if it.command == 19}
        for s in d.sorties:
            for it in planned.sortie_missions[(d.drone, s.index)].items:
                if it.command == 19 and (it.x, it.y) in own:
                    assert it.param1 == own[(it.x, it.y)]  # the same float32 item, rounded once
                    checked += 1
    assert checked
    _recheck(planned)
