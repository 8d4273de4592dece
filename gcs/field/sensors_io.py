"""Reading a user's sensor list (CSV or GeoJSON) into a validated, frozen ``SensorSet``.

CSV: a header row, then one sensor per row. Position columns are ``lat``/``lon`` (also ``latitude``,
``longitude``, ``lng``) or, for simulation studies, ``x``/``y`` in metres. Optional: ``id`` (default: the row
number, 1-based), ``data_mbit`` or ``data_bits`` (default: the caller's), ``hover_s``. Header names are matched
case-insensitively; blank lines and lines starting with ``#`` are skipped, and so are trailing separators
(``lat,lon,``). Line numbers in messages are the
file's own (an editor's), so the header is line 1 unless comments precede it.

The separator is the header's: a comma, or, when the header has none, a semicolon or a tab (what a spreadsheet
set to a decimal-comma locale exports). With a semicolon or tab a number may use a decimal comma (``-45,5``).
A number is a plain decimal (``-45.5``, ``1e6``): Python's other float spellings (``1_0``, non-ASCII
digits) are refused, since a user who typed them did not mean the value Python reads.

GeoJSON: a FeatureCollection of Point features (coordinates [lon, lat]) with the same optional properties
(``id`` may also be the feature's own ``id``). Locations in messages are ``features[i]``, 0-based.

Ids keep the user's type: a GeoJSON id stays a string or an integer; a CSV id that is a plain integer
(``7``, not ``007``) becomes an int, anything else stays a string.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs.errors import GcsInputError

__all__ = ["SensorSet", "read_sensors", "LAT_NAMES", "LON_NAMES"]

LAT_NAMES = ("lat", "latitude")
LON_NAMES = ("lon", "longitude", "lng")
_DATA_MBIT = "data_mbit"
_DATA_BITS = "data_bits"
_BITS_PER_MBIT = 1e6
_DECIMAL = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?", re.ASCII)
_DELIMITERS = (",", ";", "\t")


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


def read_sensors(path) -> SensorSet:
    """Read and validate a CSV or GeoJSON sensor file; raise ``GcsInputError`` naming file, line and field."""
    path = Path(path)
    name = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise GcsInputError(f"cannot read: {exc.strerror or exc}", file=name) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise GcsInputError(f"not UTF-8 text (byte {exc.start})", file=name) from None
    if not text.strip():
        raise GcsInputError("file is empty", file=name, line=1)
    if path.suffix.lower() in (".geojson", ".json") or text.lstrip().startswith("{"):
        return _read_geojson(name, text)
    return _read_csv(name, text)


# --------------------------------------------------------------------------------------------------- values

def _number(value, *, file, line, field, strict: bool = False, decimal_comma: bool = False) -> float:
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
            raise GcsInputError(f"not a number: {s!r}", file=file, line=line, field=field) from None
        if math.isfinite(out) and not _DECIMAL.fullmatch(plain):
            raise GcsInputError(f"not a number: {s!r}", file=file, line=line, field=field)
    if not math.isfinite(out):
        raise GcsInputError(f"not a finite number: {value!r}", file=file, line=line, field=field)
    return out


def _check_lat_lon(lat: float, lon: float, *, file, line, lat_field, lon_field) -> None:
    if not -90.0 <= lat <= 90.0:
        raise GcsInputError(f"latitude {lat} is outside [-90, 90]", file=file, line=line, field=lat_field)
    if not -180.0 <= lon <= 180.0:
        raise GcsInputError(f"longitude {lon} is outside [-180, 180]", file=file, line=line, field=lon_field)


def _non_negative(value: float, what: str, *, file, line, field) -> float:
    if value < 0:
        raise GcsInputError(f"{what} must not be negative, got {value:g}", file=file, line=line, field=field)
    return value


def _csv_id(cell: str):
    s = cell.strip()
    if s.isdigit() and (s == "0" or not s.startswith("0")):
        return int(s)
    if s.startswith("-") and s[1:].isdigit() and not s[1:].startswith("0"):
        return int(s)
    return s


def _check_unique_ids(ids, locations, *, file) -> None:
    seen: dict = {}
    for ident, loc in zip(ids, locations):
        key = (type(ident) is int, ident)  # the string "7" and the int 7 differ in JSON; so do they here
        if key in seen:
            raise GcsInputError(f"duplicate id {ident!r} (first at {seen[key]})", file=file, line=loc, field="id")
        seen[key] = loc if not isinstance(loc, int) else f"line {loc}"


def _build(file, frame, ids, coords, data, hover, locations) -> SensorSet:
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


# ------------------------------------------------------------------------------------------------------ CSV

def _header_index(header: list[str], names, *, file, what: str):
    hits = [i for i, h in enumerate(header) if h in names]
    if len(hits) > 1:
        cols = ", ".join(header[i] for i in hits)
        raise GcsInputError(f"more than one {what} column ({cols})", file=file, line=1, field=header[hits[1]])
    return hits[0] if hits else None


def _delimiter(text: str) -> str:
    """The header's separator: a comma, else a semicolon or a tab (the first of them the header holds)."""
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        return next((d for d in _DELIMITERS if d in line), ",")
    return ","


