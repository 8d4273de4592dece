"""Plan with separation by construction: the planner, then pads, layers and waits (planner.model.layout).

The planner plans at one altitude for every drone. The layout then puts drones that would meet into higher
layers, and the channel is worse up there (Eqs. (4)-(6)), so a plan made at the base altitude could leave
data uncollected by a drone in an upper layer. :func:`plan_separated` first tries cures of the plan itself
(longer take-off waits that keep one layer; longer hovers for each drone's altitude) and re-plans at the top
layer's altitude only when neither comes close to the plan's own T; the data check (gcs.mission.checks) then
finds every sensor's data met at each drone's own altitude, because nothing gets worse lower down. Each
re-plan costs one more planner run; the number of layers only grows, so it ends (at most k runs).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gcs.errors import GcsInputError

__all__ = ["Separated", "plan_separated", "pads_clear_of"]

#: A pad is kept at least this far (m) from every sensor: no drone stands on a sensor, and a stop over a pad
#: is never mistaken for a visit to a sensor (gcs.mission.checks, --visit-all).
PAD_CLEARANCE_M = 1.0

#: How much (s) take-off waits may lengthen the mission to keep every drone in one layer when the plan's
#: routes meet: a layer costs the climb to it and, for the data, longer hovers or a re-plan under the worse
#: channel up there (on the bundled example, 2 layers cost about 200 s of T).
WAIT_ALLOWANCE_S = 60.0

#: The re-plan at the top layer's altitude is skipped when a cure of the plan itself comes within this
#: fraction of the plan's T laid out in layers (the re-plan plans under a worse channel, so that T is about
#: the best it could reach); each re-plan is a whole planner run. 3 %: on the bundled example with the jerk-
#: limited templates the take-off waits come 2.0 % above that T, and the re-plan they then triggered took a
#: second planner run (plan time 2.0 -> 3.5 s) to land 7 % above the waits (1186.7 against 1105.5 s).
REPLAN_SLACK = 0.03


@dataclass(frozen=True, eq=False)
class Separated:
    """The plan (``raw``, its params the base problem's), the problem it was planned for (the base or the top
    layer's altitude), and its layout (``planner.model.layout.Layout``)."""

    raw: object
    problem: object
    layout: object

    @property
    def planning_altitude_m(self) -> float:
        return float(self.problem.params.altitude_m)

    def as_json(self) -> dict:
        """plan.json ``separation.layout``: how separation was built (per drone, in drone order)."""
        lay = self.layout
        return {"layers": lay.n_layers, "planning_altitude_m": self.planning_altitude_m,
                "layer": list(lay.layers), "start_delay_s": [round(w, 3) for w in lay.start_delays_s],
                "landing_delay_s": [round(w, 3) for w in lay.landing_delays_s]}


def pads_clear_of(sensors_xy, allowed=None):
    """``allowed(x, y)`` for pads: the caller's predicate (e.g. airspace zones) and clear of every sensor."""
    from scipy.spatial import cKDTree

    tree = cKDTree(np.asarray(sensors_xy, float))

    def ok(x: float, y: float) -> bool:
        if allowed is not None and not allowed(x, y):
            return False
        return tree.query([x, y])[0] >= PAD_CLEARANCE_M

    return ok


def _at_altitude(problem, altitude_m: float):
    from planner.model.problem import Problem

    params = problem.params.with_(altitude_m=float(altitude_m))
    try:
        params.radius  # noqa: B018 - raises when the altitude is beyond the link's range
    except ValueError as exc:
        raise GcsInputError(f"the top altitude layer ({altitude_m:g} m) is out of radio range: {exc}",
                            field="--d-min-vertical") from None
    return Problem(problem.sensors_xy, problem.data_bits, problem.depot_xy, problem.k, params,
                   hover_s=problem.hover_s, visit_all=problem.visit_all)


def plan_separated(problem, solve, template, *, allowed=None) -> Separated:
    """``solve(problem) -> Plan`` at the base altitude, laid out with pads, layers and waits. When the layout
    needs more than one layer, cheap cures of the same plan are tried first: take-off waits that lengthen the
    mission by up to ``WAIT_ALLOWANCE_S`` (one layer, nothing re-planned), and the same routes with longer
    hovers for each drone's own altitude (planner.model.layout.hovers_at_altitudes; valid when the new layout
    puts no drone higher). A re-plan at the top layer's altitude (a whole planner run, repeated while the
    layout needs more layers than planned for) runs only when neither cure comes within ``REPLAN_SLACK`` of the
    plan's own T as laid out in layers (``_reference``), which a re-plan under the worse channel up there
    could at best approach. The option with the smallest T is kept."""
    from gcs.mission.flight_plan import time_route
    from planner.model.layout import hovers_at_altitudes, layout

    params = problem.params
    step = template.hover_step_s if template.hover_step_s > 0 else 1.0
    where = pads_clear_of(problem.sensors_xy, allowed)

    def fly(route, pad_xy, altitude_m, delay_s):
        return time_route(route, template, pad_xy, altitude_m, params.speed_mps, delay_s)

    def lay_out(plan, layers_first=None, wait_allowance_s=0.0):
        try:
            return layout(plan, fly, climb_mps=template.limits().climb_s, d_min_m=params.d_min_m,
                          d_min_vertical_m=params.d_min_vertical_m, altitude_m=params.altitude_m, allowed=where,
                          step_s=step, layers_first=layers_first, wait_allowance_s=wait_allowance_s)
        except ValueError as exc:  # no room for the pads
            raise GcsInputError(str(exc), field="--d-min") from None

    raw = solve(problem)
    lay = lay_out(raw)
    if lay.n_layers == 1:
        return Separated(raw, problem, lay)
    reference = lay.completion_time_s
    options = []
    waited = lay_out(raw, wait_allowance_s=WAIT_ALLOWANCE_S)
    if waited.n_layers == 1:
        options.append(Separated(raw, problem, waited))
    longer = hovers_at_altitudes(raw, problem, lay.altitudes_m)
    if longer is not None:
        again = lay_out(longer, lay.layers)
        if all(a <= b + 1e-9 for a, b, r in zip(again.altitudes_m, lay.altitudes_m, longer.routes) if r.stops):
            options.append(Separated(longer, problem, again))
    if options and min(s.layout.completion_time_s for s in options) <= reference * (1 + REPLAN_SLACK):
        return min(options, key=lambda s: s.layout.completion_time_s)
    layers = lay.n_layers
    while True:
        current = _at_altitude(problem, params.altitude_m + (layers - 1) * params.d_min_vertical_m)
        # Planned for the top layer, judged at the base altitude: no sensor delivers less lower down, and the
        # data check judges each drone at its own altitude.
        raw = solve(current)
        raw = replace(raw, params=raw.params.with_(altitude_m=params.altitude_m))
        lay = lay_out(raw)
        if lay.n_layers <= layers:
            options.append(Separated(raw, current, lay))
            break
        layers = lay.n_layers
    return min(options, key=lambda s: s.layout.completion_time_s)
