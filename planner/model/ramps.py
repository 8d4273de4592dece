"""Jerk-limited (S-curve) speed ramps, reduced to what a mission's timing needs.

Both autopilots ramp speed with a bounded jerk, not at a constant acceleration: ArduCopter 4.x's S-curves
(AC_WPNav: WPNAV_JERK, default 1 m/s^3, with WPNAV_ACCEL 2.5 m/s^2) and PX4 v1.14's jerk-limited trajectory,
always used in missions (MPC_JERK_AUTO, default 4 m/s^3, with MPC_ACC_HOR 3 m/s^2). A speed change from v0 to
v1 that starts and ends at zero acceleration, at most ``a`` m/s^2 and ``j`` m/s^3, lasts

    tau(dv) = dv / a + a / j     when dv >= a^2 / j (the acceleration reaches a and holds there),
    tau(dv) = 2 sqrt(dv / j)     otherwise (a triangle of acceleration peaking at sqrt(j dv)),

against dv / a for the trapezoid (``jerk None``). The profile is point-symmetric about its midpoint, so it
covers exactly (v0 + v1) / 2 * tau metres. The kinematics (planner.model.kinematics) therefore keep each ramp
one constant-acceleration piece of the same duration and length (effective acceleration dv / tau): times and
positions at the ramp ends are exact, only the speed inside a ramp is approximated by a straight line (the
energy integral of a ramp sees the right speeds for the right time overall, only their order inside the ramp
is smoothed; the error is second order in the power curve's bend over one ramp).

ArduCopter shapes its jerk ramps further (a snap limit derived from the attitude controller); that shortens
nothing here and is not modelled.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ramp_s", "ramp_m", "reach_mps", "peak_mps", "effective_accel", "check_jerk"]


def ramp_s(dv, accel_mps2: float, jerk_mps3: float | None):
    """Seconds of a speed change by ``dv`` (>= 0; array or scalar) starting and ending at zero acceleration."""
    dv = np.abs(np.asarray(dv, float))
    a = float(accel_mps2)
    if jerk_mps3 is None:
        return dv / a
    j = float(jerk_mps3)
    return np.where(dv >= a * a / j, dv / a + a / j, 2.0 * np.sqrt(dv / j))


def ramp_m(v0, v1, accel_mps2: float, jerk_mps3: float | None):
    """Metres covered by the ramp from ``v0`` to ``v1``: the mean speed times :func:`ramp_s`."""
    v0, v1 = np.asarray(v0, float), np.asarray(v1, float)
    return 0.5 * (v0 + v1) * ramp_s(v1 - v0, accel_mps2, jerk_mps3)


def effective_accel(dv, accel_mps2: float, jerk_mps3: float | None):
    """The constant acceleration with the ramp's duration: dv / tau(dv) (``accel_mps2`` for dv = 0)."""
    dv = np.abs(np.asarray(dv, float))
    tau = ramp_s(dv, accel_mps2, jerk_mps3)
    return np.where(tau > 0, dv / np.where(tau > 0, tau, 1.0), float(accel_mps2))


def reach_mps(v0: float, dist_m: float, accel_mps2: float, jerk_mps3: float | None) -> float:
    """The fastest speed reachable from ``v0`` within ``dist_m`` (also: the fastest from which a ramp down to
    ``v0`` fits, by symmetry): the root of (v0 + v1) / 2 * tau(v1 - v0) = dist, in closed form."""
    a, d, v0 = float(accel_mps2), max(0.0, float(dist_m)), float(v0)
    if jerk_mps3 is None:
        return math.sqrt(v0 * v0 + 2.0 * a * d)
    j = float(jerk_mps3)
    # long ramp: (2 v0 + dv) / 2 * (dv / a + a / j) = d, a quadratic in dv
    b, c = v0 / a + a / (2.0 * j), v0 * a / j - d
    dv = (-b + math.sqrt(b * b - 2.0 * c / a)) * a
    if dv < a * a / j:  # short ramp: (2 v0 + s^2) s / sqrt(j) = d with s = sqrt(dv), Cardano's real root
        p, q = 2.0 * v0, d * math.sqrt(j)
        r = math.sqrt(q * q / 4.0 + p ** 3 / 27.0)
        s = math.cbrt(q / 2.0 + r) + math.cbrt(q / 2.0 - r)
        dv = max(0.0, s * s)
    return v0 + dv


def peak_mps(dist_m, u0, u1, speed_mps: float, accel_mps2: float, jerk_mps3: float | None, iterations: int = 60):
    """Per leg, the highest speed of a leg ``dist_m`` long entered at ``u0`` and left at ``u1``: the cruise
    speed when both ramps fit, else the peak p with ramp_m(u0, p) + ramp_m(p, u1) = dist (monotone in p,
    bisected; the knot speeds guarantee p >= max(u0, u1) fits)."""
    d = np.asarray(dist_m, float)
    u0 = np.asarray(u0, float) * np.ones_like(d)
    u1 = np.asarray(u1, float) * np.ones_like(d)

    def used(p):
        return ramp_m(u0, p, accel_mps2, jerk_mps3) + ramp_m(p, u1, accel_mps2, jerk_mps3)

    lo = np.maximum(u0, u1)
    hi = np.full_like(d, float(speed_mps))
    fits = used(hi) <= d
    hi = np.maximum(hi, lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        ok = used(mid) <= d
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return np.where(fits, np.maximum(float(speed_mps), np.maximum(u0, u1)), lo)


def check_jerk(jerk_mps3) -> None:
    """ValueError naming the field unless ``jerk_mps3`` is None (no jerk limit) or a positive number."""
    if jerk_mps3 is None:
        return
    if isinstance(jerk_mps3, bool) or not isinstance(jerk_mps3, (int, float)) or not (
            math.isfinite(jerk_mps3) and jerk_mps3 > 0):
        raise ValueError(f"jerk_mps3 must be a positive number of m/s^3 or null (no jerk limit), not {jerk_mps3!r}")
