"""Input errors that point at the file, the line and the field, and the one way the CLI reports them.

Every refusal of user input goes through ``GcsInputError`` so that the message always has the same shape,
``gcs: error: <file>:<line>: <field>: <message>``, and the process exits with code 2 (click's usage-error code)
without a traceback and before anything is written.
"""

from __future__ import annotations

import functools
import sys
from typing import NoReturn

import click

__all__ = ["GcsInputError", "GcsEnergyError", "GcsCheckError", "fail", "exit_with", "report_input_errors",
           "EXIT_INPUT", "EXIT_VEHICLE", "EXIT_ENERGY", "EXIT_CHECK"]

#: Exit code for refused input, the same as click's usage errors.
EXIT_INPUT = 2
#: Exit code when a vehicle is missing, refuses, times out or disagrees.
EXIT_VEHICLE = 1
#: Exit code when the mission does not fit its batteries (a failed plan check; nothing is written).
EXIT_ENERGY = 3
#: Exit code when a plan fails one of its own safety or feasibility checks (nothing is written).
EXIT_CHECK = 3


class GcsInputError(ValueError):
    """Refused input. ``file``, ``line`` and ``field`` locate it; any may be None.

    ``line`` is a CSV line number (the header is line 1) or, for GeoJSON, a location such as ``features[3]``.
    """

    def __init__(self, message: str, *, file=None, line=None, field: str | None = None):
        super().__init__(message)
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line
        self.field = field

    def where(self) -> str:
        parts = [p for p in (self.file, None if self.line is None else str(self.line)) if p]
        loc = ":".join(parts)
        out = [loc] if loc else []
        if self.field and self.field != str(self.line):  # an unnamed GeoJSON feature is labelled by its place
            out.append(self.field)
        return ": ".join(out)

    def __str__(self) -> str:
        where = self.where()
        return f"{where}: {self.message}" if where else self.message


class GcsEnergyError(RuntimeError):
    """A mission that does not fit its batteries within the allowed sorties; the message is one line naming the
    energy missing and how many drones would do it."""


class GcsCheckError(RuntimeError):
    """A plan that fails one of its own safety checks (a leg crossing a keep-out zone, a sensor short of data,
    ...); nothing is written, exit code 3 (``EXIT_CHECK``). Given one message, that is the line; given a list of
    failures (gcs.mission.checks), the line is the first of them and how many more there are."""

    def __init__(self, failures):
        if isinstance(failures, str):
            self.failures = (failures,)
            super().__init__(failures)
            return
        self.failures = tuple(str(f) for f in failures)
        more = len(self.failures) - 1
        text = self.failures[0] if self.failures else "a check failed"
        super().__init__(f"plan check failed: {text}" + (f" (and {more} more; --force writes it anyway)" if more
                                                          else " (--force writes it anyway)"))


def exit_with(message, code: int) -> NoReturn:
    """Print ``gcs: error: <message>`` to stderr and exit with ``code``."""
    click.echo(f"gcs: error: {message}", err=True)
    sys.exit(code)


def fail(err: GcsInputError) -> NoReturn:
    """Print ``gcs: error: ...`` to stderr and exit with ``EXIT_INPUT``."""
    exit_with(err, EXIT_INPUT)


def report_input_errors(fn):
    """Decorator for click commands: a ``GcsInputError`` becomes one stderr line and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except GcsInputError as err:
            fail(err)
        except GcsEnergyError as err:
            exit_with(err, EXIT_ENERGY)
        except GcsCheckError as err:
            exit_with(err, EXIT_CHECK)

    return wrapper
