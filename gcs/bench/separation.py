"""``gcs bench separation``: what separation by construction costs, per scenario, template and fleet size.

For each case the scenario is planned twice with the same planner and seed:

* **shared home**: the plan flown as the paper's model would have it (every drone from the one home pad, one
  altitude, all taking off at once), timed with the template's kinematics; its separation is measured with
  the same exact check (planner.model.separation) - it is what the issue found unsafe;
* **separated**: what ``gcs plan`` writes (pads, layers, staggered take-offs, landing waits, a re-plan at the
  top layer when there is more than one).

The cost is T(separated) / T(shared home) - 1. Both T are the flight-true completion times (take-off wait,
climb and accelerations counted, the final descent not). The separated plan passing every check is a
property of the construction (the run stops otherwise); the cost is a measurement.
"""

from __future__ import annotations

import time
from pathlib import Path

__all__ = ["separation_row", "COLUMNS"]

COLUMNS = ("scenario", "template", "uavs", "T_shared_s", "shared_min_h_m", "shared_conflicts", "T_separated_s",
           "cost_pct", "layers", "planning_alt_m", "max_start_delay_s", "max_landing_delay_s", "checks_ok",
           "min_h_m", "min_v_m", "plan_s", "shared_error")


def separation_row(sensors_path, uavs: int, template: str, seed: int = 0, algorithm: str | None = None) -> dict:
    """One case (see the module docstring)."""
    from planner.algorithms import solve
    from planner.model.separation import separation

    from gcs.mission.cruise import plan_at_fitting_cruise
    from gcs.mission.flight_plan import build_flight_plan, trajectories
    from gcs.mission.planning import PlanOptions, build_scenario, resolve_settings

    options = PlanOptions(uavs=int(uavs), template=template, seed=int(seed), algorithm=algorithm)
    settings = resolve_settings(options)
    scenario = build_scenario(sensors_path, options, settings)
    start = time.perf_counter()
    # as gcs plan plans it: where the template's cruise cannot carry a drone to its farthest stop, at the speed
    # that carries it farthest (gcs.mission.cruise); make_plan alone raised EnergyShortfall there (px4, seed 3)
    planned = plan_at_fitting_cruise(sensors_path, scenario, settings, options)
    plan_s = time.perf_counter() - start
    settings, scenario = planned.settings, planned.scenario  # the shared-home plan flies at the same speed
    params = settings.params

    raw = solve(scenario.problem, settings.algorithm, seed=int(seed))
    try:
        shared = build_flight_plan(raw, settings.template, frame=scenario.frame, sys_ids=settings.sys_ids,
                                   altitude_m=params.altitude_m, speed_mps=params.speed_mps)
    except ValueError as exc:  # the shared-home flight cannot be built: say so in the row, keep the rest
        shared, error = None, str(exc)
    else:
        error = None
        sep0 = separation(trajectories(shared), params.d_min_m, params.d_min_vertical_m)

    doc = planned.document
    lay = doc["separation"]["layout"]
    t1 = planned.completion_time_s
    t0 = None if shared is None else shared.completion_time_s
    return {
        "scenario": Path(sensors_path).name, "template": template, "uavs": int(uavs),
        "T_shared_s": None if t0 is None else round(t0, 1),
        "shared_min_h_m": None if shared is None else _r(sep0.min_horizontal_m),
        "shared_conflicts": None if shared is None else len(sep0.conflicts), "T_separated_s": round(t1, 1),
        "cost_pct": round(100 * (t1 / t0 - 1), 2) if t0 else None, "shared_error": error,
        "layers": lay["layers"], "planning_alt_m": lay["planning_altitude_m"],
        "max_start_delay_s": max(lay["start_delay_s"], default=0.0),
        "max_landing_delay_s": max(lay["landing_delay_s"], default=0.0),
        "checks_ok": planned.checks.ok, "min_h_m": doc["separation"]["min_horizontal_m"],
        "min_v_m": doc["separation"]["min_vertical_m"], "plan_s": round(plan_s, 2),
    }


def _r(value):
    import math

    return round(float(value), 1) if math.isfinite(value) else None
