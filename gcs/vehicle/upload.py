"""Upload ``gcs plan`` missions to vehicles through MAVSDK ``mission_raw`` and prove they arrived.

An upload is only reported as done after the mission has been downloaded back and compared item by item
with what was sent (``gcs.vehicle.transfer``: command, frame, autocontinue, params 1-4, x/y as degrees x 1e7
exactly, z), because ArduPilot uploads are not atomic and lossy links can leave a partial or mixed mission
behind (mavlink-facts.md). On ArduPilot seq 0 is home, which the vehicle overwrites with its own position, so
it only has to be present. Over a lossy radio whole transfers are repeated within ``--timeout``
(``gcs.vehicle.transfer`` says why MAVSDK alone does not finish there).

The items are MAVSDK's own import of the ``.plan`` file (``MissionRaw.import_qgroundcontrol_mission``),
so what goes up is exactly what QGroundControl would send; for ArduPilot MAVSDK inserts the plan's
planned home as item 0.
"""

from __future__ import annotations

import contextlib
import json
import logging
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from gcs.vehicle.link import DEFAULT_CONNECTION, MAVSDK_DEFAULT_TIMEOUT_S, VehicleError, VehicleState, connect
from gcs.vehicle.targets import MissionTarget, mission_targets
from gcs.vehicle.transfer import (DEFAULT_LINK_TIMEOUT_S, DEFAULT_RETRY_TIMEOUT_S, ITEM_FIELDS, MISSION, TransferError,
                                  first_difference, send_verified)

__all__ = [
    "DEFAULT_TIMEOUT_S",
    "DEFAULT_RETRY_TIMEOUT_S",
    "DEFAULT_LINK_TIMEOUT_S",
    "ITEM_FIELDS",
    "firmware_mismatch",
    "UploadError",
    "MissionTarget",
    "UploadResult",
    "UploadSummary",
    "mission_targets",
    "first_difference",
    "import_plan_items",
    "upload_mission",
    "upload_all",
    "upload_target",
]

_log = logging.getLogger(__name__)

#: Default overall limit (s) per vehicle for the upload and its verification, whole transfers repeated
#: within it: enough for a 200-item mission over a 57,600 baud radio losing 20 % each way (``gcs bench link``).
DEFAULT_TIMEOUT_S = 600.0

#: Default limit (s) for hearing the vehicles.
DEFAULT_DISCOVERY_TIMEOUT_S = 10.0

#: progress(sys_id, phase, fraction): phase is "upload" (fraction 0..1), "verify" or "done".
ProgressFn = Callable[[int, str, float], None]


class UploadError(VehicleError):
    """An upload failed or could not be verified; ``str()`` is one line naming the vehicle."""

    def __init__(self, sys_id: int | None, message: str):
        self.sys_id = sys_id
        super().__init__(message if sys_id is None else f"vehicle {sys_id}: {message}")


@dataclass(frozen=True)
class UploadResult:
    uav_id: int
    sys_id: int
    plan_path: Path
    items: int
    upload_s: float
    verify_s: float
    uploads: int = 1  # upload attempts it took
    downloads: int = 1  # verifying download attempts
    fence_polygons: int = 0  # geoFence polygons uploaded beside the mission and verified (gcs.vehicle.fence_upload)
    fence_s: float = 0.0  # the fence's verified transfer (within the same --timeout)
    download_wait_s: float = DEFAULT_RETRY_TIMEOUT_S  # the verifying download's MAVSDK timeout (measured round trips)


