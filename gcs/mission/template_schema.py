"""Validation of a template's JSON: every field checked, every error naming the source and the field
(the schema half of ``gcs.mission.templates``, which loads files and holds the types)."""

from __future__ import annotations

import json
import math

from gcs.mission.templates import (  # noqa: F401 - the schema's vocabulary lives with the types
    _ARDUPILOT_NAN_PARAM4_OK, ItemRecipe, KINEMATICS_FIELDS, POSITION_COMMANDS, Template, TemplateError, _DEFAULT_RECIPES, _KNOWN_AUTOPILOTS, _MAV, _OPTIONAL, _ROLES, _ROLE_COMMANDS, _ROLE_SLOT, _TOP_FIELDS
)

__all__ = ["parse_template"]


def parse_template(data: object, source: str = "<template>") -> Template:
    """Validate a template's decoded JSON; every error names ``source`` and the field."""

    def fail(field: str, why: str) -> TemplateError:
        return TemplateError(f"{source}: field {field!r}: {why}")

    if not isinstance(data, dict):
        raise TemplateError(f"{source}: a template is a JSON object, not {type(data).__name__}")
    unknown = sorted(set(data) - set(_TOP_FIELDS))
    if unknown:
        raise fail(unknown[0], f"unknown field (known: {', '.join(_TOP_FIELDS)})")
    values: dict[str, object] = {}
    for field, kind in _TOP_FIELDS.items():
        if field not in data:
            if field in _OPTIONAL:
                values[field] = None
                continue
            raise fail(field, "missing")
        values[field] = _check_type(data[field], kind, lambda why, f=field: fail(f, why))

    if not values["name"].strip():  # type: ignore[union-attr]
        raise fail("name", "must not be empty (plan.json and the table report it)")
    for field in ("cruise_speed_mps", "hover_speed_mps", "max_speed_mps", "default_altitude_m"):
        if not values[field] > 0:  # type: ignore[operator]
            raise fail(field, f"must be positive, not {values[field]}")
    if values["cruise_speed_mps"] > values["max_speed_mps"]:  # type: ignore[operator]
        raise fail("cruise_speed_mps", f"{values['cruise_speed_mps']} exceeds max_speed_mps {values['max_speed_mps']}")
    if values["hover_step_s"] < 0:  # type: ignore[operator]
        raise fail("hover_step_s", f"must be 0 (exact) or a positive step, not {values['hover_step_s']}")
    for field in ("climb_mps", "descent_mps", "land_mps"):
        if not values[field] > 0:  # type: ignore[operator]
            raise fail(field, f"must be a positive number of m/s, not {values[field]}")
    if values["accel_mps2"] is not None and not values["accel_mps2"] > 0:  # type: ignore[operator]
        raise fail("accel_mps2", f"must be a positive number of m/s^2 or null (instant), not {values['accel_mps2']}")
    if values["takeoff_mps"] is not None and not values["takeoff_mps"] > 0:  # type: ignore[operator]
        raise fail("takeoff_mps", f"must be a positive number of m/s or null (climb_mps), not {values['takeoff_mps']}")
    for field in ("land_alt_m", "hold_radius_m", "takeoff_alt_m", "corner_radius_m"):
        if values[field] is None:
            values[field] = 0.0
        elif not values[field] >= 0:  # type: ignore[operator]
            raise fail(field, f"must be >= 0 m, not {values[field]}")
    try:
        from planner.model.corners import check_corner_fields

        check_corner_fields(values["corner_rule"], values["corner_radius_m"], values["corner_accel_mps2"])
    except ValueError as exc:
        raise fail(str(exc).split(" ", 1)[0], str(exc).split(" ", 1)[1]) from None
    try:
        from planner.model.ramps import check_jerk

        check_jerk(values["jerk_mps3"])
    except ValueError as exc:
        raise fail("jerk_mps3", str(exc).split(" ", 1)[1]) from None
    if values["jerk_mps3"] is not None and values["accel_mps2"] is None:
        raise fail("jerk_mps3", "needs accel_mps2 (a jerk limit bounds how fast the acceleration builds up)")
    if values["max_hover_s"] is not None and not values["max_hover_s"] > 0:  # type: ignore[operator]
        raise fail("max_hover_s", f"must be positive or null, not {values['max_hover_s']}")
    autopilot = values["autopilot"]
    if autopilot not in _MAV.enums["MAV_AUTOPILOT"]:
        raise fail("autopilot", f"{autopilot} is not a MAV_AUTOPILOT value")
    if autopilot in _KNOWN_AUTOPILOTS and values["firmware_type"] != _KNOWN_AUTOPILOTS[autopilot]:
        raise fail(
            "firmware_type",
            f"{values['firmware_type']} does not match autopilot {autopilot} "
            f"(QGC firmwareType {_KNOWN_AUTOPILOTS[autopilot]})",
        )
    if values["vehicle_type"] not in _MAV.enums["MAV_TYPE"]:
        raise fail("vehicle_type", f"{values['vehicle_type']} is not a MAV_TYPE value")

    items = values["items"]
    assert isinstance(items, dict)
    extra = sorted(set(items) - set(_ROLES) - set(_DEFAULT_RECIPES))
    if extra:
        raise fail(f"items.{extra[0]}", f"unknown item role (known: {', '.join(_ROLES + tuple(_DEFAULT_RECIPES))})")
    recipes = {role: _parse_recipe(items.get(role, raw), role, autopilot, lambda f, why: fail(f, why))
               for role, raw in _DEFAULT_RECIPES.items()}
    for role in _ROLES:
        if role not in items:
            raise fail(f"items.{role}", "missing")
        recipes[role] = _parse_recipe(items[role], role, autopilot, lambda f, why: fail(f, why))

    return Template(
        name=values["name"],  # type: ignore[arg-type]
        description=values["description"],  # type: ignore[arg-type]
        firmware_type=values["firmware_type"],  # type: ignore[arg-type]
        vehicle_type=values["vehicle_type"],  # type: ignore[arg-type]
        autopilot=autopilot,  # type: ignore[arg-type]
        cruise_speed_mps=values["cruise_speed_mps"],  # type: ignore[arg-type]
        hover_speed_mps=values["hover_speed_mps"],  # type: ignore[arg-type]
        max_speed_mps=values["max_speed_mps"],  # type: ignore[arg-type]
        default_altitude_m=values["default_altitude_m"],  # type: ignore[arg-type]
        hover_step_s=values["hover_step_s"],  # type: ignore[arg-type]
        max_hover_s=values["max_hover_s"],  # type: ignore[arg-type]
        home_is_item0=values["home_is_item0"],  # type: ignore[arg-type]
        **{f: values[f] for f in KINEMATICS_FIELDS},  # type: ignore[arg-type]
        source=source,
        energy=_energy(values["energy"], fail),
        **recipes,
    )


