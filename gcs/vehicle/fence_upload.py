"""Upload a ``.plan`` file's fence (its ``geoFence`` polygons) over the same verified transfer as the mission.

The polygons go up as a MAVLink mission of type FENCE, one FENCE_POLYGON_VERTEX_INCLUSION / _EXCLUSION item
per vertex (``gcs.mission.geofence.fence_items``), through MAVSDK ``MissionRaw.upload_geofence`` inside
``gcs.vehicle.transfer.send_verified``: whole transfers repeated within the deadline, each verified by
``download_geofence`` item by item (command, frame, param1 = the polygon's vertex count, x/y exact at 1e-7
degrees), so a lossy radio delays a fence but never leaves a partial one reported as uploaded. MAVSDK's
geofence plugin would make one attempt with no verification. A plan without polygons leaves the vehicle's
fence alone (a fence set by the operator for the field stays).
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

from gcs.mission.geofence import FencePolygon, fence_items, read_geofence
from gcs.vehicle.link import VehicleError
from gcs.vehicle.transfer import DEFAULT_LINK_TIMEOUT_S, DEFAULT_RETRY_TIMEOUT_S, FENCE, TransferError, send_verified

__all__ = ["FenceError", "plan_fence", "upload_fence", "fence_mission_items"]


class FenceError(VehicleError):
    """The fence could not be uploaded or did not read back equal; the message names the vehicle."""


def plan_fence(plan_path) -> tuple[FencePolygon, ...]:
    """The fence polygons of a ``.plan`` file (none when it has no ``geoFence`` polygons)."""
    path = Path(plan_path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FenceError(f"{path}: cannot read its geoFence: {exc}") from None
    try:
        return read_geofence(data, str(path))
    except ValueError as exc:
        raise FenceError(str(exc)) from None


def fence_mission_items(polygons) -> list:
    """The MAVSDK ``MissionRaw.MissionItem`` list of ``polygons`` (what ``upload_geofence`` sends). MAVSDK's
    transfer wants exactly one item marked current, as in a mission."""
    from mavsdk.plugins.mission_raw import MissionItem

    return [MissionItem(i["seq"], i["frame"], i["command"], int(i["seq"] == 0), 1, i["param1"], i["param2"],
                        i["param3"], i["param4"], i["x"], i["y"], i["z"], i["mission_type"])
            for i in fence_items(polygons)]


def upload_fence(system, polygons, *, timeout_s: float = 60.0, sdk_timeout=None,
                 download_wait_s: float = DEFAULT_RETRY_TIMEOUT_S, silent_s=None,
                 link_timeout_s: float = DEFAULT_LINK_TIMEOUT_S) -> int:
    """Upload ``polygons`` to one MAVSDK ``System`` and verify them by download, repeating whole transfers
    within ``timeout_s``; returns the vertex count. Raises ``FenceError`` (one line, naming the vehicle).
    ``sdk_timeout`` is ``Link.sdk_timeout`` (None: MAVSDK's timeout stays as it is); ``silent_s`` and
    ``link_timeout_s`` end it when the vehicle goes silent (``send_verified``)."""
    from mavsdk.plugins.mission_raw import MissionRaw

    sys_id = system.get_system_id()
    if not polygons:
        return 0
    items = fence_mission_items(polygons)
    mission = MissionRaw(system)
    try:
        send_verified(system, mission, items, kind=FENCE, sys_id=sys_id, timeout_s=timeout_s, home_at_seq0=False,
                      sdk_timeout=sdk_timeout or (lambda _s: contextlib.nullcontext()),
                      download_wait_s=download_wait_s, silent_s=silent_s, link_timeout_s=link_timeout_s)
    except TransferError as exc:
        raise FenceError(f"vehicle {sys_id}: fence: {exc}") from None
    finally:
        mission.destroy()
    return len(items)
