"""``gcs bench paper``: reproduce the paper's Figures 5-8."""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path

import click

from gcs.cli.options import NumberRange
from gcs.cli.sweep_options import resolve_jobs, sweep_options
from gcs.errors import report_input_errors
from planner.algorithms import PAPER_ALGORITHMS


def _algorithms(ctx, param, value):
    if not value:
        return PAPER_ALGORITHMS
    names = tuple(v.strip().upper() for v in value.split(",") if v.strip())
    from planner.algorithms import ALGORITHMS

    if not names:  # "," or " ": an empty sweep wrote a header-only CSV and exited 0
        raise click.BadParameter(f"names no algorithm; choose from {', '.join(ALGORITHMS)}")

    unknown = [n for n in names if n not in ALGORITHMS]
    if unknown:
        raise click.BadParameter(f"unknown algorithm {unknown[0]!r}; choose from {', '.join(ALGORITHMS)}")
    return names


@click.command()
@click.option("--figure", type=click.Choice(["5", "6", "7", "8"]), required=True,
              help="Which figure's sweep: 5 sensors, 6 UAVs, 7 radius, 8 area side.")
@click.option("--seeds", type=click.IntRange(1, 1000), default=5, show_default=True,
              help="Random instances per sweep value (seeds 0..N-1).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="bench-out", show_default=True,
              help="Folder for figureF.csv and figureF.png.")
@click.option("--algorithms", callback=_algorithms, default="",
              help="Comma-separated subset (default: the paper's seven).")
@click.option("--data-mbit", type=NumberRange(min=0, min_open=True, finite=True), default=None,
              help="Data per sensor in Mbit (default: the calibrated DEFAULT_DATA_MBIT).")
@sweep_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@report_input_errors
def paper(figure, seeds, out_dir, algorithms, data_mbit, jobs, scheduler, resume, as_json):
    """Run the sweep of the paper's Figure 5, 6, 7 or 8 and write DIR/figureF.csv and a plot."""
    from gcs.bench import paper as bp
    from gcs.bench.plot import plot_sweep
    from planner.model.params import DEFAULT_DATA_MBIT

    fig = int(figure)
    data = DEFAULT_DATA_MBIT if data_mbit is None else data_mbit
    jobs = resolve_jobs(jobs, scheduler)
    opt_max = None
    if "OPT" in algorithms:
        from planner.paper.opt import MAX_SENSORS as opt_max
    total = sum(1 for _ in bp.tasks(fig, seeds, algorithms, data, opt_max))
    show = sys.stderr.isatty() and not as_json
    run = functools.partial(bp.figure_to_csv, fig, seeds, algorithms, out_dir, data_mbit=data, jobs=jobs,
                            scheduler=scheduler, resume=resume)
    if show:
        with click.progressbar(length=total, label=f"figure {fig}", file=sys.stderr) as bar:
            runs, csv_path = run(progress=bar.update)
    else:
        runs, csv_path = run()
    out = Path(out_dir)
    sweep = bp.FIGURES[fig]
    png = plot_sweep(runs, sweep.label, f"Figure {fig}: {seeds} seeds, {data:g} Mbit per sensor",
                     out / f"figure{fig}.png")
    rows = bp.summary(runs)
    if as_json:
        click.echo(json.dumps({"figure": fig, "csv": str(csv_path), "png": str(png) if png else None,
                               "data_mbit": data, "summary": rows}, indent=2))
        return
    click.echo(_table(runs, rows, sweep.label))
    click.echo(f"wrote {csv_path}" + (f" and {png}" if png else " (install the 'plot' extra for the PNG)"))


def _table(runs, rows, xlabel: str) -> str:
    from gcs.bench.paper import always_le

    algs = list(dict.fromkeys(r["algorithm"] for r in rows))
    xs = sorted({r["x"] for r in rows})
    cell = {(r["x"], r["algorithm"]): r for r in rows}
    head = f"{xlabel[:26]:>26} " + " ".join(f"{a:>8}" for a in algs) + "  FLY vs FHF  FLY<=FHF"
    lines = ["mean completion time (s) per sweep value", head]
    for x in xs:
        vals = [f"{cell[(x, a)]['mean_T_s']:8.1f}" if (x, a) in cell else f"{'-':>8}" for a in algs]
        tail = ""
        if (x, "FLY") in cell and (x, "FHF") in cell:
            fly, fhf = cell[(x, "FLY")]["mean_T_s"], cell[(x, "FHF")]["mean_T_s"]
            tail = f"  {100 * (fly / fhf - 1):+9.1f}%  {'yes' if always_le(runs, 'FLY', 'FHF', x) else 'NO':>8}"
        lines.append(f"{x:>26g} " + " ".join(vals) + tail)
    return "\n".join(lines)
