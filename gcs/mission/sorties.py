"""Sorties within the battery: the stage after planning that makes every drone's flight fit its battery.

For each drone the planner's visiting order is cut into sorties (planner.routing.sorties: exact for that
order, minimising the drone's time including battery swaps), each a whole mission pad -> stops -> pad. A hover
too long for one battery is flown as several hovers at the same point, in consecutive sorties, its TDMA shares
divided alike. Every sortie is then timed by the kinematics model (planner.model.kinematics) and its energy
integrated over that trajectory (planner.model.energy); a sortie whose trajectory needs more than the usable
battery (the split's per-leg costs treat pass-through points as stops) makes the split run again with the cap
lowered by the excess, so what is written never plans a sortie beyond ``battery_wh x (1 - reserve_fraction)``.
Each sortie is built by the flight plan (gcs.mission.flight_plan) like any drone's mission: its exact items,
decoded and timed, so its energy is integrated on the trajectory the autopilot is sent.

Every sortie flies from and to the drone's own pad at its own altitude layer (the flight plan's layout,
planner.model.layout); sortie 1 keeps the layout's take-off wait. Times: sortie 1 starts at the common start
t = 0; sortie j + 1 is started ``battery_swap_s`` after sortie j lands (any wait that keeps it separated from
the other drones is in its mission, gcs.mission.sortie_separation). A drone's completion time is its last
sortie's arrival back over the pad at mission altitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

__all__ = ["Sortie", "DroneEnergy", "EnergyPlan", "EnergyShortfall", "plan_sorties", "limits_for",
           "sortie_file_stem", "with_waits"]


@dataclass(frozen=True, eq=False)
class Sortie:
    """One battery's flight: ``route`` (planner Route, pad -> stops -> pad), its timed flight shifted to
    ``start_s`` (seconds from the common start), the energy the model predicts over it."""

    drone: int  # 1-based
    index: int  # 1-based sortie number
    route: object  # planner.model.plan.Route
    flight: object  # planner.model.kinematics.TimedFlight (times from the sortie's own take-off)
    start_s: float
    energy_wh: float
    mission: object = None  # gcs.mission.items.Mission (None for x/y input)

    @property
    def end_s(self) -> float:
        """Landed on the pad."""
        return self.start_s + self.flight.landed_s

    @property
    def back_s(self) -> float:
        """Back over the pad at mission altitude (the completion-time landmark)."""
        return self.start_s + self.flight.completion_time_s


@dataclass(frozen=True, eq=False)
class DroneEnergy:
    drone: int
    sorties: tuple[Sortie, ...]

    @property
    def energy_wh(self) -> float:
        return float(sum(s.energy_wh for s in self.sorties))

    @property
    def completion_time_s(self) -> float:
        return self.sorties[-1].back_s if self.sorties else 0.0


@dataclass(frozen=True, eq=False)
class EnergyPlan:
    energy: object  # planner.model.energy.EnergyParams
    drones: tuple[DroneEnergy, ...]
    max_sorties: int | None

    @property
    def completion_time_s(self) -> float:
        return max((d.completion_time_s for d in self.drones), default=0.0)

    @property
    def multi(self) -> bool:
        return any(len(d.sorties) > 1 for d in self.drones)

    def margin(self, sortie: Sortie) -> float:
        """Fraction of the usable energy left after ``sortie``."""
        return 1.0 - sortie.energy_wh / self.energy.usable_wh


class EnergyShortfall(ValueError):
    """No split within ``max_sorties`` fits: ``drone`` lacks ``missing_wh`` in its costliest sortie."""

    def __init__(self, drone: int, missing_wh: float, max_sorties: int | None, usable_wh: float,
                 reach_m: float | None = None):
        self.drone, self.missing_wh, self.max_sorties, self.usable_wh = drone, float(missing_wh), max_sorties, usable_wh
        self.reach_m = reach_m  # set when a stop is beyond one battery's round trip (more drones do not help)
        within = "" if max_sorties is None else f" within {max_sorties} sortie{'s' if max_sorties != 1 else ''}"
        where = "" if reach_m is None else f" to reach a stop {reach_m / 1000:.1f} km from its pad and come back"
        super().__init__(f"drone {drone} needs {missing_wh:.1f} Wh more than its usable {usable_wh:.1f} Wh "
                         f"battery{where}{within}")


def sortie_file_stem(drone: int, index: int) -> str:
    """``uav-<i>`` for a drone's first sortie, ``uav-<i>-<j>`` for sortie j >= 2."""
    return f"uav-{drone}" if index == 1 else f"uav-{drone}-{index}"


