"""Checks that stop the run: the flight plan re-checked on its own, independently of the planner.

Each check is a function ``check(ctx) -> list[Failure]`` reading only the problem (what the user asked for)
and the flight plan (what the vehicles are sent: decoded item positions, hover times and speeds, and the
firmware-resolved trajectory). None of them trusts the planner's own numbers for time, speed or place:

``data``         every sensor's C_j is met under the channel model at each drone's own altitude: hover shares at
                 the decoded item positions, fly-collection on the decoded legs for no longer than the
                 trajectory spends on each piece, the rate at the piece's far end (Eqs. (28), (31), (33));
``one-drone``    no sensor transmits to two drones at once (Section 3, Eq. (16)): the windows in which two
                 drones hear the same sensor must not overlap in time;
``visits``       with --visit-all, every sensor is a stop exactly once and hovered for its service time;
``flight``       speed is the problem's and no piece of the trajectory is faster; each drone starts and lands on
                 its own pad and flies at one altitude, never below the problem's;
``plan``         the plan itself passes planner.model.plan.check_plan against the problem (its speed, depot,
                 route lengths and times, TDMA shares), so a plan that claims another speed is caught too;
``airspace``     with --no-fly/--fence, every leg each drone is sent (pad -> decoded items -> pad) stays inside
                 the fence and out of every zone grown by --zone-buffer (planner.model.airspace, shapely).
``separation``   every pair of airborne drones d_min apart horizontally or d_min_vertical vertically, take-off
                 to landing (exact, planner.model.separation), and pads d_min apart.

A failure names the check, the drone, sensor or pair, and the shortfall. :data:`CHECKS` is the list
``gcs plan`` runs; later checks (separation, energy, airspace) add their functions to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.model.channel import Channel

__all__ = ["Failure", "CheckContext", "CheckReport", "CHECKS", "run_checks", "served_windows"]

#: MISSION_ITEM_INT positions are integers of 1e-7 degree (about 1.1 cm): a decoded point may sit this far
#: (m) from the planned one, so distances are compared with this slack.
POSITION_TOL_M = 0.05
_REL = 1e-6
#: Data is met within this relative shortfall: moving a stop by the 1e-7 degree quantisation changes its rates
#: by about 1e-5 relative (PX4 keeps hovers exact, so nothing rounds that back up).
DATA_REL_TOL = 1e-4


@dataclass(frozen=True)
class Failure:
    check: str
    message: str
    #: what failed within the check, for code that treats failures apart (e.g. the separation check's "pads":
    #: two pads closer than d_min, and "conflict": two drones in the air too close); None where one kind is all
    kind: str | None = None

    def __str__(self) -> str:
        return f"{self.check}: {self.message}"


@dataclass(frozen=True, eq=False)
class CheckContext:
    """What a check may read: the problem, the flight plan, and the sensors' own ids (for messages)."""

    problem: object  # planner.model.problem.Problem
    flight_plan: object  # gcs.mission.flight_plan.FlightPlan
    sensor_ids: tuple = ()
    _channels: dict = field(default_factory=dict)
    airspace: object = None  # planner.model.airspace.Airspace, None without --no-fly/--fence

    def name(self, j: int) -> str:
        return repr(self.sensor_ids[j]) if j < len(self.sensor_ids) else str(j)

    def channel(self, altitude_m: float) -> Channel:
        """The problem's channel model at a drone's altitude (one per altitude)."""
        key = float(altitude_m)
        if key not in self._channels:
            params = self.problem.params
            same = abs(params.altitude_m - key) < 1e-3
            self._channels[key] = self.problem.channel() if same else Channel(params.with_(altitude_m=key))
        return self._channels[key]


@dataclass(frozen=True)
class CheckReport:
    failures: tuple[Failure, ...]

    @property
    def ok(self) -> bool:
        return not self.failures

    def as_json(self) -> dict:
        return {"ok": self.ok, "failures": [str(f) for f in self.failures]}


def _knots(drone) -> np.ndarray:
    """(m + 2, 3): top of the climb over the pad, the decoded points, back over the pad."""
    top = np.array([drone.pad_xy[0], drone.pad_xy[1], drone.altitude_m])
    return np.vstack([top] + [p.xyz for p in drone.spec.points] + [top])


