"""``plan_batch``: plan many sensor files, one mission folder each, plus a summary CSV (the library behind
``gcs plan-batch``).

Each file goes through ``gcs.mission.planning.plan_mission``, exactly as ``gcs plan FILE --out OUT/<stem>``
would, on ``jobs`` local processes or the Dask cluster at ``scheduler`` (``gcs.parallel``). A file that is
refused (malformed row, bad coordinate, ...) or whose plan fails costs only its own row: the summary names its
one-line error and the other files are planned. Rows are in file order, whatever order they finished in.

On a cluster every worker reads the sensor file and writes the mission folder itself, so the files and OUT
must be on a file system all workers see (the same machine, or a shared mount).

OUT is written whole, as ``gcs plan`` writes its folder: every mission folder and summary.csv go into a new
sibling folder, which then replaces OUT in one rename. So an earlier batch in OUT (a folder with a plan-batch
summary.csv) is replaced as ``gcs plan`` replaces an earlier mission folder, with no stale mission folder of
it left beside the new ones, and an interrupted batch leaves the earlier OUT as it was. Any other folder with
files in it is refused, as ``gcs plan`` refuses one.
"""

from __future__ import annotations

import csv
import glob
import io
import math
from dataclasses import dataclass
from pathlib import Path

from gcs import atomic
from gcs.errors import GcsInputError
from gcs.parallel import executor

__all__ = ["SUMMARY_COLUMNS", "SENSOR_SUFFIXES", "BatchRow", "find_sensor_files", "mission_dirs", "plan_one",
           "plan_batch", "summary_csv", "check_batch_dir"]

#: summary.csv, in the issue's words: file, n, k, T, T/LB, plan time, checks ok (and why a file failed).
SUMMARY_COLUMNS = ("file", "n", "k", "T", "T/LB", "plan time", "checks ok", "mission", "error")

#: What a folder argument picks up: the formats ``gcs plan`` reads.
SENSOR_SUFFIXES = (".csv", ".geojson", ".json")


@dataclass(frozen=True)
class BatchRow:
    file: str
    mission: str | None  # the mission folder, None when nothing was written
    n: int | None = None
    k: int | None = None
    completion_time_s: float | None = None
    ratio_to_bound: float | None = None
    plan_time_s: float | None = None
    checks_ok: bool | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


def find_sensor_files(dir_or_glob: str) -> list[Path]:
    """A folder's sensor files (by suffix) or a glob's matches, sorted; refuses an empty selection."""
    p = Path(dir_or_glob)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.is_file() and f.suffix.lower() in SENSOR_SUFFIXES)
    else:
        files = sorted(Path(f) for f in glob.glob(dir_or_glob, recursive=True) if Path(f).is_file())
    if not files:
        raise GcsInputError("no sensor files (" + ", ".join(SENSOR_SUFFIXES) + ") there" if p.is_dir()
                            else "matches no file", file=dir_or_glob)
    return files


def mission_dirs(files, out_dir) -> list[Path]:
    """OUT/<file stem> per file; stems that repeat (same name in two folders) get -2, -3, ..."""
    seen: dict[str, int] = {}
    out = []
    for f in files:
        stem = Path(f).stem
        seen[stem] = seen.get(stem, 0) + 1
        out.append(Path(out_dir) / (stem if seen[stem] == 1 else f"{stem}-{seen[stem]}"))
    return out


def _checks_ok(doc: dict) -> bool:
    if isinstance(doc.get("checks"), dict) and "ok" in doc["checks"]:
        return bool(doc["checks"]["ok"])
    return bool(doc["sensors_served"]["ok"]) and bool(doc["separation"].get("ok", True))


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if isinstance(exc, GcsInputError) else f"{type(exc).__name__}: {text}"


