"""Mission templates: how a planned route becomes MAVLink mission items for one firmware.

A template is a JSON data file in the top-level ``mission_templates/`` folder (or any path a user gives with
``--template PATH``). It names the firmware (QGroundControl ``firmwareType``, ``MAV_AUTOPILOT``), the airframe's
speeds and default altitude, how hover times are stored, and one *item recipe* per role:

``takeoff``   climb to mission altitude above home (``MAV_CMD_NAV_TAKEOFF``)
``speed``     set the planned ground speed (``MAV_CMD_DO_CHANGE_SPEED``, param2 = ``"speed_mps"``)
``hover``     hover over a point (``MAV_CMD_NAV_LOITER_TIME``, param1 = ``"hover_s"`` seconds)
``waypoint``  pass a point that needs no hover (``MAV_CMD_NAV_WAYPOINT``)
``end``       come home: ``MAV_CMD_NAV_RETURN_TO_LAUNCH`` or ``MAV_CMD_NAV_LAND`` at home
``delay``     optional: wait on the pad before take-off (``MAV_CMD_NAV_DELAY``, param1 = ``"delay_s"``); by
              default ``[delay_s, -1, -1, -1]`` (-1: no time-of-day), which ArduPilot and PX4 both read

Energy (optional block ``energy``, gcs.mission.energy_block): the battery and Zeng et al.'s power parameters of the
airframe, for the energy model (planner.model.energy); every shipped template has one, with its sources.
Kinematics (planner.model.kinematics, the trajectory model): ``accel_mps2`` horizontal acceleration (``null`` =
instant, the paper's model), ``climb_mps`` take-off climb, ``descent_mps`` descent, ``land_mps`` final landing
speed below ``land_alt_m``, ``hold_radius_m`` the radius inside which a hold timer already runs (PX4's
NAV_ACC_RAD; 0 = from standing at the point, ArduCopter), ``takeoff_mps`` the take-off's climb speed below
``takeoff_alt_m`` (PX4's MPC_TKO_SPEED below MPC_LAND_ALT1; null = ``climb_mps`` throughout, as ArduCopter's
NAV_TAKEOFF at WPNAV_SPEED_UP), ``corner_rule`` / ``corner_radius_m`` / ``corner_accel_mps2`` how fast a
pass-through waypoint may be passed for its turn (planner.model.corners; null: at cruise speed), ``jerk_mps3``
the jerk limit of every speed ramp (planner.model.ramps, WPNAV_JERK / MPC_JERK_AUTO; null: trapezoids). The shipped
templates cite the firmware parameters their defaults come from.

A recipe gives the command and frame by their pymavlink names and params 1-4 (``null`` = NaN, meaning "firmware
default"); the strings ``"speed_mps"`` and ``"hover_s"`` mark where the planned value goes. Positions (params
5-7) follow from the role and are filled in by :func:`gcs.mission.items.build_mission`.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
import importlib.util
from pathlib import Path

from gcs.mission.dialect import mavlink_dialect

__all__ = [
    "TEMPLATE_NAMES",
    "SPEED_SLOT",
    "HOVER_SLOT",
    "DELAY_SLOT",
    "ItemRecipe",
    "Template",
    "TemplateError",
    "load_template",
    "templates_dir",
]

_MAV = mavlink_dialect()

#: The templates shipped in ``mission_templates/`` (file ``<name>.json``).
TEMPLATE_NAMES: tuple[str, ...] = ("ardupilot-copter", "px4-multicopter", "paper")

#: Placeholders in a recipe's params for the values that come from the plan.
SPEED_SLOT = "speed_mps"
HOVER_SLOT = "hover_s"
DELAY_SLOT = "delay_s"

_ROLES = ("takeoff", "speed", "hover", "waypoint", "end")

#: Which commands may fill each role, and which placeholder (param index 0-3) the role needs.
_ROLE_COMMANDS = {
    "takeoff": ("MAV_CMD_NAV_TAKEOFF",),
    "speed": ("MAV_CMD_DO_CHANGE_SPEED",),
    # NAV_WAYPOINT's param1 is a hold time in seconds too, so it can serve as the hover item.
    "hover": ("MAV_CMD_NAV_LOITER_TIME", "MAV_CMD_NAV_WAYPOINT"),
    "waypoint": ("MAV_CMD_NAV_WAYPOINT",),
    "end": ("MAV_CMD_NAV_RETURN_TO_LAUNCH", "MAV_CMD_NAV_LAND"),
    "delay": ("MAV_CMD_NAV_DELAY",),
}
_ROLE_SLOT = {"speed": (SPEED_SLOT, 1), "hover": (HOVER_SLOT, 0), "delay": (DELAY_SLOT, 0)}

#: Roles a template may leave out, and the recipe it then gets. NAV_DELAY param1 is the wait in seconds (a
#: float: AP_Mission's Nav_Delay_Command.seconds, PX4's mission_item time_inside); params 2-4 = -1 leave the
#: UTC time-of-day fields unused (MAVLink common.xml).
_DEFAULT_RECIPES = {"delay": {"command": "MAV_CMD_NAV_DELAY", "frame": "MAV_FRAME_MISSION",
                              "params": [DELAY_SLOT, -1, -1, -1]}}

#: Commands whose params 5-7 are a position (the rest carry none and are sent with MAV_FRAME_MISSION on PX4).
POSITION_COMMANDS = frozenset(
    {_MAV.MAV_CMD_NAV_TAKEOFF, _MAV.MAV_CMD_NAV_LOITER_TIME, _MAV.MAV_CMD_NAV_WAYPOINT, _MAV.MAV_CMD_NAV_LAND}
)

#: ArduPilot refuses NaN params (MAV_MISSION_INVALID_PARAMn) except param4 of these (AP_Mission::sanity_check_params).
_ARDUPILOT_NAN_PARAM4_OK = frozenset({_MAV.MAV_CMD_NAV_WAYPOINT, _MAV.MAV_CMD_NAV_LAND, _MAV.MAV_CMD_NAV_TAKEOFF})

_KNOWN_AUTOPILOTS = {
    _MAV.MAV_AUTOPILOT_GENERIC: 0,  # QGC firmwareType for a generic autopilot
    _MAV.MAV_AUTOPILOT_ARDUPILOTMEGA: 3,
    _MAV.MAV_AUTOPILOT_PX4: 12,
}

_TOP_FIELDS = {
    "name": str,
    "description": str,
    "notes": (dict, str, list),
    "firmware_type": int,
    "vehicle_type": int,
    "autopilot": int,
    "cruise_speed_mps": float,
    "hover_speed_mps": float,
    "max_speed_mps": float,
    "default_altitude_m": float,
    "hover_step_s": float,
    "max_hover_s": (float, type(None)),
    "home_is_item0": bool,
    "accel_mps2": (float, type(None)),
    "climb_mps": float,
    "descent_mps": float,
    "land_mps": float,
    "land_alt_m": float,
    "hold_radius_m": float,
    "takeoff_mps": (float, type(None)),
    "takeoff_alt_m": float,
    "corner_rule": (str, type(None)),
    "corner_radius_m": float,
    "corner_accel_mps2": (float, type(None)),
    "jerk_mps3": (float, type(None)),
    "items": dict,
    "energy": dict,
}
_OPTIONAL = {"notes", "max_hover_s", "energy", "land_alt_m", "hold_radius_m", "takeoff_mps", "takeoff_alt_m",
             "corner_rule", "corner_radius_m", "corner_accel_mps2", "jerk_mps3"}

#: The kinematics fields (planner.model.kinematics.Limits): horizontal acceleration (null = instant, the
#: paper's model), take-off climb, descent and final landing speeds, and the height below which the landing
#: speed applies (optional; default 0, the whole descent at descent_mps), and the radius inside which a hold
#: timer already runs (optional; default 0, the timer starts when the vehicle stands at the point), and the
#: take-off's own climb speed below ``takeoff_alt_m`` (optional; default null: the whole take-off at climb_mps),
#: and how pass-through corners slow the vehicle (optional; planner.model.corners: ``corner_rule``
#: "tangent-circle" (PX4) or "scurve-blend" (ArduCopter) with its ``corner_radius_m`` and ``corner_accel_mps2``;
#: default null: corners are passed at cruise speed, as before), and the jerk limit of the speed ramps
#: (optional; planner.model.ramps: ``jerk_mps3`` S-curves, WPNAV_JERK / MPC_JERK_AUTO; default null: trapezoids).
KINEMATICS_FIELDS = ("accel_mps2", "climb_mps", "descent_mps", "land_mps", "land_alt_m", "hold_radius_m",
                     "takeoff_mps", "takeoff_alt_m", "corner_rule", "corner_radius_m", "corner_accel_mps2",
                     "jerk_mps3")


class TemplateError(ValueError):
    """A template that cannot be used; the message names the file (or name) and the field."""


@dataclass(frozen=True)
class ItemRecipe:
    """One mission item's shape: ``command`` and ``frame`` (MAVLink values) and params 1-4.

    A param is a float (NaN = firmware default) or one of the placeholders :data:`SPEED_SLOT` /
    :data:`HOVER_SLOT`.
    """

    command: int
    frame: int
    params: tuple[float | str, float | str, float | str, float | str]

    @property
    def has_position(self) -> bool:
        return self.command in POSITION_COMMANDS

    def fill(self, **values: float) -> tuple[float, float, float, float]:
        """Params 1-4 with the placeholders replaced by ``values`` (e.g. ``speed_mps=10``)."""
        return tuple(float(values[p]) if isinstance(p, str) else p for p in self.params)  # type: ignore[return-value]


@dataclass(frozen=True)
class Template:
    """A validated mission template (see the module docstring for the JSON schema).

    ``hover_step_s`` is 1.0 where the firmware stores hover times as whole seconds (ArduPilot keeps LOITER_TIME
    param1 in a 16-bit integer) and 0.0 where it keeps them exactly; ``max_hover_s`` is the longest hover one item
    can hold (None = no limit). ``home_is_item0``: the firmware treats mission item 0 as home (ArduPilot), so a
    ground station uploads home first and the mission from seq 1.
    """

    name: str
    description: str
    firmware_type: int
    vehicle_type: int
    autopilot: int
    cruise_speed_mps: float
    hover_speed_mps: float
    max_speed_mps: float
    default_altitude_m: float
    hover_step_s: float
    max_hover_s: float | None
    home_is_item0: bool
    accel_mps2: float | None
    climb_mps: float
    descent_mps: float
    land_mps: float
    land_alt_m: float
    hold_radius_m: float
    takeoff_mps: float | None
    takeoff_alt_m: float
    takeoff: ItemRecipe
    speed: ItemRecipe
    hover: ItemRecipe
    waypoint: ItemRecipe
    end: ItemRecipe
    source: str  # the file it was read from
    energy: object = None  # planner.model.energy.EnergyParams (gcs.mission.energy_block), None: not modelled
    delay: ItemRecipe | None = None  # always set by parse_template (the default recipe when the file has none)
    corner_rule: str | None = None  # planner.model.corners (None: corners at cruise speed)
    corner_radius_m: float = 0.0
    corner_accel_mps2: float | None = None
    jerk_mps3: float | None = None  # planner.model.ramps (None: trapezoidal ramps)

    @property
    def frame(self) -> int:
        """The frame of the positional items (MAV_FRAME_GLOBAL_RELATIVE_ALT for the shipped templates)."""
        return self.waypoint.frame

    @property
    def ends_with_rtl(self) -> bool:
        return self.end.command == _MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH

    def limits(self, speed_mps: float | None = None):
        """The template's kinematics at ``speed_mps`` (default: its cruise speed), for the trajectory model."""
        from planner.model.kinematics import Limits

        return Limits(self.cruise_speed_mps if speed_mps is None else float(speed_mps), self.accel_mps2,
                      self.climb_mps, self.descent_mps, self.land_mps, self.land_alt_m, self.hold_radius_m,
                      self.takeoff_mps, self.takeoff_alt_m, self.corner_rule, self.corner_radius_m,
                      self.corner_accel_mps2, self.jerk_mps3)


