"""``plan_mission``: from a user's sensor file to a mission folder, the library behind ``gcs plan``.

Stages, each a pure function between frozen values, all input checks before any planning and all planning
before any file is written:

1. ``resolve_settings``: options -> template, Params, sys ids (refuses bad options).
2. ``read_sensors`` + ``choose_home`` + ``build_problem``: the file, the launch point, the local frame.
3. ``make_plan``: the planner, then the flight plan (gcs.mission.flight_plan: the exact MAVLink items per drone,
   hover times rounded once by the template, and the timed trajectory decoded from them), then the checks
   (gcs.mission.checks) on that flight plan. plan.json, the table and the plot all read the flight plan.
4. ``write_outputs`` (gcs.mission.output): the folder, written whole and renamed into place.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from gcs.errors import GcsCheckError, GcsInputError
from gcs.field.geodesy import LocalFrame, bbox_centre, geodesic_distance_m
from gcs.field.sensors_io import SensorSet, read_sensors
from gcs.parallel import executor

__all__ = [
    "PlanOptions", "Settings", "Scenario", "PlannedMission", "MAX_HOME_DISTANCE_M",
    "resolve_settings", "choose_home", "check_out_dir", "build_scenario", "make_plan", "make_plan_within_battery",
    "write_outputs", "plan_mission",
]

from gcs.mission.output import check_out_dir, write_outputs  # noqa: E402 - re-exported: the pipeline's last stage
from gcs.mission.settings import PlanOptions, Settings, resolve_settings  # noqa: E402 - re-exported: stage 1

log = logging.getLogger(__name__)

#: Altitudes above this (m) are warned about: the usual regulatory ceiling for small drones (400 ft).
CEILING_M = 120.0

#: A home farther than this from every sensor is refused; the local frame is tested to this range.
MAX_HOME_DISTANCE_M = 50_000.0


@dataclass(frozen=True, eq=False)
class Scenario:
    """The sensors, the launch point and the problem in the local frame (``frame`` None for x/y input)."""

    sensors: SensorSet
    home: tuple[float, float]  # (lat, lon) degrees, or (x, y) metres for x/y input
    home_defaulted: bool
    frame: LocalFrame | None
    problem: object  # planner.model.problem.Problem
    warnings: tuple[str, ...]
    airspace: object = None  # gcs.mission.airspace_stage.ScenarioAirspace, None without --no-fly/--fence


@dataclass(frozen=True, eq=False)
class PlannedMission:
    """A plan ready to write: the flight plan (items and trajectories), its checks and plan.json."""

    settings: Settings
    scenario: Scenario
    flight_plan: object  # gcs.mission.flight_plan.FlightPlan
    separation: object  # planner.model.separation.Separation
    served: dict
    checks: object  # gcs.mission.checks.CheckReport
    document: dict  # plan.json
    warnings: tuple[str, ...] = field(default=())
    energy_plan: object = None  # gcs.mission.sorties.EnergyPlan
    sortie_missions: dict = field(default_factory=dict)  # {(drone, j): Mission} (gcs.mission.energy_out)

    @property
    def plan(self):
        """The plan as flown: hover times as the items carry them."""
        return self.flight_plan.plan

    @property
    def missions(self) -> tuple:
        """gcs.mission.items.Mission per drone, None for an idle drone or x/y input."""
        return self.flight_plan.missions

    @property
    def completion_time_s(self) -> float:
        """T of the timed flight (see planner.model.kinematics for the definition)."""
        return self.flight_plan.completion_time_s



# -------------------------------------------------------------------------------------------------- stage 2

def choose_home(sensors: SensorSet, home: tuple[float, float] | None) -> tuple[tuple[float, float], bool]:
    """The launch point: the given one (checked) or the sensors' bounding-box centre; and whether defaulted.

    Refuses a home farther than ``MAX_HOME_DISTANCE_M`` from every sensor, naming the nearest and the distance.
    """
    geodetic = sensors.frame == "geodetic"
    defaulted = home is None
    if defaulted:
        if geodetic:
            a, b = bbox_centre(sensors.lat, sensors.lon)
        else:
            a, b = (float(v) for v in (sensors.coords.min(axis=0) + sensors.coords.max(axis=0)) / 2)
    else:
        a, b = (float(v) for v in home)
        if not (math.isfinite(a) and math.isfinite(b)):
            raise GcsInputError(f"home must be two finite numbers, not {home}", field="--home")
        if geodetic and not -90 <= a <= 90:
            raise GcsInputError(f"latitude {a} is outside [-90, 90] (give --home LAT,LON)", field="--home")
        if geodetic and not -180 <= b <= 180:
            raise GcsInputError(f"longitude {b} is outside [-180, 180] (give --home LAT,LON)", field="--home")
    if geodetic:
        dist = geodesic_distance_m(a, b, sensors.lat, sensors.lon)
    else:
        dist = np.hypot(sensors.coords[:, 0] - a, sensors.coords[:, 1] - b)
    j = int(np.argmin(dist))
    if dist[j] > MAX_HOME_DISTANCE_M:
        what = "the sensors' bounding-box centre" if defaulted else "home"
        raise GcsInputError(
            f"{what} ({a:g}, {b:g}) is {dist[j] / 1000:.1f} km from the nearest sensor ({sensors.ids[j]!r}); "
            f"the limit is {MAX_HOME_DISTANCE_M / 1000:g} km" + ("; give --home" if defaulted else ""),
            file=sensors.path, line=sensors.locations[j], field="--home",
        )
    return (float(a), float(b)), defaulted


def build_scenario(sensors_path, options: PlanOptions, settings: Settings) -> Scenario:
    """Read the sensors, choose home, project into the local frame and build the planner's Problem."""
    from planner.model.problem import Problem

    sensors = read_sensors(sensors_path)
    home, defaulted = choose_home(sensors, options.home)
    warnings = []
    params = settings.params
    if params.radius_m is not None and params.d_max_m > params.altitude_m and \
            params.radius_m > math.sqrt(params.d_max_m ** 2 - params.altitude_m ** 2) * (1 + 1e-9):
        reach = math.sqrt(params.d_max_m ** 2 - params.altitude_m ** 2)
        warnings.append(f"--radius {params.radius_m:g} m is beyond the link budget's {reach:.1f} m ground range at "
                        f"{params.altitude_m:g} m (Eq. (12), receiver sensitivity {params.p_min_dbm:g} dBm): a "
                        "real radio (and gcs sitl's) decodes no sensor beyond it, so hovers planned farther collect "
                        "nothing")
    if sensors.frame == "geodetic":
        frame = LocalFrame(*home)
        xy = frame.to_local(sensors.lat, sensors.lon)
        far = float(np.max(np.hypot(*xy.T)))
        if far > MAX_HOME_DISTANCE_M:
            warnings.append(f"the farthest sensor is {far / 1000:.1f} km from home; distances are checked to "
                            f"0.1 % only within {MAX_HOME_DISTANCE_M / 1000:g} km")
        depot = (0.0, 0.0)
    else:
        frame, xy, depot = None, sensors.coords, home
    airspace = None
    if options.no_fly or options.fence is not None:
        from gcs.mission.airspace_stage import OUT_OF_REACH_M, load_airspace, narrow, refuse_unreachable

        a, b = home
        airspace = load_airspace(options.no_fly, options.fence, options.zone_buffer_m, frame, depot,
                                 f"({a:.7f}, {b:.7f})" if frame is not None else f"({a:g}, {b:g})")
        if airspace.out_of_reach:
            warnings.append(f"{len(airspace.out_of_reach)} keep-out zone(s) lie more than "
                            f"{OUT_OF_REACH_M / 1000:g} km from home and are left out of planning (still in the "
                            "vehicles' fence): " + ", ".join(repr(n) for n in airspace.out_of_reach[:5]) +
                            (", ..." if len(airspace.out_of_reach) > 5 else ""))
        reach = 0.0 if options.visit_all else settings.params.radius
        airspace = narrow(airspace, xy, depot, reach, settings.params.d_min_m)
        keep, airspace = refuse_unreachable(airspace, sensors, xy, reach, depot, options.skip_unreachable)
        if len(keep) < sensors.n:
            sensors, xy = _subset(sensors, keep), xy[keep]
            warnings.append(f"{sensors_skipped(airspace)} sensor(s) cannot be served from the allowed airspace "
                            "and are skipped: " + ", ".join(repr(i) for i, _ in airspace.skipped))
    hover_s = None
    if sensors.hover_s is not None:
        if options.visit_all:
            hover_s = sensors.hover_s
        else:
            warnings.append("the hover_s column is used only with --visit-all; ignored")
    try:
        # --margin: the planner is asked for (1 + margin) C_j; plan.json's collection keeps the true C_j
        problem = Problem(xy, sensors.data_bits_or(settings.data_bits) * (1 + settings.margin), depot, int(options.uavs),
                          settings.params, hover_s=hover_s, visit_all=options.visit_all,
                          kinematics=settings.template.limits(settings.params.speed_mps))
    except ValueError as exc:
        raise GcsInputError(str(exc), file=sensors.path) from None
    return Scenario(sensors, home, defaulted, frame, problem, tuple(warnings), airspace)