def plan_one(spec) -> BatchRow:
    """Plan one file into its mission folder: ``spec = (sensor file, mission folder, PlanOptions)``. Never
    raises for the file's sake: a refusal or failure becomes the row's ``error``."""
    from gcs.mission.planning import plan_mission

    path, out, options = spec
    try:
        planned = plan_mission(path, out, options)
    except Exception as exc:  # noqa: BLE001 - one bad file must not stop the batch; its error is reported
        return BatchRow(str(path), None, k=int(options.uavs), error=_one_line(exc))
    doc = planned.document
    lb = doc.get("lower_bound_s")
    return BatchRow(str(path), str(out), n=int(doc["sensors"]), k=int(options.uavs),
                    completion_time_s=float(doc["completion_time_s"]),
                    ratio_to_bound=float(doc["ratio_to_bound"]) if doc.get("ratio_to_bound") else
                    (float(doc["completion_time_s"]) / lb if lb else None),
                    plan_time_s=float(doc.get("plan_time_s", math.nan)), checks_ok=_checks_ok(doc))


def summary_csv(rows) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    for r in rows:
        w.writerow([r.file, "" if r.n is None else r.n, "" if r.k is None else r.k,
                    "" if r.completion_time_s is None else f"{r.completion_time_s:.3f}",
                    "" if r.ratio_to_bound is None else f"{r.ratio_to_bound:.4f}",
                    "" if r.plan_time_s is None else f"{r.plan_time_s:.3f}",
                    "" if r.checks_ok is None else ("yes" if r.checks_ok else "no"), r.mission or "", r.error or ""])
    return out.getvalue()


def plan_batch(dir_or_glob: str, out_dir, options, *, jobs: int | None = 1, scheduler: str | None = None,
               progress=None) -> tuple[list[BatchRow], Path]:
    """Plan every sensor file of ``dir_or_glob`` into ``out_dir/<stem>/`` and write ``out_dir/summary.csv``.
    Returns (rows in file order, summary path). Options are checked once, before any file is planned."""
    import shutil

    from gcs.mission.planning import resolve_settings

    files = find_sensor_files(dir_or_glob)
    check_batch_dir(out_dir)
    resolve_settings(options)  # a bad option is the user's one error, not one per file
    dirs = mission_dirs(files, out_dir)
    building = atomic.new_folder(out_dir)  # OUT's replacement, renamed into place once complete
    try:
        specs = [(str(f.resolve()), str((building / d.name).resolve()), options) for f, d in zip(files, dirs)]
        rows: list = [None] * len(specs)
        with executor(jobs=jobs, scheduler=scheduler) as ex:
            for i, row in ex.map_unordered(plan_one, specs):
                rows[i] = row
                if progress:
                    progress(1)
        rows = [BatchRow(str(f), r.mission and str(d), r.n, r.k, r.completion_time_s, r.ratio_to_bound,
                         r.plan_time_s, r.checks_ok, r.error) for f, d, r in zip(files, dirs, rows)]
        atomic.write_text(building / "summary.csv", summary_csv(rows))
    except BaseException:
        shutil.rmtree(building, ignore_errors=True)
        raise
    atomic.replace_folder(building, out_dir)
    return rows, Path(out_dir) / "summary.csv"


def _is_batch_dir(out: Path) -> bool:
    try:
        with open(out / "summary.csv", encoding="utf-8", newline="") as fh:
            return next(csv.reader(fh), None) == list(SUMMARY_COLUMNS)
    except (OSError, UnicodeDecodeError):
        return False


def check_batch_dir(out_dir) -> None:
    """Refuse, before any planning, an ``--out`` that cannot become a plan-batch folder: a file, a folder with
    other files that no plan-batch wrote (no summary.csv with its header), or one that cannot be written."""
    from gcs.mission.planning import check_out_dir

    out = Path(out_dir)
    if out.is_dir() and any(out.iterdir()) and not _is_batch_dir(out):
        raise GcsInputError("is a folder with other files and no plan-batch summary.csv: not replacing it "
                            "(choose an empty or new folder, or the --out of an earlier plan-batch)",
                            file=str(out), field="--out")
    check_out_dir(out if not out.is_dir() else out.absolute().parent / f".{out.name}.probe")
