"""Zeng et al.'s power model and its integration over trajectories."""

import math

import numpy as np
import pytest

from planner.model.energy import (EnergyParams, energy_at, max_endurance_speed_mps, max_range_speed_mps,
                                  piece_energy_j, power_w, trajectory_energy_wh)
from planner.model.trajectory import Phase, Piece, Trajectory

ZENG = EnergyParams(battery_wh=74.0, reserve_fraction=0.2, battery_swap_s=120.0, weight_n=20.0, P0_w=79.86,
                    Pi_w=88.63, tip_speed_mps=120.0, v0_mps=4.03, d0=0.6, rho_kgm3=1.225, solidity=0.05,
                    rotor_area_m2=0.503)


def _reference_power(v, e=ZENG):
    """The formula exactly as printed (Zeng et al. 2019, Eq. (12))."""
    return (e.P0_w * (1 + 3 * v ** 2 / e.tip_speed_mps ** 2)
            + e.Pi_w * math.sqrt(math.sqrt(1 + v ** 4 / (4 * e.v0_mps ** 4)) - v ** 2 / (2 * e.v0_mps ** 2))
            + 0.5 * e.d0 * e.rho_kgm3 * e.solidity * e.rotor_area_m2 * v ** 3)


def test_power_matches_the_printed_formula_and_zengs_figures():
    for v in (0.0, 3.0, 10.0, 18.0, 30.0):
        assert power_w(ZENG, v) == pytest.approx(_reference_power(v), rel=1e-12)
    assert power_w(ZENG, 0.0) == pytest.approx(168.49, abs=0.01)  # hover: P0 + Pi
    assert max_range_speed_mps(ZENG) == pytest.approx(18.3, abs=0.1)  # Zeng: V_mr about 18 m/s
    assert max_endurance_speed_mps(ZENG) == pytest.approx(10.2, abs=0.1)
    assert ZENG.usable_wh == pytest.approx(59.2)


def test_climb_adds_the_work_against_gravity_and_descent_gets_no_credit():
    assert power_w(ZENG, 0.0, 2.5) == pytest.approx(168.49 + 20 * 2.5)
    assert power_w(ZENG, 0.0, -1.5) == pytest.approx(168.49)


def _traj():
    pieces, t = [], 0.0

    def add(d, p0, v0, a, ph):
        nonlocal t
        pieces.append(Piece(t, d, p0, v0, a, ph))
        t += d

    add(10.0, (0, 0, 0), (0, 0, 0), (0, 0, 0), Phase.GROUND)
    add(20.0, (0, 0, 0), (0, 0, 2.5), (0, 0, 0), Phase.CLIMB)
    add(4.0, (0, 0, 50), (0, 0, 0), (2.5, 0, 0), Phase.CRUISE)  # 0 -> 10 m/s
    add(30.0, (20, 0, 50), (10, 0, 0), (0, 0, 0), Phase.CRUISE)
    add(4.0, (320, 0, 50), (10, 0, 0), (-2.5, 0, 0), Phase.CRUISE)
    add(60.0, (340, 0, 50), (0, 0, 0), (0, 0, 0), Phase.HOVER)
    add(6.0, (340, 0, 50), (0, 0, 0), (-1.0, 1.0, 0), Phase.CRUISE)  # diagonal from rest
    return Trajectory.from_pieces(pieces)


def test_integration_matches_fine_sampling_with_varying_speed():
    traj = _traj()
    t = np.linspace(traj.start_s, traj.end_s, 2_000_001)
    v = traj.velocity(t)
    p = power_w(ZENG, np.hypot(v[:, 0], v[:, 1]), v[:, 2])
    p[t < 10.0] = 0.0  # on the ground
    fine = np.trapezoid(p, t) / 3600
    assert trajectory_energy_wh(traj, ZENG) == pytest.approx(fine, rel=1e-6)
    per = piece_energy_j(traj, ZENG)
    assert per[0] == 0.0
    assert per[1] == pytest.approx(20 * (168.49 + 50.0))
    assert per[5] == pytest.approx(60 * 168.49)
    assert per[3] == pytest.approx(30 * power_w(ZENG, 10.0))


