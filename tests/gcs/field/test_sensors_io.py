"""Reading sensor files: what is accepted, and one precise message for every kind of bad input."""

import json
import math

import numpy as np
import pytest

from gcs.errors import GcsInputError
from gcs.field.sensors_io import read_sensors


def _csv(tmp_path, text, name="s.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _geojson(tmp_path, doc, name="s.geojson"):
    p = tmp_path / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return p


def _feature(lon, lat, **props):
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat]}, "properties": props}


def _refused(path):
    with pytest.raises(GcsInputError) as exc:
        read_sensors(path)
    return exc.value


# ------------------------------------------------------------------------------------------------ accepted

def test_csv_with_ids_and_data(tmp_path):
    s = read_sensors(_csv(tmp_path, "id,lat,lon,data_mbit\nS001,48.1,11.5,12.5\nS002,48.2,11.6,\n7,48.3,11.7,3\n"))
    assert s.frame == "geodetic" and s.n == 3
    assert s.ids == ("S001", "S002", 7)
    np.testing.assert_allclose(s.coords, [[48.1, 11.5], [48.2, 11.6], [48.3, 11.7]])
    assert s.data_bits[0] == 12.5e6 and math.isnan(s.data_bits[1])
    np.testing.assert_allclose(s.data_bits_or(1e6), [12.5e6, 1e6, 3e6])
    assert s.locations == (2, 3, 4)


@pytest.mark.parametrize("lat,lon", [("latitude", "longitude"), ("Lat", "LNG"), ("LATITUDE", "lon")])
def test_csv_column_aliases(tmp_path, lat, lon):
    s = read_sensors(_csv(tmp_path, f"{lon},{lat}\n11.5,48.1\n"))
    np.testing.assert_allclose(s.coords, [[48.1, 11.5]])
    assert s.ids == (1,)  # default id: the row number


def test_csv_data_bits_bom_blank_and_comment_lines(tmp_path):
    s = read_sensors(_csv(tmp_path, "\ufeff# a comment\nlat,lon,data_bits\n\n1,2,300\n3,4,0\n"))
    np.testing.assert_allclose(s.data_bits, [300, 0])
    assert s.locations == (4, 5)  # the file's own line numbers


def test_csv_leading_zero_ids_stay_strings(tmp_path):
    assert read_sensors(_csv(tmp_path, "id,lat,lon\n007,1,2\n0,1,3\n-4,1,4\n")).ids == ("007", 0, -4)


def test_csv_local_frame_and_hover(tmp_path):
    s = read_sensors(_csv(tmp_path, "x,y,hover_s\n0,100.5,3\n-20,0,0\n"))
    assert s.frame == "local"
    np.testing.assert_allclose(s.coords, [[0, 100.5], [-20, 0]])
    np.testing.assert_allclose(s.hover_s, [3, 0])


def test_geojson_points(tmp_path):
    doc = {"type": "FeatureCollection", "features": [
        _feature(11.5, 48.1, id="a", data_mbit=2),
        {**_feature(11.6, 48.2, data_bits=5), "id": 9},
        _feature(-180, -90),
    ]}
    s = read_sensors(_geojson(tmp_path, doc))
    assert s.ids == ("a", 9, 3)
    np.testing.assert_allclose(s.coords, [[48.1, 11.5], [48.2, 11.6], [-90, -180]])
    assert s.data_bits[0] == 2e6 and s.data_bits[1] == 5 and math.isnan(s.data_bits[2])
    assert s.locations == ("features[0]", "features[1]", "features[2]")


# ------------------------------------------------------------------------------------------------- refused