def _read_csv(file: str, text: str) -> SensorSet:
    delimiter = _delimiter(text)
    rows = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter, strict=True)
    header = None
    records = []  # (line number, cells)
    try:
        for cells in rows:
            if not cells or all(not c.strip() for c in cells) or cells[0].lstrip().startswith("#"):
                continue
            if header is None:
                header = [c.strip().lower() for c in cells]
            else:
                records.append((rows.line_num, cells))
    except csv.Error as exc:
        raise GcsInputError(f"malformed CSV: {exc}", file=file, line=rows.line_num) from None
    if header is None:
        raise GcsInputError("file is empty", file=file, line=1)
    # Trailing separators (``lat,lon,``: what a spreadsheet writes after its last column) carry nothing: the
    # unnamed columns at the header's end and blank cells past its named columns are dropped.
    while header and not header[-1]:
        header.pop()
    records = [(line, cells[:len(header)] if not any(c.strip() for c in cells[len(header):]) else cells)
               for line, cells in records]
    for i, h in enumerate(header):
        if not h:
            raise GcsInputError(f"empty column name (column {i + 1})", file=file, line=1, field=f"column {i + 1}")
        if h in header[:i]:
            raise GcsInputError("duplicate column", file=file, line=1, field=h)

    i_lat = _header_index(header, LAT_NAMES, file=file, what="latitude")
    i_lon = _header_index(header, LON_NAMES, file=file, what="longitude")
    i_x = header.index("x") if "x" in header else None
    i_y = header.index("y") if "y" in header else None
    geodetic = i_lat is not None or i_lon is not None
    local = i_x is not None or i_y is not None
    if geodetic and local:
        raise GcsInputError("give lat/lon or x/y columns, not both", file=file, line=1, field="x" if i_x is not None else "y")
    if geodetic:
        if i_lat is None:
            raise GcsInputError("missing column (need lat or latitude)", file=file, line=1, field="lat")
        if i_lon is None:
            raise GcsInputError("missing column (need lon, longitude or lng)", file=file, line=1, field="lon")
        i_a, i_b = i_lat, i_lon
    elif local:
        if i_x is None:
            raise GcsInputError("missing column (x/y input needs both)", file=file, line=1, field="x")
        if i_y is None:
            raise GcsInputError("missing column (x/y input needs both)", file=file, line=1, field="y")
        i_a, i_b = i_x, i_y
    else:
        raise GcsInputError(
            f"missing column: need lat and lon (or x and y); header has {', '.join(header)}",
            file=file, line=1, field="lat",
        )
    if _DATA_MBIT in header and _DATA_BITS in header:
        raise GcsInputError("give data_mbit or data_bits, not both", file=file, line=1, field=_DATA_BITS)
    i_mbit = header.index(_DATA_MBIT) if _DATA_MBIT in header else None
    i_bits = header.index(_DATA_BITS) if _DATA_BITS in header else None
    i_id = header.index("id") if "id" in header else None
    i_hover = header.index("hover_s") if "hover_s" in header else None

    def num(cell, **where) -> float:
        return _number(cell, decimal_comma=delimiter != ",", **where)

    ids, coords, data, hover, lines = [], [], [], ([] if i_hover is not None else None), []
    for row_no, (line, cells) in enumerate(records, 1):
        if len(cells) != len(header):
            raise GcsInputError(
                f"row has {len(cells)} fields, the header has {len(header)}", file=file, line=line,
                field=header[min(len(cells), len(header)) - 1] if len(cells) < len(header) else "row",
            )
        a = num(cells[i_a], file=file, line=line, field=header[i_a])
        b = num(cells[i_b], file=file, line=line, field=header[i_b])
        if geodetic:
            _check_lat_lon(a, b, file=file, line=line, lat_field=header[i_a], lon_field=header[i_b])
        coords.append((a, b))
        if i_id is None:
            ids.append(row_no)
        else:
            if not cells[i_id].strip():
                raise GcsInputError("missing value", file=file, line=line, field="id")
            ids.append(_csv_id(cells[i_id]))
        if i_mbit is not None and cells[i_mbit].strip():
            mbit = num(cells[i_mbit], file=file, line=line, field=_DATA_MBIT)
            data.append(_non_negative(mbit, "data", file=file, line=line, field=_DATA_MBIT) * _BITS_PER_MBIT)
        elif i_bits is not None and cells[i_bits].strip():
            bits = num(cells[i_bits], file=file, line=line, field=_DATA_BITS)
            data.append(_non_negative(bits, "data", file=file, line=line, field=_DATA_BITS))
        else:
            data.append(math.nan)  # blank: the caller's default
        if i_hover is not None:
            h = num(cells[i_hover], file=file, line=line, field="hover_s")
            hover.append(_non_negative(h, "hover time", file=file, line=line, field="hover_s"))
        lines.append(line)
    if not records:
        raise GcsInputError("no sensors: the file has a header but no rows", file=file, line=2)
    return _build(file, "geodetic" if geodetic else "local", ids, coords, data, hover, lines)