def limits_for(template, speed_mps: float):
    """The template's kinematics at ``speed_mps`` (planner.model.kinematics.Limits)."""
    return template.limits(speed_mps)


# ------------------------------------------------------------------------------------------------------------

def _chunk_hovers(route, depot, cap_wh, e, limits, altitude, step_s, home=None):
    """Stops and collections with every hover too long for one battery cut into equal parts at the same point.

    Returns (stops, collections, (shortfall_wh, distance_m)): shortfall > 0 when even a sortie to a stop with no
    hover at all exceeds the cap (the stop, that far from the pad, is out of the battery's reach). ``home``: the
    pad legs (gcs.mission.sortie_airspace.HomeLegs; default straight)."""
    from gcs.mission.sortie_airspace import HomeLegs
    from planner.model.energy import climb_and_landing, power_w, rest_to_rest_legs

    home = HomeLegs(None, depot, e, limits) if home is None else home

    _, _, vert = climb_and_landing(e, limits, altitude)
    stops, remap, short, far = [], [], 0.0, 0.0
    p_hover = power_w(e, 0.0) / 3600.0  # Wh per second
    m = len(route.stops)
    busy = {c.leg for c in route.collections if c.seconds > 0}
    for idx, s in enumerate(route.stops):
        _, trip = home.cost([[s.x, s.y]])
        back = float(trip[0])
        if idx + 1 < m and idx + 1 in busy:  # a sortie ending here flies the collecting leg on, then home
            nxt = route.stops[idx + 1]
            _, leg = rest_to_rest_legs(e, limits, [math.hypot(nxt.x - s.x, nxt.y - s.y)])
            back = max(back, float(leg[0]) + float(home.cost([[nxt.x, nxt.y]])[1][0]))
        direct = cap_wh - vert - 2 * float(trip[0])  # out and straight back: the stop's reach
        carried = cap_wh - vert - float(trip[0]) - back
        room = carried if carried > 0 else direct
        need = s.hover_s * p_hover
        parts = 1
        if need > room > 0:
            # the most one part may hover, in whole hover steps (each part is rounded UP to a step below, so a
            # part sized to the room and then rounded would not fit it)
            most = 0.98 * room / p_hover
            if step_s > 0:
                most = math.floor(most / step_s + 1e-9) * step_s
            if most <= 0:  # not even one hover step fits beside the way there and back
                direct = min(direct, room - min(s.hover_s, step_s) * p_hover)
            else:
                parts = math.ceil(s.hover_s / most - 1e-9)
        if direct <= 0 and -direct > short:
            short, far = -direct, home.length(s.x, s.y)
        first = len(stops)
        for _ in range(parts):
            h = s.hover_s / parts
            if step_s > 0 and h > 0:
                h = math.ceil(h / step_s - 1e-9) * step_s
            scale = h / s.hover_s if s.hover_s > 0 else 1.0
            stops.append(replace(s, hover_s=h, sensor_s=tuple(t * scale for t in s.sensor_s)))
        remap.append((first, len(stops) - 1))
    # leg l of the route enters stop l (l = m: back to the pad); chunks are joined by zero-length legs
    cols = []
    for c in route.collections:
        cols.append(replace(c, leg=len(stops) if c.leg >= m else remap[c.leg][0]))
    return tuple(stops), tuple(cols), (short, far)


def _carried(collections, m):
    """carried[j] (j < m - 1): the leg s_j -> s_{j+1} carries fly-collection, so a sortie ending at s_j flies it
    (to s_{j+1}, passing) before going home; the next sortie starts at s_{j+1}."""
    busy = {c.leg for c in collections if c.seconds > 0}
    return np.array([(j + 1) in busy for j in range(m - 1)], bool)


