import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.discretize import piece_sensor_pairs, route_pieces

coords = st.floats(-3000, 3000, allow_nan=False)
points = st.lists(st.tuples(coords, coords), min_size=1, max_size=6)


@settings(max_examples=60, deadline=None)
@given(points, st.floats(5.0, 800.0))
def test_pieces_are_short_contiguous_and_cover_every_leg(stops, mu):
    depot = np.array([0.0, 0.0])
    pieces = route_pieces(depot, stops, mu)
    assert np.all(pieces.length_m <= mu * (1 + 1e-9))
    pts = np.vstack([depot, stops, depot])
    leg_len = np.hypot(*np.diff(pts, axis=0).T)
    per_leg = np.bincount(pieces.leg, weights=pieces.length_m, minlength=len(leg_len))
    assert per_leg == pytest.approx(leg_len, abs=1e-6)
    # Within a leg, each piece starts where the last ended; legs start at their start points.
    for leg in np.unique(pieces.leg):
        idx = np.flatnonzero(pieces.leg == leg)
        assert np.allclose(pieces.start[idx[0]], pts[leg])
        assert np.allclose(pieces.end[idx[-1]], pts[leg + 1])
        assert np.allclose(pieces.start[idx[1:]], pieces.end[idx[:-1]])


def test_no_stops_no_pieces_and_bad_mu_rejected():
    assert len(route_pieces([0, 0], np.zeros((0, 2)))) == 0
    with pytest.raises(ValueError):
        route_pieces([0, 0], [[1, 1]], 0.0)


@settings(max_examples=40, deadline=None)
@given(points, st.lists(st.tuples(coords, coords), min_size=1, max_size=15), st.floats(50.0, 1500.0))
def test_pairs_are_exactly_the_pieces_inside_each_disc(stops, sensors, r):
    pieces = route_pieces([0.0, 0.0], stops, 200.0)
    sensors = np.asarray(sensors)
    p, j, far = piece_sensor_pairs(pieces, sensors, r)
    got = set(zip(p.tolist(), j.tolist()))
    d0 = np.hypot(*(sensors[None] - pieces.start[:, None]).transpose(2, 0, 1))
    d1 = np.hypot(*(sensors[None] - pieces.end[:, None]).transpose(2, 0, 1))
    expect = {(a, b) for a, b in zip(*np.nonzero(np.maximum(d0, d1) <= r))}
    assert got == expect
    assert far == pytest.approx(np.maximum(d0, d1)[p, j])
    # The farthest point of a segment from a point is an end: sample the segments to confirm.
    t = np.linspace(0, 1, 11)[:, None, None]
    line = pieces.start[p][None] + t * (pieces.end[p] - pieces.start[p])[None]
    assert np.all(np.hypot(*(line - sensors[j][None]).transpose(2, 0, 1)) <= far + 1e-9)


# --- adaptive pieces (GCS's final allocation) -------------------------------------------------------------

from planner.model.discretize import AdaptivePieces, best_pairs, refine_pieces  # noqa: E402
from planner.model.params import Params  # noqa: E402
from planner.model.channel import Channel  # noqa: E402

_RATE = Channel(Params()).rate  # the paper's default link: H = 50 m


def _gap(rate, a, b, s):
    """(R(near) - R(far)) / R(0) of segment a -> b for sensor s, sampled densely."""
    t = np.linspace(0, 1, 201)[:, None]
    d = np.hypot(*(a + t * (b - a) - s).T)
    return (rate(d.min()) - rate(d.max())) / rate(0.0)


@settings(max_examples=50, deadline=None)
@given(points, st.lists(st.tuples(coords, coords), min_size=1, max_size=8), st.floats(10.0, 200.0),
       st.floats(0.05, 5.0), st.floats(0.5, 10.0))