@dataclass(frozen=True)
class UploadSummary:
    """All vehicles' outcomes. ``ok`` only when every requested vehicle verified."""

    results: tuple[UploadResult, ...]
    failures: tuple[UploadError, ...]
    discovery_s: float
    transfer_s: float
    seen_ids: tuple[int, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return not self.failures and bool(self.results)


def _refuse_if_flying(state, sys_id: int, force: bool) -> None:
    if not state.flying():
        return
    if not force:
        raise UploadError(sys_id, "is armed and flying; refusing to replace its mission (use --force)")
    _log.warning("vehicle %d is armed and flying; replacing its mission anyway (--force)", sys_id)


def import_plan_items(mission, plan_path: Path, sys_id: int):
    """The mission items MAVSDK's own QGroundControl importer makes of ``plan_path`` (what a GCS uploads)."""
    from mavsdk.plugins.mission_raw import MissionRawError

    try:
        data = mission.import_qgroundcontrol_mission(str(plan_path))
    except MissionRawError as exc:
        raise UploadError(sys_id, f"{plan_path}: MAVSDK cannot import it ({exc.result.name})") from None
    if not data.mission_items:
        raise UploadError(sys_id, f"{plan_path}: the plan has no mission items")
    return list(data.mission_items)


#: QGroundControl ``firmwareType`` (MAV_AUTOPILOT) of the autopilots MAVSDK tells apart, and the shipped template
#: that plans for each.
_FIRMWARE = {3: ("ArduPilot", "ardupilot-copter"), 12: ("PX4", "px4-multicopter")}


#: What a firmware does to a generic plan, per MAV_AUTOPILOT.
_GENERIC_WHY = {3: "ArduPilot keeps hover times in whole seconds, truncated: a 0.07 s hover is 0 s",
                12: "PX4 flies at most MPC_XY_VEL_MAX 12 m/s and accelerates at MPC_ACC_HOR 3 m/s^2"}


def firmware_mismatch(plan_path: Path, autopilot) -> str | None:
    """Why ``plan_path`` is not for a vehicle whose MAVSDK ``Autopilot`` is ``autopilot``, or None.

    The plan's kinematics, hover rounding (ArduPilot: whole seconds) and home item are its firmware's, so a
    plan for PX4 flown by ArduPilot (or the reverse) would not fly as predicted. A generic plan (firmwareType
    0, the ``paper`` template: exact hover times, instant acceleration, 50 m/s) would not either, on any
    firmware: ArduPilot truncates its 0.07 s hovers to 0 s and PX4 flies it at most at 12 m/s with its
    acceleration limits, so it is refused too, naming the template to plan with. Before, ArduPilot's
    verification failed on the first fractional hover and PX4 took it silently. An unknown vehicle type is
    not refused here."""
    from mavsdk import Autopilot

    vehicle = {Autopilot.ARDUPILOT: 3, Autopilot.PX4: 12}.get(autopilot)
    try:
        planned = int(json.loads(Path(plan_path).read_text(encoding="utf-8"))["mission"]["firmwareType"])
    except (OSError, ValueError, KeyError, TypeError):
        return None  # MAVSDK's importer names what is wrong with the file
    if vehicle is None or planned == vehicle:
        return None
    if planned == 0:
        vehicle_fw, template = _FIRMWARE[vehicle]
        why = _GENERIC_WHY[vehicle]
        return (f"{Path(plan_path).name} was planned with a generic template (firmwareType 0, e.g. paper: exact "
                f"hovers, instant acceleration) but the vehicle is {vehicle_fw}: it would not fly as planned "
                f"({why}): plan again with --template {template} (or --force)")
    if planned not in _FIRMWARE:
        return None
    (plan_fw, _), (vehicle_fw, template) = _FIRMWARE[planned], _FIRMWARE[vehicle]
    return (f"{Path(plan_path).name} was planned for {plan_fw} (firmwareType {planned}) but the vehicle is "
            f"{vehicle_fw}: plan again with --template {template} (or --force)")


def _fixed_timeout(seconds: float):
    """``sdk_timeout`` for a system without a ``Link`` (its MAVSDK timeout cannot be changed here)."""
    return contextlib.nullcontext()


def upload_mission(
    system,
    plan_path,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    force: bool = False,
    progress: ProgressFn | None = None,
    uav_id: int | None = None,
    state=None,
    sdk_timeout=_fixed_timeout,
    retry_timeout_s: float = MAVSDK_DEFAULT_TIMEOUT_S,
    link_timeout_s: float = DEFAULT_LINK_TIMEOUT_S,
) -> UploadResult:
    """Upload ``plan_path`` (a QGC ``.plan``) to one discovered MAVSDK ``System`` and verify it by download,
    repeating whole transfers within ``timeout_s``.

    Raises ``UploadError`` (one line) when the vehicle is flying or runs another firmware than the plan's
    (unless ``force``), rejects the mission (naming its MISSION_ACK result), is silent for ``link_timeout_s``,
    or does not hold the mission within ``timeout_s``. ``state`` is the link's ``VehicleState`` for this
    system (``Link.state``); ``sdk_timeout`` is ``Link.sdk_timeout``.
    """
    from mavsdk import Autopilot
    from mavsdk.plugins.mission_raw import MissionRaw

    plan_path = Path(plan_path)
    sys_id = system.get_system_id()
    report = progress or (lambda *_: None)
    mission = MissionRaw(system)
    own_state = state is None
    state = state or VehicleState(system, sys_id)
    try:
        mismatch = firmware_mismatch(plan_path, system.autopilot_type())
        if mismatch and not force:
            raise UploadError(sys_id, mismatch)
        if mismatch:
            _log.warning("vehicle %d: %s; uploading anyway (--force)", sys_id, mismatch)
        items = import_plan_items(mission, plan_path, sys_id)
        _refuse_if_flying(state, sys_id, force)
        try:
            done = send_verified(system, mission, items, kind=MISSION, sys_id=sys_id, timeout_s=timeout_s,
                                 home_at_seq0=system.autopilot_type() == Autopilot.ARDUPILOT,
                                 sdk_timeout=sdk_timeout, download_wait_s=retry_timeout_s,
                                 progress=lambda phase, f: report(sys_id, phase, f),
                                 silent_s=state.silent_s, link_timeout_s=link_timeout_s)
        except TransferError as exc:
            raise UploadError(sys_id, str(exc)) from None
        report(sys_id, "done", 1.0)
        _log.info("vehicle %d: %d items uploaded in %.3f s, verified in %.3f s (%d uploads, %d downloads)",
                  sys_id, len(items), done.upload_s, done.verify_s, done.uploads, done.downloads)
        return UploadResult(uav_id if uav_id is not None else sys_id, sys_id, plan_path, len(items),
                            done.upload_s, done.verify_s, done.uploads, done.downloads,
                            download_wait_s=done.download_wait_s)
    finally:
        if own_state:
            state.close()
        mission.destroy()


def upload_target(system, link, target: MissionTarget, *, timeout_s: float = DEFAULT_TIMEOUT_S, force: bool = False,
                  progress: ProgressFn | None = None,
                  link_timeout_s: float = DEFAULT_LINK_TIMEOUT_S) -> UploadResult:
    """One drone's mission file and its fence (if the .plan has one) uploaded and verified through ``link`` (a
    ``gcs.vehicle.link.Link``), both within ``timeout_s``; ``UploadError`` (one line) otherwise. Also what
    ``gcs fly`` uses to put a later battery sortie on a landed vehicle. Another gcs process transferring to
    the same vehicle (connection and system id) on this machine makes it refuse at once (gcs.vehicle.claim)."""
    from gcs.vehicle.claim import VehicleBusyError, claim_vehicle
    from gcs.vehicle.fence_upload import FenceError, plan_fence

    deadline = time.monotonic() + timeout_s  # the mission and its fence share one --timeout
    try:
        fence = plan_fence(target.plan_path)
        with claim_vehicle(link.url, target.sys_id):  # one transfer per vehicle on this machine
            done = _upload_claimed(system, link, target, fence, deadline, timeout_s, force, progress,
                                   link_timeout_s)
    except FenceError as exc:
        error = UploadError(None, str(exc))  # the fence's message names the vehicle itself
        error.sys_id = target.sys_id
        raise error from None
    except VehicleBusyError as exc:
        raise UploadError(None, str(exc)) from None  # names the vehicle itself
    return done


def _upload_claimed(system, link, target, fence, deadline, timeout_s, force, progress, link_timeout_s):
    """``upload_target``'s transfers, while the vehicle is claimed."""
    from dataclasses import replace

    from gcs.vehicle.fence_upload import upload_fence

    done = upload_mission(system, target.plan_path, timeout_s=timeout_s, force=force, progress=progress,
                          uav_id=target.uav_id, state=link.state(target.sys_id), sdk_timeout=link.sdk_timeout,
                          retry_timeout_s=link.retry_timeout_s, link_timeout_s=link_timeout_s)
    t_fence = time.monotonic()
    upload_fence(system, fence, timeout_s=max(0.0, deadline - t_fence), sdk_timeout=link.sdk_timeout,
                 download_wait_s=link.retry_timeout_s, silent_s=link.state(target.sys_id).silent_s,
                 link_timeout_s=link_timeout_s)
    return replace(done, fence_polygons=len(fence), fence_s=time.monotonic() - t_fence if fence else 0.0)


# ----------------------------------------------------------------------------------------- fleet


def upload_all(
    plan_dir,
    *,
    connection: str = DEFAULT_CONNECTION,
    sys_ids=None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    force: bool = False,
    progress: ProgressFn | None = None,
    retry_timeout_s: float = MAVSDK_DEFAULT_TIMEOUT_S,
    link=None,
    discovery_timeout_s: float | None = None,
    sortie: int = 1,
    link_timeout_s: float = DEFAULT_LINK_TIMEOUT_S,
) -> UploadSummary:
    """Upload the missions of a ``gcs plan`` folder, each to its system id, all vehicles in parallel.

    ``sys_ids`` limits the upload to those system ids (``gcs upload --sys-id``); None means every drone in
    ``plan.json``. Nothing is uploaded unless every wanted vehicle is discovered within
    ``discovery_timeout_s`` (default: ``timeout_s`` capped at 10 s; ``VehicleNotFoundError``). Each vehicle's
    upload and verification must end within ``timeout_s``, and a vehicle silent for ``link_timeout_s`` ends its
    own at once. ``sortie`` picks each drone's sortie J file
    (``uav-<i>-<J>.plan``). Per-vehicle failures are collected in the summary; ``summary.ok`` is True
    only when every upload verified. ``link`` reuses an open ``gcs.vehicle.link.Link``.
    """
    targets = mission_targets(plan_dir, sortie)
    if sys_ids is not None:
        wanted = set(sys_ids)
        unknown = wanted - {t.sys_id for t in targets}
        if unknown:
            known = ", ".join(str(t.sys_id) for t in targets)
            raise ValueError(
                f"{plan_dir}: no drone with system id {', '.join(map(str, sorted(unknown)))} (plan has {known})"
            )
        targets = [t for t in targets if t.sys_id in wanted]

    own_link = link is None
    link = link or connect(connection, retry_timeout_s=retry_timeout_s)
    try:
        t0 = time.monotonic()
        if discovery_timeout_s is None:
            discovery_timeout_s = min(timeout_s, DEFAULT_DISCOVERY_TIMEOUT_S)
        systems = link.wait_for([t.sys_id for t in targets], discovery_timeout_s)
        discovery_s = link.elapsed_s() if own_link else time.monotonic() - t0

        results: dict[int, UploadResult] = {}
        failures: dict[int, UploadError] = {}

        def run(target: MissionTarget) -> None:
            try:
                results[target.sys_id] = upload_target(systems[target.sys_id], link, target, timeout_s=timeout_s,
                                                       force=force, progress=progress,
                                                       link_timeout_s=link_timeout_s)
            except UploadError as exc:
                failures[target.sys_id] = exc
            except Exception as exc:  # a MAVSDK surprise must not look like success
                failures[target.sys_id] = UploadError(target.sys_id, f"{type(exc).__name__}: {exc}")

        t1 = time.monotonic()
        threads = [threading.Thread(target=run, args=(t,), daemon=True) for t in targets]
        for thread in threads:
            thread.start()
        # Each transfer ends by its own deadline; this bound only guards against a MAVSDK hang.
        deadline = time.monotonic() + timeout_s + 10.0
        for thread in threads:
            thread.join(max(0.0, deadline - time.monotonic()))
        transfer_s = time.monotonic() - t1
        for t in targets:
            if t.sys_id not in results and t.sys_id not in failures:
                failures[t.sys_id] = UploadError(t.sys_id, "upload did not finish (MAVSDK did not answer)")
        return UploadSummary(
            results=tuple(results[t.sys_id] for t in targets if t.sys_id in results),
            failures=tuple(failures[t.sys_id] for t in targets if t.sys_id in failures),
            discovery_s=discovery_s,
            transfer_s=transfer_s,
            # every vehicle heard during the command: read after the transfers, since the wanted ids end the
            # discovery and another vehicle's first heartbeat may come later (on a loaded machine it did)
            seen_ids=tuple(link.seen_ids()),
        )
    finally:
        if own_link:
            link.close()