def _costs(stops, collections, depot, e, limits, altitude, cap_wh, swap_s, home=None):
    from gcs.mission.sortie_airspace import HomeLegs
    from planner.model.energy import braking_from, chain_legs, climb_and_landing, power_w
    from planner.model.corners import corner_caps
    from planner.model.kinematics import knot_speeds
    from planner.routing.sorties import SortieCosts

    xy = np.array([[s.x, s.y] for s in stops], float).reshape(-1, 2)
    home_t, home_e = (HomeLegs(None, depot, e, limits) if home is None else home).cost(xy)
    hover = np.array([s.hover_s for s in stops], float)
    # legs between stops as the flight plan flies them: pass-through waypoints (no hover) at speed. Priced
    # rest to rest, every circle-crossing waypoint cost a stop and a start, and a route that one battery flies
    # was split into sorties it does not need (px4-multicopter, 120 light sensors: 6 sorties, T 1318 s -> 3, 865 s)
    stop = hover > 0
    dist = np.hypot(*np.diff(xy, axis=0).T)
    # the corners of the whole route: a sortie's first and last stop turn towards the pad instead, and those
    # knots are priced from and to rest by the pad legs (the braking below), which covers any corner there
    cap = corner_caps(xy, limits)
    leg_t, leg_e = chain_legs(e, limits, dist, stop, cap)
    # a sortie that ends at a pass-through waypoint brakes to rest there first (kinematics.route_spec): the leg
    # prices assumed speed, so the way home is charged the whole braking ramp on top (more than it costs)
    brake_t, brake_e = braking_from(e, limits, knot_speeds(dist, stop, limits.speed_mps, limits.accel_mps2, cap,
                                                                  limits.jerk_mps3))
    home_end_t, home_end_e = home_t + brake_t, home_e + brake_e
    up, down, vert = climb_and_landing(e, limits, altitude)
    carried = _carried(collections, len(stops))
    end_t, end_e = home_end_t.copy(), home_end_e.copy()
    end_t[:-1] = np.where(carried, leg_t + home_end_t[1:], home_end_t[:-1])
    end_e[:-1] = np.where(carried, leg_e + home_end_e[1:], home_end_e[:-1])
    return SortieCosts(fixed_t=up + down, fixed_e=vert, start_t=home_t, start_e=home_e, end_t=end_t, end_e=end_e,
                       leg_t=leg_t, leg_e=leg_e, stop_t=hover, stop_e=hover * power_w(e, 0.0) / 3600.0,
                       swap_s=swap_s, cap_wh=cap_wh)


def _sortie_route(stops, collections, i, j, depot, speed, home=None):
    """The planner Route of the sortie serving stops i..j, its fly-collection legs renumbered; a carried leg
    after s_j is flown to s_{j+1} as a pass-through point (no hover) before the way home. ``home``: the ways
    out from and back to the pad go round the zones (gcs.mission.sortie_airspace)."""
    from planner.model.plan import make_route

    m = len(stops)
    mine = list(stops[i:j + 1])
    if j < m - 1 and _carried(collections, m)[j]:
        mine.append(replace(stops[j + 1], hover_s=0.0, sensors=(), sensor_s=()))
    cols = []
    for c in collections:
        if c.leg == 0 and i == 0:
            cols.append(c)
        elif i < c.leg <= min(j + 1, m - 1) and c.leg - i < len(mine):
            cols.append(replace(c, leg=c.leg - i))
        elif c.leg == m and j == m - 1:
            cols.append(replace(c, leg=len(mine)))
    if home is not None:
        out, back = home.out_and_back(mine)
        # leg l enters stop l: the pieces of the way out come first, so every leg moves on by len(out)
        cols = [replace(c, leg=c.leg + len(out)) for c in cols]
        mine = out + mine + back
    return make_route(depot, mine, speed, cols)


