"""``gcs fly``: arm the drones, start their missions, watch them to the end, compare times with the plan."""

from __future__ import annotations

import json
import sys

import click

from gcs.cli.options import NumberRange, json_option, sys_id_option
from gcs.errors import EXIT_INPUT, EXIT_VEHICLE
from gcs.errors import exit_with as _fail
from gcs.vehicle.link import DEFAULT_CONNECTION
from gcs.vehicle.sortie_run import DEFAULT_MAX_LATE_S

_POSITIVE = NumberRange(min=0, min_open=True)

EXIT_INTERRUPTED = 130


def _fmt_s(value) -> str:
    return "-" if value is None else f"{value:.1f} s"


def _status_line(s) -> str:
    mission = "" if s.mission_s is None else f"  t {s.mission_s:7.1f} s"
    hover = f"  hover {s.hover_remaining_s:5.1f} s left" if s.hover_remaining_s > 0 else ""
    return (f"vehicle {s.sys_id:>3} (drone {s.uav_id}) {s.phase:<8} item {s.current_item:>3}/{s.total_items:<3}"
            f"  flown {s.distance_m / 1000:7.3f} km{mission}{hover}")


@click.command()
@click.argument("plan_dir", default="mission", type=click.Path(file_okay=False))
@click.option("--connection", default=DEFAULT_CONNECTION, show_default=True,
              help="MAVSDK connection URL: udpin://, udpout://, tcpin://, tcpout://, serial://DEV:BAUD.")
@sys_id_option("Fly only the drone with this system id.")
@click.option("--timeout", "timeout_s", type=_POSITIVE, default=3600.0, show_default=True,
              help="Wall-clock seconds before giving up (the drones are then sent home).")
@click.option("--discovery-timeout", "discovery_timeout_s", type=_POSITIVE, default=10.0, show_default=True,
              help="Seconds to wait for the vehicles to be heard.")
@click.option("--retry-timeout", "retry_timeout_s", type=_POSITIVE, default=0.5, show_default=True,
              help="MAVSDK's per-message retry timeout for commands; raise it on slow, high-latency links.")
@click.option("--sortie", type=click.IntRange(min=1), default=None, metavar="J",
              help="Fly only each drone's sortie J (its battery J: uav-<i>-<J>.plan for J >= 2), uploaded with "
                   "gcs upload --sortie J. Default: every sortie in turn, each later one uploaded by gcs fly after "
                   "the previous landed and started at plan.json's start_s.")
@click.option("--max-late", "max_late_s", type=NumberRange(min=0), default=DEFAULT_MAX_LATE_S,
              show_default=True, help="A later sortie that would start more than this many seconds after its "
                                      "planned start_s is not flown (the plan's separation holds at its times).")
@click.option("--link-timeout", "link_timeout_s", type=_POSITIVE, default=5.0, show_default=True,
              help="A drone silent this many seconds is lost: the flight ends, naming it and its last state.")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), default=None,
              help="Also write the flight report (the --json document) to this file. Default: no file.")
