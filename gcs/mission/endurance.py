"""Choices the battery drives: ``--uavs auto``, ``--speed auto``, and the refusal that says what is missing.

* ``auto_uavs``: the fewest drones (1 .. ``max_uavs``) with which the planner finishes with one sortie each.
  The search starts from the energy estimate ceil(E_total / usable) of a first plan and walks down while the
  count still fits and up while it does not, so the answer k comes with a plan for k - 1 that does not fit
  (the reason printed) or k = 1.
* ``auto_speed``: per template, the cruise speed (up to the template's maximum) that minimises the completion
  time, sorties and swaps included, among a grid around Zeng's maximum-endurance and maximum-range speeds;
  a speed at which the mission does not fit within ``--max-sorties`` is out.
* ``refusal``: a shortfall becomes one line: the drone, the energy it lacks, and how many drones would do it.

Every candidate is a whole plan through the same pipeline (gcs.mission.planning), so what is chosen is what is
written.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from gcs.errors import GcsEnergyError

__all__ = ["try_plan", "auto_uavs", "auto_speed", "refusal", "speed_candidates", "plan_auto"]


def try_plan(sensors_path, options):
    """(PlannedMission, None) or (None, EnergyShortfall): one whole plan, nothing written."""
    from gcs.mission.planning import build_scenario, make_plan, resolve_settings
    from gcs.mission.sorties import EnergyShortfall

    settings = resolve_settings(options)
    scenario = build_scenario(sensors_path, options, settings)
    try:
        return make_plan(scenario, settings, replace(options, force=False)), None
    except EnergyShortfall as exc:
        return None, exc


def _estimate(planned) -> int:
    ep = planned.energy_plan
    if ep is None:
        return 1
    return max(1, math.ceil(sum(d.energy_wh for d in ep.drones) / ep.energy.usable_wh))


def auto_uavs(sensors_path, options, max_uavs: int = 10, note=None, progress=None):
    """(k, PlannedMission) with the fewest drones that finish with one sortie each (see the module docstring).
    Raises GcsEnergyError naming the energy missing when even ``max_uavs`` drones cannot. ``progress(done,
    total)`` hears after each fleet size's whole plan, out of at most ``max_uavs`` (the walk usually stops
    sooner; the last call, done = total, is made when it has)."""
    one = replace(options, max_sorties=1, sys_ids=None)
    results: dict[int, tuple] = {}

    def at(k):
        if k not in results:
            results[k] = try_plan(sensors_path, replace(one, uavs=k))
            if progress is not None:
                progress(min(len(results), max_uavs - 1), max_uavs)
        return results[k]

    try:
        return _walk(at, options, sensors_path, max_uavs, note)
    finally:
        if progress is not None:
            progress(max_uavs, max_uavs)


def _walk(at, options, sensors_path, max_uavs, note):
    """auto_uavs' search over fleet sizes, ``at(k)`` the (plan, shortfall) of k drones on one battery each."""
    k0 = max(1, min(max_uavs, int(options.uavs) if isinstance(options.uavs, int) else 1))
    first, short = at(k0)
    if first is not None:
        k = min(k0, _estimate(first))
    else:
        unlimited, _ = try_plan(sensors_path, replace(options, uavs=k0, max_sorties=None, sys_ids=None))
        k = min(max_uavs, max(k0 + 1, _estimate(unlimited) if unlimited is not None else k0 + 1))
    while True:  # walk to the boundary: k fits, k - 1 does not (or k = 1)
        planned, _ = at(k)
        if planned is not None:
            if k == 1 or at(k - 1)[0] is not None:
                if k == 1:
                    break
                k -= 1
                continue
            break
        if k >= max_uavs:
            worst = at(max_uavs)[1]
            raise GcsEnergyError(f"--uavs auto: even {max_uavs} drones (--max-uavs) do not finish with one sortie "
                                 f"each: {worst}")
        k += 1
    planned = at(k)[0]
    if note is not None:
        why = "one drone is enough" if k == 1 else f"with {k - 1} drone{'s' if k > 2 else ''}, {at(k - 1)[1]}"
        note(f"--uavs auto: {k} drone{'s' if k > 1 else ''}, each on one battery ({why})")
    return k, planned


def speed_candidates(template, energy) -> list[float]:
    """Grid for ``--speed auto``: 8 speeds from half the maximum-endurance speed to the template's maximum, plus
    Zeng's maximum-endurance and maximum-range speeds where the template allows them."""
    from planner.model.energy import max_endurance_speed_mps, max_range_speed_mps

    vmax = float(template.max_speed_mps)
    v_me, v_mr = max_endurance_speed_mps(energy), max_range_speed_mps(energy)
    grid = set(np.round(np.linspace(min(0.5 * v_me, vmax), vmax, 8), 2).tolist())
    grid |= {round(v, 2) for v in (v_me, v_mr) if v <= vmax}
    return sorted(v for v in grid if v > 0)