def _flown(route, plan, template, frame, altitude, speed, pad=None, delay_s=0.0):
    """(route, TimedFlight, Mission) of one sortie from ``pad`` (default the depot) after a ground wait of
    ``delay_s``, through the flight plan (gcs.mission.flight_plan): its exact items, decoded and timed as for
    any drone, so the energy is integrated on what the autopilot flies. The route returned is ``route`` itself,
    with the planner's hover times: a sortie built again from it (``with_waits``) rounds and lengthens them once,
    from the same source as the flight plan, not a second time from the times held."""
    from dataclasses import replace as _replace

    from gcs.mission.flight_plan import build_flight_plan

    pad = plan.depot_xy if pad is None else pad
    fp = build_flight_plan(_replace(plan, routes=(route,)), template, frame=frame, altitude_m=altitude,
                           speed_mps=speed, pads_xy=[pad], altitudes_m=[altitude], start_delays_s=[delay_s])
    d = fp.drones[0]
    return route, d.timed, d.mission


def _drone_sorties(drone, route, plan, template, frame, e, limits, altitude, speed, step_s, max_sorties,
                   pad=None, delay_s=0.0, airspace=None):
    from gcs.mission.sortie_airspace import HomeLegs
    from planner.model.energy import trajectory_energy_wh
    from planner.routing.sorties import NoFit, split_sorties

    if not route.stops:
        return ()
    depot = plan.depot_xy if pad is None else pad
    home = HomeLegs(airspace, depot, e, limits)
    usable = e.usable_wh
    cap = usable
    for _ in range(8):
        stops, cols, (short, far) = _chunk_hovers(route, depot, cap, e, limits, altitude, step_s, home)
        if short > 0:
            raise EnergyShortfall(drone, short + usable - cap, None, usable, reach_m=far)
        costs = _costs(stops, cols, depot, e, limits, altitude, cap, e.battery_swap_s, home)
        try:
            split = split_sorties(costs, max_sorties)
        except NoFit as exc:
            raise EnergyShortfall(drone, exc.missing_wh + usable - cap, max_sorties, usable) from None
        out, t = [], 0.0
        worst = 0.0
        for n, (i, j) in enumerate(split.bounds, 1):
            r, flight, mission = _flown(_sortie_route(stops, cols, i, j, plan.depot_xy, speed, home), plan,
                                        template, frame, altitude, speed, depot, delay_s if n == 1 else 0.0)
            wh = trajectory_energy_wh(flight.trajectory, e)
            worst = max(worst, wh - usable)
            out.append(Sortie(drone, n, r, flight, t, wh, mission))
            t += flight.landed_s + e.battery_swap_s
        if worst <= 1e-9:
            return tuple(out)
        cap -= worst * 1.001 + 1e-6
    raise EnergyShortfall(drone, worst, max_sorties, usable)


def plan_sorties(plan, template, energy, altitude_m: float, speed_mps: float,
                 max_sorties: int | None = None, *, force: bool = False, frame=None, flight=None,
                 airspace=None) -> EnergyPlan:
    """Sorties for every drone of ``plan`` (see the module docstring). ``EnergyShortfall`` names the first
    drone that does not fit within ``max_sorties``; with ``force`` such a drone flies its whole route as one
    sortie regardless (for tests of the vehicles' failsafe). ``frame``: the local frame, for the sorties' items
    (None: x/y input, timed from the plan with the items' rounding). ``flight``: the flight plan whose pads,
    altitude layers and take-off waits the sorties keep (None: the depot, ``altitude_m``, no wait).
    ``airspace`` (planner.model.airspace.Airspace): the pad legs sorties add go round its zones."""
    limits = limits_for(template, speed_mps)
    step = float(template.hover_step_s)
    own = {} if flight is None else {d.drone: d for d in flight.flying()}
    drones = []
    for i, route in enumerate(plan.routes, 1):
        d = own.get(i)
        where = {} if d is None else {"pad": d.pad_xy, "delay_s": d.start_delay_s}
        alt = altitude_m if d is None else d.altitude_m
        try:
            sorties = _drone_sorties(i, route, plan, template, frame, energy, limits, alt, speed_mps, step,
                                     max_sorties, airspace=airspace, **where)
        except EnergyShortfall:
            if not force:
                raise
            sorties = _forced(i, route, plan, template, frame, energy, alt, speed_mps, **where)
        drones.append(DroneEnergy(i, sorties))
    return EnergyPlan(energy, tuple(drones), max_sorties)