def test_adaptive_pieces_cover_each_leg_exactly_and_nest_in_the_uniform_ones(stops, sensors, mu, loss, min_m):
    depot = np.array([0.0, 0.0])
    coarse = route_pieces(depot, stops, mu)
    rule = AdaptivePieces(loss_m=loss, min_m=min_m, top=0)
    fine = refine_pieces(coarse, np.asarray(sensors), _RATE, 1000.0, rule)
    pts = np.vstack([depot, stops, depot])
    leg_len = np.hypot(*np.diff(pts, axis=0).T)
    per_leg = np.bincount(fine.leg, weights=fine.length_m, minlength=len(leg_len))
    assert per_leg == pytest.approx(leg_len, abs=1e-6)
    assert np.all(fine.length_m <= mu * (1 + 1e-9))
    for leg in np.unique(fine.leg):
        idx = np.flatnonzero(fine.leg == leg)
        assert np.allclose(fine.start[idx[0]], pts[leg])
        assert np.allclose(fine.end[idx[-1]], pts[leg + 1])
        assert np.allclose(fine.start[idx[1:]], fine.end[idx[:-1]])
    # halving: every uniform boundary is an adaptive one, each adaptive piece is a power-of-two fraction of
    # its uniform piece, and none is cut below min_m (a piece is only halved when it is at least 2 min_m long)
    for leg in np.unique(coarse.leg):
        c_len = coarse.length_m[coarse.leg == leg]
        f_len = fine.length_m[fine.leg == leg]
        c_pos, f_pos = np.cumsum(c_len), np.cumsum(f_len)
        tol = 1e-6 * max(1.0, c_pos[-1])
        assert np.all(np.abs(f_pos[np.searchsorted(f_pos, c_pos - tol)] - c_pos) <= tol)
        if c_len[0] < 1e-3:
            continue
        owner = np.searchsorted(c_pos, f_pos - tol)
        level = np.log2(c_len[owner] / f_len)
        assert np.allclose(level, np.round(level), atol=1e-6)
        assert np.all((f_len >= min_m * (1 - 1e-9)) | (level < 0.5))


def test_adaptive_pieces_are_short_next_to_a_sensor_and_uniform_far_from_it():
    # a 1 km leg out of a stop straight above a sensor, and back
    sensor = np.array([[0.0, 0.0]])
    coarse = route_pieces([1000.0, 0.0], [[0.0, 0.0]], 50.0)
    rule = AdaptivePieces(loss_m=0.5, min_m=2.0)
    fine = refine_pieces(coarse, sensor, _RATE, 500.0, rule)
    d = np.hypot(*((fine.start + fine.end) / 2).T)
    assert fine.length_m[d < 100].max() < 15.0  # the rate falls 8.1 -> 5.1 Mbit/s over the first 100 m
    assert np.all(fine.length_m[d > 600] == pytest.approx(50.0))  # beyond r: nothing to lose, not cut
    # the rule holds where it was applied: every piece long enough to halve gives away at most loss_m metres
    big = np.flatnonzero((fine.length_m >= 2 * rule.min_m) & (np.maximum(
        np.hypot(*fine.start.T), np.hypot(*fine.end.T)) <= 500.0))
    for p in big:
        assert _gap(_RATE, fine.start[p], fine.end[p], sensor[0]) * fine.length_m[p] <= rule.loss_m * 1.01


def test_adaptive_pieces_reject_bad_rules():
    for kw in ({"loss_m": 0.0}, {"min_m": float("nan")}, {"top": -1}):
        with pytest.raises(ValueError):
            AdaptivePieces(**kw)


def test_best_pairs_keeps_each_pieces_best_sensors_and_the_protected_ones():
    p = np.array([0, 0, 0, 1, 1])
    j = np.array([0, 1, 2, 0, 2])
    far = np.array([30.0, 10.0, 20.0, 5.0, 50.0])
    bp, bj, bf = best_pairs(p, j, far, 1)
    assert list(zip(bp, bj)) == [(0, 1), (1, 0)]
    keep = np.array([False, False, True])
    bp, bj, bf = best_pairs(p, j, far, 1, keep)
    assert list(zip(bp, bj)) == [(0, 1), (0, 2), (1, 0), (1, 2)]
    assert best_pairs(p, j, far, 0)[1].tolist() == j.tolist()


from planner.model.discretize import split_shared  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(coords, coords, coords, coords), min_size=1, max_size=5),
       st.lists(st.tuples(coords, coords), min_size=1, max_size=4), st.floats(0.02, 2.0), st.floats(0.1, 5.0))
