"""Will the autopilot hold what gcs plan writes? Mission and fence sizes against each firmware's storage.

A vehicle answers a mission or fence larger than its storage with MISSION_ACK MAV_MISSION_NO_SPACE (the mission
protocol, mavlink.io/en/services/mission.html), so the upload fails in the field although the plan looked fine.
The documented limits (firmware sources, as of the templates' versions):

- PX4 (``px4-multicopter``, firmwareType 12). Fence: dataman keeps at most ``DM_KEY_FENCE_POINTS_MAX`` =
  ``GEOFENCE_MAX_VERTICES`` = 64 fence items (every polygon vertex is one item; 16 on memory-constrained boards),
  on flight hardware and in SITL alike: a larger fence is **refused**. Mission: ``NUM_MISSIONS_SUPPORTED`` = 500
  items on flight hardware since PX4 v1.13 (PX4-Autopilot#18827, 2000 before; 50 on memory-constrained boards),
  while SITL allocates as needed (65534): a larger mission is a **warning** naming the file, since it flies in
  SITL but not on a Pixhawk.
- ArduPilot (``ardupilot-copter``, firmwareType 3). A polygon's vertex count travels in param1 and is stored in
  8 bits (AC_PolyFence_loader), so a polygon of more than 255 vertices cannot be stored: **refused**. Mission:
  about 700 commands fit a Pixhawk's storage at 15 bytes each (ArduPilot#2391; #7254: 750 in SITL were refused);
  the exact figure depends on the board and on BRD_SD_MISSION (missions on the SD card), so more is a
  **warning**.
- A generic plan (the ``paper`` template) names no firmware: nothing is checked.

A refusal is a failed plan check (exit 3, nothing written; ``--force`` writes it anyway); its message names
the drone's file or the fence, the count, the limit and what to do.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Storage", "STORAGE", "storage_findings", "with_storage_check"]


@dataclass(frozen=True)
class Storage:
    """One firmware's storage: a limit of None is not checked; ``*_hard`` says a breach refuses the plan."""

    firmware: str
    mission_items: int | None
    mission_hard: bool
    mission_source: str
    fence_items: int | None = None
    fence_source: str = ""
    polygon_vertices: int | None = None
    polygon_source: str = ""


#: By QGroundControl firmwareType (MAV_AUTOPILOT) of the template.
STORAGE = {
    12: Storage("PX4", 500, False, "NUM_MISSIONS_SUPPORTED on flight hardware since v1.13; SITL holds 65534",
                fence_items=64, fence_source="dataman DM_KEY_FENCE_POINTS_MAX = GEOFENCE_MAX_VERTICES"),
    3: Storage("ArduPilot", 700, False, "about 700 commands of 15 bytes on a Pixhawk's storage; more with "
                                        "BRD_SD_MISSION", polygon_vertices=255,
               polygon_source="AC_PolyFence_loader keeps a polygon's vertex count in 8 bits"),
}


def storage_findings(template, missions, fence) -> tuple[list[str], list[str]]:
    """(refusals, warnings) for ``missions`` [(file stem, gcs.mission.items.Mission)] and the ``fence`` polygons
    (gcs.mission.geofence.FencePolygon) gcs plan writes with ``template``."""
    storage = STORAGE.get(int(template.firmware_type))
    if storage is None:
        return [], []
    refusals, warnings = [], []
    if storage.mission_items is not None:
        for stem, mission in missions:
            n = len(mission.upload_items())
            if n > storage.mission_items:
                text = (f"{stem}.plan has {n} mission items, more than {storage.firmware} stores "
                        f"({storage.mission_items}: {storage.mission_source}); plan with more drones (--uavs) or "
                        f"sorties (--max-sorties), or fewer sensors per file")
                (refusals if storage.mission_hard else warnings).append(text)
    vertices = sum(len(p.vertices) for p in fence)
    if storage.fence_items is not None and vertices > storage.fence_items:
        refusals.append(f"the fence (--fence and --no-fly, in every .plan) has {vertices} vertices in {len(fence)} "
                        f"polygon(s), more than {storage.firmware} stores ({storage.fence_items}: "
                        f"{storage.fence_source}); simplify the zones (fewer vertices) or leave some out")
    if storage.polygon_vertices is not None:
        for i, p in enumerate(fence, 1):
            if len(p.vertices) > storage.polygon_vertices:
                refusals.append(f"fence polygon {i} has {len(p.vertices)} vertices, more than {storage.firmware} "
                                f"stores in one polygon ({storage.polygon_vertices}: {storage.polygon_source}); "
                                f"simplify it")
    return refusals, warnings


def with_storage_check(planned):
    """``planned`` with the autopilot's storage checked (gcs.mission.capacity): a mission file or fence it cannot
    hold is a failed ``storage`` check, a likely one a warning (plan.json and the terminal)."""
    from dataclasses import replace

    from gcs.mission.checks import CheckReport, Failure
    from gcs.mission.energy_out import mission_files
    from gcs.mission.geofence import fence_polygons

    if planned.scenario.frame is None:  # x/y input: no mission files
        return planned
    airspace = getattr(planned.scenario, "airspace", None)
    fence = () if airspace is None else fence_polygons(airspace.source)
    refusals, warnings = storage_findings(planned.settings.template, mission_files(planned), fence)
    if not refusals and not warnings:
        return planned
    checks = CheckReport(planned.checks.failures + tuple(Failure("storage", r) for r in refusals))
    planned.document["checks"] = checks.as_json()
    planned.document["warnings"] = list(planned.document.get("warnings", [])) + warnings
    return replace(planned, checks=checks, warnings=tuple(planned.warnings) + tuple(warnings))
