"""The mission folder: written whole into a new folder, then renamed into place, and proving itself.

``plan.json`` lists every file it describes with its SHA-256 (``files`` [{``name``, ``sha256``}]), so
``gcs upload`` / ``gcs fly`` can refuse a half-written or hand-edited folder (:func:`verify_folder`).

Replacing: the new folder is complete before it is renamed to ``--out``; an earlier mission folder there is
moved aside and removed. A folder that is not a mission folder (no plan.json, not empty) is never replaced.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import tempfile
from pathlib import Path

from gcs import atomic
from gcs.errors import GcsInputError

__all__ = ["check_out_dir", "render_files", "write_outputs", "verify_folder", "FolderMismatch", "sha256_hex"]

log = logging.getLogger(__name__)


class FolderMismatch(ValueError):
    """A mission folder whose files do not match its plan.json."""


def sha256_hex(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def check_out_dir(out_dir) -> None:
    """Refuse, before any planning, an ``--out`` that cannot become the mission folder."""
    out = Path(out_dir)
    if str(out_dir).strip() == "":
        raise GcsInputError("empty folder name", field="--out")
    if out.exists() and not out.is_dir():
        raise GcsInputError("exists and is not a folder", file=str(out), field="--out")
    if out.is_dir() and any(out.iterdir()) and not (out / "plan.json").is_file():
        raise GcsInputError("is a folder with other files and no plan.json: not replacing it with a mission "
                            "folder (choose an empty or new folder)", file=str(out), field="--out")
    parent = out.absolute().parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise GcsInputError(f"cannot create it: {probe} is not a folder", file=str(out), field="--out")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise GcsInputError(f"cannot write in {probe} (permission denied)", file=str(out), field="--out")
    try:  # access() says yes to root everywhere and knows nothing of /proc or an exhausted quota: try it
        os.rmdir(tempfile.mkdtemp(prefix=".gcs-probe-", dir=probe))
    except OSError as exc:
        raise GcsInputError(f"cannot write in {probe} ({exc.strerror or exc})", file=str(out), field="--out") from None


def render_files(planned, *, plot: bool = False, map: bool = False) -> dict[str, bytes]:
    """Every file of the folder but plan.json, as bytes: missions (with the geofence), plan.geojson, plan.png,
    plan.html."""
    files: dict[str, bytes] = {}
    template = planned.settings.template
    if any(m is not None for m in planned.missions):
        from gcs.mission.geofence import fence_polygons
        from gcs.mission.plan_file import plan_text
        from gcs.mission.waypoints_file import waypoints_text

        airspace = getattr(planned.scenario, "airspace", None)
        fence = () if airspace is None else fence_polygons(airspace.source)
        from gcs.mission.energy_out import mission_files

        for stem, mission in mission_files(planned):  # uav-<i>, and uav-<i>-<j> for sorties j >= 2
            files[f"{stem}.plan"] = plan_text(mission, template, fence).encode("utf-8")
            files[f"{stem}.waypoints"] = waypoints_text(mission).encode("utf-8")
    if planned.scenario.frame is not None:
        from gcs.mission.geojson_out import plan_geojson_text

        files["plan.geojson"] = plan_geojson_text(planned).encode("utf-8")
    if plot:
        from gcs.mission.plot import plot_png

        files["plan.png"] = plot_png(planned)
    if map and planned.scenario.frame is not None:
        from gcs.mission.map_html import map_html

        files["plan.html"] = map_html(planned).encode("utf-8")
    return files


def write_outputs(planned, out_dir, *, plot: bool = False, map: bool = False) -> list[Path]:
    """Write the mission folder: render everything, write it into a new sibling folder, rename that into place.
    plan.json (``planned.document``) gets ``files`` with each file's SHA-256."""
    from gcs.mission.plan_json import dumps

    out = Path(out_dir)
    check_out_dir(out)
    files = render_files(planned, plot=plot, map=map)
    planned.document["files"] = [{"name": n, "sha256": sha256_hex(b)} for n, b in sorted(files.items())]
    files["plan.json"] = dumps(planned.document).encode("utf-8")

    try:
        new = atomic.new_folder(out)
    except OSError as exc:
        raise _unwritable(out, exc) from None
    try:
        for name, data in files.items():
            with open(new / name, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
    except BaseException as exc:
        shutil.rmtree(new, ignore_errors=True)
        if isinstance(exc, OSError):  # a full disk, a folder that vanished: one line, nothing half-written
            raise _unwritable(out, exc) from None
        raise
    try:
        atomic.replace_folder(new, out)  # puts the earlier folder back if it fails
    except OSError as exc:
        raise _unwritable(out, exc) from None
    return [out / name for name in files]


def _unwritable(out: Path, exc: OSError) -> GcsInputError:
    return GcsInputError(f"cannot write the mission folder ({exc.strerror or exc}); nothing was written",
                         file=str(out), field="--out")


def verify_folder(plan_dir) -> None:
    """Raise ``FolderMismatch`` (one line) unless every file plan.json lists is there with its SHA-256.

    A plan.json without ``files`` (written before folders proved themselves) is refused too: nothing ties its
    missions to it."""
    plan_dir = Path(plan_dir)
    meta = plan_dir / "plan.json"
    try:
        doc = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FolderMismatch(f"{meta}: cannot read it ({exc})") from None
    files = doc.get("files") if isinstance(doc, dict) else None
    if files == [] and str(doc.get("frame", "")).startswith("local"):
        raise FolderMismatch(f"{meta}: an x/y plan (local metres, no geodetic frame) has no mission files: nothing "
                             "to upload or fly; plan lat/lon sensors for vehicles")
    if not isinstance(files, list) or not files:
        raise FolderMismatch(f"{meta}: no 'files' list with checksums; plan the mission again with `gcs plan`")
    for entry in files:
        try:
            name, digest = str(entry["name"]), str(entry["sha256"])
        except (TypeError, KeyError):
            raise FolderMismatch(f"{meta}: files: every entry needs a name and a sha256") from None
        path = plan_dir / name
        if Path(name).name != name:
            raise FolderMismatch(f"{meta}: files: {name!r} is not a file in the folder")
        try:
            data = path.read_bytes()
        except OSError:
            raise FolderMismatch(f"{path}: listed in plan.json but missing") from None
        if sha256_hex(data) != digest:
            raise FolderMismatch(f"{path}: does not match plan.json (SHA-256 differs: edited or half-written); "
                                 "plan again with `gcs plan`")
