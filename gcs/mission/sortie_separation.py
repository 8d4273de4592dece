"""Separation across battery sorties, every drone on the common clock, take-off to landing of every sortie.

A drone that flies several sorties (gcs.mission.sorties) lands on its pad between them; its pack is swapped
(``battery_swap_s``) and its next sortie is started. Every sortie flies from the drone's own pad at its own
altitude layer, so the layout's means (planner.model.deconflict: pads d_min apart, layers d_min_vertical apart)
still hold, but a later sortie's climb, or a descent after an early return, passes through the other layers
at moments the layout never saw, and a sortie's track differs from the route the layout timed as one flight.

So here each drone's whole flight, all its sorties with the swaps on the ground between them, is one
trajectory on the common clock (:func:`timeline`), and the exact check of planner.model.separation runs on
those: every moment of every sortie, climbs and descents included, the ground excluded. Conflicts are cured by
waits written into the sorties' missions, greedily in the order the sorties start (a drone that flies one
sortie keeps the flight plan's mission untouched; the others adapt around it):

* a sortie that meets another drone before it is back over its pad waits on its pad before take-off
  (NAV_DELAY: free of energy) for the fewest seconds that clear that part of its flight;
* a descent still in conflict waits over the pad at the sortie's altitude (a last LOITER_TIME there,
  planner.model.deconflict.landing_delay), if the battery still allows it.

A wait moves the drone's later sorties by as much (each is started ``battery_swap_s`` after the previous one
lands). Whatever still conflicts afterwards is a failed check (gcs plan exits 3).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from planner.model.deconflict import hold_at_end, landing_delay, tail
from planner.model.separation import pair_approach, separation
from planner.model.trajectory import Phase, Trajectory

__all__ = ["timeline", "timeline_at", "timelines", "separate_sorties", "sortie_separation", "sortie_checks",
           "failures_on_the_ground"]

#: Longest take-off wait tried (s) before the conflict is left to the check.
MAX_WAIT_S = 4 * 3600.0


def timeline(sorties) -> Trajectory | None:
    """One drone's sorties as one trajectory on the common clock, on the ground (Phase.GROUND) between them."""
    return timeline_at([(s.flight.trajectory, s.start_s) for s in sorties])


def timeline_at(flights) -> Trajectory | None:
    """:func:`timeline` of (trajectory from its own t = 0, start on the common clock) pairs in flying order."""
    parts = []
    for trajectory, start_s in flights:
        traj = trajectory.delayed(start_s)
        if parts:
            prev = parts[-1]
            gap = traj.start_s - prev.end_s
            if gap > 1e-9:
                at = prev.position([prev.end_s])[0]
                parts.append(Trajectory(np.array([prev.end_s]), np.array([gap]), at[None, :], np.zeros((1, 3)),
                                        np.zeros((1, 3)), np.array([int(Phase.GROUND)])))
        parts.append(traj)
    if not parts:
        return None
    return Trajectory(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("t0", "dur", "p0", "v0", "a",
                                                                                  "phase")))


def timelines(energy_plan) -> list:
    return [timeline(d.sorties) for d in energy_plan.drones]


def _clear(part: Trajectory, others, d_min: float, d_v: float) -> bool:
    limit = d_min * (1 - 1e-6)
    return all(pair_approach(part, o, d_min, d_v).min_horizontal_m >= limit for o in others)


def _takeoff_wait(traj: Trajectory, back_s: float, others, d_min: float, d_v: float, step_s: float) -> float | None:
    """Fewest seconds (on a grid growing from ``step_s``) of ground wait that clear ``traj`` up to ``back_s``
    (its return over the pad); None when even ``MAX_WAIT_S`` does not."""
    up = hold_at_end(traj, back_s, 0.0)
    if not len(up):
        return 0.0
    w, grid = 0.0, step_s
    while w <= MAX_WAIT_S:
        if _clear(up.delayed(w), others, d_min, d_v):
            return w
        w += grid
        grid = min(math.ceil(grid * 1.25), 30.0)  # whole seconds, growing: a long wait needs no 1 s precision
    return None