@pytest.mark.parametrize("text,line,field,words", [
    ("", 1, None, "empty"),
    ("\n\n", 1, None, "empty"),
    ("lat,lon\n", 2, None, "no rows"),
    ("name,lon\nx,1\n", 1, "lat", "missing column"),
    ("lat,data_mbit\n1,2\n", 1, "lon", "missing column"),
    ("foo,bar\n1,2\n", 1, "lat", "missing column"),
    ("x\n1\n", 1, "y", "missing column"),
    ("lat,lon,x,y\n1,2,3,4\n", 1, "x", "not both"),
    ("lat,latitude,lon\n1,1,2\n", 1, "latitude", "more than one"),
    ("lat,lon,lat\n1,2,3\n", 1, "lat", "duplicate column"),
    ("lat,lon,data_mbit,data_bits\n1,2,3,4\n", 1, "data_bits", "not both"),
    ("lat,lon\n1,2\nabc,2\n", 3, "lat", "not a number"),
    ("lat,lon\n1,\n", 2, "lon", "missing value"),
    ("lat,lon\nnan,2\n", 2, "lat", "finite"),
    ("lat,lon\n1,inf\n", 2, "lon", "finite"),
    ("lat,lon\n90.0001,2\n", 2, "lat", "[-90, 90]"),
    ("lat,lon\n-91,2\n", 2, "lat", "[-90, 90]"),
    ("latitude,lng\n1,180.5\n", 2, "lng", "[-180, 180]"),
    ("lat,lon\n1,-181\n", 2, "lon", "[-180, 180]"),
    ("id,lat,lon\nA,1,2\nB,1,3\nA,1,4\n", 4, "id", "duplicate id 'A' (first at line 2)"),
    ("id,lat,lon\n5,1,2\n5,1,3\n", 3, "id", "duplicate"),
    ("id,lat,lon\n,1,2\n", 2, "id", "missing value"),
    ("lat,lon,data_mbit\n1,2,-0.5\n", 2, "data_mbit", "negative"),
    ("lat,lon,data_bits\n1,2,-1\n", 2, "data_bits", "negative"),
    ("lat,lon,data_mbit\n1,2,lots\n", 2, "data_mbit", "not a number"),
    ("x,y,hover_s\n1,2,-3\n", 2, "hover_s", "negative"),
    ("x,y,hover_s\n1,2,\n", 2, "hover_s", "missing value"),
    ("lat,lon\n1,2,3\n", 2, "row", "3 fields"),
    ("lat,lon,id\n1,2\n", 2, "lon", "2 fields"),
])
def test_bad_csv(tmp_path, text, line, field, words):
    err = _refused(_csv(tmp_path, text))
    assert err.line == line and err.field == field and words in err.message
    assert str(err).startswith(f"{tmp_path / 's.csv'}:{line}: ")


def test_missing_file(tmp_path):
    err = _refused(tmp_path / "nope.csv")
    assert err.file.endswith("nope.csv") and "cannot read" in err.message


def test_not_utf8(tmp_path):
    p = tmp_path / "s.csv"
    p.write_bytes(b"lat,lon\n\xff\xfe,1\n")
    assert "UTF-8" in _refused(p).message


_OK = _feature(1, 2)


@pytest.mark.parametrize("doc,line,field,words", [
    ("", 1, None, "empty"),
    ("{not json", 1, None, "not valid JSON"),
    ([1, 2], None, "type", "FeatureCollection"),
    ({"type": "Feature", "geometry": {"type": "Point", "coordinates": [1, 2]}}, None, "type", "FeatureCollection"),
    ({"type": "FeatureCollection"}, None, "features", "'features' list"),
    ({"type": "FeatureCollection", "features": []}, None, "features", "no sensors"),
    ({"type": "FeatureCollection", "features": [_OK, {"type": "Feature", "geometry":
      {"type": "LineString", "coordinates": [[1, 2], [3, 4]]}}]}, "features[1]", "geometry", "expected a Point"),
    ({"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": None}]},
     "features[0]", "geometry", "expected a Point"),
    ({"type": "FeatureCollection", "features": [[1, 2]]}, "features[0]", "type", "not a GeoJSON Feature"),
    ({"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {"type": "Point",
      "coordinates": [1]}}]}, "features[0]", "coordinates", "[lon, lat]"),
    ({"type": "FeatureCollection", "features": [_feature(1, 95)]}, "features[0]", "lat", "[-90, 90]"),
    ({"type": "FeatureCollection", "features": [_feature(200, 5)]}, "features[0]", "lon", "[-180, 180]"),
    ({"type": "FeatureCollection", "features": [_feature("1", 5)]}, "features[0]", "lon", None),
    ({"type": "FeatureCollection", "features": [_feature(1, None)]}, "features[0]", "lat", "expected a number"),
    ({"type": "FeatureCollection", "features": [_feature(1, 2, id="a"), _feature(1, 3, id="a")]},
     "features[1]", "id", "duplicate id 'a' (first at features[0])"),
    ({"type": "FeatureCollection", "features": [_feature(1, 2, id=[1])]}, "features[0]", "id", "string or"),
    ({"type": "FeatureCollection", "features": [_feature(1, 2, data_mbit=-3)]}, "features[0]", "data_mbit",
     "negative"),
    ({"type": "FeatureCollection", "features": [_feature(1, 2, data_bits="x")]}, "features[0]", "data_bits",
     "not a number"),
    ({"type": "FeatureCollection", "features": [_feature(1, 2, data_mbit=True)]}, "features[0]", "data_mbit",
     "expected a number"),
    ({"type": "FeatureCollection", "features": [_feature(1, 2, hover_s=1), _feature(1, 3)]}, "features[1]",
     "hover_s", "missing"),
])
def test_bad_geojson(tmp_path, doc, line, field, words):
    err = _refused(_geojson(tmp_path, doc))
    assert err.line == line and err.field == field
    assert words is None or words in err.message


