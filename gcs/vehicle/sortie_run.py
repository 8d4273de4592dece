"""One drone's battery sorties during ``gcs fly``: after sortie j lands, the swap, sortie j + 1 uploaded and
verified, armed, and started at plan.json's ``start_s`` on the common clock (gcs.vehicle.sortie_clock).

What ``gcs fly`` does between two sorties of a drone, on that drone's own clock:

1. sortie j has landed (and is not lost, failed or sent home by its battery or fence: then the drone's later
   sorties are not flown);
2. its next start is ``max(start_s, landed + battery_swap_s)`` (``next_start``); later than plan.json's
   ``start_s`` by more than ``--max-late`` the sortie is not flown (the drone stays on the ground, the report
   names it and the flight is not ok), since the separation the planner checked holds only at the planned times;
   a start late by less is re-checked against the other drones' flights as they now fly (``recheck``,
   gcs.mission.sortie_recheck) and, if it loses separation, held on the pad to the first start within
   ``--max-late`` that keeps it, or not flown;
3. sortie j + 1's mission (and fence) is uploaded and verified as ``gcs upload`` does, during the swap, once the
   folder is checked to be the one the flight started with (plan.json's SHA-256 then, every file it lists now:
   a folder planned again meanwhile would send another plan's sortie; it is not flown);
4. ``ARM_LEAD_S`` before the start (the plan's swap time is "land, swap, arm") the vehicle's reported charge is
   checked against what the sortie needs (gcs.vehicle.battery_check; short: the pack was not swapped, the sortie
   is not flown and the drone's later ones neither), then it is checked to hold exactly that mission and armed;
   at the start the mission is started.

A lost link, Ctrl-C, SIGTERM or ``--timeout`` ends the whole flight as for one sortie (gcs.vehicle.fly): the
drones in the air are sent home, those waiting on the ground are disarmed and fly no later sortie.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass

from gcs.vehicle.battery_check import charge_refusal
from gcs.vehicle.drone_watch import DroneWatch
from gcs.vehicle.fly_commands import begin_mission, disarm, plan_items, start_drone
from gcs.vehicle.fly_report import DroneResult
from gcs.vehicle.sortie_clock import SortieStart, next_start
from gcs.vehicle.targets import whole_flight_s

__all__ = ["ARM_LEAD_S", "DEFAULT_MAX_LATE_S", "SortieResult", "SortieRun"]

_log = logging.getLogger(__name__)

#: Vehicle seconds before a later sortie's start at which the drone is armed (the plan's swap includes arming).
ARM_LEAD_S = 5.0

#: Vehicle seconds by which a later sortie's start may follow the start judged at the landing and still be that
#: start: the commands' own latency (about 0.1 s of wall time, README "Flight-true missions").
START_SLACK_S = 1.0

#: Default --max-late (s): a sortie that would start later than planned by more is not flown. Our choice: 1 % of
#: a typical 15-minute sortie, the agreement of gcs sitl with plan.json (README, "Flight-true missions").
DEFAULT_MAX_LATE_S = 10.0


@dataclass(frozen=True)
class SortieResult:
    """One sortie as flown: times on the common clock (s from the common start) beside plan.json's."""

    sortie: int
    file: str
    planned_start_s: float | None
    start_s: float | None  # None: not flown
    planned_end_s: float | None
    end_s: float | None  # landed
    flight: DroneResult | None  # the sortie's own result (its mission time, energy, ...), None when not flown
    error: str | None = None
    held_s: float = 0.0  # seconds it was held on its pad beyond its late start so that it keeps separation
    hold: str | None = None  # why (the conflict its late start would have had)

    @property
    def late_s(self) -> float | None:
        if self.start_s is None or self.planned_start_s is None:
            return None
        return self.start_s - self.planned_start_s