@json_option("Print predicted and measured times as JSON on stdout.")
def fly(plan_dir, connection, sys_ids, timeout_s, discovery_timeout_s, retry_timeout_s, sortie, max_late_s,
        link_timeout_s, out_path, as_json):
    """Fly the missions of PLAN_DIR (default mission/), already uploaded with `gcs upload`, until every drone
    has landed.

    Ctrl-C (SIGINT, also for a backgrounded gcs fly) and SIGTERM command every drone in the air to return to
    launch, then report; drones still on the ground are left there (disarmed) and fly no later sortie.
    """
    import os
    import signal
    import threading
    from pathlib import Path

    from gcs.cli.fly_data import data_json, print_data, print_shortfalls
    from gcs.cli.fly_energy import energy_json, energy_lines, timeout_warnings
    from gcs.cli.fly_sorties import sortie_lines, sorties_json, whole_flight
    from gcs.vehicle.data_accounting import fly_with_data, load_collection
    from gcs.vehicle.live_status import LiveLines
    from gcs.vehicle.targets import sortie_chains
    from gcs.vehicle.link import VehicleError

    try:
        chains = sortie_chains(plan_dir, sortie)
        targets = [c[0] for c in chains]
    except (OSError, ValueError) as exc:
        _fail(str(exc), EXIT_INPUT)
    if sys_ids:
        unknown = set(sys_ids) - {t.sys_id for t in targets}
        if unknown:
            _fail(f"{plan_dir}: no drone with system id {', '.join(map(str, sorted(unknown)))}", EXIT_INPUT)
        targets = [t for t in targets if t.sys_id in set(sys_ids)]

    for w in timeout_warnings([whole_flight(c) for c in chains if c[0] in targets], timeout_s):
        click.echo(f"gcs: warning: {w}", err=True)
    if out_path is not None:  # refused before anything flies
        parent = Path(out_path).resolve().parent
        if Path(out_path).is_dir() or not parent.is_dir() or not os.access(parent, os.W_OK):
            _fail(f"--out {out_path}: cannot write there", EXIT_INPUT)

    # SIGINT explicitly (a shell starts `gcs fly ... &` with SIGINT ignored) and SIGTERM: both stop the flight
    # the same way, sending the drones in the air home.
    stop = threading.Event()
    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {sig: signal.signal(sig, lambda signum, frame: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    lines = LiveLines([t.sys_id for t in targets], initial=lambda k: f"vehicle {k:>3} waiting for it")
    try:
        report, data = fly_with_data(
            plan_dir, connection=connection, sys_ids=[t.sys_id for t in targets], timeout_s=timeout_s,
            discovery_timeout_s=discovery_timeout_s, retry_timeout_s=retry_timeout_s, sortie=sortie, stop=stop,
            link_timeout_s=link_timeout_s, max_late_s=max_late_s,
            status=lambda s, extra="": lines.update(s.sys_id, _status_line(s) + extra))
    except ValueError as exc:  # a bad --connection URL
        _fail(str(exc), EXIT_INPUT)
    except VehicleError as exc:
        # no vehicle answering is an outcome a script reads too (the one line still goes to stderr)
        doc = json.dumps(dict(ok=False, error=str(exc), uavs=[], interrupted=False, timed_out=False, lost=[],
                              wall_s=None, seen_sys_ids=list(getattr(exc, "seen", []))), indent=2)
        if out_path is not None:
            Path(out_path).write_text(doc + "\n")
        if as_json:
            click.echo(doc)
        _fail(str(exc), EXIT_VEHICLE)
    finally:
        lines.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)

    # vehicle-clock times to the millisecond (time_boot_ms): a difference of two such stamps is not a float's noise
    uavs = [dict(id=d.uav_id, sys_id=d.sys_id, predicted_s=d.predicted_s, measured_s=_ms(d.measured_s),
                 error_pct=None if d.error_pct is None else round(d.error_pct, 3), landed_s=_ms(d.landed_s),
                 distance_m=round(d.distance_m, 1), returned=d.returned, landed=d.landed, error=d.error,
                 fence_breach=d.fence_breach, **energy_json(d), **sorties_json(d))
            for d in report.drones]
    ok = report.ok and not any(d.failsafe for d in report.drones)  # a battery failsafe ended a mission early
    doc = json.dumps(data_json(dict(ok=ok, uavs=uavs, interrupted=report.interrupted, timed_out=report.timed_out,
                                    lost=list(report.lost), wall_s=round(report.wall_s, 3)), data), indent=2)
    if out_path is not None:
        Path(out_path).write_text(doc + "\n")
    if as_json:
        click.echo(doc)
    else:
        click.echo(f"{'drone':>5} {'sys_id':>6} {'predicted':>11} {'measured':>11} {'diff':>8}  state")
        for d in report.drones:
            diff = "-" if d.error_pct is None else f"{round(d.error_pct, 2) + 0.0:+.2f}%"  # no "-0.00%"
            state = d.error or ("landed" if d.landed else "returned" if d.returned else "not back")
            click.echo(f"{d.uav_id:>5} {d.sys_id:>6} {_fmt_s(d.predicted_s):>11} {_fmt_s(d.measured_s):>11} "
                       f"{diff:>8}  {state}")
        for line in sortie_lines(report.drones):
            click.echo(line)
        click.echo(f"wall time {report.wall_s:.1f} s")
        for line in energy_lines(report.drones):
            click.echo(line)
        print_data(data)
    print_shortfalls(data)
    if data is None and load_collection(plan_dir) is not None:
        click.echo("gcs: data not measured: no vehicle sent payload reports (NAMED_VALUE_FLOAT RX_MBIT; gcs sitl "
                   "--plan DIR simulates a payload radio)", err=True)
    for d in report.drones:
        if d.error:
            click.echo(f"gcs: error: {d.error}", err=True)
    if report.interrupted:
        click.echo("gcs: interrupted: the drones in the air were commanded to return to launch", err=True)
        sys.exit(EXIT_INTERRUPTED)
    if report.timed_out:
        click.echo(f"gcs: error: timed out after {timeout_s:g} s; the drones in the air were commanded to return",
                   err=True)
    failsafes = [d for d in report.drones if d.failsafe]
    for d in failsafes:
        click.echo(f"gcs: error: vehicle {d.sys_id} (drone {d.uav_id}): {d.failsafe}: its battery sent it home, "
                   "the mission was not completed", err=True)
    if not report.ok or failsafes:
        sys.exit(EXIT_VEHICLE)


def _ms(value):
    return None if value is None else round(value, 3)