def test_nan_in_geojson_is_refused(tmp_path):
    err = _refused(_geojson(tmp_path, '{"type": "FeatureCollection", "features": [{"type": "Feature", '
                                      '"geometry": {"type": "Point", "coordinates": [NaN, 1]}}]}'))
    assert err.field == "lon" and "finite" in err.message


def test_error_text_shape(tmp_path):
    err = _refused(_csv(tmp_path, "lat,lon\n1,x\n"))
    assert str(err) == f"{tmp_path / 's.csv'}:2: lon: not a number: 'x'"


# ------------------------------------------------------------------ separators and number spellings (QA)

@pytest.mark.parametrize("sep", [";", "\t"])
def test_csv_separated_by_semicolons_or_tabs_with_decimal_commas(tmp_path, sep):
    # a spreadsheet in a decimal-comma locale exports "lat;lon;data_mbit" rows with "-45,5"
    text = sep.join(["Lat", "Lon", "data_mbit"]) + "\r\n" + sep.join(["-45,5", "-70,25", "2,5"]) + "\r\n" \
        + sep.join(["-45.51", "-70.2", "3"]) + "\r\n"
    s = read_sensors(_csv(tmp_path, text))
    np.testing.assert_allclose(s.coords, [[-45.5, -70.25], [-45.51, -70.2]])
    np.testing.assert_allclose(s.data_bits, [2.5e6, 3e6])


def test_comma_separated_file_keeps_refusing_a_decimal_comma(tmp_path):
    err = _refused(_csv(tmp_path, 'lat,lon\n"-45,5",-70.2\n'))
    assert (err.line, err.field) == (2, "lat") and "not a number" in err.message and "decimal comma" in err.message


@pytest.mark.parametrize("cell", ["1_0", "\u0661", "\uff11", "1.2.3", "0x10"])
def test_numbers_python_reads_but_a_user_did_not_write_are_refused(tmp_path, cell):
    # float("1_0") is 10 and float("\u0661") (an Arabic-Indic one) is 1: both used to plan silently
    err = _refused(_csv(tmp_path, f"lat,lon\n{cell},1\n"))
    assert (err.line, err.field) == (2, "lat") and "not a number" in err.message


def test_unterminated_quote_is_named_as_such(tmp_path):
    err = _refused(_csv(tmp_path, 'lat,lon\n1,1\n"2,2\n3,3\n'))
    assert err.line is not None and "malformed CSV" in err.message


def test_trailing_separators_are_not_columns(tmp_path):
    # a spreadsheet's export: a separator after the last column, on the header and on some rows
    s = read_sensors(_csv(tmp_path, "lat,lon,data_mbit,\n1,2,3,\n4,5,6\n7,8,9,,\n"))
    np.testing.assert_allclose(s.coords, [[1, 2], [4, 5], [7, 8]])
    np.testing.assert_allclose(s.data_bits, [3e6, 6e6, 9e6])


