"""What both sensor-file readers (CSV, GeoJSON) share: the validated ``SensorSet``, how a cell or property
becomes a number, the range checks, and which column names carry a sensor's data.

One source of truth for the accepted names: ``LAT_NAMES``, ``LON_NAMES``, ``data_mbit`` / ``data_bits``. A
column whose name says it holds data but that gcs does not read (``data``, ``data_kbit``, ``Data (MB)``) is
refused rather than ignored: ignored, every sensor would silently get the ``--data-mbit`` default.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass

import numpy as np

from gcs.errors import GcsInputError

__all__ = ["SensorSet", "LAT_NAMES", "LON_NAMES", "DATA_MBIT", "DATA_BITS", "BITS_PER_MBIT", "number",
           "check_lat_lon", "non_negative", "check_data_columns", "looks_numeric", "build"]

LAT_NAMES = ("lat", "latitude")
LON_NAMES = ("lon", "longitude", "lng", "long")
DATA_MBIT = "data_mbit"
DATA_BITS = "data_bits"
BITS_PER_MBIT = 1e6
_DECIMAL = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?", re.ASCII)
#: Names that say "the data, in some unit" but are not one gcs reads: ``data``, ``data_kbit``, ``data (MB)``,
#: ``data_size_mb``, ``Data[bytes]``. ``data_source`` or ``datalogger`` are other columns and pass.
_DATA_LIKE = re.compile(r"data[\W_]*((size|amount|volume)[\W_]*)?([kmgt]?i?(b|bits?|bytes?|o))?[\W_]*", re.ASCII)


@dataclass(frozen=True, eq=False)
class SensorSet:
    """Validated sensors. ``frame`` is "geodetic" (``coords`` = (n, 2) lat, lon degrees) or "local"
    (``coords`` = (n, 2) x, y metres). ``data_bits`` is NaN where the file gives no data; ``hover_s`` is None
    unless the file has a ``hover_s`` column. ``locations`` says where each sensor is in the file."""

    path: str
    frame: str
    ids: tuple
    coords: np.ndarray
    data_bits: np.ndarray
    hover_s: np.ndarray | None
    locations: tuple

    @property
    def n(self) -> int:
        return len(self.ids)

    @property
    def lat(self) -> np.ndarray:
        return self.coords[:, 0]

    @property
    def lon(self) -> np.ndarray:
        return self.coords[:, 1]

    def data_bits_or(self, default_bits: float) -> np.ndarray:
        """(n,) data per sensor, ``default_bits`` where the file gave none."""
        return np.where(np.isnan(self.data_bits), float(default_bits), self.data_bits)


def number(value, *, file, line, field, strict: bool = False, decimal_comma: bool = False) -> float:
    """A finite float from a CSV cell or a JSON value, or an error naming where it came from. ``strict``: a
    JSON number only (GeoJSON coordinates), not a numeric string. ``decimal_comma``: ``-45,5`` is -45.5 (CSV
    files separated by semicolons or tabs)."""
    if isinstance(value, bool) or value is None or (strict and not isinstance(value, (int, float))):
        raise GcsInputError(f"expected a number, got {json.dumps(value)}", file=file, line=line, field=field)
    if isinstance(value, (int, float)):
        out = float(value)
    else:
        s = str(value).strip()
        if not s:
            raise GcsInputError("missing value", file=file, line=line, field=field)
        plain = s.replace(",", ".", 1) if decimal_comma and s.count(",") == 1 and "." not in s else s
        try:
            out = float(plain)
        except ValueError:
            comma = (" (a decimal comma: write a point, or separate the columns with ';')"
                     if not decimal_comma and _DECIMAL.fullmatch(s.replace(",", ".", 1)) else "")
            raise GcsInputError(f"not a number: {s!r}{comma}", file=file, line=line, field=field) from None
        if math.isfinite(out) and not _DECIMAL.fullmatch(plain):
            raise GcsInputError(f"not a number: {s!r}", file=file, line=line, field=field)
    if not math.isfinite(out):
        raise GcsInputError(f"not a finite number: {value!r}", file=file, line=line, field=field)
    return out


def check_lat_lon(lat: float, lon: float, *, file, line, lat_field, lon_field) -> None:
    if not -90.0 <= lat <= 90.0:
        swapped = " (lat and lon swapped?)" if -90.0 <= lon <= 90.0 else ""
        raise GcsInputError(f"latitude {lat} is outside [-90, 90]{swapped}", file=file, line=line, field=lat_field)
    if not -180.0 <= lon <= 180.0:
        raise GcsInputError(f"longitude {lon} is outside [-180, 180]", file=file, line=line, field=lon_field)


def non_negative(value: float, what: str, *, file, line, field) -> float:
    if value < 0:
        raise GcsInputError(f"{what} must not be negative, got {value:g}", file=file, line=line, field=field)
    return value


def looks_numeric(value, decimal_comma: bool = False) -> bool:
    """Whether a cell or property value is a number as the readers read numbers (``number``)."""
    try:
        number(value, file=None, line=None, field=None, decimal_comma=decimal_comma)
    except GcsInputError:
        return False
    return True


def check_data_columns(names, *, file, line, holds_numbers=None) -> None:
    """Refuse ``data_mbit`` together with ``data_bits``, and a data column in a unit gcs does not read when
    neither is given. ``names``: the lower-cased column (property) names as the user spelt them;
    ``holds_numbers(name)``: whether that column holds numbers (a ``data`` column of notes is not data)."""
    names = list(names)
    if DATA_MBIT in names and DATA_BITS in names:
        raise GcsInputError("give data_mbit or data_bits, not both", file=file, line=line, field=DATA_BITS)
    if DATA_MBIT in names or DATA_BITS in names:
        return
    for name in names:
        if _DATA_LIKE.fullmatch(name) and (holds_numbers is None or holds_numbers(name)):
            raise GcsInputError(
                "not a data column gcs reads: name it data_mbit (megabits) or data_bits (bits), converting "
                "the values if needed; without either, every sensor gets --data-mbit",
                file=file, line=line, field=name)


def _check_unique_ids(ids, locations, *, file) -> None:
    seen: dict = {}
    for ident, loc in zip(ids, locations):
        key = (type(ident) is int, ident)  # the string "7" and the int 7 differ in JSON; so do they here
        if key in seen:
            raise GcsInputError(f"duplicate id {ident!r} (first at {seen[key]})", file=file, line=loc, field="id")
        seen[key] = loc if not isinstance(loc, int) else f"line {loc}"


def build(file, frame, ids, coords, data, hover, locations) -> SensorSet:
    """The frozen ``SensorSet`` of the rows read, after the checks that need every row (ids unique)."""
    if not ids:
        raise GcsInputError("no sensors in the file", file=file, line=None)
    _check_unique_ids(ids, locations, file=file)
    coords_arr = np.array(coords, dtype=float).reshape(-1, 2)
    data_arr = np.array(data, dtype=float)
    hover_arr = None if hover is None else np.array(hover, dtype=float)
    for arr in (coords_arr, data_arr, hover_arr):
        if arr is not None:
            arr.setflags(write=False)
    return SensorSet(file, frame, tuple(ids), coords_arr, data_arr, hover_arr, tuple(locations))
