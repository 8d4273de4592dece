"""The one sweep runner every sweeping benchmark uses: seeded instance specs in, rows out, in spec order.

A benchmark describes its sweep as a list of *specs* (small picklable values that seed an instance, e.g.
``(figure, x, seed, algorithm, data_mbit)``) and a *row function* ``row_fn(spec) -> row | None`` defined at a
module's top level (so worker processes can import it) and pure: the row depends on the spec alone. Then

    rows = run_sweep(specs, row_fn, jobs=2)                         # local process pool (the default)
    rows = run_sweep(specs, row_fn, scheduler="tcp://host:8786")     # a Dask cluster

returns ``row_fn(spec)`` for every spec, in the order of ``specs`` whatever order they finished in, so a
sweep's output does not depend on where or how it ran. ``progress(1)`` is called as each instance completes
(a click progress bar's ``update``); ``on_row(spec, row)`` too, in completion order (``SweepJournal.append``
uses it so an interrupted sweep leaves its finished rows on disk). ``done`` maps specs already finished (from
``SweepJournal.done``, i.e. ``--resume``) to their rows: they are not run again.

Where the specs run is ``gcs.parallel`` (a process pool or a Dask ``Client``, both ``concurrent.futures``);
on Dask a worker that dies costs only its instances, which the scheduler runs again elsewhere.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from gcs import atomic
from gcs.errors import GcsInputError
from gcs.parallel import executor

__all__ = ["run_sweep", "SweepJournal"]


def run_sweep(specs, row_fn, *, jobs: int = 1, scheduler: str | None = None, progress=None, on_row=None,
              done: dict | None = None) -> list:
    """``[row_fn(s) for s in specs]`` computed on ``jobs`` local processes or on the Dask cluster at
    ``scheduler``; specs in ``done`` take their row from it instead. Rows keep the order of ``specs``."""
    specs = list(specs)
    done = done or {}
    rows: list = [None] * len(specs)
    todo = []
    for i, spec in enumerate(specs):
        if spec in done:
            rows[i] = done[spec]
            if progress:
                progress(1)
        else:
            todo.append(i)
    with executor(jobs=jobs, scheduler=scheduler) as ex:
        for i, row in ex.map_unordered(row_fn, [specs[i] for i in todo], keys=todo):
            rows[i] = row
            if on_row:
                on_row(specs[i], row)
            if progress:
                progress(1)
    return rows


class SweepJournal:
    """A sweep's output CSV, kept current while the sweep runs so that ``--resume`` can skip what is done.

    The first ``append`` starts the CSV with its header (and the rows kept by ``resume``); each ``append`` adds
    one finished row at once (in completion order) and flushes it; ``finish`` replaces the file atomically with
    the whole sweep in spec order. An interrupted sweep therefore leaves a valid CSV of the rows it finished; with ``resume`` those rows
    are read back (``rows``) and the file is appended to. A CSV whose header is not ``columns`` is refused
    rather than mixed.

    ``options`` are the run's settings that change a row's values but are not in its columns or its spec key
    (``--data-mbit`` of the paper bench, the sensors file of the fading bench, ...), as {option name: JSON value}.
    They are recorded beside the CSV (``options_path``: figure5.csv -> figure5.options.json) when its first row
    is written, and a resume whose options differ, or of rows with no record, is refused naming the option:
    rows of two settings are never mixed in one CSV.
    """

    def __init__(self, path, columns, *, resume: bool = False, options: dict | None = None):
        self.path = Path(path)
        self.columns = tuple(columns)
        # through JSON once, so that what is compared is what a record holds (tuples as lists, ...)
        self.options = None if options is None else json.loads(json.dumps(options, sort_keys=True))
        self._rows: list[dict] = []
        if resume and self.path.exists():
            with self.path.open(newline="") as fh:
                reader = csv.DictReader(fh)
                if tuple(reader.fieldnames or ()) != self.columns:
                    raise GcsInputError(f"has columns {reader.fieldnames}, not {list(self.columns)}; cannot resume "
                                        "into it", file=self.path, field="--resume")
                self._rows = [r for r in reader if None not in r.values()]  # a torn last line is run again
            if self._rows and self.options is not None:
                self._check_options()
        self._fh = None
        self._writer = None

    @property
    def options_path(self) -> Path:
        return self.path.with_suffix(".options.json")

    def _check_options(self) -> None:
        """Refuse to resume rows run with other options (or with none recorded) than this run's."""
        try:
            recorded = json.loads(self.options_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            recorded = None
        if not isinstance(recorded, dict):
            raise GcsInputError(f"has no record of the options its rows were run with ({self.options_path.name}); "
                                "cannot resume into it (run without --resume to start afresh)", file=self.path,
                                field="--resume")
        for name in sorted(set(recorded) | set(self.options)):
            if recorded.get(name) != self.options.get(name):
                raise GcsInputError(f"its rows were run with {name} {json.dumps(recorded.get(name))}, not "
                                    f"{json.dumps(self.options.get(name))}; cannot resume into it (run without "
                                    "--resume to start afresh)", file=self.path, field="--resume")

    def _record(self) -> None:
        if self.options is not None:
            atomic.write_text(self.options_path, json.dumps(self.options, indent=2, sort_keys=True) + "\n")

    def _open(self):
        """On the first finished row: (re)write the header and the rows kept, then the options record, then
        append from there. Nothing is written before a row exists, so a sweep refused at the start leaves no
        file behind. The CSV goes first: interrupted between the two, it holds no row of the new options
        that a stale record could vouch for (its kept rows passed ``_check_options``, or there are none)."""
        atomic.write_text(self.path, self._text(self._rows))  # also drops a torn last line
        self._record()
        self._fh = self.path.open("a", newline="")
        self._writer = csv.writer(self._fh, lineterminator="\n")

    def _text(self, rows) -> str:
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        w.writerow(self.columns)
        for r in rows:
            w.writerow([r[c] for c in self.columns])
        return out.getvalue()

    def rows(self) -> list[dict]:
        """The rows a resumed CSV already held (strings, as written)."""
        return list(self._rows)

    def append(self, values) -> None:
        """One finished row (values in ``columns`` order)."""
        if self._fh is None:
            self._open()
        self._writer.writerow(values)
        self._fh.flush()

    def finish(self, text: str) -> Path:
        """Replace the CSV atomically with the whole sweep (``text`` includes the header), and record its
        options."""
        self.close()
        path = atomic.write_text(self.path, text)
        self._record()
        return path

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