# -------------------------------------------------------------------------------------------------- GeoJSON

def _read_geojson(file: str, text: str) -> SensorSet:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GcsInputError(f"not valid JSON: {exc.msg} (column {exc.colno})", file=file, line=exc.lineno) from None
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        got = doc.get("type") if isinstance(doc, dict) else type(doc).__name__
        raise GcsInputError(f"expected a GeoJSON FeatureCollection, got {got!r}", file=file, field="type")
    features = doc.get("features")
    if not isinstance(features, list):
        raise GcsInputError("a FeatureCollection needs a 'features' list", file=file, field="features")
    if not features:
        raise GcsInputError("no sensors: the collection has no features", file=file, field="features")

    ids, coords, data, hover, locs = [], [], [], None, []
    has_hover = [isinstance(f, dict) and isinstance(f.get("properties"), dict) and "hover_s" in f["properties"]
                 for f in features]
    if any(has_hover):
        hover = []
    for i, feat in enumerate(features):
        loc = f"features[{i}]"
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            raise GcsInputError("not a GeoJSON Feature", file=file, line=loc, field="type")
        geom = feat.get("geometry")
        if not isinstance(geom, dict) or geom.get("type") != "Point":
            got = geom.get("type") if isinstance(geom, dict) else geom
            raise GcsInputError(f"expected a Point, got {got!r}", file=file, line=loc, field="geometry")
        pos = geom.get("coordinates")
        if not isinstance(pos, list) or len(pos) not in (2, 3):
            raise GcsInputError("a Point needs [lon, lat] coordinates", file=file, line=loc, field="coordinates")
        lon = _number(pos[0], file=file, line=loc, field="lon", strict=True)
        lat = _number(pos[1], file=file, line=loc, field="lat", strict=True)
        _check_lat_lon(lat, lon, file=file, line=loc, lat_field="lat", lon_field="lon")
        props = feat.get("properties") or {}
        if not isinstance(props, dict):
            raise GcsInputError("properties must be an object", file=file, line=loc, field="properties")
        ident = props.get("id", feat.get("id", i + 1))
        if isinstance(ident, bool) or not isinstance(ident, (int, str)) or ident == "":
            if isinstance(ident, float) and ident.is_integer():
                ident = int(ident)
            else:
                raise GcsInputError(f"id must be a string or an integer, got {json.dumps(ident)}",
                                    file=file, line=loc, field="id")
        if _DATA_MBIT in props and _DATA_BITS in props:
            raise GcsInputError("give data_mbit or data_bits, not both", file=file, line=loc, field=_DATA_BITS)
        if props.get(_DATA_MBIT) is not None:
            mbit = _number(props[_DATA_MBIT], file=file, line=loc, field=_DATA_MBIT)
            data.append(_non_negative(mbit, "data", file=file, line=loc, field=_DATA_MBIT) * _BITS_PER_MBIT)
        elif props.get(_DATA_BITS) is not None:
            bits = _number(props[_DATA_BITS], file=file, line=loc, field=_DATA_BITS)
            data.append(_non_negative(bits, "data", file=file, line=loc, field=_DATA_BITS))
        else:
            data.append(math.nan)
        if hover is not None:
            if "hover_s" not in props:
                raise GcsInputError("missing (other features give hover_s)", file=file, line=loc, field="hover_s")
            h = _number(props["hover_s"], file=file, line=loc, field="hover_s")
            hover.append(_non_negative(h, "hover time", file=file, line=loc, field="hover_s"))
        ids.append(ident)
        coords.append((lat, lon))
        locs.append(loc)
    return _build(file, "geodetic", ids, coords, data, hover, locs)
