"""Mission templates: the shipped ones say what the firmware needs; bad templates are refused by file and field."""

from __future__ import annotations

import copy
import json
import math

import pytest
from pymavlink import mavutil

from gcs.mission.templates import (
    HOVER_SLOT,
    SPEED_SLOT,
    TEMPLATE_NAMES,
    Template,
    TemplateError,
    load_template,
    templates_dir,
)
from planner.model.params import Params

_MAV = mavutil.mavlink


def _raw(name: str) -> dict:
    return json.loads((templates_dir() / f"{name}.json").read_text())


def test_shipped_templates_are_exactly_the_named_ones():
    assert set(TEMPLATE_NAMES) >= {"ardupilot-copter", "px4-multicopter", "paper"}
    assert {p.stem for p in templates_dir().glob("*.json")} == set(TEMPLATE_NAMES)
    for name in TEMPLATE_NAMES:
        t = load_template(name)
        assert isinstance(t, Template) and t.name == name


@pytest.mark.parametrize("name", TEMPLATE_NAMES)
def test_every_template_has_the_issue_recipes(name):
    t = load_template(name)
    assert t.vehicle_type == _MAV.MAV_TYPE_QUADROTOR
    assert t.takeoff.command == _MAV.MAV_CMD_NAV_TAKEOFF
    assert t.speed.command == _MAV.MAV_CMD_DO_CHANGE_SPEED
    assert t.speed.params[0] == 1 and t.speed.params[1] == SPEED_SLOT and t.speed.params[2] == -1  # ground speed
    assert t.hover.command == _MAV.MAV_CMD_NAV_LOITER_TIME and t.hover.params[0] == HOVER_SLOT
    assert t.waypoint.command == _MAV.MAV_CMD_NAV_WAYPOINT and t.waypoint.params[0] == 0  # no hold
    assert t.end.command in (_MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, _MAV.MAV_CMD_NAV_LAND)
    for recipe in (t.takeoff, t.hover, t.waypoint):
        assert recipe.frame == _MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert t.frame == _MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert 0 < t.cruise_speed_mps <= t.max_speed_mps
    raw = _raw(name)
    assert raw["description"] and raw["notes"], "every default documents its source"
    for field in ("cruise_speed_mps", "max_speed_mps", "default_altitude_m", "hover_step_s", "accel_mps2",
                  "climb_mps", "descent_mps", "land_mps", "land_alt_m"):
        assert field in raw["notes"], f"{name}: no source noted for {field}"


def test_ardupilot_copter_defaults():
    t = load_template("ardupilot-copter")
    assert (t.firmware_type, t.autopilot) == (3, _MAV.MAV_AUTOPILOT_ARDUPILOTMEGA)
    assert t.home_is_item0 and t.hover_step_s == 1.0 and t.max_hover_s == 65535
    assert (t.cruise_speed_mps, t.max_speed_mps) == (10.0, 20.0)  # WPNAV_SPEED default and range
    # Ends with LAND at the pad: RTL's return speed and loiter are parameters outside the mission file.
    assert t.end.command == _MAV.MAV_CMD_NAV_LAND and not t.ends_with_rtl
    # WPNAV_ACCEL, WPNAV_SPEED_UP, WPNAV_SPEED_DN, LAND_SPEED, LAND_ALT_LOW defaults
    assert (t.accel_mps2, t.climb_mps, t.descent_mps, t.land_mps, t.land_alt_m) == (2.5, 2.5, 1.5, 0.5, 10.0)
    for param in ("WPNAV_ACCEL", "WPNAV_SPEED_UP", "WPNAV_SPEED_DN", "LAND_SPEED"):
        assert param in json.dumps(_raw("ardupilot-copter")["notes"])
    # ArduPilot refuses NaN params except param4 of waypoint/land/takeoff: the shipped template uses none.
    for recipe in (t.takeoff, t.speed, t.hover, t.waypoint, t.end):
        assert not any(isinstance(p, float) and math.isnan(p) for p in recipe.params)


