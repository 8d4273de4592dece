"""Checks that stop the run: each catches a planted fault, `gcs plan` exits 3 and writes nothing; --force writes
with checks.ok false; a bad --out is refused before planning; an edited folder is refused by upload/fly."""

import json
import os
from dataclasses import replace

import pytest
from click.testing import CliRunner

import planner.algorithms
from gcs.cli import main
from planner.model.plan import Stop, make_plan, make_route

HOME = (47.0, 8.0)
# Four sensors about 300-400 m from home, 20 Mbit each.
SENSORS = "id,lat,lon,data_mbit\nA,47.0030,8.0000,20\nB,47.0000,8.0045,20\nC,46.9970,8.0000,20\nD,47.0000,7.9955,20\n"


def run(args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture
def field(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text(SENSORS)
    return path


def _plant(monkeypatch, mutate):
    """Make the planner return its own plan passed through ``mutate(problem, plan)``."""
    real = planner.algorithms.solve

    def solve(problem, *args, **kwargs):
        return mutate(problem, real(problem, *args, **kwargs))

    monkeypatch.setattr(planner.algorithms, "solve", solve)


def _refused(result, out, *words):
    assert result.exit_code == 3, result.output
    lines = [l for l in result.output.splitlines() if l.startswith("gcs: error:")]
    assert len(lines) == 1, result.output
    for w in words:
        assert w in lines[0], lines[0]
    assert not out.exists(), "nothing may be written"
    return lines[0]


def test_a_good_plan_passes_every_check(field, tmp_path):
    out = tmp_path / "m"
    result = run(["plan", field, "-k", 2, "--home", "47,8", "--out", out])
    assert result.exit_code == 0, result.output
    assert json.loads((out / "plan.json").read_text())["checks"] == {"ok": True, "failures": []}


def test_a_skipped_city_with_zero_service_is_caught(field, tmp_path, monkeypatch):
    zero = tmp_path / "z.csv"
    zero.write_text("id,lat,lon,hover_s\nA,47.003,8.0,0\nB,47.0,8.0045,0\nC,46.997,8.0,5\n")

    def skip(problem, plan):
        r = plan.routes[0]
        kept = tuple(s for s in r.stops if not (s.hover_s == 0 and s.sensors))[: max(0, len(r.stops) - 1)]
        routes = (make_route(plan.depot_xy, kept, plan.params.speed_mps),) + plan.routes[1:]
        return replace(plan, routes=routes)

    _plant(monkeypatch, skip)
    out = tmp_path / "m"
    line = _refused(run(["plan", zero, "-k", 1, "--home", "47,8", "--visit-all", "--out", out]), out, "visits:",
                    "not visited")
    assert "sensor '" in line


def test_a_wrong_speed_is_caught(field, tmp_path, monkeypatch):
    def fast(problem, plan):
        params = plan.params.with_(speed_mps=5000.0)
        routes = tuple(make_route(plan.depot_xy, r.stops, 5000.0, r.collections) for r in plan.routes)
        return replace(plan, params=params, routes=routes)

    _plant(monkeypatch, fast)
    out = tmp_path / "m"
    _refused(run(["plan", field, "-k", 2, "--home", "47,8", "--out", out]), out, "5000 m/s")


def test_a_sensor_served_by_two_drones_at_once_is_caught(field, tmp_path, monkeypatch):
    def twice(problem, plan):
        # Both drones fly to the same point near sensor 0 and hover there together, both hearing it.
        x, y = problem.sensors_xy[0]
        need = problem.data_bits[0] / problem.channel().best_rate
        stop = Stop(float(x), float(y), need, (0,), (need,))
        rest = [Stop(float(p[0]), float(p[1]), problem.data_bits[j] / problem.channel().best_rate, (j,),
                     (problem.data_bits[j] / problem.channel().best_rate,)) for j, p in enumerate(problem.sensors_xy)
                if j]
        r1 = make_route(problem.depot_xy, [stop] + rest, problem.params.speed_mps)
        r2 = make_route(problem.depot_xy, [stop], problem.params.speed_mps)
        return make_plan(problem, plan.algorithm, [r1, r2])

    _plant(monkeypatch, twice)
    out = tmp_path / "m"
    _refused(run(["plan", field, "-k", 2, "--home", "47,8", "--out", out, "--d-min", 0]), out, "one-drone:",
             "'A'", "drones 1 and 2 at once")


def test_a_data_shortfall_is_caught_and_force_writes_it_anyway(field, tmp_path, monkeypatch):
    def short(problem, plan):
        routes = []
        for r in plan.routes:
            stops = [replace(s, hover_s=s.hover_s / 2, sensor_s=tuple(t / 2 for t in s.sensor_s)) for s in r.stops]
            routes.append(make_route(plan.depot_xy, stops, plan.params.speed_mps))
        return replace(plan, routes=tuple(routes))

    _plant(monkeypatch, short)
    out = tmp_path / "m"
    _refused(run(["plan", field, "-k", 1, "--home", "47,8", "--out", out]), out, "data:", "Mbit short")
    result = run(["plan", field, "-k", 1, "--home", "47,8", "--out", out, "--force"])
    assert result.exit_code == 0, result.output
    checks = json.loads((out / "plan.json").read_text())["checks"]
    assert checks["ok"] is False and any("Mbit short" in f for f in checks["failures"])
    assert "written anyway (--force)" in result.output


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_an_unwritable_out_is_refused_before_planning(field, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    result = run(["plan", field, "--home", "47,8", "--out", locked / "m"])
    assert result.exit_code == 2 and "permission denied" in result.output


def test_a_folder_access_calls_writable_but_is_not_is_refused_before_planning(field, tmp_path, monkeypatch):
    """access() says yes to root everywhere (and on /proc): the probe really creates a folder. It used to plan
    and then end in a FileNotFoundError traceback, exit 1."""
    import errno
    import tempfile

    real = tempfile.mkdtemp

    def read_only(*args, **kwargs):
        if str(kwargs.get("prefix", "")).startswith(".gcs-probe-"):
            raise OSError(errno.EROFS, "Read-only file system")
        return real(*args, **kwargs)

    monkeypatch.setattr(tempfile, "mkdtemp", read_only)
    monkeypatch.setattr(planner.algorithms, "solve", lambda *a, **k: pytest.fail("planned although --out is unusable"))
    result = run(["plan", field, "--home", "47,8", "--out", tmp_path / "m"])
    assert result.exit_code == 2 and result.output.count("\n") == 1, result.output
    assert "--out: cannot write in" in result.output and "Read-only file system" in result.output


def test_a_write_that_fails_half_way_is_one_line_and_leaves_the_old_folder(field, tmp_path, monkeypatch):
    out = tmp_path / "m"
    assert run(["plan", field, "-k", 2, "--home", "47,8", "--out", out]).exit_code == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    import errno

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    result = run(["plan", field, "-k", 3, "--home", "47,8", "--out", out])
    assert result.exit_code == 2, result.output
    assert result.output.strip().splitlines()[-1].startswith("gcs: error: ") and "No space left" in result.output
    assert "Traceback" not in result.output
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".m.")] == []


def test_an_invalid_out_is_refused_before_planning(field, tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise AssertionError("planned although --out is unusable")

    monkeypatch.setattr(planner.algorithms, "solve", boom)
    a_file = tmp_path / "f"
    a_file.write_text("x")
    for out in (a_file, a_file / "m"):
        result = run(["plan", field, "--home", "47,8", "--out", out])
        assert result.exit_code == 2, result.output
        assert len(result.output.strip().splitlines()) == 1 and "--out" in result.output
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    result = run(["plan", field, "--home", "47,8", "--out", mine])
    assert result.exit_code == 2 and "not replacing" in result.output
    assert (mine / "thesis.tex").read_text() == "precious"


def test_upload_refuses_a_folder_whose_files_do_not_match_plan_json(field, tmp_path):
    out = tmp_path / "m"
    assert run(["plan", field, "-k", 2, "--home", "47,8", "--out", out]).exit_code == 0
    doc = json.loads((out / "plan.json").read_text())
    assert {f["name"] for f in doc["files"]} >= {"uav-1.plan", "uav-1.waypoints", "plan.geojson"}
    original = (out / "uav-1.plan").read_bytes()
    data = bytearray(original)
    data[len(data) // 2] ^= 0x01  # one byte edited
    (out / "uav-1.plan").write_bytes(bytes(data))
    for command in (["upload", out, "--all", "--connection", "udpin://127.0.0.1:1"],
                    ["fly", out, "--connection", "udpin://127.0.0.1:1"]):
        result = run(command)
        assert result.exit_code == 2, result.output
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and "uav-1.plan" in lines[0] and "does not match plan.json" in lines[0]
    (out / "uav-1.plan").write_bytes(original)
    (out / "uav-1.waypoints").unlink()  # a file plan.json lists
    result = run(["upload", out, "--all", "--connection", "udpin://127.0.0.1:1"])
    assert result.exit_code == 2 and "missing" in result.output


def test_upload_of_an_x_y_plan_says_it_has_no_missions(tmp_path):
    """An x/y plan writes plan.json alone (no geodetic frame): upload and fly said 'no files list with checksums;
    plan the mission again', which planning again cannot cure."""
    field = tmp_path / "sim.csv"
    field.write_text("id,x,y,hover_s\n1,0,300,5\n2,300,0,5\n")
    out = tmp_path / "xy"
    assert run(["plan", field, "-k", 1, "--home", "0,0", "--visit-all", "--out", out]).exit_code == 0
    for args in (["upload", out, "--all"], ["fly", out]):
        result = run(args)
        assert result.exit_code == 2, result.output
        assert "x/y plan" in result.output and "nothing to upload or fly" in result.output, result.output

