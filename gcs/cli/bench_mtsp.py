"""``gcs bench mtsp``: routing quality on min-max mTSP benchmark instances (``gcs.bench.mtsp``)."""

from __future__ import annotations

import json
import sys

import click

from gcs.cli.options import NumberRange
from gcs.errors import GcsInputError, report_input_errors


@click.command()
@click.option("--time-budget", "budget", type=NumberRange(min=0, min_open=True), default=10.0,
              show_default=True, help="Seconds per instance.")
@click.option("--algorithm", default=None, help="Planner to test (default: the default planner).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the router's random choices.")
@click.option("--only", default="", help="Comma-separated instance names (default: all).")
@click.option("--ortools/--no-ortools", default=True, show_default=True,
              help="Also run OR-Tools with the same time limit when it is installed.")
@click.option("--iterations", type=click.IntRange(min=1), default=None,
              help="Run the router alone with this many annealing iterations instead of the clock: reproducible "
                   "on any machine and load (default: the --time-budget through the planner).")
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@report_input_errors
def mtsp(budget, algorithm, seed, only, ortools, iterations, as_json):
    """Longest-route gap to best-known on min-max mTSP benchmark instances."""
    from gcs.bench.mtsp import mtsp_row, select_cases
    from planner.algorithms import ALGORITHMS, DEFAULT_ALGORITHM

    if algorithm is not None and iterations is not None:
        raise GcsInputError("--iterations runs the router alone, without a planner: leave out --algorithm",
                            field="--algorithm")
    alg = (algorithm or DEFAULT_ALGORITHM).upper()
    if alg not in ALGORITHMS:
        raise GcsInputError(f"unknown planner {algorithm!r}; choose from {', '.join(ALGORITHMS)}", field="--algorithm")
    cases = select_cases(only)
    rows = []
    show = sys.stderr.isatty() and not as_json
    bar = click.progressbar(length=len(cases), label="mtsp", file=sys.stderr) if show else None
    for case in cases:  # one at a time: every case has its own time budget, and a shared core would cut it
        rows.append(mtsp_row(case, alg, budget, seed, ortools, iterations))
        if bar:
            bar.update(1)
    if bar:
        bar.render_finish()
    if as_json:
        click.echo(json.dumps({"time_budget_s": budget, "iterations": iterations, "rows": rows}, indent=2))
        return
    click.echo(f"{'instance':>10} {'m':>2} {'longest':>10} {'best-known':>11} {'gap':>7} {'time s':>7} {'cpu s':>6} "
               f"{'load':>5} {'OR-Tools':>9}")
    for r in rows:
        if r["best_known"]:
            bk = f"{r['best_known']:11.2f}"
        elif r["listed_unverified"] is not None:
            bk = f"{'(' + format(r['listed_unverified'], '.2f') + ')':>11}"
        else:  # a case with no reference yet: our longest route alone
            bk = f"{'-':>11}"
        gap = f"{r['gap_pct']:+6.2f}%" if r["gap_pct"] is not None else f"{'-':>7}"
        ort = f"{r['ortools_longest']:9.2f}" if r["ortools_longest"] is not None else f"{'-':>9}"
        load = f"{r['load']:5.2f}" if r["load"] is not None else f"{'-':>5}"
        click.echo(f"{r['instance']:>10} {r['m']:>2} {r['longest_route']:10.2f} {bk} {gap} {r['plan_time_s']:7.2f} "
                   f"{r['cpu_s']:6.2f} {load} {ort}")
    gaps = [r["gap_pct"] for r in rows if r["gap_pct"] is not None]
    if gaps:
        click.echo(f"mean gap {sum(gaps) / len(gaps):+.2f}% over {len(gaps)} verified cases, worst {max(gaps):+.2f}%; "
                   "values in parentheses are listed but unverified, - has no reference")
