"""``gcs bench compare``: FLY, FHF, SHP+LP and the default planner on the paper's Figure 5-8 instances, plus a data-size
sweep (``gcs.bench.compare``)."""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path

import click

from gcs.cli.options import NumberRange
from gcs.cli.sweep_options import resolve_jobs, sweep_options
from gcs.errors import report_input_errors


def table(rows, label: str) -> str:
    head = (f"{label:>8} {'algorithm':>9} {'runs':>5} {'mean T s':>9} {'vs FLY':>8} {'T/LB':>6} "
            f"{'plan s':>7} {'worst vs FLY':>12} {'worse':>5}")
    lines = [head]
    for r in rows:
        lines.append(f"{r['figure']:>8} {r['algorithm']:>9} {r['runs']:>5} {r['mean_T_s']:9.1f} "
                     f"{r['vs_ref_pct']:+7.1f}% {r['T_over_LB']:6.2f} {r['plan_time_s']:7.2f} "
                     f"{r['worst_vs_ref_pct']:+11.1f}% {r['worse_than_ref']:>5}")
    return "\n".join(lines)


def _sizes(text):
    """--data-sizes MBIT,MBIT -> the data sweep's sizes (Mbit per sensor); the default sweep when not given."""
    from gcs.bench.compare import DATA_SWEEP_MBIT
    from gcs.errors import GcsInputError

    if text is None:
        return DATA_SWEEP_MBIT
    try:
        sizes = tuple(dict.fromkeys(float(v) for v in text.split(",") if v.strip()))
    except ValueError:
        raise GcsInputError(f"expected comma-separated numbers, not {text!r}", field="--data-sizes") from None
    bad = [s for s in sizes if not (s > 0 and s < float("inf"))]
    if not sizes or bad:
        what = f"{bad[0]:g} Mbit is not a positive data size" if bad else "no data size given"
        raise GcsInputError(what, field="--data-sizes")
    return sizes


def _values(text, figs, figures):
    """--values X,Y -> a set of sweep values, each swept by at least one chosen figure; None when not given."""
    from gcs.errors import GcsInputError

    if text is None:
        return None
    try:
        vals = {float(v) for v in text.split(",") if v.strip()}
    except ValueError:
        raise GcsInputError(f"expected comma-separated numbers, not {text!r}", field="--values") from None
    swept = {float(x) for f in figs for x in figures[f].xs}
    stray = sorted(vals - swept)
    if not vals or stray:
        what = f"{stray[0]:g} is not" if stray else "no value is"
        raise GcsInputError(f"{what} a sweep value of figure(s) {', '.join(map(str, figs))}", field="--values")
    return vals


@click.command()
@click.option("--seeds", type=click.IntRange(1, 1000), default=5, show_default=True,
              help="Random instances per sweep value (seeds 0..N-1).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="bench-out", show_default=True,
              help="Folder for compare.csv, compare_data.csv and compare.png.")
@click.option("--figures", default="5,6,7,8", show_default=True, help="Comma-separated paper figures to run.")
@click.option("--values", "values_text", metavar="X,Y",
              help="Only these sweep values of the chosen figures (e.g. 10,20 sensors in Figure 5). Default: all.")
@click.option("--data-sweep/--no-data-sweep", default=True, show_default=True,
              help="Also sweep the data per sensor (1-100 Mbit) at n = 120, k = 3.")
@click.option("--flight/--no-flight", default=True, show_default=True,
              help="Also plan Figure 5's n = 60 fields on every shipped template: T in the idealised model beside "
                   "T of the flight-true missions.")
@click.option("--data-sizes", "sizes_text", metavar="MBIT,MBIT",
              help="Data per sensor (Mbit) of the data sweep. Default: 1,5,10,20,50,100.")
@click.option("--time-budget", "budget_s", type=NumberRange(min=0, min_open=True), default=None,
              help="Also run GCS with this --time-budget (s) on every instance, reported as GCS@Ns beside the "
                   "default GCS. Default: not run.")
