"""FLY, FHF, SHP+LP and the default planner side by side on the paper's Figure 5-8 instances, plus a data-size sweep
(the library behind ``gcs bench compare``).

The instances are ``gcs.bench.paper.instance`` (the same seeded sensors the paper bench uses), so rows of the
two benches line up. Besides the figures, the data sweep varies the data per sensor at Figure 5's n = 120: a
planner that only wins in one data regime is not good enough. Every run of both parts is one spec of one
``run_sweep``, so a cluster sees the whole comparison at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from gcs.bench import paper as bp
from gcs.bench.sweep import SweepJournal, run_sweep

__all__ = ["DATA_SWEEP_MBIT", "DATA_CSV_COLUMNS", "BASELINE", "BASELINE_AP", "CompareResult", "compare_tasks", "run_compare",
           "compare_rows", "baseline_rows", "as_all", "data_csv"]

#: Data sizes (Mbit per sensor) of the data sweep, run on Figure 5's n = 120 setting.
DATA_SWEEP_MBIT = (1.0, 5.0, 10.0, 20.0, 50.0, 100.0)

#: The practitioner's baseline GCS is judged against per regime (``planner.gcs.shp_lp``). GCS keeps it as a
#: candidate, so "never slower" is a property; the margin is the measurement.
BASELINE = "SHP+LP"

#: SHP+LP on GCS's adaptive pieces (``planner.gcs.shp_lp.shp_lp_ap``): GCS / it and it / SHP+LP split GCS's gain
#: into the discretisation and the rest. Not a GCS candidate, so both are measurements.
BASELINE_AP = "SHP+LP-AP"

#: compare_data.csv: the paper bench's columns with the data size in the first.
DATA_CSV_COLUMNS = ("data_mbit",) + bp.CSV_COLUMNS[1:]


@dataclass(frozen=True)
class CompareResult:
    runs: list  # figure runs (bp.Run)
    sweep: list  # data-sweep runs: Figure 5 at n = 120 with ``figure`` replaced by the data size in Mbit
    csv_path: Path | None = None
    data_csv_path: Path | None = None


def compare_tasks(seeds: int, algorithms, figures, data_sweep, data_mbit: float, values=None) -> tuple[list, list]:
    """(figure tasks, data-sweep tasks), each a ``bp.tasks`` tuple; ``values`` keeps only those sweep values of
    the figures (None: all)."""
    fig_tasks = [t for f in figures for t in bp.tasks(f, seeds, algorithms, data_mbit, None, values)]
    data_tasks = [(5, 120.0, s, a, mb) for mb in data_sweep for s in range(seeds) for a in algorithms]
    return fig_tasks, data_tasks


def _data_task(run) -> tuple:
    return ("data", (5, 120.0, run.seed, run.algorithm, float(run.figure)))


def _run_tagged(spec):
    """Specs are ``(part, task)`` so that a data-sweep task equal to a figure task still has its own row."""
    return bp._run_star(spec[1])


def data_csv(sweep) -> str:
    return bp.to_csv(sweep).replace("figure,", "data_mbit,", 1)


def run_compare(seeds: int, algorithms, figures, data_sweep, data_mbit: float, jobs: int = 1, progress=None, *,
                scheduler: str | None = None, out_dir=None, resume: bool = False, values=None) -> CompareResult:
    """Run every figure task and data-sweep task on ``jobs`` local processes or the Dask cluster at
    ``scheduler``. With ``out_dir``, compare.csv (and compare_data.csv) grow as runs finish, so an interrupted
    comparison can be continued with ``resume`` (rows already there are not run again), and end in task order."""
    fig_tasks, data_tasks = compare_tasks(seeds, algorithms, figures, data_sweep, data_mbit, values)
    specs = [("fig", t) for t in fig_tasks] + [("data", t) for t in data_tasks]
    journals, done = {}, {}
    if out_dir is not None:
        out = Path(out_dir)
        journals["fig"] = SweepJournal(out / "compare.csv", bp.CSV_COLUMNS, resume=resume)
        for row in journals["fig"].rows():
            r = bp.from_csv(row)
            done[("fig", bp.task_of(r, data_mbit))] = r
        if data_tasks:
            journals["data"] = SweepJournal(out / "compare_data.csv", DATA_CSV_COLUMNS, resume=resume)
            for row in journals["data"].rows():
                r = bp.from_csv(dict(row, figure=row["data_mbit"]))
                done[_data_task(r)] = replace(r, figure=5, x=120.0)

    def on_row(spec, run):
        part, task = spec
        if run is not None and part in journals:
            journals[part].append(bp.csv_values(run if part == "fig" else replace(run, figure=task[4])))

    try:
        rows = run_sweep(specs, _run_tagged, jobs=jobs, scheduler=scheduler, progress=progress, on_row=on_row,
                         done=done)
    finally:
        for j in journals.values():
            j.close()
    n_fig = len(fig_tasks)
    runs = [r for r in rows[:n_fig] if r is not None]
    sweep = [replace(r, figure=t[4]) for t, r in zip(data_tasks, rows[n_fig:]) if r is not None]
    csv_path = journals["fig"].finish(bp.to_csv(runs)) if "fig" in journals else None
    data_path = journals["data"].finish(data_csv(sweep)) if "data" in journals else None
    return CompareResult(runs, sweep, csv_path, data_path)


def compare_rows(runs, reference: str = "FLY") -> list[dict]:
    """Per (figure, algorithm): mean T, % vs the reference's mean T, mean T / LB, mean plan time, and the
    worst instance against the reference (largest T / T_ref)."""
    by, ref = {}, {}
    for r in runs:
        by.setdefault((r.figure, r.algorithm), []).append(r)
        if r.algorithm == reference:
            ref[(r.figure, r.x, r.seed)] = r.completion_time_s
    rows = []
    for (fig, alg), rs in sorted(by.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        pairs = [(r.completion_time_s, ref[(fig, r.x, r.seed)]) for r in rs if (fig, r.x, r.seed) in ref]
        ratios = [t / t_ref for t, t_ref in pairs if t_ref > 0]
        rows.append({
            "figure": fig, "algorithm": alg, "runs": len(rs),
            "mean_T_s": float(np.mean([r.completion_time_s for r in rs])),
            "mean_LB_s": float(np.mean([r.lower_bound_s for r in rs])),
            "vs_ref_pct": float(100 * (np.mean([p[0] for p in pairs]) / np.mean([p[1] for p in pairs]) - 1))
            if pairs else math.nan,
            "T_over_LB": float(np.mean([r.completion_time_s / r.lower_bound_s for r in rs])),
            "plan_time_s": float(np.mean([r.plan_time_s for r in rs])),
            "max_plan_time_s": float(np.max([r.plan_time_s for r in rs])),
            "worst_vs_ref_pct": float(100 * (max(ratios) - 1)) if ratios else math.nan,
            "worse_than_ref": int(sum(1 for t, t_ref in pairs if t > t_ref * (1 + 1e-9))),
        })
    return rows


def baseline_rows(runs, key, algorithm: str = "GCS", baseline: str = BASELINE) -> list[dict]:
    """Per group (``key(run)``: a data size, a k, ...): mean and worst T_alg / T_baseline over the instances
    both ran, how many instances the algorithm is slower on, and each one's mean T / LB (LB: the certified
    bound, ``planner.model.bound``) and the largest LB / T seen (must stay <= 1)."""
    by = {}
    for r in runs:
        by.setdefault(key(r), {}).setdefault(r.algorithm, {})[(r.figure, r.x, r.seed)] = r
    rows = []
    for group in sorted(by, key=lambda g: (str(type(g)), g)):
        mine, base = by[group].get(algorithm, {}), by[group].get(baseline, {})
        both = sorted(set(mine) & set(base))
        if not both:
            continue
        ratio = [mine[i].completion_time_s / base[i].completion_time_s for i in both]
        every = [r for alg in by[group].values() for r in alg.values()]
        rows.append({
            "group": group, "runs": len(both), "algorithm": algorithm, "baseline": baseline,
            "mean_ratio": float(np.mean(ratio)), "worst_ratio": float(np.max(ratio)),
            "slower": int(sum(t > 1 + 1e-9 for t in ratio)),
            "T_over_LB": float(np.mean([mine[i].completion_time_s / mine[i].lower_bound_s for i in both])),
            "baseline_T_over_LB": float(np.mean([base[i].completion_time_s / base[i].lower_bound_s for i in both])),
            "max_LB_over_T": float(max(r.lower_bound_s / r.completion_time_s for r in every)),
            "plan_time_s": float(np.mean([mine[i].plan_time_s for i in both])),
        })
    return rows


def as_all(run):
    """The run counted in the "all" row (every figure's runs together)."""
    return replace(run, figure="all", x=(run.figure, run.x))