def test_split_shared_halves_each_piece_in_order_and_meets_the_rule(segs, sensors, loss, min_m):
    start = np.array([s[:2] for s in segs])
    end = np.array([s[2:] for s in segs])
    sxy = np.asarray(sensors, float)
    # every sensor transmits on every piece
    pair_piece = np.repeat(np.arange(len(segs)), len(sxy))
    pair_xy = np.tile(sxy, (len(segs), 1))
    rule = AdaptivePieces(loss_m=loss, min_m=min_m, top=0)
    sub_start, sub_end, parent = split_shared(start, end, pair_piece, pair_xy, _RATE, rule)
    assert np.all(np.diff(parent) >= 0) and set(parent) == set(range(len(segs)))
    for p in range(len(segs)):
        idx = np.flatnonzero(parent == p)
        assert np.allclose(sub_start[idx[0]], start[p]) and np.allclose(sub_end[idx[-1]], end[p])
        assert np.allclose(sub_start[idx[1:]], sub_end[idx[:-1]])  # contiguous, in order along the piece
        length = np.hypot(*(sub_end[idx] - sub_start[idx]).T)
        for q, L in zip(idx, length):
            if L >= 2 * min_m:  # long enough to halve, so it meets the rule for its worst sensor
                worst = max(_gap(_RATE, sub_start[q], sub_end[q], s) for s in sxy)
                assert worst * L <= loss * 1.02 + 1e-9


def test_split_shared_leaves_pieces_nobody_uses_or_with_a_flat_rate():
    start, end = np.array([[0.0, 0.0], [2000.0, 0.0]]), np.array([[50.0, 0.0], [2050.0, 0.0]])
    # one sensor under the first piece's start; nothing scheduled on the second
    sub_start, sub_end, parent = split_shared(start, end, [0], [[0.0, 0.0]], _RATE, AdaptivePieces(0.05, 0.5))
    assert list(parent).count(1) == 1 and np.allclose(sub_start[parent == 1], start[1])
    assert list(parent).count(0) > 4


def test_a_leg_to_a_sensor_ten_thousand_km_away_is_cut_only_where_a_sensor_hears_it():
    """An x/y file with one sensor 10,000 km out made 400,150 pieces (gcs plan ran for minutes in the LP and its
    pairs); the runs no sensor hears are one piece each, the others are the uniform pieces exactly."""
    from planner.model.discretize import LONG_LEG_PIECES

    rng = np.random.default_rng(0)
    sensors = np.vstack([rng.uniform(0, 3000, (30, 2)), [[1e7, 0.0]]])
    stops = np.vstack([sensors[:5], [[1e7, 0.0]]])
    uniform = route_pieces([0, 0], stops, 50.0)
    heard = route_pieces([0, 0], stops, 50.0, reach=(sensors, 200.0))
    assert len(uniform) == 400150 and len(heard) < 300
    assert heard.length_m.sum() == pytest.approx(uniform.length_m.sum(), rel=1e-12)
    assert np.all(np.diff(heard.leg) >= 0)
    same = {(tuple(s), tuple(e)) for s, e in zip(uniform.start, uniform.end)}
    short = heard.length_m <= 50.0 + 1e-9
    assert all((tuple(s), tuple(e)) in same for s, e in zip(heard.start[short], heard.end[short]))
    # every (piece, sensor) pair of the uniform cut is there, on the same piece
    pu, ju, fu = piece_sensor_pairs(uniform, sensors, 200.0)
    ph, jh, fh = piece_sensor_pairs(heard, sensors, 200.0)
    assert sorted(zip(ju, np.round(fu, 9))) == sorted(zip(jh, np.round(fh, 9)))
    # legs of ordinary length are not touched at all
    near = route_pieces([0, 0], sensors[:8], 50.0, reach=(sensors, 200.0))
    plain = route_pieces([0, 0], sensors[:8], 50.0)
    assert np.array_equal(near.start, plain.start) and np.array_equal(near.end, plain.end)
    assert LONG_LEG_PIECES * 50.0 >= 100e3
