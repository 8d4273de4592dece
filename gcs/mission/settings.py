"""Stage 1 of ``gcs plan``: the user's options (``PlanOptions``) resolved against the planner's registry, the
template, Table 3 and the battery into ``Settings``, refusing any bad option with the option's name before
anything is read or planned."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs.errors import GcsInputError

__all__ = ["PlanOptions", "Settings", "resolve_settings"]

@dataclass(frozen=True)
class PlanOptions:
    """Everything ``gcs plan`` can be told. None means "the template's" (speed, altitude), "Eqs. (11)-(12)"
    (radius), "Table 3" (d_min), "Params' 10 m" (d_min_vertical), "the bounding-box centre" (home), "1..k"
    (sys ids)."""

    uavs: int | str = 3  # or "auto" (gcs.mission.endurance)
    home: tuple[float, float] | None = None
    radius_m: float | None = None
    altitude_m: float | None = None
    speed_mps: float | str | None = None  # or "auto"
    data_mbit: float | None = None
    algorithm: str | None = None
    seed: int = 0
    template: str = "ardupilot-copter"
    sys_ids: tuple[int, ...] | None = None
    visit_all: bool = False
    time_budget_s: float | None = None
    rate_model: str | None = None
    outage_eps: float | None = None
    d_min_m: float | None = None
    d_min_vertical_m: float | None = None
    plot: bool = False
    jobs: int | None = None  # local processes for a large field's sectors (None: in this process)
    scheduler: str | None = None  # or a Dask scheduler address for them (gcs.parallel)
    # airspace (gcs.mission.airspace_stage): keep-out zone files, the operating-area file, the buffer kept from
    # both (None: planner.model.airspace.DEFAULT_BUFFER_M), plan without unservable sensors
    no_fly: tuple[str, ...] = ()
    fence: str | None = None
    zone_buffer_m: float | None = None
    skip_unreachable: bool = False
    map: bool = False  # write plan.html (gcs.mission.map_html)
    # energy (gcs.mission.sorties): overrides of the template's battery, the sortie limit, and --force
    battery_wh: float | None = None
    reserve: float | None = None
    max_sorties: int | None = None
    max_uavs: int = 10
    force: bool = False
    margin: float = 0.0  # collect this fraction more than each sensor holds (a fading margin)


@dataclass(frozen=True)
class Settings:
    """Options resolved against the template and Table 3."""

    template: object  # gcs.mission.templates.Template
    params: object  # planner.model.params.Params
    algorithm: str
    data_bits: float
    sys_ids: tuple[int, ...]
    energy: object = None  # planner.model.energy.EnergyParams with --battery-wh/--reserve, None: not modelled
    margin: float = 0.0




def resolve_settings(options: PlanOptions) -> Settings:
    """Check every option against the planner's registry, the template and Table 3."""
    from planner.algorithms import ALGORITHMS, DEFAULT_ALGORITHM
    from planner.model.params import DEFAULT_DATA_MBIT, Params

    from gcs.mission.templates import TemplateError, load_template

    if int(options.uavs) < 1:
        raise GcsInputError(f"need at least one drone, not {options.uavs}", field="--uavs")
    if options.sys_ids is None and int(options.uavs) > 255:
        raise GcsInputError(f"at most 255 drones (MAVLink system ids 1..255), not {options.uavs}", field="--uavs")
    if int(options.seed) < 0:
        raise GcsInputError(f"must be a non-negative integer, not {options.seed}", field="--seed")
    if options.outage_eps is not None and options.rate_model != "outage":
        raise GcsInputError("applies only with --rate-model outage", field="--outage-eps")
    algorithm = (options.algorithm or DEFAULT_ALGORITHM).upper()
    if algorithm not in ALGORITHMS:
        raise GcsInputError(f"unknown algorithm {options.algorithm!r}; choose from {', '.join(ALGORITHMS)}",
                            field="--algorithm")
    try:
        template = load_template(options.template)
    except TemplateError as exc:
        raise GcsInputError(str(exc), field="--template") from None

    speed = template.cruise_speed_mps if options.speed_mps is None else float(options.speed_mps)
    if not (math.isfinite(speed) and speed > 0):
        raise GcsInputError(f"speed must be a positive number of m/s, not {speed}", field="--speed")
    if speed > template.max_speed_mps:
        raise GcsInputError(
            f"{speed:g} m/s is above the {template.name} template's maximum speed of {template.max_speed_mps:g} m/s",
            field="--speed",
        )
    altitude = template.default_altitude_m if options.altitude_m is None else float(options.altitude_m)
    changes = {"speed_mps": speed, "altitude_m": altitude}
    for name, value in (("radius_m", options.radius_m), ("rate_model", options.rate_model),
                        ("outage_eps", options.outage_eps), ("d_min_m", options.d_min_m),
                        ("d_min_vertical_m", options.d_min_vertical_m)):
        if value is not None:
            changes[name] = value
    flag = {"altitude_m": "--altitude", "radius_m": "--radius", "outage_eps": "--outage-eps",
            "rate_model": "--rate-model", "speed_mps": "--speed", "d_min_vertical_m": "--d-min-vertical",
            "d_min_m": "--d-min"}
    try:
        params = Params(**changes)
        params.radius  # noqa: B018 - raises when the altitude is beyond the link's range
    except ValueError as exc:
        text = str(exc)
        which = next((f for n, f in flag.items() if n in text), "--altitude" if "altitude" in text else None)
        raise GcsInputError(text, field=which) from None
    if options.d_min_m is not None and not options.d_min_m >= 0:
        raise GcsInputError(f"d_min must be >= 0 m, not {options.d_min_m}", field="--d-min")

    data_mbit = DEFAULT_DATA_MBIT if options.data_mbit is None else float(options.data_mbit)
    if not (math.isfinite(data_mbit) and data_mbit >= 0):
        raise GcsInputError(f"must be a non-negative number of megabits, not {data_mbit}", field="--data-mbit")

    k = int(options.uavs)
    sys_ids = tuple(range(1, k + 1)) if options.sys_ids is None else tuple(int(s) for s in options.sys_ids)
    if len(sys_ids) != k:
        raise GcsInputError(f"{len(sys_ids)} system ids for {k} drones", field="--sys-id")
    if len(set(sys_ids)) != k:
        raise GcsInputError("system ids must be distinct", field="--sys-id")
    bad = [s for s in sys_ids if not 1 <= s <= 255]
    if bad:
        raise GcsInputError(f"MAVLink system id {bad[0]} is outside 1..255", field="--sys-id")
    if options.time_budget_s is not None and not (math.isfinite(options.time_budget_s) and options.time_budget_s > 0):
        # inf passed click's range and GCS's search then never stopped
        raise GcsInputError(f"must be a positive, finite number of seconds, not {options.time_budget_s}",
                            field="--time-budget")
    if options.zone_buffer_m is not None and not (math.isfinite(options.zone_buffer_m) and options.zone_buffer_m >= 0):
        raise GcsInputError(f"must be a number of metres >= 0, not {options.zone_buffer_m}", field="--zone-buffer")
    margin = float(options.margin)
    if not (math.isfinite(margin) and 0 <= margin <= 10):
        raise GcsInputError(f"must be a fraction in [0, 10], not {options.margin}", field="--margin")
    return Settings(template, params, algorithm, data_mbit * 1e6, sys_ids, _energy_settings(template, options),
                    margin)


def _energy_settings(template, options: PlanOptions):
    from gcs.mission.energy_block import energy_with_overrides

    if options.max_sorties is not None and int(options.max_sorties) < 1:
        raise GcsInputError(f"need at least one sortie, not {options.max_sorties}", field="--max-sorties")
    try:
        return energy_with_overrides(template.energy, options.battery_wh, options.reserve)
    except ValueError as exc:
        raise GcsInputError(str(exc), field="--battery-wh" if "battery" in str(exc) else "--reserve") from None
