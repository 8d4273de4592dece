"""The paper's simulation sweeps (Section 6.3-6.6, Figures 5-8) as a reproducible benchmark.

Each figure sweeps one parameter with the others at the paper's setting: sensors uniform in a square area
(5 km x 5 km unless swept), the depot at the area's centre, Table 3 parameters, every sensor holding
``DEFAULT_DATA_MBIT``. Instance ``(figure, x, seed)`` is drawn from ``numpy.random.default_rng((figure, x_index,
seed))``, so every algorithm sees the same sensors and any row can be re-run alone.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from planner.model.params import DEFAULT_DATA_MBIT, Params
from planner.model.problem import Problem

from gcs.bench.sweep import run_sweep
from gcs.parallel import default_jobs

__all__ = ["FIGURES", "Sweep", "Run", "instance", "budgeted", "run_one", "run_figure", "to_csv", "summary", "always_le", "CSV_COLUMNS",
           "default_jobs", "task_of", "from_csv",
           "csv_values", "figure_to_csv"]

CSV_COLUMNS = ("figure", "x", "seed", "algorithm", "completion_time_s", "lower_bound_s", "plan_time_s")


@dataclass(frozen=True)
class Sweep:
    """One figure: which parameter moves (``xs``) and the fixed setting of the others."""

    figure: int
    label: str
    xs: tuple[float, ...]
    n: int = 100
    k: int = 3
    side_m: float = 5000.0
    radius_m: float | None = None  # None: Eqs. (11)-(12)

    def setting(self, x: float) -> tuple[int, int, float, float | None]:
        """(n, k, side_m, radius_m) at sweep value x."""
        n, k, side, radius = self.n, self.k, self.side_m, self.radius_m
        if self.figure == 5:
            n = int(x)
        elif self.figure == 6:
            k = int(x)
        elif self.figure == 7:
            radius = float(x)
        elif self.figure == 8:
            side = float(x) * 1000.0
        return n, k, side, radius


FIGURES: dict[int, Sweep] = {
    5: Sweep(5, "number of sensors n", tuple(range(10, 121, 10)), k=3),
    6: Sweep(6, "number of UAVs k", tuple(range(1, 11)), n=100),
    7: Sweep(7, "communication radius r (m)", tuple(range(100, 801, 100)), n=120, k=3),
    8: Sweep(8, "area side (km)", tuple(range(1, 11)), n=100, k=3),
}


def instance(figure: int, x: float, seed: int, data_mbit: float = DEFAULT_DATA_MBIT) -> Problem:
    """The sensors of run (figure, x, seed): uniform in the square, depot at its centre."""
    sweep = FIGURES[figure]
    n, k, side, radius = sweep.setting(x)
    rng = np.random.default_rng((figure, sweep.xs.index(x), seed))
    xy = rng.uniform(0.0, side, size=(n, 2))
    return Problem(xy, data_mbit * 1e6, (side / 2, side / 2), k, Params(radius_m=radius))


@dataclass(frozen=True)
class Run:
    figure: int
    x: float
    seed: int
    algorithm: str
    completion_time_s: float
    lower_bound_s: float
    plan_time_s: float


def budgeted(algorithm: str) -> tuple[str, float | None]:
    """(planner name, time budget in s or None) of a bench algorithm label: ``"GCS@10s"`` is GCS with
    ``time_budget_s=10`` (``gcs bench compare --time-budget 10``), ``"GCS"`` the fixed default effort."""
    name, at, budget = algorithm.partition("@")
    return (name, float(budget.removesuffix("s"))) if at else (algorithm, None)


def run_one(figure: int, x: float, seed: int, algorithm: str, data_mbit: float = DEFAULT_DATA_MBIT) -> Run:
    """Plan one instance with one algorithm (a ``budgeted`` label); the plan is checked before its time is
    reported."""
    from planner.algorithms import solve
    from planner.model.plan import check_plan

    problem = instance(figure, x, seed, data_mbit)
    name, budget = budgeted(algorithm)
    plan = solve(problem, name, seed=seed, time_budget_s=budget)
    check_plan(problem, plan)
    return Run(figure, x, seed, algorithm, plan.completion_time_s, plan.lower_bound_s,
               dict(plan.settings)["plan_time_s"])


def _run_star(args) -> Run | None:
    from planner.paper.opt import OptSizeError

    try:
        return run_one(*args)
    except OptSizeError:  # a dense instance beyond OPT's state limit: no OPT row
        return None


def tasks(figure: int, seeds: int, algorithms, data_mbit: float, opt_max_n: int | None, values=None):
    """Every (figure, x, seed, algorithm) run of a figure, OPT only where its size limit allows; ``values``
    keeps only those sweep values (None: all)."""
    sweep = FIGURES[figure]
    for x in sweep.xs:
        if values is not None and x not in values:
            continue
        n = sweep.setting(x)[0]
        for seed in range(seeds):
            for alg in algorithms:
                if alg == "OPT" and (opt_max_n is None or n > opt_max_n):
                    continue
                yield (figure, x, seed, alg, data_mbit)


def run_figure(figure: int, seeds: int, algorithms, *, data_mbit: float = DEFAULT_DATA_MBIT, jobs: int = 1,
               scheduler: str | None = None, progress=None, on_row=None, done=None) -> list[Run]:
    """All runs of a figure, on ``jobs`` local processes or the Dask cluster at ``scheduler``
    (``gcs.bench.sweep.run_sweep``), in task order. ``progress(n_done)`` is called as runs end; ``done`` maps
    tasks already run (``--resume``) to their ``Run``."""
    opt_max_n = None
    if "OPT" in algorithms:
        from planner.paper.opt import MAX_SENSORS as opt_max_n
    work = list(tasks(figure, seeds, algorithms, data_mbit, opt_max_n))
    rows = run_sweep(work, _run_star, jobs=jobs, scheduler=scheduler, progress=progress, on_row=on_row, done=done)
    return [r for r in rows if r is not None]


def figure_to_csv(figure: int, seeds: int, algorithms, out_dir, *, data_mbit: float = DEFAULT_DATA_MBIT,
                  jobs: int = 1, scheduler: str | None = None, resume: bool = False, progress=None):
    """``run_figure`` writing ``out_dir/figureF.csv`` as runs finish (so ``resume`` can skip the rows it already
    holds) and, at the end, in task order. Returns (runs, csv path)."""
    from pathlib import Path

    from gcs.bench.sweep import SweepJournal

    # the CSV has no data-size column: the record keeps a resume at another --data-mbit from mixing its rows in
    journal = SweepJournal(Path(out_dir) / f"figure{figure}.csv", CSV_COLUMNS, resume=resume,
                           options={"--data-mbit": float(data_mbit)})
    done = {task_of(r, data_mbit): r for r in map(from_csv, journal.rows())}
    try:
        runs = run_figure(figure, seeds, algorithms, data_mbit=data_mbit, jobs=jobs, scheduler=scheduler,
                          progress=progress, done=done,
                          on_row=lambda task, run: run is not None and journal.append(csv_values(run)))
    finally:
        journal.close()
    return runs, journal.finish(to_csv(runs))


def csv_values(run: Run) -> list[str]:
    """One CSV row of ``CSV_COLUMNS`` (the rounding every bench CSV uses)."""
    return [str(run.figure), _num(run.x), str(run.seed), run.algorithm, f"{run.completion_time_s:.3f}",
            f"{run.lower_bound_s:.3f}", f"{run.plan_time_s:.4f}"]


def to_csv(runs) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in runs:
        w.writerow(csv_values(r))
    return out.getvalue()


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def _parse_num(text: str):
    value = float(text)
    return int(value) if value.is_integer() and "." not in text else value


def from_csv(row: dict) -> Run:
    """The ``Run`` of a CSV row written by ``csv_values`` (values as rounded there)."""
    return Run(_parse_num(row["figure"]), _parse_num(row["x"]), int(row["seed"]), row["algorithm"],
               float(row["completion_time_s"]), float(row["lower_bound_s"]), float(row["plan_time_s"]))


def task_of(run: Run, data_mbit: float) -> tuple:
    """The task (as ``tasks`` yields it) that produced ``run`` at ``data_mbit`` Mbit per sensor."""
    return (run.figure, run.x, run.seed, run.algorithm, data_mbit)


def summary(runs, reference: str = "FLY") -> list[dict]:
    """Per (x, algorithm): mean T, mean T/LB, mean plan time, % vs the reference's mean T, and whether the
    algorithm was <= the reference on every seed."""
    by = {}
    for r in runs:
        by.setdefault((r.x, r.algorithm), []).append(r)
    ref_t = {(r.x, r.seed): r.completion_time_s for r in runs if r.algorithm == reference}
    rows = []
    for (x, alg), rs in sorted(by.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        t = np.mean([r.completion_time_s for r in rs])
        ref = [ref_t[(x, r.seed)] for r in rs if (x, r.seed) in ref_t]
        rows.append({
            "x": x, "algorithm": alg, "runs": len(rs), "mean_T_s": float(t),
            "T_over_LB": float(np.mean([r.completion_time_s / r.lower_bound_s for r in rs])),
            "plan_time_s": float(np.mean([r.plan_time_s for r in rs])),
            "vs_ref_pct": float(100 * (t / np.mean(ref) - 1)) if ref else math.nan,
            "never_worse_than_ref": all(r.completion_time_s <= ref_t[(x, r.seed)] * (1 + 1e-9)
                                        for r in rs if (x, r.seed) in ref_t),
        })
    return rows


def always_le(runs, a: str, b: str, x: float) -> bool | None:
    """Whether algorithm ``a``'s T was <= ``b``'s on every seed at sweep value x (None if either is missing)."""
    ta = {r.seed: r.completion_time_s for r in runs if r.algorithm == a and r.x == x}
    tb = {r.seed: r.completion_time_s for r in runs if r.algorithm == b and r.x == x}
    common = ta.keys() & tb.keys()
    if not common:
        return None
    return all(ta[s] <= tb[s] * (1 + 1e-9) for s in common)