def sensors_skipped(airspace) -> int:
    return len(airspace.skipped) if airspace is not None else 0


def _subset(sensors: SensorSet, keep) -> SensorSet:
    from dataclasses import replace

    return replace(sensors, ids=tuple(sensors.ids[j] for j in keep), coords=sensors.coords[keep],
                   data_bits=sensors.data_bits[keep], hover_s=None if sensors.hover_s is None else sensors.hover_s[keep],
                   locations=tuple(sensors.locations[j] for j in keep))


# -------------------------------------------------------------------------------------------------- stage 3

def _served(problem, plan) -> dict:
    """Every sensor served? (``check_plan``), with a count of the sensors whose data is met."""
    from planner.model.plan import PlanError, check_plan, collected_bits

    try:
        check_plan(problem, plan)
        ok, why = True, None
    except PlanError as exc:
        ok, why = False, str(exc)
    if problem.visit_all:
        count = problem.n if ok else None
    else:
        got = collected_bits(problem, plan)
        count = int(np.sum(got >= problem.data_bits * (1 - 1e-6) - 1e-6))
    out = {"ok": ok, "served": count, "total": problem.n}
    if why:
        out["problem"] = why
    return out


def make_plan(scenario: Scenario, settings: Settings, options: PlanOptions) -> PlannedMission:
    """Plan, resolve the flight plan (items + trajectories), check it, and build plan.json."""
    from planner.algorithms import solve
    from planner.model.plan import PlanError
    from planner.model.separation import separation

    from gcs.mission.collection import collection_document
    from gcs.mission.checks import run_checks
    from gcs.mission.deconfliction import plan_separated
    from gcs.mission.flight_plan import build_flight_plan, trajectories
    from gcs.mission.items import MissionError
    from gcs.mission.plan_json import plan_document
    from gcs.forked import forked

    fitted = scenario.airspace

    def plan_at(problem):
        nonlocal fitted
        try:
            with executor(jobs=options.jobs, scheduler=options.scheduler) as ex:  # where a large field's sectors run
                raw = solve(problem, settings.algorithm, seed=int(options.seed),
                            time_budget_s=options.time_budget_s, sector_map=ex.map, background=forked)
        except (PlanError, GcsInputError):
            raise  # an infeasible plan is a bug (keep the traceback); --scheduler's refusal is already one line
        except ValueError as exc:  # a planner refusing this instance (e.g. OPT beyond its size limit)
            raise GcsInputError(f"{settings.algorithm}: {exc}", field="--algorithm") from None
        if scenario.airspace is not None:
            from planner.algorithms import PAPER_ALGORITHMS

            from gcs.mission.airspace_stage import fit_plan

            raw, fitted = fit_plan(scenario.airspace, problem, raw,
                                   reroute=settings.algorithm not in PAPER_ALGORITHMS)
        return raw

    problem = scenario.problem
    # Pads stand where the airspace allows flying (planner.model.airspace; zones grown by the buffer).
    allowed = None if scenario.airspace is None else \
        (lambda x, y, a=scenario.airspace.airspace: a.empty or a.point_free((x, y)))
    separated = plan_separated(problem, plan_at, settings.template, allowed=allowed)
    if fitted is not scenario.airspace:
        scenario = replace(scenario, airspace=fitted)
    lay, raw = separated.layout, separated.raw
    try:
        flight = build_flight_plan(lay.plan, settings.template, frame=scenario.frame, sys_ids=settings.sys_ids,
                                   altitude_m=settings.params.altitude_m, speed_mps=settings.params.speed_mps,
                                   pads_xy=lay.pads_xy, altitudes_m=lay.altitudes_m,
                                   start_delays_s=lay.start_delays_s)
    except MissionError as exc:
        # The template is fine; the data behind the stop is what asks for the impossible item.
        route = raw.routes[getattr(exc, "drone", 1) - 1]
        ids = sorted({scenario.sensors.ids[j] for s in route.stops for j in s.sensors}, key=str)
        shown = ", ".join(map(str, ids[:5])) + (", ..." if len(ids) > 5 else "")
        raise GcsInputError(f"{exc} (the data of sensor(s) {shown})", file=scenario.sensors.path,
                            field="data") from None
    plan = flight.plan
    served = _served(problem, lay.plan)
    sep = separation(trajectories(flight), settings.params.d_min_m, settings.params.d_min_vertical_m)
    checks = run_checks(problem, flight, scenario.sensors.ids,
                        airspace=None if scenario.airspace is None else scenario.airspace.airspace)

    warnings = list(scenario.warnings)
    top = max((d.altitude_m for d in flight.flying()), default=0.0)
    if top > CEILING_M:
        warnings.append(f"the top altitude layer is {top:g} m, above the usual {CEILING_M:g} m (400 ft) ceiling; "
                        "fewer drones, a lower --altitude or a smaller --d-min-vertical bring it down")
    idle = [i for i, r in enumerate(plan.routes, 1) if not r.stops]
    for i in idle:
        warnings.append(f"drone {i} has nothing to do; no mission is written for it")
    if scenario.frame is None:
        warnings.append("x/y input: no geodetic frame, so only plan.json (and plan.png) are written")
    from gcs.mission.airspace_stage import airspace_document
    from gcs.mission.energy_out import energy_fields, sortie_missions
    from gcs.mission.sorties import adopt_flight_plan, energy_stage

    # the planner's hovers (lay.plan), not the flight plan's held ones: the sorties' items are built from them
    # once, as the flight plan's are (held times fed back in were lengthened by the PX4 brake-in margin again)
    energy_plan = energy_stage(lay.plan, settings, options, warnings, scenario.frame, flight,
                               None if scenario.airspace is None else scenario.airspace.airspace)
    energy_plan = adopt_flight_plan(energy_plan, flight, settings.energy, options.force, warnings)
    if energy_plan is not None and energy_plan.multi and len(flight.flying()) > 1:
        # every sortie of every drone on the common clock (gcs.mission.sortie_separation), not the route as one
        from gcs.mission.sortie_separation import sortie_checks

        energy_plan, sep, checks = sortie_checks(energy_plan, plan, settings, scenario.frame, checks)
    doc = energy_fields(plan_document(scenario, settings, flight, sep, served, checks, warnings), energy_plan,
                        scenario.frame is not None)
    doc["airspace"] = airspace_document(scenario.airspace, flight, scenario.frame is not None, energy_plan)
    if doc["airspace"]["violations"]:  # battery sorties' own legs (the flight plan's are in checks already)
        from gcs.mission.checks import CheckReport, Failure

        checks = CheckReport(checks.failures + tuple(Failure("airspace", v) for v in doc["airspace"]["violations"]))
        doc["checks"] = checks.as_json()
    doc["collection"] = collection_document(scenario, settings, plan, settings.margin, flight)
    doc["separation"]["layout"] = separated.as_json()
    return PlannedMission(settings, scenario, flight, sep, served, checks, doc, tuple(warnings), energy_plan,
                          sortie_missions(scenario, settings, energy_plan, flight))