@sweep_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@report_input_errors
def compare(seeds, out_dir, figures, values_text, data_sweep, flight, sizes_text, budget_s, jobs, scheduler, resume,
            as_json):
    """FLY, FHF, SHP+LP and the default planner on the paper's Figure 5-8 settings, plus a data-size sweep.

    OR-Tools has no model of hovering and fly-collection, so it is compared on routing alone: gcs bench mtsp."""
    from gcs.bench import compare as bc
    from gcs.bench import paper as bp
    from gcs.bench.plot import plot_compare
    from planner.algorithms import DEFAULT_ALGORITHM
    from planner.model.params import DEFAULT_DATA_MBIT

    try:
        figs = tuple(int(f) for f in figures.split(",") if f.strip())
    except ValueError:
        raise click.BadParameter(f"must be comma-separated numbers, not {figures!r}", param_hint="--figures")
    bad = [f for f in figs if f not in bp.FIGURES]
    if bad:
        raise click.BadParameter(f"unknown figure {bad[0]}; choose from 5, 6, 7, 8", param_hint="--figures")
    values = _values(values_text, figs, bp.FIGURES)
    budgeted = f"GCS@{budget_s:g}s" if budget_s is not None else None
    algorithms = tuple(dict.fromkeys(("FLY", "FHF", bc.BASELINE, bc.BASELINE_AP, DEFAULT_ALGORITHM, "GCS")
                                     + ((budgeted,) if budgeted else ())))
    jobs = resolve_jobs(jobs, scheduler)
    sweep_mb = _sizes(sizes_text) if data_sweep else ()
    fig_tasks, data_tasks = bc.compare_tasks(seeds, algorithms, figs, sweep_mb, DEFAULT_DATA_MBIT, values)
    run = functools.partial(bc.run_compare, seeds, algorithms, figs, sweep_mb, DEFAULT_DATA_MBIT, jobs,
                            scheduler=scheduler, out_dir=out_dir, resume=resume, values=values)
    if sys.stderr.isatty() and not as_json:
        with click.progressbar(length=len(fig_tasks) + len(data_tasks), label="compare", file=sys.stderr) as bar:
            res = run(bar.update)
    else:
        res = run()
    runs, sweep, csv_path, data_path = res.runs, res.sweep, res.csv_path, res.data_csv_path
    png = plot_compare(runs, {f: s.label for f, s in bp.FIGURES.items()}, Path(out_dir) / "compare.png")
    rows, data_rows = bc.compare_rows(runs), bc.compare_rows(sweep)
    overall = bc.compare_rows([bc.as_all(r) for r in runs])
    per_data = bc.baseline_rows(sweep, key=lambda r: r.figure)
    per_k = bc.baseline_rows([r for r in runs if r.figure == 6], key=lambda r: int(r.x))
    per_fig = bc.baseline_rows(runs, key=lambda r: r.figure)
    # how much of GCS's gain is the discretisation: SHP+LP re-allocated on GCS's adaptive pieces
    ap_rows = {"gcs_per_data_mbit": bc.baseline_rows(sweep, key=lambda r: r.figure, baseline=bc.BASELINE_AP),
               "ap_per_data_mbit": bc.baseline_rows(sweep, key=lambda r: r.figure, algorithm=bc.BASELINE_AP)}
    budget_rows = {} if not budgeted else {
        "per_data_mbit": bc.baseline_rows(sweep, key=lambda r: r.figure, algorithm=budgeted, baseline="GCS"),
        "per_figure": bc.baseline_rows(runs, key=lambda r: r.figure, algorithm=budgeted, baseline="GCS")}
    flight_rows = _flight(seeds) if flight else []
    if as_json:
        click.echo(json.dumps({"csv": str(csv_path), "data_csv": str(data_path) if data_path else None,
                               "png": str(png) if png else None, "seeds": seeds, "data_mbit": DEFAULT_DATA_MBIT,
                               "figures": rows, "overall": overall,
                               "data_sweep": data_rows, "vs_baseline": {"baseline": bc.BASELINE,
                                                                        "per_data_mbit": per_data, "per_k": per_k,
                                                                        "per_figure": per_fig},
                               "vs_adaptive_pieces": dict(ap_rows, baseline=bc.BASELINE_AP),
                               "time_budget": dict(budget_rows, algorithm=budgeted, time_budget_s=budget_s)
                               if budgeted else None,
                               "flight": flight_rows}, indent=2))
        return
    click.echo(f"paper settings, {seeds} seeds, {DEFAULT_DATA_MBIT:g} Mbit per sensor (figure: all = every run)")
    click.echo(table(rows + overall, "figure"))
    if data_rows:
        click.echo("\ndata per sensor sweep at n = 120, k = 3 (first column: Mbit)")
        click.echo(table(data_rows, "Mbit"))
    for title, label, brows in ((f"per figure ({DEFAULT_DATA_MBIT:g} Mbit)", "figure", per_fig),
                                ("per k (Figure 6)", "k", per_k), ("per data size at n = 120, k = 3", "Mbit", per_data)):
        if brows:
            click.echo(f"\nGCS / {bc.BASELINE} {title}; never slower is a property (it is a GCS candidate), the "
                       "margin is the measurement")
            click.echo(baseline_table(brows, label))
    for title, brows in ((f"GCS / {bc.BASELINE_AP} (SHP+LP with GCS's adaptive pieces in its LP)",
                          ap_rows["gcs_per_data_mbit"]),
                         (f"{bc.BASELINE_AP} / {bc.BASELINE}: what the adaptive pieces alone give",
                          ap_rows["ap_per_data_mbit"])):
        if brows:
            click.echo(f"\n{title}, per data size at n = 120, k = 3 (measurements: neither is a GCS candidate)")
            click.echo(baseline_table(brows, "Mbit"))
    for title, label, brows in (("per data size at n = 120, k = 3", "Mbit", budget_rows.get("per_data_mbit")),
                                ("per figure", "figure", budget_rows.get("per_figure"))):
        if brows:
            click.echo(f"\n{budgeted} (GCS with --time-budget {budget_s:g}) / default GCS {title}; below 1: the budget "
                       "bought a faster mission")
            click.echo(baseline_table(brows, label))
    if flight_rows:
        from gcs.bench.flight import FLIGHT_N

        click.echo(f"\nthe cost of reality: Figure 5 fields (n = {FLIGHT_N}, k = 3) planned per template at its cruise "
                   "speed; T of the same plan in the idealised model (Eq. (18)) and as flown (climb, acceleration, "
                   "the items' hovers, from the common start)")
        click.echo(flight_table(flight_rows))
    click.echo(f"wrote {csv_path}" + (f", {data_path}" if data_path else "") + (f" and {png}" if png else ""))