def test_px4_multicopter_defaults():
    t = load_template("px4-multicopter")
    assert (t.firmware_type, t.autopilot) == (12, _MAV.MAV_AUTOPILOT_PX4)
    assert not t.home_is_item0 and t.hover_step_s == 0.0
    assert (t.cruise_speed_mps, t.max_speed_mps) == (5.0, 12.0)  # MPC_XY_CRUISE, MPC_XY_VEL_MAX
    # PX4 answers MAV_MISSION_UNSUPPORTED to DO_CHANGE_SPEED / RTL in a global frame; LAND carries a position.
    assert t.speed.frame == _MAV.MAV_FRAME_MISSION
    assert t.end.command == _MAV.MAV_CMD_NAV_LAND and t.end.frame == _MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT
    # MPC_ACC_HOR, MPC_Z_V_AUTO_UP, MPC_Z_V_AUTO_DN, MPC_LAND_SPEED, MPC_LAND_ALT2, NAV_ACC_RAD defaults
    assert (t.accel_mps2, t.climb_mps, t.descent_mps, t.land_mps, t.land_alt_m, t.hold_radius_m) == \
        (3.0, 3.0, 1.5, 0.7, 5.0, 10.0)
    for param in ("MPC_ACC_HOR", "MPC_Z_V_AUTO_UP", "MPC_Z_V_AUTO_DN", "MPC_LAND_SPEED", "MPC_TKO_SPEED",
                  "MPC_LAND_ALT1"):
        assert param in json.dumps(_raw("px4-multicopter")["notes"])
    # MPC_TKO_SPEED 1.5 m/s below MPC_LAND_ALT1 10 m, then MPC_Z_V_AUTO_UP: 50 m take 10/1.5 + 40/3 s
    assert (t.takeoff_mps, t.takeoff_alt_m) == (1.5, 10.0)
    assert t.limits().climb_s(50.0) == pytest.approx(10 / 1.5 + 40 / 3.0)


def test_ardupilot_takes_off_at_its_climb_speed():
    # NAV_TAKEOFF climbs at WPNAV_SPEED_UP from the ground up: the take-off speed is the climb speed.
    t = load_template("ardupilot-copter")
    assert t.takeoff_mps == t.climb_mps == 2.5
    assert t.limits().climb_s(50.0) == pytest.approx(50 / 2.5)


def test_paper_template_keeps_instant_acceleration():
    assert load_template("paper").accel_mps2 is None


def test_firmware_templates_slow_for_corners_and_the_paper_does_not():
    px4, ardu, paper = (load_template(n).limits() for n in ("px4-multicopter", "ardupilot-copter", "paper"))
    assert (px4.corner_rule, px4.corner_radius_m, px4.corner_accel_mps2) == ("tangent-circle", 10.0, 1.5)
    assert (ardu.corner_rule, ardu.corner_radius_m, ardu.corner_accel_mps2) == ("scurve-blend", 2.0, 5.0)
    assert paper.corner_rule is None  # and a template without the fields keeps corners at cruise speed


def test_paper_template_is_table_3():
    t = load_template("paper")
    p = Params()
    assert (t.firmware_type, t.autopilot) == (0, _MAV.MAV_AUTOPILOT_GENERIC)
    assert t.cruise_speed_mps == t.max_speed_mps == p.speed_mps == 50.0
    assert t.default_altitude_m == p.altitude_m == 50.0
    assert t.hover_step_s == 0.0


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(TemplateError) as err:
        load_template("ardupilot-plane")
    for name in TEMPLATE_NAMES:
        assert name in str(err.value)


def test_user_template_by_path(tmp_path):
    raw = _raw("px4-multicopter")
    raw["name"] = "my-quad"
    raw["cruise_speed_mps"] = 7.5
    path = tmp_path / "my-quad.json"
    path.write_text(json.dumps(raw))
    t = load_template(str(path))
    assert t.name == "my-quad" and t.cruise_speed_mps == 7.5 and t.source == str(path)
    assert load_template(path) == t


def test_user_template_saved_with_a_bom(tmp_path):
    # Windows editors (Notepad) save UTF-8 with a byte-order mark; the sensor reader accepts it, so does this
    raw = _raw("ardupilot-copter")
    raw["name"] = "notepad-quad"
    path = tmp_path / "notepad.json"
    path.write_text(json.dumps(raw), encoding="utf-8-sig")
    assert load_template(str(path)).name == "notepad-quad"


