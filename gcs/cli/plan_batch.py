"""``gcs plan-batch DIR_OR_GLOB``: plan many sensor files, one mission folder each, plus summary.csv
(``gcs.mission.batch``)."""

from __future__ import annotations

import functools
import sys

import click

from gcs.cli.options import json_option, uavs_option
from gcs.cli.plan import planning_options
from gcs.cli.sweep_options import backend_options, resolve_jobs
from gcs.errors import EXIT_INPUT, exit_with, report_input_errors


@click.command("plan-batch")
@click.argument("dir_or_glob")
@uavs_option()
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Folder for one mission folder per sensor file (OUT/<file stem>/) and summary.csv.")
@planning_options
@(lambda fn: backend_options(fn, what="sensor files"))
@json_option("Print the summary rows as JSON.")
@report_input_errors
def plan_batch(dir_or_glob, uavs, out_dir, data_mbit, algorithm, seed, time_budget, template, jobs, scheduler,
               as_json):
    """Plan every sensor file in a folder (or matching a glob such as 'fields/*.csv') with K drones: one mission
    folder per file and OUT/summary.csv (file, n, k, T, T/LB, plan time, checks ok, error). A bad file is
    reported in the summary with its error and does not stop the others; the exit code is then 2."""
    import json
    from dataclasses import asdict

    from gcs.mission.batch import find_sensor_files, plan_batch as run
    from gcs.mission.planning import PlanOptions

    jobs = resolve_jobs(jobs, scheduler)
    options = PlanOptions(uavs=uavs, data_mbit=data_mbit, algorithm=algorithm, seed=seed, template=template,
                          time_budget_s=time_budget)
    go = functools.partial(run, dir_or_glob, out_dir, options, jobs=jobs, scheduler=scheduler)
    if sys.stderr.isatty() and not as_json:
        with click.progressbar(length=len(find_sensor_files(dir_or_glob)), label="plan-batch",
                               file=sys.stderr) as bar:
            rows, summary = go(progress=bar.update)
    else:
        rows, summary = go()
    if as_json:
        click.echo(json.dumps({"summary": str(summary), "rows": [asdict(r) for r in rows]}, indent=2))
    else:
        width = max(len(r.file) for r in rows)
        click.echo(f"{'file':<{width}} {'n':>7} {'k':>3} {'T s':>9} {'T/LB':>6} {'plan s':>7} checks")
        for r in rows:
            if r.ok:
                click.echo(f"{r.file:<{width}} {r.n:>7} {r.k:>3} {r.completion_time_s:9.1f} "
                           f"{r.ratio_to_bound or float('nan'):6.2f} {r.plan_time_s:7.2f} "
                           f"{'ok' if r.checks_ok else 'FAILED'}")
            else:
                click.echo(f"{r.file:<{width}} error: {r.error}")
    failed = [r for r in rows if not r.ok]
    written = len(rows) - len(failed)
    click.echo(f"gcs: wrote {written} mission folder{'' if written == 1 else 's'} and {summary}", err=True)
    if failed:
        exit_with(f"{len(failed)} of {len(rows)} files not planned (first: {failed[0].error}); see {summary}",
                  EXIT_INPUT)
