"""The drones of a ``gcs plan`` output folder: which mission file (and sortie) goes to which system id."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

__all__ = ["MissionTarget", "mission_targets", "check_plan_file", "sortie_chains", "whole_flight_s", "battery_swap_s", "plan_battery",
           "folder_seal", "folder_changed"]


@dataclass(frozen=True)
class MissionTarget:
    """Drone ``uav_id``'s mission file and the MAVLink system id it goes to."""

    uav_id: int
    sys_id: int
    plan_path: Path
    predicted_s: float | None = None
    predicted_wh: float | None = None  # plan.json's energy for this sortie (gcs.mission.sorties)
    sortie: int = 1
    accel_mps2: float | None = None  # the template's horizontal acceleration (plan.json kinematics), if known
    #: plan.json's sortie start and landing (s from the common start, sorties[].start_s / end_s), if it has sorties
    start_s: float | None = None
    end_s: float | None = None


def mission_targets(plan_dir, sortie: int = 1) -> list[MissionTarget]:
    """The drones of a ``gcs plan`` output folder, from its ``plan.json`` (``uavs: [{id, sys_id, ...}]``).

    Each drone's mission is ``uav-<id>.plan`` beside it (or the entry's ``plan_file``). A folder without
    ``plan.json`` falls back to its ``uav-<i>.plan`` files with system id ``i``. A plan.json that lists its
    ``files`` with their SHA-256 (every folder ``gcs plan`` writes) must match them: a half-written or edited
    folder raises ``FolderMismatch`` (gcs.mission.output.verify_folder).
    """
    plan_dir = Path(plan_dir)
    if not plan_dir.is_dir():
        raise FileNotFoundError(f"{plan_dir}: no such mission folder (run `gcs plan` first)")
    meta = plan_dir / "plan.json"
    targets = []
    if meta.exists():
        try:
            doc = json.loads(meta.read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(f"{meta}: not valid JSON ({exc})") from None
        uavs = doc.get("uavs") if isinstance(doc, dict) else None
        if not isinstance(uavs, list):
            raise ValueError(f"{meta}: uavs: missing or not a list")
        if "files" in doc:
            from gcs.mission.output import verify_folder

            verify_folder(plan_dir)
        kin = doc.get("kinematics") if isinstance(doc.get("kinematics"), dict) else {}
        accel = kin.get("accel_mps2") if isinstance(kin.get("accel_mps2"), (int, float)) else None
        for i, uav in enumerate(uavs):
            try:
                uav_id = int(uav["id"])
                sys_id = int(uav.get("sys_id", uav_id))
            except (KeyError, TypeError, ValueError):
                raise ValueError(f"{meta}: uavs[{i}]: needs an integer id and sys_id") from None
            if "plan_file" in uav and uav["plan_file"] is None:
                continue  # a drone with nothing to do: gcs plan writes no mission for it
            name = uav.get("plan_file") or f"uav-{uav_id}.plan"
            predicted = uav.get("completion_time_s")
            target = MissionTarget(uav_id, sys_id, plan_dir / name, None if predicted is None else float(predicted),
                                   accel_mps2=None if accel is None else float(accel))
            target = _sortie_target(target, uav, sortie, plan_dir)  # --sortie J (gcs.mission.energy_out)
            if target is not None:
                targets.append(target)
    else:
        for path in sorted(plan_dir.glob("uav-*.plan")):
            try:
                uav_id = int(path.stem.split("-", 1)[1])
            except ValueError:
                continue
            targets.append(MissionTarget(uav_id, uav_id, path))
        targets.sort(key=lambda t: t.uav_id)
    if not targets and sortie > 1:
        raise ValueError(f"{plan_dir}: no drone flies sortie {sortie} (see plan.json's sorties)")
    if not targets:
        raise ValueError(f"{plan_dir}: no missions (expected plan.json and uav-<i>.plan files)")
    for t in targets:
        if not t.plan_path.exists():
            raise FileNotFoundError(f"{t.plan_path}: mission file listed in plan.json is missing")
    # every mission file of the folder (each sortie's too: gcs fly sends them later) is read before anything is
    # sent, so a garbage file is one input error naming it, not a vehicle's failure halfway through a fleet
    for path in sorted({t.plan_path for t in targets} | _sortie_files(plan_dir, doc if meta.exists() else {})):
        check_plan_file(path)
    if len({t.sys_id for t in targets}) != len(targets):
        raise ValueError(f"{meta}: two drones share one system id")
    return targets


def check_plan_file(path) -> None:
    """Raise ``PlanFileError`` (a ValueError, one line naming the file and field) unless ``path`` is a QGroundControl
    ``.plan`` gcs can send: the mission as ``gcs.mission.plan_file`` reads it, the geoFence as
    ``gcs.mission.geofence`` does."""
    from gcs.mission.geofence import read_geofence
    from gcs.mission.plan_file import PlanFileError, mission_from_plan

    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise PlanFileError(f"{path}:{exc.lineno}: not valid JSON: {exc.msg}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanFileError(f"{path}: cannot read: {exc}") from None
    if isinstance(data, dict) and isinstance(data.get("geoFence"), dict):
        try:
            read_geofence(data, str(path))
        except ValueError as exc:
            raise PlanFileError(str(exc)) from None
        # the mission reader takes plans without fences and rally points: the fence was read above
        data = dict(data, geoFence=dict(data["geoFence"], polygons=[], circles=[]))
    if isinstance(data, dict) and isinstance(data.get("rallyPoints"), dict):
        data = dict(data, rallyPoints=dict(data["rallyPoints"], points=[]))
    mission = mission_from_plan(data, source=str(path))
    if not mission.items:
        raise PlanFileError(f"{path}: field 'mission.items': the plan has no mission items")


def _sortie_files(plan_dir: Path, doc) -> set[Path]:
    """The sortie files plan.json lists (``uavs[].sorties[].file``)."""
    out = set()
    for uav in (doc.get("uavs") or []) if isinstance(doc, dict) else []:
        for s in (uav.get("sorties") or []) if isinstance(uav, dict) else []:
            if isinstance(s, dict) and isinstance(s.get("file"), str) and (plan_dir / s["file"]).exists():
                out.add(plan_dir / s["file"])
    return out


def _sortie_target(target: MissionTarget, uav: dict, sortie: int, plan_dir: Path) -> MissionTarget | None:
    """The drone's sortie ``sortie`` (plan.json ``sorties``: file, energy, its own mission time); None when the
    drone flies fewer sorties. A plan.json without sorties has only sortie 1."""
    from dataclasses import replace

    sorties = uav.get("sorties") or []
    if sortie > max(1, len(sorties)):
        return None
    if not sorties:
        return target
    s = sorties[sortie - 1]
    # one sortie: the drone's completion time as plan.json defines it; several: each sortie's own mission time
    predicted = target.predicted_s if len(sorties) == 1 else s.get("mission_time_s")
    return replace(target, plan_path=plan_dir / s["file"] if s.get("file") else target.plan_path,
                   predicted_s=None if predicted is None else float(predicted),
                   predicted_wh=None if s.get("energy_wh") is None else float(s["energy_wh"]), sortie=sortie,
                   start_s=_num(s.get("start_s")), end_s=_num(s.get("end_s")))


def _num(value) -> float | None:
    return float(value) if isinstance(value, (int, float)) else None


def _plan_json(plan_dir) -> dict:
    try:
        doc = json.loads((Path(plan_dir) / "plan.json").read_text())
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


def sortie_chains(plan_dir, sortie: int | None = None) -> list[list[MissionTarget]]:
    """Every drone's sorties in flying order, one list per drone (plan.json's ``sorties``; a plan without them
    flies one sortie per drone); with ``sortie``, that sortie alone per drone. Raises as :func:`mission_targets`
    does."""
    if sortie is not None:
        return [[t] for t in mission_targets(plan_dir, sortie)]
    uavs = _plan_json(plan_dir).get("uavs") or []
    count = max([len(u.get("sorties") or []) for u in uavs if isinstance(u, dict)] + [1])
    chains = {t.uav_id: [t] for t in mission_targets(plan_dir, 1)}
    for j in range(2, count + 1):
        for t in mission_targets(plan_dir, j):
            chains[t.uav_id].append(t)
    return list(chains.values())


def whole_flight_s(chain) -> float | None:
    """A drone's predicted completion over all its sorties, from the common start (plan.json's definition): the
    last sortie's ``start_s`` plus its mission time; None when either is unknown."""
    last = chain[-1]
    return None if last.start_s is None or last.predicted_s is None else last.start_s + last.predicted_s


def battery_swap_s(plan_dir) -> float:
    """The ground time between two sorties the plan assumed (plan.json ``energy.params.battery_swap_s``; 0 without
    an energy block)."""
    energy = _plan_json(plan_dir).get("energy")
    params = energy.get("params") if isinstance(energy, dict) else None
    value = params.get("battery_swap_s") if isinstance(params, dict) else None
    return float(value) if isinstance(value, (int, float)) else 0.0


def plan_battery(plan_dir):
    """The pack and reserve plan.json's sorties were planned on (gcs.vehicle.battery_check.BatteryNeed), or None."""
    from gcs.vehicle.battery_check import battery_need

    return battery_need(_plan_json(plan_dir).get("energy"))


def folder_seal(plan_dir) -> str | None:
    """The SHA-256 of the folder's plan.json as ``gcs fly`` read it at start-up (None without one)."""
    from gcs.mission.output import sha256_hex

    try:
        return sha256_hex((Path(plan_dir) / "plan.json").read_bytes())
    except OSError:
        return None


def folder_changed(plan_dir, seal: str | None) -> str | None:
    """Why the folder is no longer the one ``gcs fly`` started with (its plan.json rewritten, or a file it lists
    edited or missing), or None. ``gcs fly`` reads plan.json once; each later sortie's file is read at its upload,
    so a folder planned again in between would send a sortie of another plan."""
    from gcs.mission.output import FolderMismatch, verify_folder

    if seal is None:
        return None
    now = folder_seal(plan_dir)
    if now != seal:
        return f"{Path(plan_dir) / 'plan.json'} changed since gcs fly started (planned again?)"
    try:
        if "files" in _plan_json(plan_dir):
            verify_folder(plan_dir)
    except FolderMismatch as exc:
        return str(exc)
    return None
