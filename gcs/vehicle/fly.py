"""Fly uploaded missions: arm, start, watch every drone until it has landed, time it on its own clock.

Commands go through MAVSDK (``gcs.vehicle.fly_commands``: each confirmed by its COMMAND_ACK and repeated
over a lossy link): ``Action.arm`` for every drone first, then ``MissionRaw.start_mission`` for all of them
together (the plan's common start; on ArduPilot MAVSDK switches to AUTO, on PX4 to mission mode), and
``Action.return_to_launch`` for the drones in the air when the user stops the flight (SIGINT, SIGTERM,
``stop``) or the timeout passes. Drones still on the ground are not sent anywhere.

Telemetry is read with MAVSDK's ``mavlink_direct`` plugin (``gcs.vehicle.drone_watch``), because the
measurement needs the vehicle's clock (``time_boot_ms``) together with position and velocity in one message:

- GLOBAL_POSITION_INT: position, relative altitude, velocity and the vehicle's ``time_boot_ms`` (simulated
  time in ``gcs sitl``);
- MISSION_CURRENT: the current item; HEARTBEAT: armed; EXTENDED_SYS_STATE (if sent): landed state;
- STATUSTEXT ``mission start|home|landed t=<s> s``: ``gcs sitl``'s own markers of those instants on its
  simulated clock (see ``sitl/__init__.py``). When a vehicle sends them they are the measurement; otherwise
  (real autopilots) the time comes from the position samples (``gcs.vehicle.clock.MissionClock``).

Measured completion time is what plan.json calls completion time: from the mission's start to the arrival
back over home at mission altitude; ``landed_s`` to touchdown. The flight ends when every drone has landed.

A drone that sends nothing for ``link_timeout_s`` (wall clock) is lost: the flight ends at once with one line
naming it and its last known state, the other drones in the air are sent home, and the report is not ok.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable

from gcs.vehicle.battery_check import charge_refusal
from gcs.vehicle.clock import HOME_TOLERANCE_M, MissionClock
from gcs.vehicle.drone_watch import DroneWatch
from gcs.vehicle.fly_commands import begin_mission, disarm, plan_items, return_home, start_drone
from gcs.vehicle.fly_report import DroneResult, DroneStatus, FlyError, FlyReport
from gcs.vehicle.link import DEFAULT_CONNECTION, MAVSDK_DEFAULT_TIMEOUT_S, connect
from gcs.vehicle.sortie_run import DEFAULT_MAX_LATE_S, SortieRun
from gcs.vehicle.targets import (battery_swap_s, folder_changed, folder_seal, mission_targets, plan_battery,
                                 sortie_chains)
from gcs.vehicle.upload import DEFAULT_TIMEOUT_S

__all__ = [
    "DEFAULT_FLY_TIMEOUT_S",
    "DEFAULT_LINK_TIMEOUT_S",
    "HOME_TOLERANCE_M",
    "FlyError",
    "DroneStatus",
    "DroneResult",
    "FlyReport",
    "MissionClock",
    "fly_missions",
]

_log = logging.getLogger(__name__)

#: Wall-clock limit (s) for the whole flight by default.
DEFAULT_FLY_TIMEOUT_S = 3600.0

#: No message from a drone for this long (wall s) is a lost link. Telemetry comes at 5 Hz and heartbeats at
#: 1 Hz, so at 20 % loss a silence of 5 s happens with probability about 0.2^25: never by chance.
DEFAULT_LINK_TIMEOUT_S = 5.0


def _parallel(target, args_list, join_s: float = 60.0) -> None:
    threads = [threading.Thread(target=target, args=args, daemon=True) for args in args_list]
    for t in threads:
        t.start()
    for t in threads:
        t.join(join_s)


def _late_recheck(plan_dir, chains):
    """recheck(runs, uav_id, sortie, earliest_s, latest_s) for a late sortie's separation against the others as
    they now fly (gcs.mission.sortie_recheck), or None when no drone flies a later sortie or the folder's flights
    cannot be rebuilt (then a late sortie within --max-late flies unchecked, as the log says)."""
    if all(len(c) == 1 for c in chains):
        return None
    from gcs.mission.sortie_recheck import clear_start, folder_flights

    try:
        flights = folder_flights(plan_dir)
    except ValueError as exc:
        _log.warning("%s; a late sortie's separation is not re-checked", exc)
        return None

    def recheck(runs, uav_id, sortie, earliest_s, latest_s):
        starts = {r.chain[0].uav_id: list(r.starts_s) for r in runs}
        return clear_start(flights, uav_id, sortie, earliest_s, latest_s, starts)

    return recheck


def fly_missions(
    plan_dir,
    *,
    connection: str = DEFAULT_CONNECTION,
    sys_ids=None,
    timeout_s: float = DEFAULT_FLY_TIMEOUT_S,
    discovery_timeout_s: float = 10.0,
    link_timeout_s: float = DEFAULT_LINK_TIMEOUT_S,
    status: Callable[[DroneStatus], None] | None = None,
    stop: threading.Event | None = None,
    poll_s: float = 0.1,
    retry_timeout_s: float = MAVSDK_DEFAULT_TIMEOUT_S,
    link=None,
    sortie: int | None = 1,
    max_late_s: float = DEFAULT_MAX_LATE_S,
    upload_timeout_s: float = DEFAULT_TIMEOUT_S,
) -> FlyReport:
    """Arm every drone of a ``gcs plan`` folder, start the missions together and watch until all landed.

    ``status`` is called with each drone's ``DroneStatus`` every ``poll_s``. The flight ends when every drone
    has landed, when ``timeout_s`` (wall clock) passes, when a drone is silent for ``link_timeout_s``, or
    when ``stop`` is set or the caller is interrupted (KeyboardInterrupt): then every drone in the air is
    commanded to RTL and the report says ``interrupted`` / ``timed_out`` / ``lost``. Missions must already be
    on the vehicles (``gcs upload``).

    ``sortie=None`` flies every drone's battery sorties in turn (gcs.vehicle.sortie_run): sortie 1 as above, each
    later one uploaded (verified, within ``upload_timeout_s``) after the previous one landed and started at
    plan.json's ``start_s`` on the common clock, unless that is more than ``max_late_s`` late, and armed only
    when its vehicle reports the charge the sortie needs (gcs.vehicle.battery_check: the pack was swapped).
    """
    seal = folder_seal(plan_dir)  # the folder as read now: a later sortie is flown only from this one
    chains = sortie_chains(plan_dir, sortie)
    if sys_ids is not None:
        chains = [c for c in chains if c[0].sys_id in set(sys_ids)]
    targets = [c[0] for c in chains]
    swap_s, battery = battery_swap_s(plan_dir), plan_battery(plan_dir)
    recheck = _late_recheck(plan_dir, chains)
    halt = threading.Event()  # no later sortie starts once set
    own_link = link is None
    link = link or connect(connection, retry_timeout_s=retry_timeout_s)
    watches: list[DroneWatch] = []
    runs: list[SortieRun] = []
    t0 = time.monotonic()
    interrupted = timed_out = False
    lost: list[str] = []
    try:
        systems = link.wait_for([t.sys_id for t in targets], discovery_timeout_s)
        for chain in chains:
            system = systems[chain[0].sys_id]
            watches.append(DroneWatch(system, chain[0], plan_items(system, chain[0])))
            runs.append(SortieRun(system, link, chain, watches[-1], swap_s=swap_s, max_late_s=max_late_s,
                                  upload_timeout_s=upload_timeout_s, halt=halt, battery=battery,
                                  recheck=recheck and (lambda *a, _runs=runs: recheck(_runs, *a)),
                                  folder_check=lambda: folder_changed(plan_dir, seal)))
        try:
            for w in watches:  # --sortie J >= 2: that battery too must have been swapped in
                if w.target.sortie > 1:
                    w.error = charge_refusal(w, battery, f"vehicle {w.sys_id} (drone {w.target.uav_id}) sortie "
                                                         f"{w.target.sortie}", halt)
            # Inside the try: Ctrl-C while the drones are being armed must send those in the air home too.
            _parallel(lambda w: start_drone(systems[w.sys_id], w, link.sdk_timeout, link.retry_timeout_s,
                                            arm_only=True), [(w,) for w in watches if not w.error])
            # The common start: every armed drone's mission together (one that failed its checks stays on the
            # ground; fewer drones in the air cannot bring two of the others closer).
            if stop is None or not stop.is_set():
                for r in runs:
                    r.begun_vehicle_s = r.watch.vclock.now()  # the common start on its clock, without markers
                _parallel(lambda w: begin_mission(systems[w.sys_id], w), [(w,) for w in watches if not w.error])
            for w in watches:
                w.last_heard_s = max(w.last_heard_s, time.monotonic())  # silence counts from now on
            while True:
                for r in runs:
                    r.poll()
                watches = [r.watch for r in runs]
                if status is not None:
                    for r in runs:
                        status(r.status())
                if all(r.finished() for r in runs):
                    break
                now = time.monotonic()
                silent = [r.watch for r in runs
                          if not r.finished() and now - r.watch.last_heard_s > link_timeout_s]
                if silent:
                    for w in silent:
                        w.lost = (f"vehicle {w.sys_id} (drone {w.target.uav_id}): no telemetry for "
                                  f"{now - w.last_heard_s:.1f} s (--link-timeout {link_timeout_s:g} s); last known: "
                                  f"{w.describe()}")
                        lost.append(w.lost)
                    break
                if stop is not None and stop.is_set():
                    interrupted = True
                    break
                if now - t0 > timeout_s:
                    timed_out = True
                    break
                time.sleep(poll_s)
        except KeyboardInterrupt:
            interrupted = True
        halt.set()
        for r in runs:
            r.join()
        watches = [r.watch for r in runs]
        if interrupted or timed_out or lost:
            # home for those in the air; those still on the ground are disarmed where they stand
            return_home([systems[w.sys_id] for w in watches if not w.finished() and w.airborne_now])
            disarm([systems[w.sys_id] for w in watches
                    if not w.airborne_now and not w.lost and (w.armed or (w.commanded and not w.error))])
        if status is not None:
            for w in watches:
                status(w.status())
        return FlyReport(drones=tuple(r.combined() for r in runs), interrupted=interrupted,
                         timed_out=timed_out, wall_s=time.monotonic() - t0, lost=tuple(lost))
    finally:
        for w in watches:
            w.close()
        if own_link:
            link.close()
