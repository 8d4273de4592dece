"""plan.html: self-contained (no script or stylesheet from the network), and in headless Chromium with the
network cut off the routes' colours and the zones' fill are on the screenshot as pixels."""

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from gcs.cli import main
from gcs.mission.map_html import ROUTE_COLOURS, ZONE_FILL, ZONE_OPACITY, find_leaflet

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"
CHROMIUM = next((shutil.which(c) for c in ("chromium", "chromium-browser", "google-chrome") if shutil.which(c)), None)


def _rgb(hex_colour):
    return np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)], float)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    find_leaflet()  # .ci/run installs libjs-leaflet; without it --map refuses, tested below
    out = tmp_path_factory.mktemp("map") / "mission"
    r = CliRunner().invoke(main, ["plan", str(EXAMPLES / "sensors.csv"), "-k", "3", "--no-fly",
                                  str(EXAMPLES / "zones.geojson"), "--fence", str(EXAMPLES / "fence.geojson"),
                                  "--map", "--out", str(out)])
    assert r.exit_code == 0, r.output
    return out / "plan.html"


def test_the_page_loads_nothing_from_the_network(page):
    text = page.read_text()
    assert "L.map(" in text and "L.polygon(" in text and "L.polyline(" in text
    assert not re.findall(r"<script[^>]+src=", text)
    assert not re.findall(r"<link[^>]+stylesheet", text)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_headless_chromium_shows_routes_and_zones(page, tmp_path):
    import matplotlib.image as mpimg

    shot = tmp_path / "shot.png"
    subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--host-resolver-rules=MAP * ~NOTFOUND", "--window-size=1200,900", "--virtual-time-budget=3000",
                    f"--screenshot={shot}", page.as_uri()], check=True, capture_output=True, timeout=120)
    img = mpimg.imread(shot)[:, :, :3] * 255
    doc = json.loads((page.parent / "plan.json").read_text())
    used = [ROUTE_COLOURS[u["id"] - 1] for u in doc["uavs"] if u["waypoints"]]
    assert len(used) == 3
    for colour in used:
        hits = np.sum(np.all(np.abs(img - _rgb(colour)) <= 8, axis=2))
        assert hits > 300, f"route colour {colour}: {hits} pixels"
    # the zone fill over Leaflet's empty-map grey (#ddd), as the page draws it with no tiles
    fill = ZONE_OPACITY * _rgb(ZONE_FILL) + (1 - ZONE_OPACITY) * 221
    hits = np.sum(np.all(np.abs(img - fill) <= 8, axis=2))
    assert hits > 5000, f"zone fill: {hits} pixels"


def test_map_without_a_local_leaflet_is_refused_before_planning(tmp_path, monkeypatch):
    import gcs.mission.map_html as mh

    monkeypatch.setattr(mh, "_LEAFLET_DIRS", ())
    monkeypatch.setenv("GCS_LEAFLET_DIR", str(tmp_path / "none"))
    out = tmp_path / "m"
    r = CliRunner().invoke(main, ["plan", str(EXAMPLES / "sensors.csv"), "--map", "--out", str(out)])
    assert r.exit_code == 2 and "--map" in r.output and "libjs-leaflet" in r.output and not out.exists()


def test_the_same_plan_writes_the_same_page(tmp_path):
    """folium names every element with os.urandom; the page is renumbered so --seed reproduces plan.html."""
    find_leaflet()
    from gcs.mission.map_html import map_html
    from gcs.mission.planning import plan_mission
    from gcs.mission.settings import PlanOptions

    planned = plan_mission(EXAMPLES / "near-home-heavy.csv", None, PlanOptions(uavs=2))
    first, second = map_html(planned), map_html(planned)
    assert first == second
    assert re.search(r"var map_0{29}[0-9a-f]{3} = L\.map\(", first)  # numbered, not random
