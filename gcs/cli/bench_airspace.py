"""``gcs bench airspace``: T around random keep-out zones against the zone-free plan, planning time, and proof
that every route is clear (``gcs.bench.airspace``)."""

from __future__ import annotations

import io
import json
import sys
from dataclasses import asdict

import click

from planner.model.params import DEFAULT_DATA_MBIT

from gcs.cli.options import NumberRange
from gcs.cli.sweep_options import backend_options, resolve_jobs
from gcs.errors import GcsInputError, report_input_errors


def _floats(text: str, flag: str) -> list[float]:
    try:
        out = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise GcsInputError(f"must be comma-separated numbers, not {text!r}", field=flag) from None
    if not out or any(not 0 < x < 1 for x in out):
        raise GcsInputError(f"needs fractions between 0 and 1, not {text!r}", field=flag)
    return out


@click.command()
@click.option("--coverage", default="0.05,0.1,0.2,0.3", show_default=True,
              help="Comma-separated fractions of the area the zones cover.")
@click.option("--seeds", type=click.IntRange(min=1), default=5, show_default=True, help="Instances per coverage.")
@click.option("--algorithms", default="GCS,FLY", show_default=True, help="Comma-separated planners.")
@click.option("--data-mbit", type=NumberRange(min=0), default=DEFAULT_DATA_MBIT, show_default=True,
              help="Data per sensor, megabits.")
@backend_options
@click.option("--json", "as_json", is_flag=True, help="Print every run and the summary as JSON.")
@report_input_errors
def airspace(coverage, seeds, algorithms, data_mbit, jobs, scheduler, as_json):
    """The paper's setting (100 sensors, 5 km x 5 km, 3 drones) with random keep-out zones."""
    from planner.algorithms import ALGORITHMS

    from gcs.bench.airspace import run_task, summary
    from gcs.bench.sweep import run_sweep

    covs = _floats(coverage, "--coverage")
    algs = [a.strip().upper() for a in algorithms.split(",") if a.strip()]
    bad = [a for a in algs if a not in ALGORITHMS]
    if bad or not algs:
        raise GcsInputError(f"unknown algorithm {bad[0] if bad else algorithms!r}; choose from {', '.join(ALGORITHMS)}",
                            field="--algorithms")
    jobs = resolve_jobs(jobs, scheduler)
    tasks = [(c, s, a, data_mbit) for c in covs for s in range(seeds) for a in algs]
    show = sys.stderr.isatty() and not as_json
    with click.progressbar(length=len(tasks), label="airspace", file=sys.stderr if show else io.StringIO()) as bar:
        runs = run_sweep(tasks, run_task, jobs=jobs, scheduler=scheduler, progress=bar.update)
    rows = summary(runs)
    if as_json:
        click.echo(json.dumps({"runs": [asdict(r) for r in runs], "summary": rows}, indent=2))
        return
    click.echo(f"{'cover':>5} {'meas':>5} {'zones':>5} {'alg':>5} {'T free s':>9} {'T zones s':>9} {'ratio':>6} "
               f"{'worst':>6} {'plan s':>7} {'+zones s':>8} {'skip':>4}  clear")
    for r in rows:
        click.echo(f"{r['coverage']:5.2f} {r['covered']:5.2f} {r['zones']:5.1f} {r['algorithm']:>5} "
                   f"{r['free_time_s']:9.1f} {r['zoned_time_s']:9.1f} {r['ratio_mean']:6.3f} {r['ratio_max']:6.3f} "
                   f"{r['free_plan_s']:7.2f} {r['zoned_plan_s']:8.2f} {r['skipped']:>4}  "
                   f"{'every leg' if r['all_clear'] else 'NO'}")
    if not all(r["all_clear"] for r in rows):
        sys.exit(3)