class SortieRun:
    """Drone ``chain[0].uav_id``'s sorties (``chain``: its MissionTargets in order), sortie 1 watched by
    ``first``; the flight loop calls ``poll`` and reads ``watch`` (the current sortie's telemetry)."""

    def __init__(self, system, link, chain, first: DroneWatch, *, swap_s: float, max_late_s: float,
                 upload_timeout_s: float, halt: threading.Event, battery=None, recheck=None, folder_check=None):
        self.system, self.link, self.chain = system, link, list(chain)
        self.watch = first
        self.swap_s, self.max_late_s, self.upload_timeout_s = swap_s, max_late_s, upload_timeout_s
        self.halt = halt
        self.battery = battery  # gcs.vehicle.battery_check.BatteryNeed: the pack plan.json's sorties assume
        #: recheck(uav_id, sortie, earliest_s, latest_s) -> gcs.mission.sortie_recheck.LateCheck, or None: a late
        #: sortie's separation against the other drones as they now fly (None: not re-checked)
        self.recheck = recheck
        #: each sortie's start on the common clock as known now: planned, then as decided; None: not flown
        self.starts_s: list = [t.start_s for t in self.chain]
        self.holds: dict = {}  # sortie -> (held_s, why)
        #: folder_check() -> why the plan folder changed since the flight started, or None (gcs.vehicle.targets)
        self.folder_check = folder_check
        self.done: list[SortieResult] = []
        self.next = 1  # index into chain of the next sortie to fly
        self.stopped: str | None = None  # why the drone's remaining sorties are not flown
        self.begun_vehicle_s: float | None = None  # the vehicle clock when the current sortie was started
        self._thread: threading.Thread | None = None
        self._origin_s: float | None = None

    # --- the flight loop's side -------------------------------------------------------------------
    def poll(self) -> None:
        """Start the wait for the next sortie once the current one has landed cleanly."""
        if self._busy() or self.next >= len(self.chain) or self.stopped or self.halt.is_set():
            return
        w = self.watch
        if not w.landed and not w.finished():  # landed: not waiting for its battery's last report (see _fly_next)
            return
        if w.lost or w.error or w.energy.failsafe or not w.landed:
            self._stop(f"sortie {w.target.sortie} did not end on its pad")
            return
        self._thread = threading.Thread(target=self._fly_next, daemon=True)
        self._thread.start()

    def status(self):
        """The current sortie's live status; ``swap`` while the drone waits on its pad for its next sortie."""
        from dataclasses import replace

        s = self.watch.status()
        if self._busy() and not self.watch.commanded and s.phase in ("arming", "landed"):
            return replace(s, phase="swap")
        return s

    def finished(self) -> bool:
        if self._busy():
            return False
        return self.watch.finished() and (self.next >= len(self.chain) or self.stopped is not None
                                          or self.halt.is_set() or bool(self.watch.lost))

    def join(self, timeout_s: float = 30.0) -> None:
        if self._thread is not None:
            self._thread.join(timeout_s)

    def _busy(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # --- between two sorties --------------------------------------------------------------------
    def origin_s(self) -> float | None:
        """The common start (t = 0) on this vehicle's clock: its first sortie's start."""
        if self._origin_s is None and self.next == 1:
            self._origin_s = _started_s(self.watch, self.begun_vehicle_s)
        return self._origin_s

    def _fly_next(self) -> None:
        from gcs.vehicle.upload import UploadError, upload_target

        old, target = self.watch, self.chain[self.next]
        sid = self.system.get_system_id()
        who = f"vehicle {sid} (drone {target.uav_id}) sortie {target.sortie}"
        origin = self.origin_s()
        landed_v = old.markers.get("landed", old.vclock.now())
        if origin is None or landed_v is None or target.start_s is None:
            self._stop(f"{who}: no common clock (no start or landing time from the vehicle, or no start_s in "
                       "plan.json); not flown")
            return
        when = next_start(target.start_s, landed_v - origin, self.swap_s, self.max_late_s)
        if not when.fly:
            self._stop(f"{who} would start {when.late_s:.1f} s late (t = {when.at_s:.1f} s, planned "
                       f"{target.start_s:.1f} s; --max-late {self.max_late_s:g} s): not flown, the plan's separation "
                       "holds only at its times")
            return
        if when.late_s > 0:  # _separated lets it stand when there is no re-check
            when = self._separated(when, target, who)
            if when is None:
                return
        changed = self.folder_check() if self.folder_check is not None else None
        if changed is not None:
            self._stop(f"{who}: {changed}: not flown")
            return
        self.starts_s[self.next] = when.at_s
        try:
            upload_target(self.system, self.link, target, timeout_s=self.upload_timeout_s)
        except UploadError as exc:
            self._stop(f"{who}: {exc}")
            return
        new = DroneWatch(self.system, target, plan_items(self.system, target), vclock=old.vclock, fresh_pack=True)
        arm_at = origin + when.at_s - ARM_LEAD_S
        while not old.finished() and not self.halt.is_set() and (new.vclock.now() or 0.0) < arm_at:
            self.halt.wait(0.02)  # the old pack's report after touchdown, if it comes before the arming
        self._switch(old, new)  # from now on the flight loop watches the next sortie (it is on the ground)
        if not new.vclock.wait_until(arm_at, self.halt):
            return
        short = charge_refusal(new, self.battery, who, self.halt)
        if self.halt.is_set():
            return
        if short is not None:
            new.error = short  # the flight loop sees this sortie end on the ground
            self._stop(short, self.next - 1)
            return
        start_drone(self.system, new, self.link.sdk_timeout, self.link.retry_timeout_s, arm_only=True)
        if new.error:
            self._stop(new.error, self.next - 1)
            return
        if not new.vclock.wait_until(origin + when.at_s, self.halt):
            return  # armed on the ground: the flight loop disarms it
        if not self._still_on_time(new, origin, when, target, who):
            return
        self.begun_vehicle_s = new.vclock.now()
        begin_mission(self.system, new)

    def _still_on_time(self, new, origin: float, when: SortieStart, target, who: str) -> bool:
        """The start judged again as it is given. Upload, the charge check and arming take wall time, a lot of
        vehicle time under a simulator's speed-up, so the start can come later than judged at the landing:
        later than planned by more than --max-late, or later than judged and no longer clear of the other
        drones, the sortie is not flown and the drone is disarmed on its pad; a start that needs holding is
        held."""
        at = (new.vclock.now() or 0.0) - origin
        if at <= when.at_s + START_SLACK_S:
            return True
        late = at - target.start_s
        if late > self.max_late_s:
            why = (f"{who} would start {late:.1f} s late (t = {at:.1f} s, planned {target.start_s:.1f} s; "
                   f"--max-late {self.max_late_s:g} s) after its upload and arming: not flown, the plan's "
                   "separation holds only at its times")
        else:
            again = self._separated(SortieStart(at, late, True), target, who, self.next - 1)
            if again is not None:
                self.starts_s[self.next - 1] = again.at_s
                return again.at_s <= at or new.vclock.wait_until(origin + again.at_s, self.halt)
            why = self.stopped
        disarm([self.system])
        new.error = why  # the flight loop sees this sortie end on the ground
        self._stop(why, self.next - 1)
        return False

    def _separated(self, when: SortieStart, target, who: str, first: int | None = None) -> SortieStart | None:
        """A late start re-checked against the other drones' flights (gcs.mission.sortie_recheck): as it is, held
        on the pad to the first clear start within --max-late, or None (refused from sortie index ``first``, the
        reason kept). Without a re-check (no plan.json timelines) the start stands as it is."""
        if self.recheck is None:
            return when
        check = self.recheck(target.uav_id, target.sortie, when.at_s, target.start_s + self.max_late_s)
        if check.start_s is None:
            self._stop(f"{who} would start {when.late_s:.1f} s late and lose separation: {check.conflict}; no start "
                       f"within --max-late {self.max_late_s:g} s keeps it: not flown", first)
            return None
        if check.held_s > 0:
            self.holds[target.sortie] = (check.held_s, check.conflict)
            _log.info("%s held %.1f s on its pad: %s", who, check.held_s, check.conflict)
        return SortieStart(check.start_s, check.start_s - target.start_s, True)

    def _switch(self, old: DroneWatch, new: DroneWatch) -> None:
        self.done.append(self._flown(old))
        self.begun_vehicle_s = None  # set when the new sortie is started
        self.watch = new
        self.next += 1
        old.close()  # before the new sortie's arming and start: its battery and markers would overwrite the old

    def _stop(self, why: str, first: int | None = None) -> None:
        """The drone's sorties from index ``first`` (default: the next) are not flown, for ``why``."""
        _log.info("%s", why)  # the report and gcs fly's error line say it
        self.stopped = why
        first = self.next if first is None else first
        self.starts_s[first:] = [None] * (len(self.starts_s) - first)

    # --- results ----------------------------------------------------------------------------------
    def _flown(self, w: DroneWatch) -> SortieResult:
        held, hold = self.holds.get(w.target.sortie, (0.0, None))
        if w.target.sortie > 1 and not w.commanded:  # uploaded, but the flight ended before its start
            return SortieResult(w.target.sortie, w.target.plan_path.name, w.target.start_s, None, w.target.end_s,
                                None, None, self.stopped or "not flown (the flight ended before it)", held, hold)
        r = w.result()
        origin = self.origin_s()
        started = _started_s(w, self.begun_vehicle_s)
        start = None if origin is None or started is None else started - origin
        end = None if start is None or r.landed_s is None else start + r.landed_s
        return SortieResult(w.target.sortie, w.target.plan_path.name, w.target.start_s, start, w.target.end_s, end,
                            r, r.error, held, hold)

    def results(self) -> tuple[SortieResult, ...]:
        """Every sortie of the drone: those flown, the current one, then those not flown (with the reason)."""
        out = [*self.done, self._flown(self.watch)]
        for t in self.chain[self.next:]:
            out.append(SortieResult(t.sortie, t.plan_path.name, t.start_s, None, t.end_s, None, None,
                                    self.stopped or "not flown (the flight ended before it)"))
        return tuple(out)


    def combined(self) -> DroneResult:
        """The drone's result over all its sorties, on the common clock: ``predicted_s`` / ``measured_s`` its
        completion time as plan.json defines it (the last sortie back over the pad, from the common start),
        ``landed_s`` its last touchdown, energy summed over the sorties; ``sorties`` each one. One sortie: that
        sortie's own result, unchanged."""
        rs = self.results()
        if len(rs) == 1:
            return rs[0].flight
        last, t_last = rs[-1], self.chain[-1]
        flown = [r.flight for r in rs if r.flight is not None]
        predicted = whole_flight_s(self.chain)
        measured = (None if last.flight is None or last.start_s is None or last.flight.measured_s is None
                    else last.start_s + last.flight.measured_s)
        wh = [t.predicted_wh for t in self.chain]
        used = [f.energy_wh for f in flown]
        return DroneResult(
            uav_id=t_last.uav_id, sys_id=t_last.sys_id, predicted_s=predicted, measured_s=measured,
            distance_m=sum(f.distance_m for f in flown),
            returned=last.flight is not None and last.flight.returned,
            landed=all(f.landed for f in flown),
            error=next((r.error for r in rs if r.error), None),
            landed_s=last.end_s,
            fence_breach=next((f.fence_breach for f in flown if f.fence_breach), None),
            predicted_wh=None if None in wh else sum(wh),
            energy_wh=None if not used or None in used or len(used) < len(rs) else sum(used),
            failsafe=next((f.failsafe for f in flown if f.failsafe), None),
            sorties=rs)


def _started_s(w: DroneWatch, begun_vehicle_s: float | None) -> float | None:
    """The sortie's mission start on the vehicle clock: the vehicle's own marker (gcs sitl), else the clock when
    the start was commanded."""
    return w.markers.get("start", begun_vehicle_s)
