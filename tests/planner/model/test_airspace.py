"""Airspace geometry: regions, clearance, and shortest paths around keep-out zones (hypothesis for geometry)."""

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st
from shapely.geometry import LineString, MultiPoint, Point, Polygon, box

from planner.model.airspace import Airspace, Zone, _polygons, clear_legs
from planner.model.zone_relevance import relevant_zones


def _square(cx, cy, h, name="z"):
    return Zone(name, box(cx - h, cy - h, cx + h, cy + h))


def test_a_wall_between_two_points_is_flown_around_at_the_buffer():
    a = Airspace((_square(0, 0, 100),), None, buffer_m=20)
    path = a.path((-300, 0), (300, 0))
    assert len(path) > 2  # not the straight line
    line = LineString(path)
    assert not line.intersects(box(-120, -120, 120, 120).buffer(-1e-6))
    assert a.polyline_clear(path)
    # shortest: over the mitred corners of the grown square, (122 m from the centre with the margin)
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
    expect = 2 * np.hypot(300 - 122, 122) + 2 * 122
    assert length == pytest.approx(expect, rel=1e-6)
    assert a.distances(np.array([[-300, 0], [300, 0]]))[0, 1] == pytest.approx(length)


def test_the_fence_keeps_paths_inside_and_a_concave_fence_bends_them():
    fence = Polygon([(0, 0), (1000, 0), (1000, 1000), (600, 1000), (600, 300), (400, 300), (400, 1000), (0, 1000)])
    a = Airspace((), fence, buffer_m=10)
    path = a.path((200, 800), (800, 800))
    assert a.polyline_clear(path) and len(path) == 4  # down round the notch's two concave corners and back up
    assert not a.leg_clear((200, 800), (800, 800))
    assert not a.leg_clear((5, 5), (200, 200))  # inside the fence but within the buffer of its edge


def _component(a, pts):
    """Index of the part of ``a.free`` nearest each point (a point in the band next to free belongs to it)."""
    parts = _polygons(a.free)
    return np.array([int(np.argmin([g.distance(Point(*p)) for g in parts])) for p in pts])


def _check_paths(a, pts):
    """Between every two points of one part: symmetric finite distances, clear paths of that length, never
    shorter than the straight line."""
    comp = _component(a, pts)
    pts = pts[comp == comp[0]]
    if len(pts) < 2:
        return
    d = a.distances(pts)
    assert np.allclose(d, d.T)
    assert np.all(np.isfinite(d))
    for i in range(len(pts) - 1):
        path = a.path(pts[i], pts[i + 1])
        length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
        assert a.polyline_clear(path)
        assert length >= np.hypot(*(pts[i + 1] - pts[i])) - 1e-6
        assert length == pytest.approx(d[i, i + 1], rel=1e-9, abs=1e-6)


_SQUARES = st.lists(st.tuples(st.floats(-800, 800), st.floats(-800, 800), st.floats(30, 200)), min_size=1, max_size=6)


@settings(max_examples=25, deadline=None)
@given(_SQUARES, st.integers(0, 2**31 - 1))
def test_paths_are_clear_and_no_shorter_than_the_straight_line(squares, seed):
    a = Airspace(tuple(_square(x, y, h) for x, y, h in squares), box(-1200, -1200, 1200, 1200), buffer_m=15)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1100, 1100, (30, 2))
    _check_paths(a, pts[[a.point_free(p) for p in pts]])


@settings(max_examples=25, deadline=None)
@given(_SQUARES, st.integers(0, 2**31 - 1), st.floats(0.02, 0.98))
# two buffers 0.5 m apart: the straight hop into free from the channel between them cuts a corner
@example(squares=[(325.0, 0.0, 30.0), (62.5, 0.0, 200.0)], seed=0, depth=0.25)
def test_points_in_the_band_outside_free_join_the_graph(squares, seed, depth):
    """A point clear of the blocker test but outside ``free`` (the margin / 2 band between them: where a
    pad or a point moved to the nearest allowed spot may lie) still has a clear path to every point of its part."""
    zones = tuple(_square(x, y, h) for x, y, h in squares)
    a = Airspace(zones, box(-1200, -1200, 1200, 1200), buffer_m=15)
    rng = np.random.default_rng(seed)
    # on the outline of the zones and of the fence grown/shrunk into the band, at a random depth across it
    d = a.buffer_m + a.margin_m * (0.5 + 0.5 * depth)
    rings = [g.exterior for z in zones for g in _polygons(z.shape.buffer(d, join_style="mitre", mitre_limit=2.0))]
    rings.append(box(-1200, -1200, 1200, 1200).buffer(-d, join_style="mitre", mitre_limit=2.0).exterior)
    band = np.array([ring.interpolate(f, normalized=True).coords[0] for ring in rings for f in rng.uniform(0, 1, 4)])
    band = band[[a.point_free(p) and not a.free.covers(Point(*p)) for p in band]]
    inside = rng.uniform(-1100, 1100, (10, 2))
    inside = inside[[a.free.covers(Point(*p)) for p in inside]]
    pts = np.vstack([band, inside])
    for p in band:
        assert a.point_free(p)
    _check_paths(a, pts)