@pytest.mark.parametrize("text,line,field", [
    ("lat,,lon\n1,2,3\n", 1, "column 2"),  # an unnamed column inside the header
    ("lat,lon\n1,2,3\n", 2, "row"),  # a value past the header's columns
    ("lat,lon,\n1,2,x\n", 2, "row"),  # a value under a trailing separator
])
def test_unnamed_columns_with_values_are_still_refused(tmp_path, text, line, field):
    err = _refused(_csv(tmp_path, text))
    assert (err.line, err.field) == (line, field)


# ------------------------------------------------------------------------- files as exporters write them

def test_qgis_export_crs84_single_multipoints_and_upper_case_properties(tmp_path):
    """QGIS writes a legacy crs member, point layers as one-position MultiPoints and keeps the user's
    property case; geojson.io writes numbers as strings when typed in its table."""
    doc = {"type": "FeatureCollection", "name": "sensors",
           "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:OGC:1.3:CRS84"}},
           "features": [
               {"type": "Feature", "properties": {"fid": 1, "ID": "A", "Data_Mbit": 12.5},
                "geometry": {"type": "MultiPoint", "coordinates": [[-93.6, 41.9]]}},
               {"type": "Feature", "properties": {"fid": 2, "ID": "B", "Data_Mbit": "7"},
                "geometry": {"type": "Point", "coordinates": [-93.61, 41.91, 280.0]}}]}
    s = read_sensors(_geojson(tmp_path, doc))
    assert s.ids == ("A", "B")
    np.testing.assert_allclose(s.coords, [[41.9, -93.6], [41.91, -93.61]])
    np.testing.assert_allclose(s.data_bits, [12.5e6, 7e6])


@pytest.mark.parametrize("crs", ["urn:ogc:def:crs:EPSG::32615", "EPSG:3857"])
def test_geojson_in_a_projected_crs_is_refused_not_misread(tmp_path, crs):
    doc = {"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": crs}},
           "features": [_feature(45.0, 40.0)]}  # small enough to pass as degrees: it must not
    err = _refused(_geojson(tmp_path, doc))
    assert err.field == "crs" and "not WGS84" in err.message


@pytest.mark.parametrize("geometry,words", [
    ({"type": "MultiPoint", "coordinates": [[1, 2], [1, 3]]}, "MultiPoint of 2 positions"),
    ({"type": "MultiPoint", "coordinates": []}, "MultiPoint of 0 positions"),
    (None, "no position"),
])
def test_features_that_are_not_one_position_are_refused_by_name(tmp_path, geometry, words):
    doc = {"type": "FeatureCollection", "features": [_OK, {"type": "Feature", "properties": {}, "geometry": geometry}]}
    err = _refused(_geojson(tmp_path, doc))
    assert (err.line, err.field) == ("features[1]", "geometry") and words in err.message


def test_geojson_property_names_differing_only_in_case_are_refused(tmp_path):
    err = _refused(_geojson(tmp_path, {"type": "FeatureCollection", "features": [_feature(1, 2, id="a", ID="b")]}))
    assert err.line == "features[0]" and "case-insensitive" in err.message


def test_excel_csv_bom_crlf_quoted_headers_and_extra_columns(tmp_path):
    p = tmp_path / "excel.csv"
    p.write_bytes(b'\xef\xbb\xbf"ID","Lat","Long","Data_Mbit","Notes"\r\n'
                  b'"S1","41.9","-93.6","12.5","near barn"\r\n"S2","41.91","-93.61","3","x, y"\r\n')
    s = read_sensors(p)
    assert s.ids == ("S1", "S2")
    np.testing.assert_allclose(s.coords, [[41.9, -93.6], [41.91, -93.61]])
    np.testing.assert_allclose(s.data_bits, [12.5e6, 3e6])


def test_excel_unicode_text_is_utf16_tab_separated(tmp_path):
    p = tmp_path / "unicode.txt"
    p.write_bytes("id\tlat\tlon\tdata_mbit\r\n1\t41,9\t-93,6\t5\r\n".encode("utf-16"))
    s = read_sensors(p)
    np.testing.assert_allclose(s.coords, [[41.9, -93.6]])
    np.testing.assert_allclose(s.data_bits, [5e6])