def auto_speed(sensors_path, options, note=None, progress=None):
    """(speed, PlannedMission) with the least completion time within the battery (see the module docstring).
    ``progress(done, total)`` hears after each candidate speed's whole plan (the CLI's progress bar)."""
    from gcs.mission.templates import load_template

    template = load_template(options.template)
    if template.energy is None:
        raise GcsEnergyError(f"--speed auto needs an energy block in the {template.name} template")
    from gcs.mission.energy_block import energy_with_overrides

    energy = energy_with_overrides(template.energy, options.battery_wh, options.reserve)
    best, last_short, tried = None, None, []
    speeds = speed_candidates(template, energy)
    for i, v in enumerate(speeds, 1):
        planned, short = try_plan(sensors_path, replace(options, speed_mps=v))
        if progress is not None:
            progress(i, len(speeds))
        if planned is None:
            last_short = short
            tried.append(f"{v:g}: no fit")
            continue
        tried.append(f"{v:g}: {planned.energy_plan.completion_time_s:.0f} s")
        if best is None or planned.energy_plan.completion_time_s < best[1].energy_plan.completion_time_s - 1e-9:
            best = (v, planned)
    if best is None:
        raise GcsEnergyError(f"--speed auto: no speed up to {template.max_speed_mps:g} m/s fits: {last_short}")
    if note is not None:
        note(f"--speed auto: {best[0]:g} m/s, the fastest completion within the battery (m/s: T {', '.join(tried)})")
    return best


def refusal(sensors_path, options, shortfall, max_uavs: int = 10) -> GcsEnergyError:
    """The one-line refusal for ``shortfall``: what is missing, and how many drones would do it."""
    if shortfall.reach_m is not None:
        return GcsEnergyError(f"{shortfall}; more drones do not help: fly faster (--speed, --speed auto) or carry a "
                              "bigger battery (--battery-wh)")
    k = int(options.uavs)
    for more in range(k + 1, max(max_uavs, k) + 1):
        planned, short = try_plan(sensors_path, replace(options, uavs=more, sys_ids=None))
        if planned is not None:
            return GcsEnergyError(f"{shortfall}; {more} drones would do it (--uavs {more})")
        if short.reach_m is not None:
            break
    limit = max(max_uavs, k)
    if options.max_sorties is None:  # sorties are already unlimited: more of them is no advice
        return GcsEnergyError(f"{shortfall}; not even {limit} drones would (--max-uavs): carry a bigger battery "
                              "(--battery-wh) or fly faster (--speed, --speed auto)")
    return GcsEnergyError(f"{shortfall}; not even {limit} drones would (--max-uavs), allow more sorties "
                          "(--max-sorties)")


def _cruise_too_slow(sensors_path, options):
    """(speed, why) when no ``--speed`` is given and the template's cruise leaves a sensor out of one battery's
    reach (gcs.mission.cruise), else None."""
    from gcs.mission.cruise import battery_speed, cruise_fallback_why, fallback_note
    from gcs.mission.planning import build_scenario, resolve_settings

    if options.speed_mps is not None:
        return None
    settings = resolve_settings(options)
    if settings.energy is None:
        return None
    v = battery_speed(settings.template, settings.energy)
    why = cruise_fallback_why(lambda: build_scenario(sensors_path, options, settings), settings, v)
    return None if why is None else (v, fallback_note(settings.template, v, why))


def plan_auto(sensors_path, options, note=None, progress=None):
    """(PlannedMission, options as chosen) for ``uavs="auto"`` and/or ``speed_mps="auto"``. With both, every
    candidate speed gets its own fewest-drones search; the fewest drones win, then the shortest time.
    ``progress(done, total)`` counts the candidate speeds of ``speed_mps="auto"``, or with ``uavs="auto"`` alone
    the fleet sizes tried."""
    auto_k, auto_v = options.uavs == "auto", options.speed_mps == "auto"
    base = replace(options, uavs=1 if auto_k else options.uavs, speed_mps=None if auto_v else options.speed_mps)
    if auto_k and not auto_v:
        why = _cruise_too_slow(sensors_path, base)
        if why is not None:  # the template's cruise leaves a sensor out of reach (gcs.mission.cruise)
            base = replace(base, speed_mps=why[0])
        k, planned = auto_uavs(sensors_path, base, options.max_uavs, note, progress)
        if why is not None:
            from gcs.mission.cruise import speed_choice

            if note is not None:
                note(why[1])
            planned.document["speed_choice"] = speed_choice(planned.settings.template, why[0], "battery", why[1])
        return planned, replace(base, uavs=k)
    if auto_v and not auto_k:
        v, planned = auto_speed(sensors_path, base, note, progress)
        return planned, replace(base, speed_mps=v)
    from gcs.mission.templates import load_template
    from gcs.mission.energy_block import energy_with_overrides

    template = load_template(options.template)
    energy = energy_with_overrides(template.energy, options.battery_wh, options.reserve)
    best, err = None, None
    speeds = speed_candidates(template, energy)
    for i, v in enumerate(speeds, 1):
        try:
            k, planned = auto_uavs(sensors_path, replace(base, speed_mps=v), options.max_uavs)
        except GcsEnergyError as exc:
            err = exc
            continue
        finally:
            if progress is not None:
                progress(i, len(speeds))
        key = (k, planned.energy_plan.completion_time_s)
        if best is None or key < best[0]:
            best = (key, v, planned)
    if best is None:
        raise err
    (k, t), v, planned = best
    if note is not None:
        note(f"--uavs auto --speed auto: {k} drone{'s' if k > 1 else ''} at {v:g} m/s, the fewest drones on one "
             f"battery each, then the shortest time ({t:.0f} s)")
    return planned, replace(base, uavs=k, speed_mps=v)