def templates_dir() -> Path:
    """The folder that holds the shipped templates.

    From a checkout or an editable install that is ``mission_templates/`` next to the ``gcs`` package; from a
    regular install it is the installed ``mission_templates`` data package (found through importlib).
    """
    checkout = _checkout_dir()
    if (checkout / f"{TEMPLATE_NAMES[0]}.json").is_file():
        return checkout
    # A namespace package (no __init__.py) may span several folders: take the first that holds the templates.
    try:
        spec = importlib.util.find_spec("mission_templates")
    except (ImportError, ValueError):
        spec = None
    for folder in (spec.submodule_search_locations or []) if spec is not None else []:
        if (Path(folder) / f"{TEMPLATE_NAMES[0]}.json").is_file():
            return Path(folder)
    raise TemplateError(
        f"cannot find the mission_templates folder (looked in {checkout} and for an installed 'mission_templates' "
        "package); reinstall gcs or pass --template PATH"
    )


def _checkout_dir() -> Path:
    return Path(__file__).resolve().parents[2] / "mission_templates"


def load_template(name_or_path: str | Path) -> Template:
    """Load and validate a template by shipped name (see :data:`TEMPLATE_NAMES`) or by path to a JSON file
    (``.toml`` files work too; TOML spells NaN ``nan`` where JSON says ``null``)."""
    text = str(name_or_path)
    looks_like_path = (isinstance(name_or_path, Path) or text.endswith((".json", ".toml")) or "/" in text
                       or "\\" in text or (text not in TEMPLATE_NAMES and Path(text).is_file()))
    if not looks_like_path:
        if text not in TEMPLATE_NAMES:
            raise TemplateError(f"unknown template {text!r}; known templates: {', '.join(TEMPLATE_NAMES)} (or a path)")
        path = templates_dir() / f"{text}.json"
    else:
        path = Path(name_or_path)
    try:
        raw = path.read_text(encoding="utf-8-sig")  # a BOM, as Windows editors write it, is not content
    except FileNotFoundError:
        raise TemplateError(f"{path}: template file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TemplateError(f"{path}: cannot read template: {getattr(exc, 'strerror', None) or exc}") from None
    if path.suffix.lower() == ".toml":
        try:
            data = tomllib.loads(raw)
        except tomllib.TOMLDecodeError as exc:
            raise TemplateError(f"{path}: not valid TOML: {exc}") from None
    else:
        try:
            data = json.loads(raw)
        except json.JSONDecodeError as exc:
            raise TemplateError(f"{path}:{exc.lineno}: not valid JSON: {exc.msg}") from None
    return parse_template(data, source=str(path))


# Validation lives in its own module; imported last because it builds on the types above.
from gcs.mission.template_schema import parse_template  # noqa: E402
