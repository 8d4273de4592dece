"""Reading a user's sensor list (CSV or GeoJSON) into a validated, frozen ``SensorSet``.

CSV: a header row, then one sensor per row. Position columns are ``lat``/``lon`` (also ``latitude``,
``longitude``, ``lng``) or, for simulation studies, ``x``/``y`` in metres. Optional: ``id`` (default: the row
number, 1-based), ``data_mbit`` or ``data_bits`` (default: the caller's), ``hover_s``. Header names are matched
case-insensitively; blank lines and lines starting with ``#`` are skipped, and so are trailing separators
(``lat,lon,``). A column whose name says it holds data in another unit (``data``, ``data_kbit``) is refused
(``gcs.field.sensor_values``). Line numbers in messages are the
file's own (an editor's), so the header is line 1 unless comments precede it.

The separator is the header's: a comma, or, when the header has none, a semicolon or a tab (what a spreadsheet
set to a decimal-comma locale exports). With a semicolon or tab a number may use a decimal comma (``-45,5``).
A number is a plain decimal (``-45.5``, ``1e6``): Python's other float spellings (``1_0``, non-ASCII
digits) are refused, since a user who typed them did not mean the value Python reads.

GeoJSON: a FeatureCollection of Point features (coordinates [lon, lat]) with the same optional properties
(``gcs.field.sensors_geojson``). Locations in messages are ``features[i]``, 0-based.

Encodings: UTF-8, with or without the byte-order mark Excel's "CSV UTF-8" writes, or UTF-16 with its mark
(Excel's "Unicode Text", tab-separated). Anything else is refused with the line of the first bad byte.

Ids keep the user's type: a GeoJSON id stays a string or an integer; a CSV id that is a plain integer
(``7``, not ``007``) becomes an int, anything else stays a string.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

from gcs.errors import GcsInputError
from gcs.field.sensor_values import (DATA_BITS as _DATA_BITS, DATA_MBIT as _DATA_MBIT, LAT_NAMES, LON_NAMES,
                                     BITS_PER_MBIT as _BITS_PER_MBIT, SensorSet, build as _build,
                                     check_data_columns, check_lat_lon as _check_lat_lon, looks_numeric,
                                     non_negative as _non_negative, number as _number)
from gcs.field.sensors_geojson import read_geojson as _read_geojson

__all__ = ["SensorSet", "read_sensors", "LAT_NAMES", "LON_NAMES"]

_DELIMITERS = (",", ";", "\t")


def read_sensors(path) -> SensorSet:
    """Read and validate a CSV or GeoJSON sensor file; raise ``GcsInputError`` naming file, line and field."""
    path = Path(path)
    name = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise GcsInputError(f"cannot read: {exc.strerror or exc}", file=name) from None
    _refuse_other_formats(path, raw, name)
    text = _decode(raw, name)
    if not text.strip():
        raise GcsInputError("file is empty", file=name, line=1)
    if path.suffix.lower() in (".geojson", ".json") or text.lstrip().startswith("{"):
        return _read_geojson(name, text)
    return _read_csv(name, text)


#: Files users export that are not CSV or GeoJSON: (suffixes, leading bytes, what to do instead).
_OTHER_FORMATS = (
    ((".kml", ".kmz", ".gpx"), (b"<",), "a KML/GPX (XML) file: gcs reads CSV or GeoJSON; export GeoJSON "
     "(QGIS: Export > Save Features As > GeoJSON; Google Earth: save as KML, then convert with ogr2ogr)"),
    ((".xlsx", ".xls", ".ods"), (b"PK\x03\x04", b"\xd0\xcf\x11\xe0"), "a spreadsheet workbook, not CSV: "
     "save it as CSV UTF-8 (Excel: File > Save As > CSV UTF-8)"),
    ((".shp", ".dbf", ".gpkg"), (), "a shapefile/GeoPackage: export the layer as GeoJSON or CSV"),
)


def _refuse_other_formats(path: Path, raw: bytes, name: str) -> None:
    """One line that says what the file is and what to export instead, rather than a CSV parser's complaint
    about its first bytes (a .kmz is a zip, so its name decides before its bytes)."""
    suffix = path.suffix.lower()
    head = raw.lstrip()[:8]
    for suffixes, magics, why in _OTHER_FORMATS:
        if suffix in suffixes or (suffix not in (".csv", ".txt", ".json", ".geojson") and
                                  any(head.startswith(m) for m in magics)):
            raise GcsInputError(why, file=name)


def _decode(raw: bytes, name: str) -> str:
    """The file's text: UTF-16 when it starts with a UTF-16 byte-order mark, else UTF-8 (a leading UTF-8 mark
    dropped)."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError as exc:
            raise GcsInputError(f"not UTF-16 text (byte {exc.start})", file=name) from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise GcsInputError(f"not UTF-8 text (byte {exc.start}): save it as UTF-8 (Excel: CSV UTF-8)",
                            file=name, line=line) from None


# ------------------------------------------------------------------------------------------------------ CSV

def _csv_id(cell: str):
    s = cell.strip()
    if s.isdigit() and (s == "0" or not s.startswith("0")):
        return int(s)
    if s.startswith("-") and s[1:].isdigit() and not s[1:].startswith("0"):
        return int(s)
    return s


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


_EXCEL_SEP = re.compile(r'\s*"?sep=(.)"?\s*')


def _read_csv(file: str, text: str) -> SensorSet:
    first, newline, rest = text.partition("\n")
    hint = _EXCEL_SEP.fullmatch(first.rstrip("\r"))
    if hint:  # Excel's "sep=;" line names the separator; blanked, so line numbers stay the file's
        text = newline + rest
    delimiter = hint.group(1) if hint else _delimiter(text)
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
    def holds_numbers(name: str) -> bool:
        i = header.index(name)
        return any(looks_numeric(cells[i], delimiter != ",") for _, cells in records if i < len(cells))

    check_data_columns(header, file=file, line=1, holds_numbers=holds_numbers)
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
