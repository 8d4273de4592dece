"""gcs.mission.sortie_airspace: the pad legs battery sorties add go round the zones, and cost what they fly."""

import numpy as np
from hypothesis import given, settings, strategies as st
from shapely.geometry import box

from gcs.mission.sortie_airspace import HomeLegs
from gcs.mission.templates import load_template
from planner.model.airspace import Airspace, Zone
from planner.model.energy import rest_to_rest_legs
from planner.model.plan import Stop

T = load_template("ardupilot-copter")
E, LIMITS = T.energy, T.limits(10.0)


@settings(max_examples=25, deadline=None)
@given(y=st.floats(-900, 900), x=st.floats(450, 1500), width=st.floats(20, 200), half=st.floats(100, 700))
def test_the_way_to_any_point_beyond_a_wall_is_clear_and_costs_at_least_the_straight_leg(y, x, width, half):
    a = Airspace((Zone("wall", box(200, -half, 200 + width, half)),), None, buffer_m=20)
    if not a.point_free((x, y)):
        return
    legs = HomeLegs(a, (0.0, 0.0), E, LIMITS)
    pts = np.vstack([[0.0, 0.0], legs.via(x, y), [x, y]])
    assert a.polyline_clear(pts)
    t, wh = legs.cost([[x, y]])
    t0, wh0 = rest_to_rest_legs(E, LIMITS, [np.hypot(x, y)])
    assert wh[0] >= wh0[0] - 1e-9 and t[0] >= t0[0] - 1e-9
    assert legs.length(x, y) >= np.hypot(x, y) - 1e-6
    out, back = legs.out_and_back([Stop(x, y, 5.0)])
    assert [(s.x, s.y) for s in back] == [(s.x, s.y) for s in out][::-1] and all(s.hover_s == 0 for s in out)


def test_without_an_airspace_the_legs_are_straight():
    legs = HomeLegs(None, (10.0, 0.0), E, LIMITS)
    assert legs.via(500.0, 0.0).shape == (0, 2)
    t, wh = legs.cost([[500.0, 0.0]])
    assert (t, wh) == tuple(rest_to_rest_legs(E, LIMITS, [490.0]))