def test_a_windows_1252_file_is_refused_at_its_line(tmp_path):
    p = tmp_path / "s.csv"
    p.write_bytes("id,lat,lon\ncapteur \u00e9,41.9,-93.6\n".encode("cp1252"))
    err = _refused(p)
    assert err.line == 2 and "CSV UTF-8" in err.message


@pytest.mark.parametrize("column", ["data", "data_kbit", "Data (MB)", "data_size_mb", "DATA[bytes]"])
def test_a_data_column_in_another_unit_is_refused_not_defaulted(tmp_path, column):
    err = _refused(_csv(tmp_path, f"id,lat,lon,{column}\n1,41.9,-93.6,500\n"))
    assert err.line == 1 and err.field == column.lower() and "data_mbit" in err.message
    err = _refused(_geojson(tmp_path, {"type": "FeatureCollection", "features": [_feature(1, 2, **{column: 5})]}))
    assert err.line == "features[0]" and err.field == column.lower()


@pytest.mark.parametrize("column", ["data_source", "datalogger"])
def test_other_columns_starting_with_data_are_ignored(tmp_path, column):
    s = read_sensors(_csv(tmp_path, f"id,lat,lon,{column},data_mbit\n1,41.9,-93.6,x,4\n"))
    np.testing.assert_allclose(s.data_bits, [4e6])
    assert math.isnan(read_sensors(_csv(tmp_path, f"id,lat,lon,{column}\n1,41.9,-93.6,x\n")).data_bits[0])


@pytest.mark.parametrize("name,data,words", [
    ("sensors.kml", b'<?xml version="1.0"?><kml xmlns="http://www.opengis.net/kml/2.2"></kml>', "KML"),
    ("sensors.kmz", b"PK\x03\x04rest of a zip", "KML"),
    ("sensors.xlsx", b"PK\x03\x04rest of a zip", "CSV UTF-8"),
    ("sensors", b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1 an old .xls", "CSV UTF-8"),
    ("sensors.shp", b"\x00\x00'\n", "GeoJSON"),
])
def test_other_formats_users_export_are_named_with_what_to_do(tmp_path, name, data, words):
    p = tmp_path / name
    p.write_bytes(data)
    err = _refused(p)
    assert words in err.message and err.line is None and "\n" not in str(err)


def test_excel_sep_line_names_the_separator_and_keeps_line_numbers(tmp_path):
    s = read_sensors(_csv(tmp_path, "sep=;\r\nid;lat;lon;data_mbit\r\n1;41,9;-93,6;5\r\n"))
    np.testing.assert_allclose(s.coords, [[41.9, -93.6]])
    assert s.locations == (3,)
    err = _refused(_csv(tmp_path, '"sep=,"\nid,lat,lon\n1,41.9,-93.6\n2,95,-93.6\n'))
    assert (err.line, err.field) == (4, "lat")


def test_swapped_lat_lon_is_suggested():
    from gcs.field.sensor_values import check_lat_lon

    with pytest.raises(GcsInputError, match=r"swapped"):
        check_lat_lon(-93.6, 41.9, file="f", line=2, lat_field="lat", lon_field="lon")
    with pytest.raises(GcsInputError) as exc:
        check_lat_lon(95.0, 120.0, file="f", line=2, lat_field="lat", lon_field="lon")
    assert "swapped" not in exc.value.message


def test_a_data_column_of_notes_is_not_taken_for_data(tmp_path):
    """Only a data-named column that holds numbers is refused: 'data' with text in it is some other column."""
    s = read_sensors(_csv(tmp_path, "id,lat,lon,data\n1,41.9,-93.6,logger A\n2,41.8,-93.6,\n"))
    assert np.isnan(s.data_bits).all()
    s = read_sensors(_geojson(tmp_path, {"type": "FeatureCollection",
                                         "features": [_feature(1, 2, data="installed 2024")]}))
    assert np.isnan(s.data_bits).all()
    err = _refused(_geojson(tmp_path, {"type": "FeatureCollection", "features": [_feature(1, 2, data="12.5")]}))
    assert err.field == "data"