def _flight(seeds: int) -> list[dict]:
    from gcs.bench.flight import FLIGHT_DATA_MBIT, flight_rows, flight_run
    from gcs.mission.templates import TEMPLATE_NAMES

    return flight_rows([flight_run(t, s, data_mbit=mb) for t in TEMPLATE_NAMES for mb in FLIGHT_DATA_MBIT
                        for s in range(seeds)])


def flight_table(rows) -> str:
    head = f"{'template':>16} {'Mbit':>5} {'runs':>5} {'ideal T s':>10} {'flight T s':>10} {'cost':>7} {'worst':>7} {'hover stops':>11}"
    lines = [head]
    for r in rows:
        lines.append(f"{r['template']:>16} {r['data_mbit']:5g} {r['runs']:>5} {r['ideal_T_s']:10.1f} {r['flight_T_s']:10.1f} "
                     f"{r['cost_pct']:+6.1f}% {r['worst_cost_pct']:+6.1f}% {r['stops']:11.1f}")
    return "\n".join(lines)


def baseline_table(rows, label: str) -> str:
    head = (f"{label:>8} {'runs':>5} {'mean':>6} {'worst':>6} {'slower':>6} {'T/LB':>6} {'base T/LB':>9} "
            f"{'max LB/T':>8} {'plan s':>7}")
    lines = [head]
    for r in rows:
        lines.append(f"{r['group']:>8} {r['runs']:>5} {r['mean_ratio']:6.3f} {r['worst_ratio']:6.3f} "
                     f"{r['slower']:>6} {r['T_over_LB']:6.2f} {r['baseline_T_over_LB']:9.2f} "
                     f"{r['max_LB_over_T']:8.3f} {r['plan_time_s']:7.2f}")
    return "\n".join(lines)
