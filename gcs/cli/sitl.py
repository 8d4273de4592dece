"""``gcs sitl``: simulated multirotors speaking MAVLink 2 on UDP (see ``sitl`` for the protocol details)."""

from __future__ import annotations

import logging
import math
import signal
import sys

import click

from gcs.cli.options import NumberRange, check_latitude_longitude, parse_udp_target, sys_id_option, uavs_option
from gcs.cli.sitl_radio import fit_radios, radio_options

__all__ = ["sitl", "parse_home"]

DEFAULT_HOME = (47.397742, 8.545594, 488.0)


def parse_home(text: str) -> tuple[float, float, float | None]:
    """``LAT,LON`` or ``LAT,LON,ALT`` (degrees, metres above mean sea level)."""
    try:
        values = [float(p) for p in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise click.BadParameter(f"expected LAT,LON[,ALT] in degrees (and metres), not {text!r}", param_hint="--home")
    check_latitude_longitude(values[0], values[1], "--home")
    return values[0], values[1], values[2] if len(values) == 3 else None


def _targets(ctx, param, values):
    return tuple(parse_udp_target(v) for v in values)


_DEFAULT_AIRFRAME = {"ardupilot": "ardupilot-copter", "px4": "px4-multicopter"}


def _battery_model(airframe, firmware, battery_wh, reserve):
    """sitl.battery.BatteryModel from a template's JSON file (sitl reads the file, not gcs's template code)."""
    from gcs.mission.templates import TEMPLATE_NAMES, templates_dir
    from sitl.battery import BatteryModel

    name = airframe or _DEFAULT_AIRFRAME[firmware]
    if name.lower() == "none":
        return None
    path = templates_dir() / f"{name}.json" if name in TEMPLATE_NAMES else name
    try:
        return BatteryModel.from_template(path, battery_wh, reserve)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--airframe") from None


@click.command()
@uavs_option(default=1, aliases=("-n", "--vehicles"), help="Number of simulated vehicles.")
@sys_id_option("System ids of the vehicles. Default: 1..K.")
@click.option("--home", "home_text", metavar="LAT,LON[,ALT]",
              help="Home (take-off point) of every vehicle. Default: each vehicle starts at 47.397742,8.545594 "
                   "and, while landed and disarmed, moves to the home of every mission it is given.")
@click.option("--speedup", type=NumberRange(min=0.001), default=1.0, show_default=True,
              help="Simulated seconds per wall-clock second.")
@click.option("--capacity", type=click.IntRange(1, 65535), default=500, show_default=True,
              help="Mission items a vehicle stores; more get MAV_MISSION_NO_SPACE.")
@click.option("--firmware", type=click.Choice(["ardupilot", "px4"]), default="ardupilot", show_default=True,
              help="Autopilot the vehicles pretend to be (HEARTBEAT, modes, seq 0 = home on ArduPilot).")
@click.option("--speed", "speed_mps", type=NumberRange(min=0.1), default=None,
              help="Cruise-speed parameter (m/s): the speed until a DO_CHANGE_SPEED and of the RTL return. "
                   "Default: the firmware's (ArduCopter WPNAV_SPEED 10, PX4 MPC_XY_CRUISE 5).")
@click.option("--connection", "--connect", "targets", multiple=True, metavar="udpout://HOST:PORT", callback=_targets,
              help="Send to this ground station (repeatable) instead of udpout://127.0.0.1:14540 and "
                   "udpout://127.0.0.1:14550 (--connect udp:HOST:PORT: old spelling, still accepted).")
@click.option("--port-base", type=click.IntRange(0, 65000), default=14600, show_default=True,
              help="Vehicle with system id S listens on UDP PORT_BASE+S (0: any free port).")
@click.option("--airframe", metavar="TEMPLATE|PATH",
              help="Mission template whose energy block is the simulated airframe and battery. Default: the "
                   "firmware's (ardupilot-copter, px4-multicopter); 'none': no battery simulated.")
@click.option("--battery-wh", type=NumberRange(min=0, min_open=True), metavar="WH",
              help="Battery energy, Wh. Default: the airframe template's energy.battery_wh.")
@click.option("--reserve", type=NumberRange(min=0, max=1, max_open=True), metavar="FRACTION",
              help="Failsafe RTL when this fraction is left. Default: the template's energy.reserve_fraction.")
@click.option("--battery-swap-s", "battery_swap_s", type=NumberRange(min=0), default=60.0, show_default=True,
              metavar="S", help="Simulated seconds a vehicle stands landed and disarmed before its used pack is "
                                "swapped for a full one (the operator's swap between sorties); inf: never.")
@click.option("--loss", type=NumberRange(0.0, 1.0, max_open=True), default=0.0, show_default=True,
              help="Telemetry radio: fraction of MAVLink datagrams lost, each way, independently (seeded by --seed).")
@click.option("--latency-ms", type=NumberRange(min=0.0), default=0.0, show_default=True,
              help="Telemetry radio: one-way delay added to every datagram (ms).")
@click.option("--baud", type=click.IntRange(min=300), default=None,
              help="Telemetry radio: serial byte rate (bits/s, 10 bits a byte) each way, e.g. 57600 for SiK. "
                   "Default: no limit.")
@radio_options
def sitl(uavs, sys_ids, home_text, speedup, capacity, firmware, speed_mps, targets, port_base, airframe, battery_wh,
         reserve, battery_swap_s, loss, latency_ms, baud, **radio):
    """Start simulated multirotors until Ctrl-C.

    Each vehicle sends MAVLink 2 from its own UDP port to 127.0.0.1:14540 (gcs upload / gcs fly listen
    there with udpin://0.0.0.0:14540) and to 127.0.0.1:14550 (QGroundControl's default), and answers any
    address that talks to it.
    """
    from sitl.fleet import make_fleet
    from sitl.link import DEFAULT_TARGETS
    from sitl.radio_link import RadioModel
    from sitl.vehicle import VehicleConfig

    source = click.get_current_context().get_parameter_source("uavs")
    if sys_ids and source is not click.core.ParameterSource.DEFAULT and len(sys_ids) != uavs:
        raise click.BadParameter(f"{len(sys_ids)} system ids for {uavs} vehicles", param_hint="--sys-id")
    sys_ids = list(sys_ids) if sys_ids else list(range(1, uavs + 1))
    lat, lon, alt = parse_home(home_text) if home_text else DEFAULT_HOME
    if port_base and port_base + max(sys_ids) > 65535:
        raise click.BadParameter("PORT_BASE + system id exceeds 65535", param_hint="--port-base")
    config = VehicleConfig(firmware=firmware, home_lat_deg=lat, home_lon_deg=lon,
                           home_alt_amsl_m=DEFAULT_HOME[2] if alt is None else alt, capacity=capacity,
                           default_speed_mps=speed_mps, auto_home=not home_text,
                           battery=_battery_model(airframe, firmware, battery_wh, reserve),
                           battery_swap_s=battery_swap_s)
    try:
        link_model = RadioModel(loss=loss, latency_s=latency_ms / 1000.0, baud=baud, seed=radio["radio_seed"])
        fleet = make_fleet(sys_ids, config, speedup, tuple(targets) or DEFAULT_TARGETS, port_base=port_base,
                           radio=link_model)
    except OSError as exc:
        click.echo(f"gcs: error: cannot open the vehicles' UDP ports (--port-base {port_base}): {exc}",
                   err=True)
        raise SystemExit(2)
    try:
        radio_line = fit_radios(fleet.vehicles, **radio)
    except click.BadParameter:
        fleet.stop()
        raise

    sitl_log = logging.getLogger("sitl")
    if sitl_log.getEffectiveLevel() > logging.INFO:  # what each vehicle receives is the point of this command
        sitl_log.setLevel(logging.INFO)
        if not logging.getLogger().handlers:
            logging.basicConfig(format="%(levelname)s %(name)s: %(message)s")

    def stop(signum, frame):
        fleet.request_stop()

    # Installed before anything is printed (a script may signal as soon as it reads the first line), and
    # SIGINT explicitly: a shell starts `gcs sitl ... &` with SIGINT ignored, so `kill -INT` would do nothing.
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        sends_to = ", ".join(f"{h}:{p}" for h, p in (tuple(targets) or DEFAULT_TARGETS))
        for link, members in fleet.members:
            for v in members:
                click.echo(f"vehicle sys_id={v.sys_id} {firmware} udp 0.0.0.0:{link.port} -> {sends_to}")
        where = "" if home_text else " (until a mission gives another)"
        link_text = "" if link_model.ideal else (
            f", telemetry radio loss {loss:g} each way, latency {latency_ms:g} ms, "
            f"{'no byte limit' if baud is None else f'{baud} baud'}, seed {link_model.seed}")
        click.echo(f"home {lat:.7f},{lon:.7f} alt {config.home_alt_amsl_m:g} m{where}, speedup {speedup:g}, "
                   f"capacity {capacity}{link_text}; Ctrl-C stops")
        if config.battery is not None:
            b = config.battery
            swap = "never swapped" if battery_swap_s == float("inf") else f"swapped {battery_swap_s:g} s after landing"
            click.echo(f"battery {b.battery_wh:g} Wh, failsafe RTL at {b.reserve_fraction:.0%} (airframe "
                       f"{airframe or _DEFAULT_AIRFRAME[firmware]}), {swap}")
        if radio_line:
            click.echo(radio_line)
        sys.stdout.flush()
        fleet.run()
    except KeyboardInterrupt:
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        fleet.stop()
    click.echo("stopped", err=True)
