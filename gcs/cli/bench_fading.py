"""``gcs bench fading``: collection policies flown by the simulator's own radio over fading seeds."""

from __future__ import annotations

import csv
import io
import json
import sys
from dataclasses import asdict, astuple, fields
from pathlib import Path

import click

from gcs.cli.options import NumberRange
from gcs.cli.sweep_options import resolve_jobs, sweep_options
from gcs.errors import GcsInputError, report_input_errors


def _list(text: str, flag: str, cast=float) -> list:
    try:
        return [cast(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise GcsInputError(f"must be comma-separated numbers, not {text!r}", field=flag) from None


def _sizes(text: str) -> list:
    out = []
    for p in (p.strip() for p in text.split(",") if p.strip()):
        if p == "file":
            out.append(None)
        else:
            try:
                value = float(p)
            except ValueError:
                raise GcsInputError(f"'file' or Mbit values, not {p!r}", field="--data") from None
            if not value > 0:
                raise GcsInputError(f"data sizes must be positive, not {p}", field="--data")
            out.append(value)
    return out


def _row_options(sensors_path, uavs, margin, outage_eps, cap_s, template) -> dict:
    """What a fading.csv row depends on beyond its key (data, shadowing, policy, seed): the field (by its bytes,
    so an edited file is not resumed into, a moved one is) and the plan's and policies' settings."""
    import hashlib

    return {"--sensors (sha256)": hashlib.sha256(Path(sensors_path).read_bytes()).hexdigest(),
            "--uavs": uavs, "--margin": margin, "--outage-eps": outage_eps, "--adaptive-cap-s": cap_s,
            "--template": template}


@click.command()
@click.option("--seeds", type=click.IntRange(min=1), default=20, show_default=True, help="Fading seeds per case.")
@click.option("--sensors", "sensors_path", type=click.Path(exists=True, dir_okay=False), default=None,
              help="Sensor field (lat/lon). Default: the bundled examples/sensors.csv (from any directory).")
@click.option("-k", "--uavs", type=click.IntRange(1, 50), default=3, show_default=True, help="Number of drones.")
@click.option("--data", "data_text", default="file,2,20", show_default=True,
              help="Data sizes: 'file' (each sensor's own) or Mbit per sensor, comma-separated.")
@click.option("--shadowing-db", "shadow_text", default="0,4", show_default=True,
              help="Shadowing sigmas (dB), comma-separated.")
@click.option("--policies", default=",".join(("ergodic", "margin", "outage", "adaptive", "greedy")),
              show_default=True, help="Policies, comma-separated.")
@click.option("--margin", type=NumberRange(min=0, max=10), default=1.0, show_default=True,
              help="The margin policy's --margin.")
@click.option("--outage-eps", type=NumberRange(0, 1, min_open=True, max_open=True), default=0.01,
              show_default=True, help="The outage policy's --outage-eps.")
@click.option("--adaptive-cap-s", "cap_s", type=NumberRange(min=0), default=None,
              help="The adaptive policy's hold cap. Default: gcs sitl's (300 s).")
@click.option("--template", default="ardupilot-copter", show_default=True, help="Mission template.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), help="Write fading.csv (one row per flight) "
              "here. Default: no file.")
@sweep_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary and every flight as JSON.")
@report_input_errors
def fading(seeds, sensors_path, uavs, data_text, shadow_text, policies, margin, outage_eps, cap_s, template,
           out_dir, jobs, scheduler, resume, as_json):
    """Plan, then fly each plan over fading (and shadowing) seeds with gcs sitl's radio: per policy, the
    fraction of bits and of sensors collected, every sensor complete, and completion time against the plan."""
    from gcs.bench.fading import (POLICIES, FadingRow, fading_cases, row_from_csv, row_key, run_fading,
                                  summarise)

    chosen = [p.strip() for p in policies.split(",") if p.strip()]
    bad = [p for p in chosen if p not in POLICIES]
    if bad or not chosen:
        raise GcsInputError(f"unknown policy {bad[0] if bad else '(none)'}; choose from {', '.join(POLICIES)}",
                            field="--policies")
    sizes, shadows = _sizes(data_text), _list(shadow_text, "--shadowing-db")
    if any(s < 0 for s in shadows):
        raise GcsInputError("sigmas must be >= 0 dB", field="--shadowing-db")
    if resume and not out_dir:
        raise GcsInputError("resumes the fading.csv of an --out folder; give --out", field="--resume")
    if sensors_path is None:  # the bundled field, wherever the command is run from
        from gcs.bench.plantime import EXAMPLES

        sensors_path = str(EXAMPLES / "sensors.csv")
    jobs = resolve_jobs(jobs, scheduler)
    cases = fading_cases(sensors_path, uavs=uavs, seeds=seeds, data_sizes=sizes, shadowing=shadows,
                         policies=chosen, margin=margin, outage_eps=outage_eps, cap_s=cap_s, template=template)
    journal = None
    done = {}
    if out_dir:
        from gcs.bench.sweep import SweepJournal

        Path(out_dir).mkdir(parents=True, exist_ok=True)
        journal = SweepJournal(Path(out_dir) / "fading.csv", [f.name for f in fields(FadingRow)], resume=resume,
                               options=_row_options(sensors_path, uavs, margin, outage_eps, cap_s, template))
        done = {row_key(r): r for r in map(row_from_csv, journal.rows())}
    show = sys.stderr.isatty() and not as_json
    bar = click.progressbar(length=len(cases), label="fading plans", file=sys.stderr) if show else None
    try:
        rows = run_fading(sensors_path, uavs=uavs, seeds=seeds, data_sizes=sizes, shadowing=shadows,
                          policies=chosen, margin=margin, outage_eps=outage_eps, cap_s=cap_s, template=template,
                          jobs=jobs, scheduler=scheduler, progress=bar.update if bar else None, done=done,
                          on_rows=(lambda rs: [journal.append(astuple(r)) for r in rs]) if journal else None)
    finally:
        if journal:
            journal.close()
    if bar:
        bar.render_finish()
    summary = summarise(rows)
    if journal:
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        w.writerow([f.name for f in fields(FadingRow)])
        w.writerows(astuple(r) for r in rows)
        journal.finish(out.getvalue())
    if as_json:
        click.echo(json.dumps({"summary": summary, "flights": [asdict(r) for r in rows]}, indent=2))
        return
    click.echo(f"{'data':>6} {'shadow':>6} {'policy':<9} {'bits':>7} {'sensors':>8} {'all done':>9} "
               f"{'T plan s':>9} {'T flown s':>10} {'T/plan':>7} {'hold s':>7}")
    for r in summary:
        click.echo(f"{r['data']:>6} {r['shadowing_db']:>5g}dB {r['policy']:<9} {100 * r['bits_frac']:6.2f}% "
                   f"{100 * r['sensors_frac']:7.2f}% {100 * r['all_complete_frac']:8.0f}% {r['t_planned_s']:9.1f} "
                   f"{r['t_measured_s']:10.1f} {r['t_ratio']:7.3f} {r['extra_s']:7.1f}")
