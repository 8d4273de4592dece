"""``gcs plan`` through click's CliRunner: the real default planner end to end, and every refusal."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from gcs.cli import main

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "sensors.csv"

# Twelve sensors in two clusters near Lake Constance: quick to plan with any algorithm.
SMALL = """id,lat,lon,data_mbit
A1,47.6000,9.4000,20
A2,47.6020,9.4030,35
A3,47.6045,9.3990,
A4,47.5990,9.4060,10
A5,47.6060,9.4080,60
A6,47.6010,9.3950,5
B1,47.6200,9.4400,25
B2,47.6230,9.4420,40
B3,47.6190,9.4460,15
B4,47.6250,9.4380,30
B5,47.6215,9.4500,50
B6,47.6170,9.4350,8
"""


def run(args):
    result = CliRunner().invoke(main, [str(a) for a in args])
    return result


@pytest.fixture
def small(tmp_path):
    p = tmp_path / "small.csv"
    p.write_text(SMALL)
    return p


@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("example") / "mission"
    result = run(["plan", EXAMPLE, "--uavs", 3, "--out", out])
    return result, out


def test_example_end_to_end_with_the_default_planner(example_run):
    result, out = example_run
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in out.iterdir())
    assert names == ["plan.geojson", "plan.json"] + [f"uav-{i}.{e}" for i in (1, 2, 3) for e in ("plan", "waypoints")]
    doc = json.loads((out / "plan.json").read_text())
    from planner.algorithms import DEFAULT_ALGORITHM

    assert doc["algorithm"] == DEFAULT_ALGORITHM and doc["sensors"] == 120
    assert doc["sensors_served"] == {"ok": True, "served": 120, "total": 120}
    assert doc["home_source"] == "bounding-box centre"
    assert "bounding box" in result.stderr
    # The table shows each drone and T as plan.json has them.
    for u in doc["uavs"]:
        assert f"{u['completion_time_s']:.1f}" in result.stdout
    assert f"T = {doc['completion_time_s']:.1f} s" in result.stdout
    assert doc["completion_time_s"] == max(u["completion_time_s"] for u in doc["uavs"])


def test_json_flag_prints_plan_json(small, tmp_path):
    out = tmp_path / "m"
    result = run(["plan", small, "--uavs", 2, "--out", out, "--json", "--algorithm", "fhf"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout) == json.loads((out / "plan.json").read_text())
    assert json.loads(result.stdout)["algorithm"] == "FHF"  # case-insensitive choice


def test_sys_ids_home_and_template_speed(small, tmp_path):
    out = tmp_path / "m"
    result = run(["plan", small, "-k", 2, "--out", out, "--json", "--sys-ids", "11,12", "--home", "47.61,9.42",
                  "--template", "px4-multicopter", "--algorithm", "FHF",
                  "--battery-wh", 150])  # the X500's 74 Wh does not reach 2.3 km and back at 5 m/s
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    from gcs.mission.templates import load_template

    tpl = load_template("px4-multicopter")
    assert [u["sys_id"] for u in doc["uavs"]] == [11, 12]
    assert doc["home"] == {"lat": 47.61, "lon": 9.42} and doc["home_source"] == "given"
    assert doc["params"]["speed_mps"] == tpl.cruise_speed_mps
    assert doc["params"]["altitude_m"] == tpl.default_altitude_m
    assert doc["template"] == "px4-multicopter"
    assert "bounding box" not in result.stderr


def test_speed_altitude_and_radio_options_reach_params(small, tmp_path):
    result = run(["plan", small, "--out", tmp_path / "m", "--json", "--speed", "7.5", "--altitude", "40",
                  "--radius", "300", "--rate-model", "outage", "--outage-eps", "0.05", "--d-min", "50",
                  "--algorithm", "FHF"])
    assert result.exit_code == 0, result.output
    p = json.loads(result.stdout)["params"]
    assert (p["speed_mps"], p["altitude_m"], p["radius_m"], p["rate_model"], p["outage_eps"], p["d_min_m"]) == \
        (7.5, 40.0, 300.0, "outage", 0.05, 50.0)
    assert json.loads(result.stdout)["separation"]["d_min_m"] == 50.0


def test_data_mbit_default_fills_blank_cells(small, tmp_path):
    out1, out2 = tmp_path / "a", tmp_path / "b"
    assert run(["plan", small, "--out", out1, "--algorithm", "FHF", "--data-mbit", "1"]).exit_code == 0
    assert run(["plan", small, "--out", out2, "--algorithm", "FHF", "--data-mbit", "500"]).exit_code == 0
    t1 = json.loads((out1 / "plan.json").read_text())["uavs"]
    t2 = json.loads((out2 / "plan.json").read_text())["uavs"]
    assert sum(u["hover_time_s"] for u in t2) > sum(u["hover_time_s"] for u in t1)


def test_fewer_drones_remove_the_earlier_runs_missions(small, tmp_path):
    out = tmp_path / "m"
    assert run(["plan", small, "-k", 3, "--out", out, "--algorithm", "FHF"]).exit_code == 0
    assert (out / "uav-3.plan").exists()
    (out / "notes.txt").write_text("mine")
    (out / "plan.png").write_bytes(b"an earlier --plot")
    assert run(["plan", small, "-k", 1, "--out", out, "--algorithm", "FHF"]).exit_code == 0
    # The folder is replaced as a whole: it describes one plan and nothing else.
    assert sorted(p.name for p in out.iterdir()) == ["plan.geojson", "plan.json", "uav-1.plan", "uav-1.waypoints"]
    xy = out.parent / "xy.csv"
    xy.write_text("x,y\n0,0\n900,0\n")
    assert run(["plan", xy, "-k", 1, "--out", out, "--algorithm", "FHF"]).exit_code == 0
    assert sorted(p.name for p in out.iterdir()) == ["plan.json"]
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".m.")], "no temporary folders left"


def test_a_large_d_min_is_met_by_construction_pads_that_far_apart(tmp_path):
    result = run(["plan", EXAMPLE, "--out", tmp_path / "m", "--json", "--algorithm", "FHF", "--d-min", "1500"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    sep = doc["separation"]
    assert sep["ok"] and sep["d_min_m"] == 1500 and sep["d_min_vertical_m"] == 10
    assert sep["min_horizontal_m"] is None or sep["min_horizontal_m"] >= 1500
    pads = [(u["pad"]["lat"], u["pad"]["lon"]) for u in doc["uavs"]]
    from gcs.field.geodesy import geodesic_distance_m

    gaps = [geodesic_distance_m(*a, *b) for i, a in enumerate(pads) for b in pads[i + 1:]]
    assert min(gaps) >= 1500 - 0.05


def _shared_pad(monkeypatch):
    """Plant a conflict: every drone on the home pad, no waits (what the paper's model would fly)."""
    import dataclasses

    import planner.model.layout as layout_module

    real = layout_module.layout

    def planted(plan, *args, **kwargs):
        lay = real(plan, *args, **kwargs)
        k = len(lay.pads_xy)
        return dataclasses.replace(lay, pads_xy=(tuple(plan.depot_xy),) * k, start_delays_s=(0.0,) * k,
                                   altitudes_m=(lay.altitudes_m[0],) * k)

    monkeypatch.setattr(layout_module, "layout", planted)


def test_a_planted_conflict_stops_the_run_with_one_line_and_nothing_written(tmp_path, monkeypatch):
    _shared_pad(monkeypatch)
    out = tmp_path / "m"
    result = run(["plan", EXAMPLE, "--out", out, "--algorithm", "FHF"])
    assert result.exit_code == 3, result.output
    errors = [line for line in result.stderr.splitlines() if line.startswith("gcs: error:")]
    assert len(errors) == 1 and "separation: " in errors[0]
    assert "drones 1 and 2 are 0.0 m apart horizontally and 0.0 m vertically at t = 0.0 s" in result.stderr \
        or "pads of drones" in errors[0]
    assert not out.exists()


def test_a_planted_conflict_under_force_is_written_and_says_so(tmp_path, monkeypatch):
    _shared_pad(monkeypatch)
    out = tmp_path / "m"
    result = run(["plan", EXAMPLE, "--out", out, "--algorithm", "FHF", "--force", "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "plan.json").read_text())
    assert not doc["separation"]["ok"] and doc["separation"]["min_horizontal_m"] == 0.0
    assert not doc["checks"]["ok"] and any(f.startswith("separation: ") for f in doc["checks"]["failures"])


def test_d_min_vertical_is_an_option_and_refuses_zero(tmp_path):
    result = run(["plan", EXAMPLE, "--out", tmp_path / "m", "--json", "--algorithm", "FHF", "--d-min-vertical", "25"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["separation"]["d_min_vertical_m"] == 25 and doc["params"]["d_min_vertical_m"] == 25
    alts = {u["altitude_m"] for u in doc["uavs"]}
    assert all((a - 50) % 25 == 0 for a in alts)
    bad = run(["plan", EXAMPLE, "--out", tmp_path / "m2", "--d-min-vertical", "0"])
    assert bad.exit_code == 2 and "--d-min-vertical" in bad.stderr
    assert not (tmp_path / "m2").exists()


def test_geojson_input(tmp_path):
    feats = [{"type": "Feature", "geometry": {"type": "Point", "coordinates": [9.40 + 0.004 * i, 47.60 + 0.003 * i]},
              "properties": {"id": f"g{i}", "data_mbit": 10 + i}} for i in range(6)]
    p = tmp_path / "s.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    result = run(["plan", p, "-k", 2, "--out", tmp_path / "m", "--json", "--algorithm", "FHF"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    served = [s for u in doc["uavs"] for w in u["waypoints"] for s in w["sensors"]]
    assert sorted(served) == [f"g{i}" for i in range(6)]


def test_xy_input_writes_plan_json_with_metres(tmp_path):
    p = tmp_path / "xy.csv"
    p.write_text("x,y,data_mbit\n0,0,10\n800,100,20\n-600,900,5\n1500,-1200,30\n")
    out = tmp_path / "m"
    result = run(["plan", p, "-k", 2, "--home", "100,-50", "--out", out, "--algorithm", "FHF"])
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "plan.json").read_text())
    assert doc["home"] == {"x": 100.0, "y": -50.0}
    wps = [w for u in doc["uavs"] for w in u["waypoints"]]
    assert wps and all("x" in w and "y" in w and "lat" not in w for w in wps)
    assert sorted(q.name for q in out.iterdir()) == ["plan.json"]
    assert "x/y input" in result.stderr


def test_visit_all_uses_the_hover_column(tmp_path):
    p = tmp_path / "v.csv"
    p.write_text("id,lat,lon,hover_s\np,47.60,9.40,12.2\nq,47.61,9.41,0\nr,47.59,9.42,30\n")
    result = run(["plan", p, "-k", 1, "--visit-all", "--out", tmp_path / "m", "--json", "--algorithm", "FHF"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    (u,) = doc["uavs"]
    hovers = {w["sensors"][0]: w["hover_s"] for w in u["waypoints"]}
    assert hovers == {"p": 13.0, "q": 0.0, "r": 30.0}  # ArduPilot: whole seconds, rounded up
    # Each stop sits on its sensor: the local frame and back lands on the file's coordinates.
    where = {"p": (47.60, 9.40), "q": (47.61, 9.41), "r": (47.59, 9.42)}
    for w in u["waypoints"]:
        assert (w["lat"], w["lon"]) == pytest.approx(where[w["sensors"][0]], abs=1e-8)
    assert doc["visit_all"] and doc["sensors_served"]["ok"]


def test_hover_column_without_visit_all_is_ignored_with_a_warning(tmp_path):
    p = tmp_path / "v.csv"
    p.write_text("lat,lon,hover_s\n47.60,9.40,12\n47.61,9.41,3\n")
    result = run(["plan", p, "-k", 1, "--out", tmp_path / "m", "--algorithm", "FHF"])
    assert result.exit_code == 0 and "hover_s column" in result.stderr


def test_plot(small, tmp_path):
    out = tmp_path / "m"
    assert run(["plan", small, "-k", 2, "--out", out, "--plot", "--algorithm", "FHF"]).exit_code == 0
    assert (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------------------------------------------ refusals

def _bad_csv(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    return p


REFUSALS = [
    # (file text or None for SMALL, extra args, expected stderr fragment)
    ("lat,lon\n47.6,abc\n", [], "bad.csv:2: lon: not a number"),
    ("lat\n47.6\n", [], "bad.csv:1: lon: missing column"),
    ("lat,lon\n95,9\n", [], "bad.csv:2: lat: latitude 95.0 is outside [-90, 90]"),
    ("lat,lon\n47,190\n", [], "bad.csv:2: lon: longitude 190.0 is outside [-180, 180]"),
    ("lat,lon\n47,nan\n", [], "bad.csv:2: lon: not a finite number"),
    ("id,lat,lon\nA,47,9\nA,47.1,9\n", [], "bad.csv:3: id: duplicate id 'A'"),
    ("lat,lon,data_mbit\n47,9,-2\n", [], "bad.csv:2: data_mbit: data must not be negative"),
    ("", [], "bad.csv:1: file is empty"),
    ("id,lat,lon\nw,47.0,8.0\ne,47.0,10.0\n", [],
     "bad.csv:2: --home: the sensors' bounding-box centre (47, 9) is 76.1 km from the nearest sensor ('w'); the limit is 50 km; give --home"),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {"type": "Polygon", '
     '"coordinates": []}}]}', [], "bad.csv:features[0]: geometry: expected a Point"),
    (None, ["--home", "48.5,9.4"], "small.csv:11: --home: home (48.5, 9.4) is 97.3 km from the nearest sensor ('B4'); the limit is 50 km"),
    (None, ["--home", "48.5"], "--home: expected two numbers"),
    (None, ["--home", "95,9"], "--home: latitude 95.0 is outside"),
    (None, ["--template", "betaflight"], "--template: unknown template 'betaflight'"),
    (None, ["--template", "/nonexistent/t.json"], "--template: /nonexistent/t.json: template file not found"),
    (None, ["--speed", "35"], "--speed: 35 m/s is above the ardupilot-copter template's maximum speed of 20 m/s"),
    (None, ["--sys-ids", "1,2"], "--sys-id: 2 system ids for 3 drones"),
    (None, ["--sys-ids", "1,1,2"], "--sys-id: system ids must be distinct"),
    (None, ["--sys-ids", "1,2,300"], "--sys-id: MAVLink system id 300 is outside 1..255"),
    (None, ["--sys-ids", "a,b,c"], "--sys-id: expected integers"),
    ("lat,lon\n" + "".join(f"47.{i:02d},9.0\n" for i in range(40)), ["--algorithm", "opt"],
     "--algorithm: OPT: OPT is limited to"),
    (None, ["--altitude", "600"], "--altitude: altitude 600.0 m is above the link's range"),
    (None, ["--time-budget", "inf"], "--time-budget: must be a positive, finite number"),  # used to run forever
    (None, ["--zone-buffer", "nan"], "--zone-buffer: 'nan' is not a number"),
]


@pytest.mark.parametrize("text,args,expect", REFUSALS)
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, small, text, args, expect):
    sensors = small if text is None else _bad_csv(tmp_path, text)
    out = tmp_path / "out"
    result = run(["plan", sensors, "--out", out, *args])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gcs: error: "), result.stderr
    assert expect in lines[0]
    assert "Traceback" not in result.output
    assert not out.exists()
    assert result.stdout == ""


@pytest.mark.parametrize("args", [["--algorithm", "DIJKSTRA"], ["--uavs", "0"], ["--rate-model", "best"]])
def test_click_refuses_bad_choices_with_exit_2(small, tmp_path, args):
    out = tmp_path / "out"
    result = run(["plan", small, "--out", out, *args])
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert not out.exists()


def test_out_that_is_a_file_is_refused(small, tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    result = run(["plan", small, "--out", f])
    assert result.exit_code == 2 and f.read_text() == "x"


def test_plan_does_not_import_heavy_optional_packages(small, tmp_path):
    # cvxpy is imported only when trajectory refinement runs: with heavy data (SMALL) it does, with light data not
    light = tmp_path / "light.csv"
    light.write_text("\n".join(line.rsplit(",", 1)[0] + ",1" if i else line
                               for i, line in enumerate(SMALL.strip().splitlines())) + "\n")
    for path, expected in ((small, "['cvxpy']"), (light, "[]")):
        out = tmp_path / path.stem
        code = (
            "import sys\n"
            "from gcs.cli import main\n"
            f"try:\n    main(['plan', {str(path)!r}, '--out', {str(out)!r}])\n"
            "except SystemExit as e:\n    assert e.code in (0, None), e.code\n"
            "print(sorted(m for m in ('matplotlib', 'cvxpy', 'mavsdk') if m in sys.modules))\n"
        )
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip().splitlines()[-1] == expected