def test_energy_at_is_cumulative_and_ends_at_the_total():
    traj = _traj()
    e = energy_at(traj, ZENG, [0.0, 10.0, 30.0, traj.end_s, traj.end_s + 100])
    assert e[0] == e[1] == 0.0
    assert e[2] == pytest.approx(20 * 218.49 / 3600)
    assert e[3] == e[4] == pytest.approx(trajectory_energy_wh(traj, ZENG))
    assert np.all(np.diff(e) >= 0)


@pytest.mark.parametrize("field,value", [("battery_wh", 0.0), ("reserve_fraction", 1.0), ("P0_w", math.nan),
                                         ("battery_swap_s", -1.0)])
def test_bad_parameters_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        EnergyParams(**{**ZENG.__dict__, field: value})


def test_rest_to_rest_legs_match_the_timed_flight():
    from planner.model.energy import climb_and_landing, rest_to_rest_legs
    from planner.model.kinematics import FlightSpec, Limits, Point, timed_flight

    for accel in (2.5, None):
        lim = Limits(12.0, accel, 2.5, 1.5, 0.5, 10.0)
        spec = FlightSpec((0.0, 0.0), 50.0, (Point(300.0, 400.0, 50.0, 60.0), Point(310.0, 400.0, 50.0, 5.0)))
        flight = timed_flight(lim, spec)
        t, wh = rest_to_rest_legs(ZENG, lim, [500.0, 10.0, np.hypot(310, 400)])
        up, down, vert = climb_and_landing(ZENG, lim, 50.0)
        assert flight.landed_s == pytest.approx(t.sum() + 65.0 + up + down)
        want = wh.sum() + vert + 65.0 * power_w(ZENG, 0.0) / 3600
        assert trajectory_energy_wh(flight.trajectory, ZENG) == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("template", ["px4-multicopter", "ardupilot-copter", "paper"])
def test_chain_legs_price_a_chain_as_the_kinematics_fly_it(template):
    """Pass-through knots cost no braking and no start: the chain's legs add up to the energy integrated over the
    timed trajectory of the same flight (less its climb and landing); all stops give rest_to_rest_legs."""
    from gcs.mission.templates import load_template
    from planner.model.energy import chain_legs, climb_and_landing, rest_to_rest_legs, trajectory_energy_wh
    from planner.model.corners import corner_caps
    from planner.model.kinematics import FlightSpec, Point, timed_flight

    t = load_template(template)
    e, lim = t.energy, t.limits(12.0)
    d = np.array([300.0, 5.0, 400.0, 80.0, 260.0])
    stop = [True, False, False, True, False, True]
    x = np.concatenate([[0.0], np.cumsum(d)])
    pts = tuple(Point(float(v), 0.0, 50.0, 0.0, s) for v, s in zip(x[1:], stop[1:]))  # stops, no hold
    flight = timed_flight(lim, FlightSpec((0.0, 0.0), 50.0, pts))
    knots = np.append(x, 0.0)[:, None] * [1.0, 0.0]  # out along x and straight back to the pad
    lt, le = chain_legs(e, lim, np.append(d, x[-1]), stop + [True], corner_caps(knots, lim))
    assert le.sum() + climb_and_landing(e, lim, 50.0)[2] == pytest.approx(
        trajectory_energy_wh(flight.trajectory, e), rel=1e-9)
    assert np.allclose(chain_legs(e, lim, d, [True] * 6)[1], rest_to_rest_legs(e, lim, d)[1])
    if lim.accel_mps2 is not None:
        assert le[1:3].sum() < rest_to_rest_legs(e, lim, d[1:3])[1].sum()