def _leg_clock(drone, leg: int):
    """(u -> t): when the drone, flying leg ``leg`` of its trajectory, is ``u`` metres along it (exact: the
    trajectory's pieces on a straight leg move along it at constant acceleration)."""
    knots = _knots(drone)
    a, b = knots[leg], knots[leg + 1]
    length = float(np.linalg.norm(b - a))
    e = (b - a) / max(length, 1e-12)
    timed, traj = drone.timed, drone.trajectory
    t0 = timed.airborne_s if leg == 0 else float(timed.departure_s[leg - 1])
    t1 = timed.completion_time_s if leg == len(knots) - 2 else float(timed.arrival_s[leg])
    on = np.flatnonzero((traj.t0 >= t0 - 1e-9) & (traj.t0 + traj.dur <= t1 + 1e-9) & (traj.dur > 0))
    s0 = (traj.p0[on] - a) @ e
    v0 = traj.v0[on] @ e
    acc = traj.a[on] @ e

    def clock(q: float) -> float:
        if len(on) == 0:
            return t0
        k = int(np.clip(np.searchsorted(s0, q, side="right") - 1, 0, len(on) - 1))
        rest = max(0.0, q - s0[k])
        if abs(acc[k]) < 1e-12:
            tau = rest / v0[k] if v0[k] > 0 else 0.0
        else:  # s0 + v0 tau + acc tau^2 / 2 = q, the root in the piece
            disc = max(0.0, v0[k] * v0[k] + 2 * acc[k] * rest)
            tau = (math.sqrt(disc) - v0[k]) / acc[k]
        return float(traj.t0[on[k]] + min(max(tau, 0.0), traj.dur[on[k]]))

    return clock, a, b, length


def _pieces(ctx: CheckContext, drone):
    """Per fly-collection entry of the drone: (sensor, seconds, far-end distance m, t_start, t_end, on_leg)."""
    out = []
    clocks = {}
    for c in drone.route.collections:
        if c.seconds <= 0:
            continue
        if c.leg not in clocks:
            clocks[c.leg] = _leg_clock(drone, c.leg)
        clock, a, b, length = clocks[c.leg]
        e = (b - a)[:2] / max(np.linalg.norm((b - a)[:2]), 1e-12)
        ends = []
        on_leg = True
        for q in (np.asarray(c.start, float), np.asarray(c.end, float)):
            u = float((q - a[:2]) @ e)
            off = float(np.linalg.norm(a[:2] + e * u - q))
            on_leg &= off <= POSITION_TOL_M + _REL * length and -POSITION_TOL_M <= u <= length + POSITION_TOL_M
            ends.append(min(max(u, 0.0), length))
        lo, hi = min(ends), max(ends)
        s = ctx.problem.sensors_xy[c.sensor]
        far = max(float(np.linalg.norm(a[:2] + e * u - s)) for u in (lo, hi))
        out.append((c.sensor, c.seconds, far, clock(lo), clock(hi), on_leg, c.leg))
    return out


def served_windows(ctx: CheckContext) -> dict:
    """sensor -> [(drone, t_start, t_end)]: when each drone may hear each sensor (hover windows with a share,
    fly-collection pieces), on the trajectory's clock."""
    windows: dict[int, list] = {}
    for d in ctx.flight_plan.flying():
        for i, stop in enumerate(d.route.stops):
            for j, share in zip(stop.sensors, stop.sensor_s):
                if share > 0:
                    windows.setdefault(j, []).append((d.drone, float(d.timed.arrival_s[i]),
                                                      float(d.timed.departure_s[i])))
        for j, _, _, t0, t1, _, _ in _pieces(ctx, d):
            windows.setdefault(j, []).append((d.drone, t0, t1))
    return windows