def make_plan_within_battery(sensors_path, scenario, settings, options):
    """make_plan, a battery shortfall turned into the one-line refusal (gcs.mission.endurance)."""
    from gcs.mission.endurance import refusal
    from gcs.mission.sorties import EnergyShortfall

    try:
        return make_plan(scenario, settings, options)
    except EnergyShortfall as exc:
        raise refusal(sensors_path, options, exc, options.max_uavs) from None


def plan_mission(sensors_path, out_dir=None, options: PlanOptions = PlanOptions(), note=None,
                 progress=None) -> PlannedMission:
    """The whole of ``gcs plan``: check, plan and (when ``out_dir`` is given) write. Raises ``GcsInputError``
    for bad input before anything is planned or written, ``GcsCheckError`` when the flight plan fails a check
    (nothing written; ``options.force`` writes it anyway, plan.json saying ``"checks": {"ok": false, ...}``).
    ``note(text)`` hears about choices made for the user (the default home); ``progress(done, total)`` about
    the whole plans a ``--speed auto`` search has made (gcs.mission.endurance)."""
    if out_dir is not None:
        check_out_dir(out_dir)
    if options.map:
        from gcs.mission.map_html import find_leaflet

        find_leaflet()  # refuse before planning, not after
    if options.uavs == "auto" or options.speed_mps == "auto":  # gcs.mission.endurance: whole plans per choice
        from gcs.mission.endurance import plan_auto

        from gcs.mission.cruise import speed_choice

        asked = options.speed_mps
        planned, options = plan_auto(sensors_path, options, note, progress)
        scenario = planned.scenario
        source = "--speed auto" if asked == "auto" else "template" if asked is None else "--speed"
        planned.document.setdefault("speed_choice", speed_choice(planned.settings.template,
                                                                 planned.settings.params.speed_mps, source))
    else:
        settings = resolve_settings(options)
        scenario = build_scenario(sensors_path, options, settings)
        log.info("%s: %d sensors; home %s%s; template %s", sensors_path, scenario.sensors.n,
                 ",".join(f"{c:.7f}" for c in scenario.home), " (defaulted)" if scenario.home_defaulted else "",
                 settings.template.name)
        started = time.perf_counter()
        from gcs.mission.cruise import plan_at_fitting_cruise

        planned = plan_at_fitting_cruise(sensors_path, scenario, settings, options, note)
        log.info("planned in %.2f s: T = %.1f s over %d hover point(s)", time.perf_counter() - started,
                 planned.completion_time_s, planned.plan.hover_points)
    if scenario.home_defaulted and note is not None:  # after planning, so a refusal stays one line
        a, b = scenario.home
        unit = "" if scenario.frame is not None else " m"
        note(f"no --home given: launching from the centre of the sensors' bounding box, {a:.7f}{unit}, "
             f"{b:.7f}{unit}")
    from gcs.mission.capacity import with_storage_check

    planned = with_storage_check(planned)  # the autopilot's mission and fence storage
    if not planned.checks.ok and not options.force:
        raise GcsCheckError(planned.checks.failures)
    if out_dir is not None:
        write_outputs(planned, out_dir, plot=options.plot, map=options.map)
        log.info("wrote %s", out_dir)
    return planned
