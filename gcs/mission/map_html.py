"""``plan.html``: one self-contained page (folium on Leaflet) a person can read the plan from.

Layers, each toggled in the layer control: the sensors (coloured by their data), the hover points with their
radius r, each drone's route in its own colour (its tooltip gives the drone's time and length), the keep-out
zones and their buffer, the fence, home. A legend names the colours and the data scale.

Self-contained: folium links Leaflet, jQuery, Bootstrap and icon fonts from CDNs; this page uses Leaflet only
(circles, polylines, polygons, a layer control and a legend need nothing else) and inlines a local copy of
leaflet.js and leaflet.css, so every layer renders with no network. Only the OpenStreetMap base tiles need one.
The local copy is found at ``$GCS_LEAFLET_DIR``, Debian's ``libjs-leaflet`` (/usr/share/javascript/leaflet)
or an npm install (node_modules/leaflet/dist), in that order.
"""

from __future__ import annotations

import html
import os
from pathlib import Path

import numpy as np

from gcs.errors import GcsInputError

__all__ = ["ROUTE_COLOURS", "ZONE_FILL", "ZONE_OPACITY", "find_leaflet", "map_html"]

#: Route colours (matplotlib's tab10, so plan.png and plan.html agree).
ROUTE_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                 "#bcbd22", "#17becf")
ZONE_FILL = "#e0115f"
ZONE_OPACITY = 0.45
_LEAFLET_DIRS = ("/usr/share/javascript/leaflet", "node_modules/leaflet/dist", "/usr/lib/node_modules/leaflet/dist")


def find_leaflet() -> Path:
    """The folder holding leaflet.js and leaflet.css; refuses (``--map``) when there is none."""
    env = os.environ.get("GCS_LEAFLET_DIR")
    for d in ([env] if env else []) + list(_LEAFLET_DIRS):
        p = Path(d)
        if (p / "leaflet.js").is_file() and (p / "leaflet.css").is_file():
            return p
    raise GcsInputError("needs a local copy of Leaflet for a page that works offline: apt-get install "
                        "libjs-leaflet, npm install leaflet, or set GCS_LEAFLET_DIR", field="--map")


def _data_colour(mbit: np.ndarray):
    import branca.colormap as cm

    lo, hi = float(np.min(mbit)), float(np.max(mbit))
    scale = cm.LinearColormap(["#440154", "#31688e", "#35b779", "#fde725"], vmin=lo, vmax=max(hi, lo + 1e-9),
                              caption="sensor data, Mbit")
    return scale


def _legend(rows: list[tuple[str, str]], title: str, scale) -> str:
    stops = ", ".join(scale(scale.vmin + f * (scale.vmax - scale.vmin)) for f in np.linspace(0, 1, 5))
    ramp = (f'<div><span style="display:inline-block;width:60px;height:10px;margin-right:6px;'
            f'background:linear-gradient(to right, {stops})"></span>sensor data {scale.vmin:.0f}-{scale.vmax:.0f} '
            'Mbit</div>')
    items = ramp + "".join(f'<div><span style="display:inline-block;width:22px;height:10px;margin-right:6px;'
                    f'background:{c}"></span>{html.escape(t)}</div>' for c, t in rows)
    return (f'<div id="gcs-legend" style="position:fixed;bottom:24px;left:12px;z-index:1000;background:white;'
            f'padding:8px 10px;border:1px solid #888;border-radius:4px;font:12px sans-serif">'
            f'<b>{html.escape(title)}</b>{items}</div>')