def with_waits(sortie, plan, template, frame, e, speed, extra_delay_s: float, wait_s: float):
    """``sortie`` flown with ``extra_delay_s`` more on its pad before take-off (NAV_DELAY) and a hover of
    ``wait_s`` over the pad before landing (a last LOITER_TIME there): its items built, decoded and timed again,
    its energy integrated again; None when that exceeds the usable battery (gcs.mission.sortie_separation)."""
    from planner.model.energy import trajectory_energy_wh
    from planner.model.plan import Stop, make_route

    spec = sortie.flight.spec
    route = sortie.route
    if wait_s > 0:
        route = make_route(plan.depot_xy, list(route.stops) + [Stop(float(spec.pad[0]), float(spec.pad[1]),
                                                                    float(wait_s))], speed, route.collections)
    r, flight, mission = _flown(route, plan, template, frame, spec.altitude_m, speed, spec.pad,
                                spec.start_delay_s + extra_delay_s)
    wh = float(trajectory_energy_wh(flight.trajectory, e))
    if wh > e.usable_wh * (1 + 1e-9):
        return None
    return replace(sortie, route=r, flight=flight, energy_wh=wh, mission=mission)


def _forced(drone, route, plan, template, frame, e, altitude, speed, pad=None, delay_s=0.0):
    from planner.model.energy import trajectory_energy_wh

    r, flight, mission = _flown(route, plan, template, frame, altitude, speed, pad, delay_s)
    return (Sortie(drone, 1, r, flight, 0.0, trajectory_energy_wh(flight.trajectory, e), mission),)


def energy_stage(plan, settings, options, warnings: list, frame=None, flight=None, airspace=None):
    """The pipeline's energy stage: sorties for ``plan`` under ``settings.energy`` (None when the template has
    no energy block: a warning says the battery is not checked). Raises :class:`EnergyShortfall` unless
    ``options.force``; forced shortfalls become warnings."""
    if settings.energy is None:
        warnings.append(f"the {settings.template.name} template has no energy block: batteries are not checked")
        return None
    params = settings.params
    try:
        return plan_sorties(plan, settings.template, settings.energy, params.altitude_m, params.speed_mps,
                            options.max_sorties, frame=frame, flight=flight, airspace=airspace)
    except EnergyShortfall as exc:
        if not options.force:
            raise
        warnings.append(f"--force: {exc}; the mission is written anyway and will end in a battery failsafe")
        return plan_sorties(plan, settings.template, settings.energy, params.altitude_m, params.speed_mps,
                            options.max_sorties, force=True, frame=frame, flight=flight, airspace=airspace)


def adopt_flight_plan(energy_plan, flight, energy, force: bool, warnings: list):
    """A drone that flies its whole route on one battery sends the flight plan's own mission (its pad, altitude
    layer and take-off wait): its sortie, and so its energy, is that mission's trajectory, not the stage's
    home-based rebuild. Raises :class:`EnergyShortfall` when that trajectory exceeds the usable battery
    (unless ``force``: then a warning)."""
    from dataclasses import replace

    from planner.model.energy import trajectory_energy_wh

    if energy_plan is None or flight is None:
        return energy_plan
    own = {d.drone: d for d in flight.flying() if d.mission is not None}
    drones = []
    for d in energy_plan.drones:
        df = own.get(d.drone)
        if len(d.sorties) != 1 or df is None:
            drones.append(d)
            continue
        wh = float(trajectory_energy_wh(df.timed.trajectory, energy))
        if wh > energy.usable_wh * (1 + 1e-9):
            text = (f"drone {d.drone} needs {wh - energy.usable_wh:.1f} Wh more than its usable "
                    f"{energy.usable_wh:.1f} Wh battery from its own pad and altitude layer")
            if not force:
                raise EnergyShortfall(text)
            warnings.append(f"--force: {text}; the mission is written anyway and will end in a battery failsafe")
        sortie = Sortie(d.drone, 1, d.sorties[0].route, df.timed, 0.0, wh, df.mission)  # planned hovers
        drones.append(replace(d, sorties=(sortie,)))
    return replace(energy_plan, drones=tuple(drones))
