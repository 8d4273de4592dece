"""Route shrinking around what the allocation LP needs (GCS's refinement of a candidate plan).

After the Section 5 LP on a candidate's routes, stops it left with zero hover are dropped and the others pulled
toward the chord of their neighbours, as long as the path still passes every sensor it served in flight within
``reach_frac`` r (``shrink_routes``); the kept stops are re-routed; where re-routing moved the path away from a
sensor a pass-through point (hover 0) is put back (``repair_coverage``); the LP runs again, while T improves
(``shrink_refine``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.gcs.clustering import route_stops
from planner.gcs.crossings import with_crossings
from planner.gcs.geometry import legs, point_seg, seg_dist
from planner.gcs.options import REACH_FRAC
from planner.gcs.shrink_local import LOCAL_ABOVE, local_repair, local_shrink, path_distance, pull_toward
from planner.model.plan import Plan, Stop, make_plan, make_route
from planner.model.problem import Problem
from planner.paper.allocate import Serve, allocate_routes

__all__ = ["shrink_routes", "repair_coverage", "shrink_refine"]


def shrink_routes(problem: Problem, plan: Plan, reach_frac: float = REACH_FRAC, hover_frac: float = 0.98, passes: int = 2):
    """Shorten the routes without losing what the LP relied on: drop zero-hover stops and pull the others
    toward the chord between their route neighbours, while (a) every sensor the path passed within
    ``reach_frac * r`` (or closer than it does now, if farther) stays that close to the path and (b) every
    sensor a stop hovers for stays within ``hover_frac * r`` of that stop.

    Returns (per route a list of (position, Stop), the per-sensor path-distance limit)."""
    r = problem.radius
    P = problem.sensors_xy
    depot = np.asarray(problem.depot_xy, float)
    routes_pos = [[s.xy.astype(float) for s in route.stops] for route in plan.routes]
    routes_st = [list(route.stops) for route in plan.routes]
    n_legs = sum(len(p) + 1 for p in routes_pos if p)
    if len(P) * n_legs > LOCAL_ABOVE:  # thousands of stops: the same steps through look-ups (shrink_local)
        d0 = path_distance(P, depot, routes_pos)[0]
        limit = np.where(d0 <= r, np.maximum(d0, reach_frac * r), np.inf)
        watch = np.isfinite(limit)
        local_shrink(P[watch], limit[watch] * (1 + 1e-9), depot, routes_pos, routes_st,
                     lambda stop: _hovered(P, stop), r, hover_frac, passes)
        return [list(zip(pos, st)) for pos, st in zip(routes_pos, routes_st)], limit
    A, B = legs(depot, routes_pos)
    d0 = seg_dist(P, A, B).min(axis=1) if len(A) else np.full(len(P), np.inf)
    limit = np.where(d0 <= r, np.maximum(d0, reach_frac * r), np.inf)
    watch = np.isfinite(limit)
    Pw, lim = P[watch], limit[watch] * (1 + 1e-9)
    # per route, (w, legs) distances of the watched sensors to each leg; leg i enters stop i
    mats = []
    for pos in routes_pos:
        pts = [depot] + pos + [depot]
        mats.append(np.stack([point_seg(Pw, pts[i], pts[i + 1]) for i in range(len(pts) - 1)], axis=1)
                    if pos else np.full((len(Pw), 0), np.inf))
    mins = [m.min(axis=1) if m.shape[1] else np.full(len(Pw), np.inf) for m in mats]

    def base(ri: int, i: int) -> np.ndarray:
        """Distance of each watched sensor to the path without legs i and i+1 of route ri."""
        out = np.full(len(Pw), np.inf)
        for rj, mn in enumerate(mins):
            if rj != ri:
                out = np.minimum(out, mn)
        m = mats[ri]
        rest = np.delete(m, [i, i + 1], axis=1)
        return np.minimum(out, rest.min(axis=1)) if rest.shape[1] else out

    def hovered(stop: Stop) -> np.ndarray:
        return _hovered(P, stop)

    # (1) drop zero-hover stops, biggest detour first
    for ri, (pos, st) in enumerate(zip(routes_pos, routes_st)):
        order = []
        for i, s in enumerate(st):
            if s.hover_s <= 1e-6:
                prev = pos[i - 1] if i > 0 else depot
                nxt = pos[i + 1] if i + 1 < len(pos) else depot
                order.append((-(np.hypot(*(pos[i] - prev)) + np.hypot(*(nxt - pos[i])) - np.hypot(*(nxt - prev))), i))
        # ties (pass-through stops on a straight line detour 0) go in route order: keyed by the original
        # position, not by id(), whose memory addresses made the plan differ from run to run
        alive = list(range(len(st)))
        for _, orig in sorted(order):
            i = alive.index(orig)
            prev = pos[i - 1] if i > 0 else depot
            nxt = pos[i + 1] if i + 1 < len(pos) else depot
            chord = point_seg(Pw, prev, nxt)
            if len(Pw) == 0 or np.all(np.minimum(base(ri, i), chord) <= lim):
                pos.pop(i)
                st.pop(i)
                alive.pop(i)
                mats[ri] = np.concatenate([mats[ri][:, :i], chord[:, None], mats[ri][:, i + 2:]], axis=1)
                mins[ri] = mats[ri].min(axis=1) if mats[ri].shape[1] else np.full(len(Pw), np.inf)
    # (2) pull the rest toward their chords
    for _ in range(passes):
        for ri, (pos, st) in enumerate(zip(routes_pos, routes_st)):
            for i, s in enumerate(st):
                prev = pos[i - 1] if i > 0 else depot
                nxt = pos[i + 1] if i + 1 < len(pos) else depot
                seg = nxt - prev
                L2 = float(seg @ seg)
                t = 0.0 if L2 == 0 else float(np.clip((pos[i] - prev) @ seg / L2, 0.0, 1.0))
                start, target = pos[i].copy(), prev + t * seg
                mem = hovered(s)
                others = base(ri, i)
                pos[i] = pull_toward(start, target, prev, nxt, mem, hover_frac * r, Pw, others, lim)
                if len(Pw):
                    mats[ri][:, i] = point_seg(Pw, prev, pos[i])
                    mats[ri][:, i + 1] = point_seg(Pw, pos[i], nxt)
                    mins[ri] = mats[ri].min(axis=1)
    return [list(zip(pos, st)) for pos, st in zip(routes_pos, routes_st)], limit


def _hovered(P: np.ndarray, stop: Stop) -> np.ndarray:
    """The sensors a stop hovers for (positive time)."""
    js = [j for j, t in zip(stop.sensors, stop.sensor_s) if t > 1e-9]
    return P[js] if js else np.zeros((0, 2))


def repair_coverage(problem: Problem, routes_pos: list[list[np.ndarray]], routes_st: list[list[Stop]], limit: np.ndarray,
            max_new: int | None = None) -> None:
    """Re-routing moved the path away from sensors it used to pass by: insert a pass-through stop (no hover)
    at the sensor's ``limit`` distance toward the nearest path point, into that leg, until every watched
    sensor is back within its limit. In place."""
    P = problem.sensors_xy
    depot = np.asarray(problem.depot_xy, float)
    watch = np.flatnonzero(np.isfinite(limit))
    if len(watch) == 0:
        return
    if len(watch) * sum(len(p) + 1 for p in routes_pos if p) > LOCAL_ABOVE:
        return local_repair(P, limit, depot, routes_pos, routes_st, max_new)
    Pw, lim = P[watch], limit[watch] * (1 - 1e-6)
    A, B = legs(depot, routes_pos)
    if len(A) == 0:
        return
    M = seg_dist(Pw, A, B)  # (w, S): updated column-wise as legs split
    for _ in range(max_new if max_new is not None else len(watch)):
        leg = M.argmin(axis=1)
        over = M[np.arange(len(watch)), leg] - lim
        w = int(np.argmax(over))
        if over[w] <= 0:
            return
        j, s = watch[w], int(leg[w])
        a, b = A[s], B[s]
        ab = b - a
        t = float(np.clip((P[j] - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
        q = a + t * ab
        gap = float(np.hypot(*(q - P[j])))
        target = P[j] + (q - P[j]) * (limit[j] * (1 - 1e-3) / gap) if gap > 0 else P[j].copy()
        # leg s -> (route, position): legs are numbered route by route, len(route)+1 legs each
        rest = s
        for pos, st in zip(routes_pos, routes_st):
            if not pos:
                continue
            if rest <= len(pos):
                pos.insert(rest, target)
                st.insert(rest, Stop(float(target[0]), float(target[1]), 0.0))
                break
            rest -= len(pos) + 1
        A = np.concatenate([A[:s], [a, target], A[s + 1:]])
        B = np.concatenate([B[:s], [target, b], B[s + 1:]])
        M = np.concatenate([M[:, :s], point_seg(Pw, a, target)[:, None], point_seg(Pw, target, b)[:, None],
                            M[:, s + 1:]], axis=1)


def shrink_refine(problem: Problem, plan: Plan, rng, iterations: int, rounds: int,
                  reach_frac: float = REACH_FRAC, crossings: bool = True) -> Plan:
    """Shrink the routes (``shrink_routes``); re-route the kept stops on the LP's hover times and repair the
    path coverage the LP relied on (``repair_coverage``); allocate both the shrunk and the re-routed plan and
    keep the best while T improves.

    The kept stops' hover times came from an LP that also relied on fly-collection these routes may no longer
    have, so the routes' own T is not achievable: the LP's answer is compared with the best plan so far, never
    with its input (``allocate_routes``).

    ``crossings=False`` leaves out the circle-crossing waypoints (``planner.gcs.crossings``) even where they
    pay: the lean sector plans of large fields (``planner.gcs.lean``) pass it."""
    best = plan
    cross = with_crossings if crossings else (lambda _problem, _depot, stops: list(stops))
    for _ in range(rounds):
        shrunk, limit = shrink_routes(problem, best, reach_frac)
        kept_routes = [[s for _, s in r] for r in shrunk]
        stops = [s for r in kept_routes for s in r]
        if not stops:
            break
        xy = np.array([p for r in shrunk for p, _ in r])
        hover = np.array([s.hover_s for s in stops])
        seed, t = [], 0
        for r in kept_routes:
            seed.append(list(range(t, t + len(r))))
            t += len(r)
        routes = route_stops(problem, xy, hover, rng, iterations=iterations, initial=seed)
        improved = False
        for order in (seed, routes):
            pos = [[xy[i].copy() for i in r] for r in order]
            st = [[stops[i] for i in r] for r in order]
            repair_coverage(problem, pos, st, limit)
            built = [make_route(problem.depot_xy, cross(problem, problem.depot_xy, [
                replace(s, x=float(p[0]), y=float(p[1])) for p, s in zip(pr, sr)]), problem.params.speed_mps)
                for pr, sr in zip(pos, st)]
            res = allocate_routes(problem, make_plan(problem, "GCS", built), serve=Serve.ANY, cap_hover=False)
            if res.ok and res.plan.completion_time_s < best.completion_time_s * (1 - 1e-6):
                best, improved = res.plan, True
        if not improved:
            break
    return best