def check_data(ctx: CheckContext) -> list[Failure]:
    problem = ctx.problem
    if problem.visit_all:
        return []  # service is the visit itself: see check_visits
    got = np.zeros(problem.n)
    by = [set() for _ in range(problem.n)]
    failures = []
    for d in ctx.flight_plan.flying():
        ch = ctx.channel(d.altitude_m)
        r = ch.params.radius + POSITION_TOL_M
        for stop, point in zip(d.route.stops, d.spec.points):
            if sum(stop.sensor_s) > point.hover_s * (1 + _REL) + 1e-9:
                failures.append(Failure("data", f"drone {d.drone}: stop ({point.x:.1f}, {point.y:.1f}) shares "
                                                f"{sum(stop.sensor_s):.3f} s among its sensors, hovers {point.hover_s:.3f} s"))
            for j, share in zip(stop.sensors, stop.sensor_s):
                dist = math.hypot(*(problem.sensors_xy[j] - (point.x, point.y)))
                if share > 0 and dist <= r:
                    got[j] += float(ch.rate(min(dist, ch.params.radius))) * share
                    by[j].add(d.drone)
        pieces = _pieces(ctx, d)
        claimed: dict = {}
        for j, seconds, far, t0, t1, on_leg, leg in pieces:
            if not on_leg:
                failures.append(Failure("data", f"drone {d.drone}: a fly-collection piece for sensor {ctx.name(j)} "
                                                f"is not on leg {leg} of the mission"))
                continue
            key = (leg, round(t0, 6), round(t1, 6))
            claimed[key] = claimed.get(key, 0.0) + seconds
            if far <= r:
                got[j] += float(ch.rate(min(far, ch.params.radius))) * seconds
                by[j].add(d.drone)
        for (leg, t0, t1), seconds in claimed.items():
            if seconds > (t1 - t0) * (1 + _REL) + 2 * POSITION_TOL_M / d.speed_mps:
                failures.append(Failure("data", f"drone {d.drone}: {seconds:.3f} s of fly-collection on a piece of "
                                                f"leg {leg} it flies in {t1 - t0:.3f} s"))
    short = np.flatnonzero(got < problem.data_bits * (1 - DATA_REL_TOL) - 1e-6)
    for j in short:
        who = ", ".join(f"drone {i}" for i in sorted(by[j])) or "no drone"
        failures.append(Failure("data", f"sensor {ctx.name(j)} delivers {got[j] / 1e6:.3f} of "
                                        f"{problem.data_bits[j] / 1e6:.3f} Mbit ({(problem.data_bits[j] - got[j]) / 1e6:.3f}"
                                        f" Mbit short; served by {who})"))
    return failures


def check_one_drone(ctx: CheckContext) -> list[Failure]:
    """Eq. (16): at any moment a sensor transmits to at most one drone."""
    failures = []
    for j, wins in sorted(served_windows(ctx).items()):
        wins = sorted(wins, key=lambda w: w[1])
        for x in range(len(wins)):
            for y in range(x + 1, len(wins)):
                (a, a0, a1), (b, b0, b1) = wins[x], wins[y]
                if b0 >= a1 - 1e-6:
                    break
                if a != b and min(a1, b1) - max(a0, b0) > 1e-6:
                    failures.append(Failure("one-drone", f"sensor {ctx.name(j)} is served by drones {min(a, b)} and "
                                                         f"{max(a, b)} at once ({max(a0, b0):.1f}-{min(a1, b1):.1f} s)"))
                    break
            else:
                continue
            break
    return failures


def check_visits(ctx: CheckContext) -> list[Failure]:
    """--visit-all: every sensor a stop exactly once, hovered for its service time."""
    problem = ctx.problem
    if not problem.visit_all:
        return []
    need = problem.stop_service_s()
    visits = [[] for _ in range(problem.n)]
    xy = problem.sensors_xy
    for d in ctx.flight_plan.flying():
        for point in d.spec.points:
            dist = np.hypot(xy[:, 0] - point.x, xy[:, 1] - point.y)
            for j in np.flatnonzero(dist <= POSITION_TOL_M):
                visits[j].append((d.drone, point.hover_s))
    failures = []
    for j in range(problem.n):
        if not visits[j]:
            failures.append(Failure("visits", f"sensor {ctx.name(j)} is not visited"))
        elif len(visits[j]) > 1:
            who = ", ".join(f"drone {i}" for i, _ in visits[j])
            failures.append(Failure("visits", f"sensor {ctx.name(j)} is visited {len(visits[j])} times ({who})"))
        elif visits[j][0][1] < need[j] * (1 - _REL) - 1e-9:
            drone, hover = visits[j][0]
            failures.append(Failure("visits", f"drone {drone} hovers {hover:.3f} s over sensor {ctx.name(j)}, which "
                                              f"needs {need[j]:.3f} s ({need[j] - hover:.3f} s short)"))
    return failures


