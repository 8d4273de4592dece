"""``gcs upload``: put ``gcs plan``'s missions on the vehicles through MAVSDK and verify them."""

from __future__ import annotations

import json
import sys

import click

from gcs.cli.options import NumberRange, json_option, sys_id_option
from gcs.errors import EXIT_INPUT, EXIT_VEHICLE
from gcs.errors import exit_with as _fail
from gcs.vehicle.link import DEFAULT_CONNECTION
from gcs.vehicle.transfer import DEFAULT_LINK_TIMEOUT_S, DEFAULT_RETRY_TIMEOUT_S
from gcs.vehicle.upload import DEFAULT_TIMEOUT_S

_POSITIVE = NumberRange(min=0, min_open=True)



@click.command()
@click.argument("plan_dir", default="mission", type=click.Path(file_okay=False))
@sys_id_option("Upload the drone with this system id.")
@click.option("--all", "all_", is_flag=True, help="Upload every drone's mission to its system id, in parallel.")
@click.option("--connection", default=DEFAULT_CONNECTION, show_default=True,
              help="MAVSDK connection URL: udpin://, udpout://, tcpin://, tcpout://, serial://DEV:BAUD.")
@click.option("--timeout", "timeout_s", type=_POSITIVE, default=DEFAULT_TIMEOUT_S, show_default=True,
              help="Seconds each vehicle's upload and verification may take in all; whole transfers are "
                   "repeated within it on a lossy link (enough for 200 items at 20 % loss and 57,600 baud).")
@click.option("--discovery-timeout", "discovery_timeout_s", type=_POSITIVE, default=10.0, show_default=True,
              help="Seconds to wait for the vehicles to be heard.")
@click.option("--retry-timeout", "retry_timeout_s", type=_POSITIVE, default=DEFAULT_RETRY_TIMEOUT_S,
              show_default=True,
              help="Longest MAVSDK per-message retry timeout of the verifying download (the spec's 250 ms item "
                   "retry); it is shortened to 3 round trips measured during the upload, never lengthened: "
                   "raise it on slow, high-latency links.")
@click.option("--link-timeout", "link_timeout_s", type=_POSITIVE, default=DEFAULT_LINK_TIMEOUT_S, show_default=True,
              help="A vehicle that sends nothing (no heartbeat, position or landed state) for this many seconds "
                   "has gone: its upload ends at once, saying so.")
@click.option("--force", is_flag=True, help="Replace the mission even of a vehicle that is armed and flying, or "
                                            "that runs another firmware than the plan was made for.")
@click.option("--sortie", type=click.IntRange(min=1), default=1, show_default=True, metavar="J",
              help="Which battery's mission: sortie J of each drone (uav-<i>-<J>.plan for J >= 2).")
@json_option("Print the results as JSON on stdout.")
def upload(plan_dir, sys_ids, all_, connection, timeout_s, discovery_timeout_s, retry_timeout_s, link_timeout_s,
           force, sortie, as_json):
    """Upload the missions in PLAN_DIR (default mission/) and verify each by downloading it back."""
    from gcs.vehicle.live_status import LiveLines, bar
    from gcs.vehicle.upload import mission_targets, upload_all
    from gcs.vehicle.link import VehicleError

    if all_ and sys_ids:
        _fail("give either --sys-id or --all, not both", EXIT_INPUT)
    try:
        targets = mission_targets(plan_dir, sortie)
    except (OSError, ValueError) as exc:
        _fail(str(exc), EXIT_INPUT)
    if not all_ and not sys_ids:
        if len(targets) != 1:
            ids = ", ".join(str(t.sys_id) for t in targets)
            _fail(f"{plan_dir} holds {len(targets)} missions (system ids {ids}): give --sys-id N or --all",
                  EXIT_INPUT)
        sys_ids = (targets[0].sys_id,)
    wanted = sorted({t.sys_id for t in targets} if all_ else set(sys_ids))

    lines = LiveLines([f"v{i}" for i in wanted], initial=lambda k: f"vehicle {k[1:]:>3} waiting for it")
    phases = {"upload": "uploading", "verify": "verifying", "done": "verified"}

    def progress(sys_id, phase, fraction):
        lines.update(f"v{sys_id}", f"vehicle {sys_id:>3} {bar(fraction)} {fraction:4.0%} {phases[phase]}",
                     force=phase != "upload")

    try:
        summary = upload_all(plan_dir, connection=connection, sys_ids=wanted, timeout_s=timeout_s, force=force,
                             progress=progress, retry_timeout_s=retry_timeout_s,
                             discovery_timeout_s=discovery_timeout_s, sortie=sortie, link_timeout_s=link_timeout_s)
    except ValueError as exc:
        _fail(str(exc), EXIT_INPUT)
    except VehicleError as exc:
        if as_json:  # no vehicle answering is an outcome a script reads too (the one line still goes to stderr)
            click.echo(json.dumps(dict(ok=False, connection=connection, error=str(exc), uavs=[], timeout_s=timeout_s,
                                       seen_sys_ids=list(getattr(exc, "seen", []))), indent=2))
        _fail(str(exc), EXIT_VEHICLE)
    finally:
        lines.close()

    if as_json:
        failed = {f.sys_id: str(f) for f in summary.failures}
        uavs = [dict(id=r.uav_id, sys_id=r.sys_id, plan=str(r.plan_path), items=r.items, ok=True,
                     upload_s=round(r.upload_s, 4), verify_s=round(r.verify_s, 4), uploads=r.uploads,
                     downloads=r.downloads, download_wait_s=round(r.download_wait_s, 4),
                     fence_polygons=r.fence_polygons, fence_s=round(r.fence_s, 4)) for r in summary.results]
        uavs += [dict(id=t.uav_id, sys_id=t.sys_id, plan=str(t.plan_path), ok=False, error=failed[t.sys_id])
                 for t in targets if t.sys_id in failed]
        uavs.sort(key=lambda u: u["sys_id"])
        click.echo(json.dumps(dict(ok=summary.ok, connection=connection, uavs=uavs,
                                   discovery_s=round(summary.discovery_s, 4),
                                   transfer_s=round(summary.transfer_s, 4), timeout_s=timeout_s,
                                   seen_sys_ids=list(summary.seen_ids)), indent=2))
    else:
        for r in summary.results:
            fence = f", fence of {r.fence_polygons} polygon(s) verified" if r.fence_polygons else ""
            click.echo(f"vehicle {r.sys_id}: drone {r.uav_id}'s {r.items} items uploaded and verified "
                       f"({r.plan_path.name}, upload {r.upload_s:.3f} s, verify {r.verify_s:.3f} s, "
                       f"{r.uploads} upload / {r.downloads} download attempt(s){fence})")
        if summary.ok:
            click.echo(f"{len(summary.results)} mission(s) uploaded and verified in {summary.transfer_s:.3f} s "
                       f"of --timeout {timeout_s:g} s (discovery {summary.discovery_s:.3f} s)")
    for failure in summary.failures:
        click.echo(f"gcs: error: {failure}", err=True)
    if not summary.ok:
        sys.exit(EXIT_VEHICLE)