def map_html(planned, leaflet_dir: Path | None = None) -> str:
    """The page for a geodetic plan (``planned.scenario.frame`` set) as text."""
    import branca.element as be
    import folium

    leaflet_dir = leaflet_dir or find_leaflet()
    sc, plan = planned.scenario, planned.plan
    frame = sc.frame
    r = planned.settings.params.radius

    def geo(xy):
        lat, lon = frame.to_geodetic(np.asarray(xy, float).reshape(-1, 2))
        return [[float(a), float(b)] for a, b in zip(lat, lon)]

    home = [float(sc.home[0]), float(sc.home[1])]
    m = folium.Map(location=home, zoom_start=14, tiles=None, control_scale=True)
    m.default_js, m.default_css = [], []  # no CDN: Leaflet is inlined below
    head = m.get_root().header
    head.add_child(be.Element(f"<style>{(leaflet_dir / 'leaflet.css').read_text()}</style>"), name="leaflet_css")
    head.add_child(be.Element(f"<script>{(leaflet_dir / 'leaflet.js').read_text()}</script>"), name="leaflet_js")
    folium.TileLayer("OpenStreetMap", name="base map (needs network)", control=True).add_to(m)

    airspace = sc.airspace
    if airspace is not None:
        zones = folium.FeatureGroup(name="keep-out zones")
        for src in airspace.source.zones:
            for poly in src.polygons:
                folium.Polygon([[float(b), float(a)] for a, b in poly[0]], color=ZONE_FILL, weight=1, fill=True,
                               fill_color=ZONE_FILL, fill_opacity=ZONE_OPACITY, tooltip=src.name).add_to(zones)
        buffer_group = folium.FeatureGroup(name=f"zone buffer ({airspace.airspace.buffer_m:g} m)")
        for z in airspace.airspace.zones:
            grown = z.shape.buffer(airspace.airspace.buffer_m)
            for part in getattr(grown, "geoms", [grown]):
                folium.PolyLine(geo(np.asarray(part.exterior.coords)), color=ZONE_FILL, weight=1,
                                dash_array="4 4").add_to(buffer_group)
        zones.add_to(m)
        buffer_group.add_to(m)
        if airspace.source.fence is not None:
            fence = folium.FeatureGroup(name="fence")
            ring = airspace.source.fence.polygons[0][0]
            folium.PolyLine([[float(b), float(a)] for a, b in ring], color="#000000", weight=2, dash_array="8 6",
                            tooltip=f"fence: {airspace.source.fence.name}").add_to(fence)
            fence.add_to(m)

    hover = folium.FeatureGroup(name=f"hover points (radius r = {r:.0f} m)")
    legend_rows = []
    for i, route in enumerate(plan.routes, 1):
        if not route.stops:
            continue
        colour = ROUTE_COLOURS[(i - 1) % len(ROUTE_COLOURS)]
        label = f"drone {i}: {route.completion_time_s:.0f} s, {route.length_m / 1000:.2f} km"
        group = folium.FeatureGroup(name=label)
        folium.PolyLine(geo(route.path_xy(plan.depot_xy)), color=colour, weight=4, opacity=1.0,
                        tooltip=label).add_to(group)
        group.add_to(m)
        legend_rows.append((colour, label))
        for s in route.stops:
            if s.hover_s <= 0:
                continue
            (lat, lon), = geo([s.xy])
            folium.Circle([lat, lon], radius=r, color=colour, weight=1, fill=True, fill_opacity=0.06).add_to(hover)
            folium.CircleMarker([lat, lon], radius=4, color=colour, fill=True, fill_opacity=1.0,
                                tooltip=f"drone {i}: hover {s.hover_s:.0f} s, {len(s.sensors)} sensor(s)").add_to(hover)
    hover.add_to(m)

    sensors = folium.FeatureGroup(name=f"sensors ({sc.sensors.n})")
    mbit = sc.problem.data_bits / 1e6
    scale = _data_colour(mbit)
    lat, lon = sc.sensors.lat, sc.sensors.lon
    for sid, a, b, d in zip(sc.sensors.ids, lat, lon, mbit):
        folium.CircleMarker([float(a), float(b)], radius=4, color="#222222", weight=1, fill=True,
                            fill_color=scale(float(d)), fill_opacity=1.0, tooltip=f"{sid}: {d:.1f} Mbit").add_to(sensors)
    sensors.add_to(m)
    folium.CircleMarker(home, radius=7, color="#000000", fill=True, fill_color="#ffffff", fill_opacity=1.0,
                        tooltip="home").add_to(m)

    if airspace is not None:
        legend_rows.append((ZONE_FILL, "keep-out zone"))
        if airspace.source.fence is not None:
            legend_rows.append(("#000000", "fence"))
    m.get_root().html.add_child(be.Element(_legend(legend_rows, f"{plan.algorithm}: T = {planned.completion_time_s:.0f} s", scale)))
    folium.LayerControl(collapsed=False).add_to(m)
    bounds = geo(np.vstack([plan.depot_xy, sc.problem.sensors_xy]))
    m.fit_bounds([[min(p[0] for p in bounds), min(p[1] for p in bounds)],
                  [max(p[0] for p in bounds), max(p[1] for p in bounds)]])
    _stable_ids(m.get_root())
    return m.get_root().render()


def _stable_ids(root) -> None:
    """Give every element of the page an id from its place in the tree instead of folium's random one
    (``os.urandom``), so the same plan writes the same plan.html byte for byte (``--seed`` reproduces files).
    Names are read at render time (``get_name()``), so renumbering before ``render`` renames consistently."""
    count = 0
    stack = [root]
    while stack:
        element = stack.pop()
        element._id = f"{count:032x}"
        count += 1
        stack.extend(reversed(list(element._children.values())))
