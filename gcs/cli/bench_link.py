"""``gcs bench link``: upload, verify and fly start over a lossy telemetry radio (see ``gcs.bench.link``)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import click

from gcs.bench.link import DEFAULT_JOBS, VIAS
from gcs.vehicle.upload import DEFAULT_RETRY_TIMEOUT_S, DEFAULT_TIMEOUT_S
from gcs.cli.options import NumberRange, json_option
from gcs.errors import report_input_errors


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(",") if v.strip())


def _check_grid(grid: dict) -> None:
    """Every value of the grid in its range, refused in one line naming the option before any run starts (a
    loss of 2 used to end in a traceback from the radio, after the first vehicles had started)."""
    for loss in grid["--loss"]:
        if not 0.0 <= loss < 1.0:
            raise click.BadParameter(f"a loss fraction is in [0, 1), not {loss:g}", param_hint="--loss")
    for n in grid["--items"]:
        if n != int(n) or not 1 <= n <= _MAX_ITEMS:
            raise click.BadParameter(f"a mission size is a whole number of items in 1..{_MAX_ITEMS}, not {n:g}",
                                     param_hint="--items")
    for b in grid["--baud"]:
        if b != int(b) or b < 0:
            raise click.BadParameter(f"a byte rate is a whole number of bits/s >= 0 (0 = no limit), not {b:g}",
                                     param_hint="--baud")


#: The simulated vehicle's default mission capacity (gcs sitl --capacity): a larger mission gets NO_SPACE.
_MAX_ITEMS = 500


@click.command()
@click.option("--loss", "losses", default="0,0.1,0.2,0.3", show_default=True,
              help="Loss fractions each way to try, comma-separated.")
@click.option("--items", "items", default="10,50", show_default=True,
              help="Mission sizes (MAVLink items) to try, comma-separated (1-500).")
@click.option("--baud", "bauds", default="57600", show_default=True,
              help="Radio byte rates (bits/s) to try, comma-separated; 0 = no limit.")
@click.option("--firmware", type=click.Choice(["ardupilot", "px4"]), default="ardupilot", show_default=True,
              help="Autopilot the simulated vehicle is.")
@click.option("--runs", type=click.IntRange(1, 10000), default=1, show_default=True,
              help="Runs per case and method (--runs 100 for the 99 % figure).")
@click.option("--method", "methods", multiple=True, type=click.Choice(["ours", "mavsdk", "start"]),
              help="Methods to measure (repeatable). Default: all three.")
@click.option("--timeout", "timeout_s", type=NumberRange(min=1.0), default=DEFAULT_TIMEOUT_S, show_default=True,
              help="gcs upload's --timeout for each transfer.")
@click.option("--retry-timeout", "retry_timeout_s", type=NumberRange(min=0.01), default=DEFAULT_RETRY_TIMEOUT_S,
              show_default=True, help="gcs upload's --retry-timeout (the verifying download's MAVSDK timeout).")
@click.option("--via", type=click.Choice(VIAS), default="radio", show_default=True,
              help="What drops the packets: gcs sitl's telemetry radio (--baud applies), or an external UDP "
                   "relay (loss only, no byte limit).")
@click.option("--jobs", type=click.IntRange(1, 64), default=None,
              help=f"Runs at a time, each with its own vehicle, radio and ports (runs wait on the radio, not "
                   f"the CPU; default {DEFAULT_JOBS}). Not with --scheduler.")
@click.option("--scheduler", metavar="ADDRESS",
              help="Run the runs on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786; needs the "
                   "'cluster' extra). Default: none, run locally (--jobs).")
@click.option("--seed", type=int, default=0, show_default=True, help="Run r uses radio seed SEED + r.")
@json_option("Print the rows as JSON.")
@report_input_errors
def link(losses, items, bauds, firmware, runs, methods, timeout_s, retry_timeout_s, via, jobs, scheduler, seed,
         as_json):
    """Success rate and median/worst time of verified uploads (ours beside MAVSDK's defaults) and of the
    fly start, against loss, mission size and baud, on gcs sitl's telemetry radio."""
    from gcs.bench.link import LinkCase, run_link_bench
    from gcs.parallel import check_backend

    check_backend(jobs, scheduler)  # one line naming --jobs or --scheduler, before any run starts
    if scheduler is None:
        jobs = jobs or DEFAULT_JOBS

    grid = {}
    for hint, text in (("--loss", losses), ("--items", items), ("--baud", bauds)):
        try:
            grid[hint] = _floats(text)
        except ValueError:
            raise click.BadParameter(f"expected comma-separated numbers, not {text!r}", param_hint=hint) from None
        if not grid[hint]:
            raise click.BadParameter("give at least one value", param_hint=hint)
    _check_grid(grid)
    cases = [LinkCase(loss, int(n), int(b) or None, firmware) for loss in grid["--loss"]
             for n in grid["--items"] for b in grid["--baud"]]
    with tempfile.TemporaryDirectory() as tmp:
        rows = run_link_bench(cases, runs=runs, methods=methods or ("ours", "mavsdk", "start"),
                              timeout_s=timeout_s, seed=seed, workdir=Path(tmp), jobs=jobs, via=via,
                              scheduler=scheduler,
                              retry_timeout_s=retry_timeout_s, progress=lambda line: click.echo(line, err=True))
    if as_json:
        click.echo(json.dumps([dict(method=r.method, loss=r.case.loss, items=r.case.items, baud=r.case.baud,
                                    firmware=r.case.firmware, runs=r.runs, ok=r.ok, false_ok=r.false_ok,
                                    median_s=r.median_s, worst_s=r.worst_s, uploads=r.uploads,
                                    downloads=r.downloads, via=via, jobs=jobs, scheduler=scheduler,
                                    timeout_s=timeout_s)
                               for r in rows], indent=2))
        return
    click.echo(f"{'method':<7} {'loss':>5} {'items':>5} {'baud':>6} {'ok':>9} {'false ok':>8} {'median s':>9} "
               f"{'worst s':>8} {'up/down':>9}")
    for r in rows:
        fmt = lambda v: "-" if v is None else f"{v:.1f}"  # noqa: E731
        click.echo(f"{r.method:<7} {r.case.loss:>5g} {r.case.items:>5} {r.case.baud or '-':>6} "
                   f"{r.ok:>4}/{r.runs:<4} {r.false_ok:>8} {fmt(r.median_s):>9} {fmt(r.worst_s):>8} "
                   f"{f'{r.uploads}/{r.downloads}':>9}")