def test_user_template_in_toml(tmp_path):
    """The issue allows JSON or TOML: the same schema, NaN spelled ``nan``."""
    path = tmp_path / "quad.toml"
    path.write_text(_PX4_TOML)
    t = load_template(str(path))
    ref = load_template("px4-multicopter")
    assert t.name == "toml-quad" and t.max_speed_mps == 12.0
    assert (t.takeoff, t.speed, t.hover, t.waypoint, t.end) == (ref.takeoff, ref.speed, ref.hover, ref.waypoint,
                                                                ref.end)
    path.write_text(_PX4_TOML.replace("hover_step_s = 0.0", "hover_step_s = "))
    with pytest.raises(TemplateError, match="quad.toml: not valid TOML"):
        load_template(str(path))


def test_existing_file_without_suffix_is_a_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "myquad").write_text(json.dumps(_raw("paper") | {"name": "myquad"}))
    assert load_template("myquad").name == "myquad"


_PX4_TOML = """
name = "toml-quad"
description = "PX4 quad written in TOML"
firmware_type = 12
vehicle_type = 2
autopilot = 12
cruise_speed_mps = 5.0
hover_speed_mps = 5.0
max_speed_mps = 12.0
default_altitude_m = 50.0
hover_step_s = 0.0
home_is_item0 = false
accel_mps2 = 3.0
climb_mps = 1.5
descent_mps = 1.5
land_mps = 0.7

[items.takeoff]
command = "MAV_CMD_NAV_TAKEOFF"
frame = "MAV_FRAME_GLOBAL_RELATIVE_ALT"
params = [0, 0, 0, nan]

[items.speed]
command = "MAV_CMD_DO_CHANGE_SPEED"
frame = "MAV_FRAME_MISSION"
params = [1, "speed_mps", -1, 0]

[items.hover]
command = "MAV_CMD_NAV_LOITER_TIME"
frame = "MAV_FRAME_GLOBAL_RELATIVE_ALT"
params = ["hover_s", 0, 0, nan]

[items.waypoint]
command = "MAV_CMD_NAV_WAYPOINT"
frame = "MAV_FRAME_GLOBAL_RELATIVE_ALT"
params = [0, 0, 0, nan]

[items.end]
command = "MAV_CMD_NAV_LAND"
frame = "MAV_FRAME_GLOBAL_RELATIVE_ALT"
params = [0, 0, 0, nan]
"""


def test_missing_file_and_bad_json_name_the_file(tmp_path):
    with pytest.raises(TemplateError, match="nope.json.*not found"):
        load_template(str(tmp_path / "nope.json"))
    bad = tmp_path / "bad.json"
    bad.write_text('{\n  "name": "x",\n  oops\n}')
    with pytest.raises(TemplateError, match=r"bad\.json:3: not valid JSON"):
        load_template(str(bad))


def _set(path, value):
    def mutate(raw):
        obj = raw
        for key in path[:-1]:
            obj = obj[key]
        if value is _DELETE:
            del obj[path[-1]]
        else:
            obj[path[-1]] = value
    return mutate


_DELETE = object()

