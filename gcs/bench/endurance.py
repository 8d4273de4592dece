"""``gcs bench endurance``: completion time, energy and sorties within the battery (gcs.mission.sorties).

The paper's Figure 6 setting (100 sensors uniform in 5 km x 5 km, depot at the centre, seeded as
``gcs bench paper`` draws them) planned by one planner, then split into battery-capped sorties for a template's
airframe and battery. Three sweeps: against the number of drones k (at the template's cruise speed), against
the cruise speed (k fixed), and against the data per sensor (1-100 Mbit). Every figure is a measurement on
the planned sorties; "fits" counts the runs whose every sortie is within the usable battery (a property of the
stage: it never writes one that is not, so anything else is a refusal, counted as such).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EnduranceRun", "run_one", "run_task", "summary", "SWEEPS"]

#: (sweep name, default values)
SWEEPS = {
    "k": (1, 2, 3, 4, 6, 8, 10),
    "speed": (5.0, 8.0, 10.0, 12.0, 15.0, 18.0, 20.0),
    "data": (1.0, 5.0, 20.0, 50.0, 100.0),
}


@dataclass(frozen=True)
class EnduranceRun:
    sweep: str
    x: float
    seed: int
    k: int
    speed_mps: float
    data_mbit: float
    ok: bool  # planned within the battery (else refused: missing_wh says by how much)
    completion_time_s: float  # with sorties and swaps (nan if refused)
    paper_time_s: float  # the planner's own T (Eq. (18): instant acceleration, no climb, endless battery)
    energy_wh: float  # all drones, all sorties
    sorties: int
    swaps: int
    max_sortie_wh: float
    usable_wh: float
    missing_wh: float


def _problem(seed: int, k: int, speed: float, data_mbit: float, altitude_m: float):
    from planner.model.params import Params
    from planner.model.problem import Problem

    from gcs.bench.paper import FIGURES

    sweep = FIGURES[6]
    n, _, side, radius = sweep.setting(float(k))
    rng = np.random.default_rng((6, 1000, seed))  # one field per seed, the same across k, speed and data
    xy = rng.uniform(0.0, side, size=(n, 2))
    return Problem(xy, data_mbit * 1e6, (side / 2, side / 2), k,
                   Params(radius_m=radius, speed_mps=speed, altitude_m=altitude_m))


def run_task(task) -> "EnduranceRun":
    """``(sweep, x, seed, template, k, data_mbit, algorithm)`` -> ``run_one``: the sweep runner's row function
    (``gcs.bench.sweep.run_sweep``)."""
    sweep, x, seed, template, k, data_mbit, algorithm = task
    return run_one(sweep, x, seed, template, k=k, data_mbit=data_mbit, algorithm=algorithm)


def run_one(sweep: str, x: float, seed: int, template, *, k: int = 3, speed: float | None = None,
            data_mbit: float = 10.0, algorithm: str = "GCS") -> EnduranceRun:
    """One planned instance of sweep ``sweep`` at value ``x``, split into sorties for ``template``."""
    from planner.algorithms import solve

    from gcs.mission.flight_plan import build_flight_plan
    from gcs.mission.sorties import EnergyShortfall, plan_sorties

    speed = float(template.cruise_speed_mps if speed is None else speed)
    if sweep == "k":
        k = int(x)
    elif sweep == "speed":
        speed = float(x)
    elif sweep == "data":
        data_mbit = float(x)
    alt = float(template.default_altitude_m)
    problem = _problem(seed, k, speed, data_mbit, alt)
    planned = solve(problem, algorithm, seed=seed)
    plan = build_flight_plan(planned, template, speed_mps=speed).plan  # hovers as the template's items keep them
    e = template.energy
    try:
        ep = plan_sorties(planned, template, e, alt, speed)  # the sorties round the planner's hovers themselves
    except EnergyShortfall as exc:
        return EnduranceRun(sweep, x, seed, k, speed, data_mbit, False, math.nan, plan.completion_time_s,
                            math.nan, 0, 0, math.nan, e.usable_wh, exc.missing_wh)
    sorties = [s for d in ep.drones for s in d.sorties]
    return EnduranceRun(sweep, x, seed, k, speed, data_mbit, True, ep.completion_time_s, plan.completion_time_s,
                        sum(s.energy_wh for s in sorties), len(sorties),
                        sum(max(0, len(d.sorties) - 1) for d in ep.drones),
                        max((s.energy_wh for s in sorties), default=0.0), e.usable_wh, 0.0)


def summary(runs) -> list[dict]:
    """Means over seeds per (sweep, x); T and energy over the runs that fit."""
    rows = []
    keys = sorted({(r.sweep, r.x) for r in runs}, key=lambda t: (list(SWEEPS).index(t[0]) if t[0] in SWEEPS else 9,
                                                                 t[1]))
    for sweep, x in keys:
        group = [r for r in runs if r.sweep == sweep and r.x == x]
        fit = [r for r in group if r.ok]
        mean = (lambda f: float(np.mean([f(r) for r in fit])) if fit else math.nan)
        rows.append({
            "sweep": sweep, "x": x, "runs": len(group), "fits": len(fit),
            "k": group[0].k, "speed_mps": group[0].speed_mps, "data_mbit": group[0].data_mbit,
            "T_s": mean(lambda r: r.completion_time_s), "T_paper_s": float(np.mean([r.paper_time_s for r in group])),
            "energy_wh": mean(lambda r: r.energy_wh), "sorties": mean(lambda r: r.sorties),
            "swaps": mean(lambda r: r.swaps), "max_sortie_wh": mean(lambda r: r.max_sortie_wh),
            "usable_wh": group[0].usable_wh,
            "missing_wh": float(max((r.missing_wh for r in group), default=0.0)),
        })
    return rows
