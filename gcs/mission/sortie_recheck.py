"""Separation of a late battery sortie, re-checked before ``gcs fly`` starts it (gcs.vehicle.sortie_run).

``gcs plan`` checked every sortie of every drone at plan.json's ``sorties[].start_s`` (gcs.mission.sortie_separation).
A sortie started later (its drone landed late, or the swap took longer) meets the other drones at moments no
check saw. Before starting it ``gcs fly`` asks here whether, at the start it now has, its whole flight (take-off
wait, climb, route, descent) keeps d_min horizontally or d_min_vertical vertically from every other drone's
flight, with the same exact check (planner.model.separation.pair_approach, the ground excluded); if not, which
later start on a 1 s grid, up to the latest the caller allows, clears it (the drone holds on its pad until then).

The flights are rebuilt from the folder's files as an independent reader would (and as
tests/gcs/mission/test_sortie_separation.py re-checks a folder): each sortie's ``.plan`` decoded from the drone's
pad (gcs.mission.flight_plan.decode_mission) and timed with the template's kinematics
(planner.model.kinematics.timed_flight): the trajectories the plan's own check ran on, to within the items'
1e-7 degree rounding (about 1 cm), judged with the plan's own limit. Every other drone's
sortie is placed at the start the caller knows: its actual start once started, else its planned ``start_s``
(``gcs fly`` never starts one earlier); one that will not fly is left out (a drone on the ground is no conflict).
Not modelled: a sortie that runs longer in the air than its plan (its landing late) until the next start looks.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

__all__ = ["FolderFlights", "LateCheck", "folder_flights", "clear_start"]


@dataclass(frozen=True)
class FolderFlights:
    """Every drone's sorties as flown from its pad, each trajectory from its own start (t = 0)."""

    flights: dict  # uav_id -> tuple[planner.model.trajectory.Trajectory, ...], sortie 1 first
    planned: dict  # uav_id -> tuple of plan.json's sorties[].start_s
    d_min_m: float
    d_min_vertical_m: float


@dataclass(frozen=True)
class LateCheck:
    start_s: float | None  # the earliest start tried that keeps separation; None: none up to the latest allowed
    conflict: str | None  # at the first start tried, the closest breach (one line), or None when clear there
    held_s: float = 0.0  # start_s minus the first start tried


def folder_flights(plan_dir) -> FolderFlights:
    """The flights of a ``gcs plan`` folder with sorties; ValueError naming what is missing (the caller then
    cannot re-check)."""
    import numpy as np

    from gcs.field.geodesy import LocalFrame
    from gcs.mission.flight_plan import decode_mission
    from gcs.mission.plan_file import read_plan
    from gcs.mission.templates import load_template
    from planner.model.kinematics import timed_flight

    path = Path(plan_dir) / "plan.json"
    try:
        doc = json.loads(path.read_text())
        frame = LocalFrame(float(doc["home"]["lat"]), float(doc["home"]["lon"]))
        template = load_template(doc["template"])
        d_min, d_v = float(doc["separation"]["d_min_m"]), float(doc["separation"]["d_min_vertical_m"])
        flights, planned = {}, {}
        for u in doc["uavs"]:
            if not u.get("sorties"):
                continue
            pad = frame.to_local(np.array([float(u["pad"]["lat"])]), np.array([float(u["pad"]["lon"])]))[0]
            out = []
            for s in u["sorties"]:
                spec, speed = decode_mission(read_plan(Path(plan_dir) / s["file"], template), frame, pad)
                out.append(timed_flight(template.limits(speed), spec).trajectory)
            flights[int(u["id"])] = tuple(out)
            planned[int(u["id"])] = tuple(float(s["start_s"]) for s in u["sorties"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: cannot rebuild the sorties' flights ({exc})") from None
    return FolderFlights(flights, planned, d_min, d_v)


def _breach(part, others: dict, d_min: float, d_v: float):
    """(other uav, PairApproach) of the closest breach of d_min by ``part``, or None."""
    from planner.model.separation import pair_approach

    worst, limit = None, d_min * (1 - 1e-6)  # the plan's own limit (gcs.mission.sortie_separation)
    for uav, other in others.items():
        p = pair_approach(part, other, d_min, d_v)
        if p.min_horizontal_m < limit and (worst is None or p.min_horizontal_m < worst[1].min_horizontal_m):
            worst = (uav, p)
    return worst


def clear_start(ff: FolderFlights, uav_id: int, sortie: int, earliest_s: float, latest_s: float, starts: dict,
                step_s: float = 1.0) -> LateCheck:
    """The first start in [``earliest_s``, ``latest_s``] (``earliest_s``, then every ``step_s``) at which drone
    ``uav_id``'s sortie ``sortie`` keeps separation from the other drones, whose sorties start at ``starts``
    (uav_id -> a start on the common clock per sortie, None for one that will not fly; a drone not in it, flown
    by another ground station, at its planned starts)."""
    from gcs.mission.sortie_separation import timeline_at

    others = {}
    for uav, flights in ff.flights.items():
        if uav == uav_id:
            continue
        known = list(starts.get(uav, ff.planned[uav]))
        pairs = [(f, at) for f, at in zip(flights, known) if at is not None]
        line = timeline_at(pairs)
        if line is not None:
            others[uav] = line
    mine = ff.flights[uav_id][sortie - 1]
    first, conflict, at = None, None, earliest_s
    while at <= latest_s + 1e-9:
        hit = _breach(mine.delayed(at), others, ff.d_min_m, ff.d_min_vertical_m)
        if first is None:
            first = hit
            if hit is not None:
                uav, p = hit
                conflict = (f"at a start of t = {at:.1f} s it comes within {p.min_horizontal_m:.1f} m horizontally "
                            f"and {p.vertical_m:.1f} m vertically of drone {uav} at t = {p.time_s:.1f} s (d_min "
                            f"{ff.d_min_m:g} m, d_min_vertical {ff.d_min_vertical_m:g} m)")
        if hit is None:
            return LateCheck(at, conflict, at - earliest_s)
        at += step_s
    return LateCheck(None, conflict, 0.0)