_BAD = [
    ("ardupilot-copter", ("cruise_speed_mps",), _DELETE, "cruise_speed_mps", "missing"),
    ("ardupilot-copter", ("cruise_speed_mps",), "fast", "cruise_speed_mps", "number"),
    ("ardupilot-copter", ("max_speed_mps",), -1, "max_speed_mps", "positive"),
    ("ardupilot-copter", ("cruise_speed_mps",), 25.0, "cruise_speed_mps", "exceeds"),
    ("ardupilot-copter", ("home_is_item0",), 1, "home_is_item0", "bool"),
    ("ardupilot-copter", ("hover_step_s",), -1, "hover_step_s", "step"),
    ("ardupilot-copter", ("firmware_type",), 12, "firmware_type", "does not match"),
    ("ardupilot-copter", ("autopilot",), 999, "autopilot", "MAV_AUTOPILOT"),
    ("ardupilot-copter", ("colour",), "red", "colour", "unknown field"),
    ("ardupilot-copter", ("items", "hover"), _DELETE, "items.hover", "missing"),
    ("ardupilot-copter", ("items", "survey"), {}, "items.survey", "unknown item role"),
    ("ardupilot-copter", ("items", "hover", "command"), "MAV_CMD_NAV_LOITER_UNLIM", "items.hover.command",
     "cannot serve as hover"),
    ("ardupilot-copter", ("items", "takeoff", "frame"), "MAV_FRAME_BOGUS", "items.takeoff.frame", "MAV_FRAME_"),
    ("ardupilot-copter", ("items", "waypoint", "frame"), "MAV_FRAME_GLOBAL", "items.waypoint.frame",
     "RELATIVE_ALT"),
    ("ardupilot-copter", ("items", "hover", "params"), [1, 2, 3], "items.hover.params", "exactly 4"),
    ("ardupilot-copter", ("items", "hover", "params"), [0, "hover_s", 0, 0], "items.hover.params[1]",
     "placeholder"),
    ("ardupilot-copter", ("items", "speed", "params"), [1, 10, -1, 0], "items.speed.params[1]", "placeholder"),
    ("ardupilot-copter", ("items", "hover", "params"), ["hover_s", None, 0, 0], "items.hover.params[1]",
     "ArduPilot rejects NaN"),
    ("ardupilot-copter", ("items", "waypoint", "params"), [5, 0, 0, 0], "items.waypoint.params[0]", "holds 0 s"),
    ("ardupilot-copter", ("items", "end", "params"), [0, 0, True, 0], "items.end.params[2]", "number"),
    ("px4-multicopter", ("items", "speed", "frame"), "MAV_FRAME_GLOBAL_RELATIVE_ALT", "items.speed.frame",
     "MAV_FRAME_MISSION"),
    ("px4-multicopter", ("items", "end", "frame"), "MAV_FRAME_MISSION", "items.end.frame", "RELATIVE_ALT"),
    ("ardupilot-copter", ("accel_mps2",), _DELETE, "accel_mps2", "missing"),
    ("ardupilot-copter", ("accel_mps2",), -2.5, "accel_mps2", "positive"),
    ("ardupilot-copter", ("climb_mps",), 0, "climb_mps", "positive"),
    ("px4-multicopter", ("land_mps",), "slow", "land_mps", "number"),
    ("px4-multicopter", ("land_alt_m",), -1, "land_alt_m", ">= 0"),
    ("px4-multicopter", ("takeoff_mps",), 0, "takeoff_mps", "positive"),
    ("px4-multicopter", ("takeoff_alt_m",), -3, "takeoff_alt_m", ">= 0"),
    ("px4-multicopter", ("items",), [], "items", "object"),
    ("px4-multicopter", ("corner_rule",), "smooth", "corner_rule", "tangent-circle"),
    ("px4-multicopter", ("corner_radius_m",), 0, "corner_radius_m", "positive"),
    ("ardupilot-copter", ("corner_accel_mps2",), None, "corner_accel_mps2", "positive"),
    ("ardupilot-copter", ("corner_rule",), 3, "corner_rule", "string or null"),
    ("ardupilot-copter", ("name",), "  ", "name", "empty"),
]


@pytest.mark.parametrize("base, path, value, field, why", _BAD, ids=[f"{b[3]}-{b[4]}" for b in _BAD])
def test_invalid_template_names_file_and_field(tmp_path, base, path, value, field, why):
    raw = copy.deepcopy(_raw(base))
    _set(path, value)(raw)
    file = tmp_path / "user.json"
    file.write_text(json.dumps(raw))
    with pytest.raises(TemplateError) as err:
        load_template(str(file))
    message = str(err.value)
    assert str(file) in message and repr(field) in message and why in message, message


def test_installed_templates_found_through_importlib(tmp_path, monkeypatch):
    """A regular install has no checkout next to gcs/: the installed mission_templates package is used."""
    import importlib
    import shutil
    import sys

    import gcs.mission.templates as templates

    installed = tmp_path / "site" / "mission_templates"
    shutil.copytree(templates_dir(), installed)
    monkeypatch.setattr(templates, "_checkout_dir", lambda: tmp_path / "no-checkout")
    monkeypatch.delitem(sys.modules, "mission_templates", raising=False)
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    importlib.invalidate_caches()
    assert templates_dir() == installed
    assert load_template("paper").source == str(installed / "paper.json")


def test_missing_templates_folder_is_a_clear_error(tmp_path, monkeypatch):
    import sys

    import gcs.mission.templates as templates

    monkeypatch.setattr(templates, "_checkout_dir", lambda: tmp_path / "no-checkout")
    monkeypatch.setitem(sys.modules, "mission_templates", None)  # not importable
    with pytest.raises(TemplateError, match="cannot find the mission_templates folder"):
        load_template("paper")


def test_template_error_is_a_value_error():
    assert issubclass(TemplateError, ValueError)
