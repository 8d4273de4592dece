"""GeoJSON's legacy ``crs`` member (GeoJSON 2008; RFC 7946 dropped it, QGIS still writes it): positions are
read as WGS84 [lon, lat] degrees, so a file that names another system is refused instead of misread."""

from __future__ import annotations

from gcs.errors import GcsInputError

__all__ = ["WGS84_NAMES", "check_crs"]

#: ``crs`` names that mean WGS84 [lon, lat] degrees.
WGS84_NAMES = ("CRS84", "EPSG:4326", "EPSG::4326", "WGS84")


def check_crs(name: str, doc) -> None:
    """Refuse a legacy ``crs`` member naming anything but WGS84 degrees: a file in a projected system (UTM,
    Web Mercator) would otherwise be read as degrees, or its metres refused as out-of-range positions."""
    crs = doc.get("crs") if isinstance(doc, dict) else None
    if crs is None:
        return
    props = crs.get("properties") if isinstance(crs, dict) else None
    label = props.get("name") if isinstance(props, dict) else None
    if isinstance(label, str) and any(label.upper().replace("URN:OGC:DEF:CRS:", "").endswith(w) for w in WGS84_NAMES):
        return
    raise GcsInputError(f"crs {label if isinstance(label, str) else crs!r} is not WGS84: positions must be "
                        "[lon, lat] degrees (RFC 7946); reproject the file (e.g. ogr2ogr -t_srs EPSG:4326)",
                        file=name, field="crs")