def separate_sorties(energy_plan, rebuild, d_min_m: float, d_min_vertical_m: float, step_s: float = 1.0):
    """The energy plan with the waits of the module docstring. ``rebuild(sortie, extra_delay_s, wait_s)``
    returns the sortie flown with ``extra_delay_s`` more on the ground before take-off and a hover of
    ``wait_s`` over the pad before landing (its items, timing and energy), or None when that does not fit the
    battery."""
    drones = [list(d.sorties) for d in energy_plan.drones]
    swap = energy_plan.energy.battery_swap_s
    todo = {(i, j) for i, ss in enumerate(drones) if len(ss) > 1 for j in range(len(ss))}
    while todo:
        i, j = min(todo, key=lambda ij: (drones[ij[0]][ij[1]].start_s, ij))
        todo.discard((i, j))
        s = drones[i][j]
        others = [t for t in (timeline(ss) for x, ss in enumerate(drones) if x != i) if t is not None]
        traj = s.flight.trajectory.delayed(s.start_s)
        w = _takeoff_wait(traj, s.back_s, others, d_min_m, d_min_vertical_m, step_s)
        w = 0.0 if w is None else w
        descent = tail(traj, s.back_s).delayed(w)
        wait = 0.0
        if len(descent) and not _clear(descent, others, d_min_m, d_min_vertical_m):
            wait = float(landing_delay(descent, others, d_min_m, d_min_vertical_m, step_s))
        if w > 0 or wait > 0:
            moved = rebuild(s, w, wait)
            if moved is None and wait > 0:  # the battery cannot hover that long: keep the free ground wait
                moved = rebuild(s, w, 0.0) if w > 0 else None
            if moved is not None:
                drones[i][j] = s = moved
        for k in range(j + 1, len(drones[i])):  # the next sortie is started a swap after this one lands
            prev = drones[i][k - 1]
            drones[i][k] = replace(drones[i][k], start_s=prev.end_s + swap)
    return replace(energy_plan, drones=tuple(replace(d, sorties=tuple(ss))
                                             for d, ss in zip(energy_plan.drones, drones)))


def sortie_separation(energy_plan, d_min_m: float, d_min_vertical_m: float):
    """planner.model.separation.Separation of every drone's whole flight (all sorties, on the common clock)."""
    return separation(timelines(energy_plan), d_min_m, d_min_vertical_m)


def failures_on_the_ground(checks) -> tuple:
    """The check report's failures that sorties do not change: every other check's, and the separation check's
    pads (``kind`` "pads"); its conflicts in the air are judged again over every sortie."""
    return tuple(f for f in checks.failures if f.check != "separation" or f.kind == "pads")


def sortie_checks(energy_plan, plan, settings, frame, checks):
    """(energy plan with waits, Separation of all sorties, the check report with its separation verdict on the
    drones' flights as sorties instead of the routes flown as one) for gcs plan (gcs.mission.planning)."""
    from gcs.mission.checks import CheckReport, Failure
    from gcs.mission.sorties import with_waits

    params, template, e = settings.params, settings.template, settings.energy
    step = template.hover_step_s if template.hover_step_s > 0 else 1.0

    def rebuild(sortie, extra_s, wait_s):
        return with_waits(sortie, plan, template, frame, e, params.speed_mps, extra_s, wait_s)

    energy_plan = separate_sorties(energy_plan, rebuild, params.d_min_m, params.d_min_vertical_m, step)
    sep = sortie_separation(energy_plan, params.d_min_m, params.d_min_vertical_m)
    kept = failures_on_the_ground(checks)
    found = tuple(Failure("separation", f"drones {c.a} and {c.b} are {c.min_horizontal_m:.1f} m apart horizontally "
                                        f"and {c.vertical_m:.1f} m vertically at t = {c.time_s:.1f} s, counting "
                                        f"every battery sortie (d_min {params.d_min_m:g} m, d_min_vertical "
                                        f"{params.d_min_vertical_m:g} m)", kind="conflict") for c in sep.conflicts)
    return energy_plan, sep, CheckReport(kept + found)
