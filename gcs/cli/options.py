"""The one vocabulary of the command line: every option two commands share is declared here, once.

Canonical spellings (old ones stay as aliases, named in each option's help):

- drone count: ``-k/--uavs`` (``sitl`` also takes ``-n/--vehicles``);
- MAVLink system ids: ``--sys-id N``, repeatable or a comma list (``--sys-ids`` is an alias);
- links: ``--connection URL`` in MAVSDK's URL style (``sitl`` also takes ``--connect udp:HOST:PORT``);
- timeouts by what they time: ``--timeout`` the command's overall deadline, ``--discovery-timeout`` the wait
  for vehicles, ``--link-timeout`` the telemetry silence that counts as a lost link.
"""

from __future__ import annotations

import math

import click

__all__ = [
    "POSITIVE", "MAX_SYS_ID", "uavs_option", "sys_id_option", "parse_sys_id_values", "seed_option", "json_option",
    "parse_pair", "parse_udp_target", "check_latitude_longitude", "NumberRange",
]


class NumberRange(click.FloatRange):
    """``click.FloatRange`` that also refuses NaN: click's bounds are comparisons, which NaN passes, so
    ``--battery-swap-s nan`` would be taken (and never swap). ``inf`` stays where the range allows it, unless
    ``finite`` (a quantity such as a data size, where inf is as meaningless as NaN)."""

    def __init__(self, *args, finite: bool = False, **kwargs):
        super().__init__(*args, **kwargs)
        self.finite = finite

    def convert(self, value, param, ctx):
        number = super().convert(value, param, ctx)
        if isinstance(number, float) and math.isnan(number):
            self.fail(f"{value!r} is not a number", param, ctx)
        if self.finite and isinstance(number, float) and math.isinf(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number


POSITIVE = NumberRange(min=0, min_open=True)
#: MAVLink system ids are one byte; 0 is the broadcast id.
MAX_SYS_ID = 255


def uavs_option(*, default: int = 3, aliases: tuple[str, ...] = (), help: str = "Number of drones."):
    """``-k/--uavs K``; ``aliases`` are old spellings kept working (say so in the help)."""
    note = f" ({' / '.join(aliases)}: old spelling, still accepted)" if aliases else ""
    return click.option("-k", "--uavs", *aliases, "uavs", type=click.IntRange(1, MAX_SYS_ID), default=default,
                        show_default=True, help=help + note)


def parse_sys_id_values(values, option: str = "--sys-id") -> tuple[int, ...] | None:
    """Repeated and comma-separated ids -> a tuple of distinct ids in 1..255, in the order given; None if none."""
    if values is None:
        return None
    if isinstance(values, str):
        values = (values,)
    ids: list[int] = []
    for value in values:
        for part in str(value).split(","):
            part = part.strip()
            if not part:
                continue
            try:
                sid = int(part)
            except ValueError:
                raise click.BadParameter(f"expected integers like 1,2,3, not {value!r}", param_hint=option) from None
            if not 1 <= sid <= MAX_SYS_ID:
                raise click.BadParameter(f"MAVLink system id {sid} is outside 1..{MAX_SYS_ID}", param_hint=option)
            ids.append(sid)
    if len(set(ids)) != len(ids):
        raise click.BadParameter("system ids must be distinct", param_hint=option)
    return tuple(ids) or None


def sys_id_option(help: str):
    """``--sys-id N`` (repeatable, or ``--sys-id 1,2,3``); ``--sys-ids`` is the old spelling."""
    return click.option(
        "--sys-id", "--sys-ids", "sys_ids", multiple=True, metavar="N[,N...]",
        callback=lambda ctx, param, value: parse_sys_id_values(value),
        help=help + " Repeatable, or a comma list (--sys-ids: old spelling, still accepted).",
    )


def seed_option(help: str = "Random seed (results are reproducible)."):
    return click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help=help)


def json_option(help: str = "Print machine-readable JSON on stdout."):
    return click.option("--json", "as_json", is_flag=True, help=help)


def parse_pair(text: str | None, flag: str) -> tuple[float, float] | None:
    """"A,B" -> (A, B) floats; None stays None."""
    if text is None:
        return None
    parts = [p.strip() for p in text.replace(";", ",").split(",")]
    try:
        if len(parts) != 2:
            raise ValueError
        a, b = float(parts[0]), float(parts[1])
    except ValueError:
        raise click.BadParameter(f"expected two numbers like 48.137,11.575, not {text!r}", param_hint=flag) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise click.BadParameter(f"expected two finite numbers, not {text!r}", param_hint=flag)
    return a, b


def check_latitude_longitude(lat: float, lon: float, flag: str) -> None:
    """Refuse coordinates off the globe, saying which one and why."""
    if not -90 <= lat <= 90:
        raise click.BadParameter(f"latitude {lat:g} is outside [-90, 90]", param_hint=flag)
    if not -180 <= lon <= 180:
        raise click.BadParameter(f"longitude {lon:g} is outside [-180, 180]", param_hint=flag)


def parse_udp_target(text: str, flag: str = "--connection") -> tuple[str, int]:
    """Where a simulated vehicle sends: ``udpout://HOST:PORT`` or ``udp://HOST:PORT`` (MAVSDK style, as a
    ground station listening with ``udpin://`` sees it), or the old ``udp:HOST:PORT`` / ``HOST:PORT``."""
    body = text
    for scheme in ("udpout://", "udp://"):
        if text.startswith(scheme):
            body = text[len(scheme):]
            break
    else:
        if "://" in text:
            raise click.BadParameter(f"a simulated vehicle sends over UDP: expected udpout://HOST:PORT, not {text!r}",
                                     param_hint=flag)
        if body.startswith("udp:"):
            body = body[4:]
    host, sep, port = body.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise click.BadParameter(f"expected udpout://HOST:PORT, not {text!r}", param_hint=flag)
    return host, int(port)