def _energy(raw, fail):
    """The ``energy`` block (gcs.mission.energy_block), or None for a template without one."""
    if raw is None:
        return None
    from gcs.mission.energy_block import parse_energy

    return parse_energy(raw, fail)


def _check_type(value, kind, fail):
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if float in kinds and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise fail(f"must be a finite number, not {value}")
        return float(value)
    if int in kinds and isinstance(value, int) and not isinstance(value, bool):
        return value
    if any(k not in (int, float) and isinstance(value, k) for k in kinds):
        return value
    names = " or ".join("null" if k is type(None) else {"float": "number", "str": "string",
                                                         "dict": "object"}.get(k.__name__, k.__name__) for k in kinds)
    raise fail(f"must be {names}, not {json.dumps(value)}")


def _parse_recipe(raw, role: str, autopilot: int, fail) -> ItemRecipe:
    where = f"items.{role}"
    if not isinstance(raw, dict):
        raise fail(where, "must be an object with command, frame and params")
    extra = sorted(set(raw) - {"command", "frame", "params", "comment"})
    if extra:
        raise fail(f"{where}.{extra[0]}", "unknown field (known: command, frame, params, comment)")
    for key in ("command", "frame", "params"):
        if key not in raw:
            raise fail(f"{where}.{key}", "missing")

    command_name = raw["command"]
    if command_name not in _ROLE_COMMANDS[role]:
        raise fail(f"{where}.command", f"{json.dumps(command_name)} cannot serve as {role}; use one of "
                   f"{', '.join(_ROLE_COMMANDS[role])}")
    command = getattr(_MAV, command_name)

    frame_name = raw["frame"]
    if not (isinstance(frame_name, str) and frame_name.startswith("MAV_FRAME_") and hasattr(_MAV, frame_name)):
        raise fail(f"{where}.frame", f"{json.dumps(frame_name)} is not a MAV_FRAME_* name")
    frame = getattr(_MAV, frame_name)
    if command in POSITION_COMMANDS:
        # Mission altitudes are planned above home, so positional items use the relative-altitude frame.
        if frame != _MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT:
            raise fail(f"{where}.frame", f"{command_name} needs MAV_FRAME_GLOBAL_RELATIVE_ALT (altitude above home)")
    elif frame not in (_MAV.MAV_FRAME_MISSION, _MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT):
        raise fail(f"{where}.frame", f"{command_name} carries no position: use MAV_FRAME_MISSION")
    elif autopilot == _MAV.MAV_AUTOPILOT_PX4 and frame != _MAV.MAV_FRAME_MISSION:
        # PX4's mission parser answers MAV_MISSION_UNSUPPORTED for DO_* / RTL items in a global frame.
        raise fail(f"{where}.frame", f"PX4 accepts {command_name} only in MAV_FRAME_MISSION")

    params = raw["params"]
    if not (isinstance(params, list) and len(params) == 4):
        raise fail(f"{where}.params", "must be a list of exactly 4 values (params 1-4; 5-7 are the position)")
    slot_name, slot_index = _ROLE_SLOT.get(role, (None, None))
    clean: list[float | str] = []
    for i, p in enumerate(params):
        field = f"{where}.params[{i}]"
        if isinstance(p, str):
            if p != slot_name or i != slot_index:
                expect = f"only {json.dumps(slot_name)} at params[{slot_index}]" if slot_name else "no placeholder"
                raise fail(field, f"placeholder {json.dumps(p)} not allowed here ({role} takes {expect})")
            clean.append(p)
        elif p is None or (isinstance(p, float) and math.isnan(p)):
            if autopilot == _MAV.MAV_AUTOPILOT_ARDUPILOTMEGA and not (i == 3 and command in _ARDUPILOT_NAN_PARAM4_OK):
                raise fail(field, "ArduPilot rejects NaN (null) here; it allows NaN only in param4 of "
                           "NAV_WAYPOINT, NAV_LAND and NAV_TAKEOFF")
            clean.append(math.nan)
        elif isinstance(p, (int, float)) and not isinstance(p, bool) and math.isfinite(p):
            clean.append(float(p))
        else:
            raise fail(field, f"must be a number, null or a placeholder, not {json.dumps(p)}")
    if slot_name is not None and clean[slot_index] != slot_name:
        raise fail(f"{where}.params[{slot_index}]", f"must be the placeholder {json.dumps(slot_name)}")
    if role == "waypoint" and clean[0] != 0:
        # NAV_WAYPOINT's param1 is a hold time: a point that needs no hover must not hold.
        raise fail(f"{where}.params[0]", f"a plain waypoint holds 0 s, not {json.dumps(params[0])}")
    return ItemRecipe(command=command, frame=frame, params=tuple(clean))  # type: ignore[arg-type]