def test_a_point_in_a_channel_between_two_buffers_enters_free_down_the_channel():
    """The buffers of two zones leave a 0.5 m channel (narrower than free's margin): the straight hop from a
    point in it to free's nearest point cuts the small zone's buffer, so the way in bends at its corner."""
    a = Airspace((_square(325, 0, 30), _square(62.5, 0, 200)), None, buffer_m=15)
    p, q = np.array([278.75, -38.93]), np.array([600.0, 0.0])
    assert a.point_free(p) and not a.free.covers(Point(*p))
    assert not a._visible(p[None], np.array([[279.5, -47.0]]))[0, 0]  # the hop to free's nearest point is blocked
    path = a.path(p, q)
    assert a.polyline_clear(path) and len(path) >= 4
    assert path[1][1] < -46  # down the channel, past the small zone's buffer, before turning
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
    assert a.distances(np.vstack([p, q]))[0, 1] == pytest.approx(length)
    back = a.path(q, p)
    assert a.polyline_clear(back) and float(np.sum(np.hypot(*np.diff(back, axis=0).T))) == pytest.approx(length)


def test_unreachable_names_the_sensor_and_its_distance():
    a = Airspace((Zone("lake", box(-500, -500, 500, 500)),), None, buffer_m=20)
    sensors = np.array([[0, 0], [-450, 0], [900, 0]])
    bad = a.unreachable(sensors, radius_m=100, home_xy=(900, 900))
    assert [u.sensor for u in bad] == [0]
    assert bad[0].distance_m == pytest.approx(522, abs=0.5)  # 500 + 20 buffer + 2 margin


def test_nearest_serving_stays_within_the_radius_of_every_sensor():
    a = Airspace((Zone("z", box(-100, -100, 100, 100)),), None, buffer_m=10)
    sensors = np.array([[80, 0], [80, 40]])
    q = a.nearest_serving((0, 20), sensors, radius_m=60)
    assert q is not None and a.point_free(q)
    assert np.all(np.hypot(*(sensors - q).T) <= 60)
    assert a.nearest_serving((0, 0), np.array([[0, 0]]), radius_m=50) is None


def test_clear_legs_names_the_drone_and_the_leg():
    from planner.model.plan import Stop, make_route

    class P:  # the two fields clear_legs reads
        depot_xy = (-300.0, 0.0)
        routes = (make_route((-300, 0), [Stop(300, 0, 1.0)], 10.0),)

    a = Airspace((_square(0, 0, 100),), None, buffer_m=20)
    assert clear_legs(a, P) == [(1, 1), (1, 2)]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(-3000, 3000), st.floats(-3000, 3000), st.floats(30, 400)), min_size=1,
                max_size=10), st.integers(0, 10_000))
def test_zones_left_out_by_relevant_zones_change_no_shortest_path(squares, seed):
    """Paths between seed points with only the relevant zones equal those with all zones, and stay clear of
    all of them (the convex-hull argument of relevant_zones)."""
    rng = np.random.default_rng(seed)
    zones = tuple(_square(x, y, s) for x, y, s in squares)
    full = Airspace(zones, None, buffer_m=15)
    pts = rng.uniform(-800, 800, (4, 2))
    pts = np.array([p for p in pts if full.point_free(p) and full.free.covers(Point(*p))])
    if len(pts) < 2:
        return
    keep = relevant_zones(zones, None, MultiPoint(pts).buffer(50), 15)
    part = Airspace(tuple(zones[i] for i in keep), None, buffer_m=15)
    d_full, d_part = full.distances(pts), part.distances(pts)
    assert np.allclose(d_full, d_part, rtol=1e-9, atol=1e-6, equal_nan=True)
    for i in range(len(pts) - 1):
        if np.isfinite(d_part[i, i + 1]):
            assert full.polyline_clear(part.path(pts[i], pts[i + 1]))


def test_relevant_zones_drops_zones_no_route_comes_near_and_follows_a_chain_of_zones():
    near, far = _square(300, 0, 50), _square(50_000, 0, 500)
    wall = Zone("wall", box(600, -5000, 700, 5000))  # routes round the near zone stay west of x = 350 ...
    beyond = _square(800, 4000, 200)  # ... but the wall's detour reaches this one's buffer: kept
    keep = relevant_zones((near, far, wall, beyond), None, MultiPoint([(0, 0), (1200, 0)]).buffer(10), 20)
    assert keep == (0, 2, 3)
    fence = box(-1000, -1000, 1000, 1000)
    assert relevant_zones((near, far), fence, Point(0, 0).buffer(10), 20) == (0,)