def check_flight(ctx: CheckContext) -> list[Failure]:
    """Speed as the problem says; each drone starts and lands on its own pad; it flies at one altitude, never
    below the problem's (its layer, planner.model.layout), in the items and along the whole trajectory."""
    params = ctx.problem.params
    v = params.speed_mps
    failures = []
    for d in ctx.flight_plan.flying():
        if abs(d.speed_mps - v) > _REL * v:
            failures.append(Failure("flight", f"drone {d.drone} is sent {d.speed_mps:g} m/s, the problem flies "
                                              f"{v:g} m/s"))
        traj = d.trajectory
        ends = np.vstack([traj.v0, traj.v0 + traj.a * traj.dur[:, None]])
        fastest = float(np.hypot(ends[:, 0], ends[:, 1]).max())
        if fastest > v * (1 + _REL):
            failures.append(Failure("flight", f"drone {d.drone} flies {fastest:g} m/s, above the problem's {v:g} m/s"))
        start, end = traj.position([traj.start_s, traj.end_s])
        pad = d.pad_xy
        for what, p in (("starts", start), ("lands", end)):
            off = math.hypot(p[0] - pad[0], p[1] - pad[1])
            if off > POSITION_TOL_M or abs(p[2]) > 1e-6:
                failures.append(Failure("flight", f"drone {d.drone} {what} {off:.1f} m from its pad"))
        if d.altitude_m < params.altitude_m - 1e-3:
            failures.append(Failure("flight", f"drone {d.drone} flies at {d.altitude_m:g} m, below the problem's "
                                              f"{params.altitude_m:g} m"))
        wrong = [p.z for p in d.spec.points if abs(p.z - d.altitude_m) > 1e-3]
        if wrong:
            failures.append(Failure("flight", f"drone {d.drone} changes altitude to {wrong[0]:g} m in flight "
                                              f"(its layer is {d.altitude_m:g} m)"))
    return failures


def check_separation(ctx: CheckContext) -> list[Failure]:
    """Every pair of airborne drones at least d_min apart horizontally or d_min_vertical vertically, at every
    moment from the first take-off to the last landing (planner.model.separation, exact); and every pad at
    least d_min from every other, so drones standing, climbing or descending there are apart."""
    from planner.model.separation import separation

    params = ctx.problem.params
    flying = ctx.flight_plan.flying()
    failures = []
    for x, a in enumerate(flying):
        for b in flying[x + 1:]:
            gap = math.dist(a.pad_xy, b.pad_xy)
            if gap < params.d_min_m - POSITION_TOL_M:
                failures.append(Failure("separation", f"the pads of drones {a.drone} and {b.drone} are {gap:.1f} m "
                                                      f"apart (d_min {params.d_min_m:g} m)", kind="pads"))
    sep = separation([d.trajectory for d in flying], params.d_min_m, params.d_min_vertical_m)
    for c in sep.conflicts:
        a, b = flying[c.a - 1].drone, flying[c.b - 1].drone
        failures.append(Failure("separation", f"drones {a} and {b} are {c.min_horizontal_m:.1f} m apart "
                                              f"horizontally and {c.vertical_m:.1f} m vertically at t = "
                                              f"{c.time_s:.1f} s (d_min {params.d_min_m:g} m, d_min_vertical "
                                              f"{params.d_min_vertical_m:g} m)", kind="conflict"))
    return failures


def check_plan_model(ctx: CheckContext) -> list[Failure]:
    from planner.model.plan import PlanError, check_plan

    try:
        check_plan(ctx.problem, ctx.flight_plan.plan)
    except PlanError as exc:
        return [Failure("plan", str(exc))]
    return []


#: The checks ``gcs plan`` runs, in order. Append a function (ctx -> list[Failure]) to add one.
def check_airspace(ctx: CheckContext) -> list[Failure]:
    airspace = ctx.airspace
    if airspace is None or airspace.empty:
        return []
    failures = []
    for d in ctx.flight_plan.flying():
        pts = np.array([d.pad_xy] + [(p.x, p.y) for p in d.spec.points] + [d.pad_xy], float)
        for m in range(1, len(pts)):
            if not airspace.leg_clear(pts[m - 1], pts[m]):
                (ax, ay), (bx, by) = pts[m - 1], pts[m]
                failures.append(Failure("airspace", f"drone {d.drone}: leg {m} ({ax:.0f}, {ay:.0f}) -> ({bx:.0f}, "
                                                    f"{by:.0f}) m crosses a zone's {airspace.buffer_m:g} m buffer "
                                                    "or leaves the fence"))
    return failures


CHECKS = (check_data, check_one_drone, check_visits, check_flight, check_plan_model, check_separation,
          check_airspace)


def run_checks(problem, flight_plan, sensor_ids=(), checks=CHECKS, airspace=None) -> CheckReport:
    ctx = CheckContext(problem, flight_plan, tuple(sensor_ids), airspace=airspace)
    failures: list[Failure] = []
    for check in checks:
        failures.extend(check(ctx))
    return CheckReport(tuple(failures))
