"""``gcs plan SENSORS``: plan a multi-UAV data-collection mission and write its mission folder."""

from __future__ import annotations

import sys

import click

from planner.algorithms import ALGORITHMS, DEFAULT_ALGORITHM
from planner.model.params import DEFAULT_DATA_MBIT

from gcs.cli.options import NumberRange, MAX_SYS_ID, json_option, parse_pair, seed_option, sys_id_option
from gcs.errors import GcsInputError, report_input_errors
from gcs.parallel import check_backend
from gcs.mission.templates import TEMPLATE_NAMES

__all__ = ["plan", "planning_options"]


class _OrAuto(click.ParamType):
    """A number (``cast``, at least ``low``) or the word ``auto``."""

    def __init__(self, cast, low, name):
        self.cast, self.low, self.name = cast, low, name

    def convert(self, value, param, ctx):
        if isinstance(value, str) and value.strip().lower() == "auto":
            return "auto"
        try:
            v = self.cast(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not {self.name} or 'auto'", param, ctx)
        if not (v >= self.low if self.cast is int else v > self.low):
            self.fail(f"{value!r} must be {'at least' if self.cast is int else 'above'} {self.low}", param, ctx)
        return v


_COUNT_OR_AUTO = _OrAuto(int, 1, "a whole number")  # like gcs.cli.options.uavs_option, plus "auto"
_SPEED_OR_AUTO = _OrAuto(float, 0, "a number")


def planning_options(fn):
    """--data-mbit, --algorithm, --seed, --time-budget, --template: what plans a field (plan and plan-batch)."""
    for option in reversed((
        click.option("--data-mbit", type=NumberRange(min=0), default=DEFAULT_DATA_MBIT, show_default=True,
                     help="Data per sensor (megabits) for sensors whose file gives none."),
        click.option("--algorithm", type=click.Choice(list(ALGORITHMS), case_sensitive=False),
                     default=DEFAULT_ALGORITHM, show_default=True, help="Planner."),
        seed_option("Random seed (plans are reproducible)."),
        click.option("--time-budget", type=NumberRange(min=0, min_open=True), metavar="SECONDS",
                     help="Wall-clock budget for planners that can use more time. Default: the planner's own effort."),
        click.option("--template", default="ardupilot-copter", show_default=True, metavar="NAME|PATH",
                     help=f"Mission template: {', '.join(TEMPLATE_NAMES)}, or a JSON or TOML file."),
    )):
        fn = option(fn)
    return fn


def backend_options_for_sectors(fn):
    """--jobs/--scheduler: where the sectors of a large field (one per drone) are planned."""
    from gcs.cli.sweep_options import backend_options

    return backend_options(fn, what="sectors of a large field (one per drone, above 400 sensors)",
                           jobs_default="1, in this process")


@click.command("plan")
@click.argument("sensors", type=click.Path(dir_okay=False), required=False)
@click.option("-k", "--uavs", type=_COUNT_OR_AUTO, default="3", show_default=True, metavar="K|auto",
              help="Number of drones, or 'auto': the fewest (up to --max-uavs) that finish on one battery each.")
@click.option("--max-uavs", type=click.IntRange(1, MAX_SYS_ID), default=10, show_default=True,
              help="Most drones --uavs auto (and the refusal's suggestion) may use.")
@click.option("--home", metavar="LAT,LON",
              help="Launch point (X,Y metres for x/y input). Default: centre of the sensors' bounding box.")
@click.option("--radius", type=NumberRange(min=0, min_open=True), metavar="M",
              help="Communication radius r in metres. Default: from Eqs. (11)-(12) at the mission altitude.")
@click.option("--altitude", type=NumberRange(min=0, min_open=True), metavar="M",
              help="Mission altitude above home, metres. Default: the template's.")
@click.option("--speed", type=_SPEED_OR_AUTO, metavar="M/S|auto",
              help="Ground speed, m/s, or 'auto': the speed with the shortest completion time within the battery. "
                   "Default: the template's cruise speed; at most its maximum.")
@click.option("--battery-wh", type=NumberRange(min=0, min_open=True), metavar="WH",
              help="Battery energy per drone, Wh. Default: the template's energy.battery_wh.")
@click.option("--reserve", type=NumberRange(min=0, max=1, max_open=True), metavar="FRACTION",
              help="Fraction of the battery never planned into. Default: the template's energy.reserve_fraction.")
@click.option("--max-sorties", type=click.IntRange(min=1), metavar="N",
              help="Most sorties (batteries) per drone; a mission that needs more is refused. Default: as needed.")
@click.option("--force", is_flag=True,
              help="Write the plan even when it fails its checks (battery, data, one drone per sensor, visits, "
                   "speed/depot/altitude); plan.json then says checks ok: false.")
@planning_options
@sys_id_option("MAVLink system id of each drone, in drone order. Default: 1..k.")
@click.option("--visit-all", is_flag=True,
              help="Every sensor is a stop (hover_s column = hover time there; else its data at R(H)).")
@click.option("--rate-model", type=click.Choice(["ergodic", "outage"]), help="Link rate model. Default: ergodic.")
@click.option("--outage-eps", type=NumberRange(0, 1, min_open=True, max_open=True), metavar="P",
              help="Outage probability for --rate-model outage (only with it). Default: 0.01.")
@click.option("--margin", type=NumberRange(min=0, max=10), default=0.0, show_default=True, metavar="FRACTION",
              help="Fading margin: plan to collect this fraction more than each sensor holds (0.2 = 20 %).")
@click.option("--revisit", type=click.Path(dir_okay=False), metavar="FLY.json",
              help="Plan a second pass for the sensors a flight left short (gcs fly --json output; instead of "
                   "SENSORS). Default: none.")
@click.option("--d-min", type=NumberRange(min=0), metavar="M",
              help="Minimum distance between drones for the separation check. Default: Table 3's 100 m.")
@click.option("--d-min-vertical", type=NumberRange(min=0, min_open=True), metavar="M",
              help="Vertical separation that counts instead of --d-min between drones at different heights; "
                   "also the spacing of the altitude layers. Default: 10 m.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="mission", show_default=True,
              help="Output folder.")
@click.option("--plot", is_flag=True, help="Also write plan.png (needs matplotlib).")
@click.option("--no-fly", "no_fly", multiple=True, type=click.Path(dir_okay=False), metavar="ZONES.geojson",
              help="Keep-out zones (GeoJSON Polygon/MultiPolygon features, optional 'name'). Repeatable.")
@click.option("--fence", type=click.Path(dir_okay=False), metavar="AREA.geojson",
              help="Operating area (one GeoJSON Polygon) every route stays inside. Default: none (unbounded).")
@click.option("--zone-buffer", "zone_buffer", type=NumberRange(min=0), metavar="METRES",
              help="Distance kept from every zone edge and from the fence. Default: 20 m.")
@click.option("--skip-unreachable", is_flag=True,
              help="Plan without sensors no allowed point serves (listed in plan.json) instead of refusing.")
@click.option("--map", "write_map", is_flag=True,
              help="Also write plan.html, a self-contained map (folium; needs a local Leaflet, see README).")
@json_option("Print plan.json to stdout instead of the table.")
@backend_options_for_sectors
@report_input_errors
def plan(sensors, uavs, max_uavs, home, radius, altitude, speed, battery_wh, reserve, max_sorties, force, data_mbit,
         algorithm, seed, time_budget, template, sys_ids, visit_all, rate_model, outage_eps, margin, revisit, d_min,
         d_min_vertical, out_dir, plot, as_json, no_fly, fence, zone_buffer, skip_unreachable, write_map, jobs, scheduler):
    """Plan missions for SENSORS (CSV or GeoJSON) and write uav-<i>.plan, uav-<i>.waypoints, plan.json and
    plan.geojson into the output folder."""
    from gcs.mission.planning import PlanOptions, plan_mission
    from gcs.mission.plan_json import dumps
    from gcs.cli.table import plan_table

    options = PlanOptions(
        uavs=uavs, home=parse_pair(home, "--home"), radius_m=radius, altitude_m=altitude, speed_mps=speed,
        data_mbit=data_mbit, algorithm=algorithm, seed=seed, template=template, sys_ids=sys_ids,
        visit_all=visit_all, time_budget_s=time_budget, rate_model=rate_model, outage_eps=outage_eps,
        d_min_m=d_min, d_min_vertical_m=d_min_vertical, plot=plot, no_fly=tuple(no_fly), fence=fence,
        zone_buffer_m=zone_buffer, skip_unreachable=skip_unreachable, map=write_map, battery_wh=battery_wh,
        reserve=reserve, max_sorties=max_sorties, max_uavs=max_uavs, force=force, margin=margin, jobs=jobs,
        scheduler=scheduler,
    )
    check_backend(jobs, scheduler)
    note = lambda text: click.echo(f"gcs: {text}", err=True)  # noqa: E731
    if revisit is not None:
        from gcs.mission.revisit import plan_revisit

        if sensors is not None:
            raise GcsInputError("give either SENSORS or --revisit FLY.json, not both", field="--revisit")
        planned = plan_revisit(revisit, out_dir, options, note=note)
    elif sensors is None:
        raise GcsInputError("missing: a sensor file (CSV or GeoJSON), or --revisit FLY.json", field="SENSORS")
    else:
        with _TerminalBar("--speed auto" if options.speed_mps == "auto" else "--uavs auto") as progress:
            planned = plan_mission(sensors, out_dir, options, note=note, progress=progress)
    for w in planned.warnings:
        click.echo(f"gcs: warning: {w}", err=True)
    for f in planned.checks.failures:  # only with --force: otherwise plan_mission refused
        click.echo(f"gcs: warning: check failed, written anyway (--force): {f}", err=True)
    if as_json:
        click.echo(dumps(planned.document), nl=False)
    else:
        click.echo(plan_table(planned.document))
    click.echo(f"gcs: wrote {out_dir}/", err=True)


class _TerminalBar:
    """``progress(done, total)`` as a click progress bar on stderr when it is a terminal (nothing when piped);
    the bar is drawn from the first call, when the total is known, and closed at the last or on leaving."""

    def __init__(self, label: str):
        self.label, self.bar = label, None

    def __enter__(self):
        return self if sys.stderr.isatty() else None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            self.bar = click.progressbar(length=total, label=self.label, file=sys.stderr)
            self.bar.__enter__()
        self.bar.update(done - self.bar.pos)
        if done >= total:
            self._close()

    def _close(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
            self.bar = None

    def __exit__(self, *exc) -> None:
        self._close()
