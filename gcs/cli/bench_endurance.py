"""``gcs bench endurance``: T, energy and sorties within the battery against k, speed and data size
(``gcs.bench.endurance``)."""

from __future__ import annotations

import io
import json
import math
import sys
from dataclasses import asdict

import click

from gcs.cli.options import NumberRange
from gcs.cli.sweep_options import backend_options, resolve_jobs
from gcs.errors import GcsInputError, report_input_errors


_FLAG = {"k": "--k-values", "speed": "--speed", "data": "--data"}


def _values(text: str | None, sweep: str) -> list[float]:
    from gcs.bench.endurance import SWEEPS

    if text is None:
        return list(SWEEPS[sweep])
    try:
        out = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise GcsInputError(f"must be comma-separated numbers, not {text!r}", field=_FLAG[sweep]) from None
    if not out or any(not (math.isfinite(v) and v > 0) for v in out):
        raise GcsInputError(f"needs positive numbers, not {text!r}", field=_FLAG[sweep])
    return out


def _cell(v, fmt):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


@click.command()
@click.option("--template", default="paper", show_default=True, metavar="NAME|PATH",
              help="Airframe, battery and kinematics (the paper template: Zeng et al.'s airframe).")
@click.option("--seeds", type=click.IntRange(min=1), default=2, show_default=True, help="Fields per value.")
@click.option("--algorithm", default="GCS", show_default=True, help="Planner.")
@click.option("--k-values", "k_values", metavar="LIST", help="Drone counts for the k sweep. Default: 1,2,3,4,6,8,10.")
@click.option("--speed", "speed_values", metavar="LIST", help="Speeds (m/s) for the speed sweep, at most the "
              "template's maximum. Default: 5,8,10,12,15,18,20.")
@click.option("--data", "data_values", metavar="LIST", help="Mbit per sensor for the data sweep. Default: 1,5,20,50,100.")
@click.option("-k", "--uavs", type=click.IntRange(min=1), default=3, show_default=True,
              help="Drones in the speed and data sweeps.")
@click.option("--data-mbit", type=NumberRange(min=0), default=10.0, show_default=True,
              help="Mbit per sensor in the k and speed sweeps.")
@click.option("--only", type=click.Choice(["k", "speed", "data"]), multiple=True,
              help="Run only these sweeps (repeatable). Default: all three.")
@backend_options
@click.option("--json", "as_json", is_flag=True, help="Print every run and the summary as JSON.")
@report_input_errors
def endurance(template, seeds, algorithm, k_values, speed_values, data_values, uavs, data_mbit, only, jobs,
              scheduler, as_json):
    """The paper's Figure 6 setting (100 sensors, 5 km x 5 km) planned within the template's battery."""
    from planner.algorithms import ALGORITHMS

    from gcs.bench.endurance import run_task, summary
    from gcs.bench.sweep import run_sweep
    from gcs.mission.templates import TemplateError, load_template

    try:
        tpl = load_template(template)
    except TemplateError as exc:
        raise GcsInputError(str(exc), field="--template") from None
    if tpl.energy is None:
        raise GcsInputError(f"the {tpl.name} template has no energy block", field="--template")
    alg = algorithm.upper()
    if alg not in ALGORITHMS:
        raise GcsInputError(f"unknown algorithm {algorithm!r}; choose from {', '.join(ALGORITHMS)}", field="--algorithm")
    speeds = _values(speed_values, "speed")
    fast = [v for v in speeds if v > tpl.max_speed_mps]
    if fast:
        raise GcsInputError(f"{fast[0]:g} m/s is above the {tpl.name} template's maximum {tpl.max_speed_mps:g} m/s",
                            field="--speed")
    sweeps = {"k": _values(k_values, "k"), "speed": speeds, "data": _values(data_values, "data")}
    jobs = resolve_jobs(jobs, scheduler)
    tasks = [(s, x, seed, tpl, uavs, data_mbit, alg) for s in (only or sweeps) for x in sweeps[s]
             for seed in range(seeds)]
    show = sys.stderr.isatty() and not as_json
    with click.progressbar(length=len(tasks), label="endurance", file=sys.stderr if show else io.StringIO()) as bar:
        runs = run_sweep(tasks, run_task, jobs=jobs, scheduler=scheduler, progress=bar.update)
    rows = summary(runs)
    if as_json:
        click.echo(json.dumps({"template": tpl.name, "runs": [asdict(r) for r in runs], "summary": rows}, indent=2))
        return
    e = tpl.energy
    click.echo(f"{tpl.name}: battery {e.battery_wh:g} Wh, usable {e.usable_wh:g} Wh, hover {e.hover_power_w:.1f} W, "
               f"swap {e.battery_swap_s:g} s; {alg}, {seeds} field(s) per value")
    click.echo(f"{'sweep':>5} {'value':>6} {'k':>3} {'v m/s':>5} {'Mbit':>5} {'fits':>5} {'T s':>8} {'T paper s':>9} "
               f"{'energy Wh':>9} {'sorties':>7} {'swaps':>5} {'max/sortie':>10} {'missing':>7}")
    for r in rows:
        click.echo(f"{r['sweep']:>5} {r['x']:6g} {r['k']:>3} {r['speed_mps']:5g} {r['data_mbit']:5g} "
                   f"{r['fits']:>2}/{r['runs']:<2} {_cell(r['T_s'], '8.0f')} {r['T_paper_s']:9.0f} "
                   f"{_cell(r['energy_wh'], '9.1f')} {_cell(r['sorties'], '7.1f')} {_cell(r['swaps'], '5.1f')} "
                   f"{_cell(r['max_sortie_wh'], '10.1f')} {_cell(r['missing_wh'] or None, '7.1f')}")
