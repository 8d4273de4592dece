"""Propulsion energy of a rotary-wing drone over its timed trajectory.

Level flight at horizontal speed V (Zeng, Xu and Zhang, "Energy minimization for wireless communication with
rotary-wing UAV", IEEE Trans. Wireless Commun. 18(4), 2019, Eq. (12); reference [50] of Qin et al.):

    P(V) = P0 (1 + 3 V^2 / U_tip^2)                                   blade profile
         + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)       induced
         + (1/2) d0 rho s A V^3                                       parasite (fuselage drag)

with P0 = (delta / 8) rho s A Omega^3 R^3, Pi = (1 + k) W^(3/2) / sqrt(2 rho A), v0 = sqrt(W / (2 rho A)).
Zeng's Table I airframe: W = 20 N, rho = 1.225 kg/m^3, R = 0.4 m, A = 0.503 m^2, Omega = 300 rad/s,
U_tip = 120 m/s, s = 0.05, delta = 0.012, k = 0.1, d0 = 0.6, giving P0 = 79.86 W, Pi = 88.63 W, v0 = 4.03 m/s;
hover P(0) = P0 + Pi = 168.5 W.

Vertical motion (our choices, documented in the README):

* climbing at v_z > 0: P(V_h) + W v_z, the level-flight power plus the rate of work against gravity (the
  usual first-order climb model: the rotor's extra induced power is neglected, W v_z dominates);
* descending at v_z < 0: P(V_h), no credit for the potential energy released. A descending multirotor still
  carries its weight on the rotors (it cannot glide or regenerate), and slow descents sit in the vortex-ring
  region where momentum theory underestimates power, so crediting W v_z would be optimistic; this choice is
  conservative by at most W |v_z| (30 W at 1.5 m/s for the paper's airframe);
* on the ground (Phase.GROUND): motors idle or off, 0 W.

Zeng's trajectory energy also carries (1/2) m (|v(T)|^2 - |v(0)|^2); every sortie starts and ends at rest, so
that term is zero over a sortie and is not added piece by piece.

Integration: within a constant-acceleration piece the speed varies (trapezoidal legs), so the power is
integrated by Gauss-Legendre quadrature on each piece, split where the speed is smallest (the only place |v|
can have a kink); P is smooth in V, so 8 nodes are exact to ~1e-9 relative on the pieces kinematics makes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from planner.model.trajectory import Phase, Trajectory

__all__ = ["EnergyParams", "power_w", "piece_energy_j", "trajectory_energy_wh", "energy_at", "chain_legs", "braking_from",
           "max_range_speed_mps", "max_endurance_speed_mps"]

J_PER_WH = 3600.0
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True)
class EnergyParams:
    """An airframe's power parameters (Zeng et al. 2019) and its battery. Units in the names; ``d0``, ``solidity``
    dimensionless; ``reserve_fraction`` of ``battery_wh`` is never planned into; ``battery_swap_s`` on the pad."""

    battery_wh: float
    reserve_fraction: float
    battery_swap_s: float
    weight_n: float
    P0_w: float
    Pi_w: float
    tip_speed_mps: float
    v0_mps: float
    d0: float
    rho_kgm3: float
    solidity: float
    rotor_area_m2: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"energy {f.name} must be a finite number, not {value!r}")
            if f.name in ("reserve_fraction", "battery_swap_s", "d0"):
                if value < 0:
                    raise ValueError(f"energy {f.name} must be >= 0, not {value!r}")
            elif value <= 0:
                raise ValueError(f"energy {f.name} must be positive, not {value!r}")
        if self.reserve_fraction >= 1:
            raise ValueError(f"energy reserve_fraction must be below 1, not {self.reserve_fraction!r}")

    @property
    def usable_wh(self) -> float:
        """What a sortie may use: battery_wh x (1 - reserve_fraction)."""
        return self.battery_wh * (1.0 - self.reserve_fraction)

    @property
    def hover_power_w(self) -> float:
        return float(power_w(self, 0.0))

    def with_battery(self, battery_wh: float | None = None, reserve_fraction: float | None = None) -> "EnergyParams":
        changes = {}
        if battery_wh is not None:
            changes["battery_wh"] = float(battery_wh)
        if reserve_fraction is not None:
            changes["reserve_fraction"] = float(reserve_fraction)
        return replace(self, **changes)


def power_w(e: EnergyParams, speed_mps, climb_mps=0.0):
    """Propulsion power (W) at horizontal speed ``speed_mps`` and vertical speed ``climb_mps`` (see module)."""
    v = np.abs(np.asarray(speed_mps, float))
    v2 = v * v
    r = v2 / (2.0 * e.v0_mps ** 2)
    # sqrt(1 + r^2) - r, written as 1 / (sqrt(1 + r^2) + r) to stay accurate at high speed
    induced = e.Pi_w * np.sqrt(1.0 / (np.sqrt(1.0 + r * r) + r))
    p = (e.P0_w * (1.0 + 3.0 * v2 / e.tip_speed_mps ** 2) + induced
         + 0.5 * e.d0 * e.rho_kgm3 * e.solidity * e.rotor_area_m2 * v2 * v)
    p = p + e.weight_n * np.maximum(np.asarray(climb_mps, float), 0.0)
    return p if p.ndim else float(p)


def piece_energy_j(traj: Trajectory, e: EnergyParams) -> np.ndarray:
    """Energy (J) of each piece: the power at the piece's velocity, integrated over its duration."""
    n = len(traj)
    dur = traj.dur
    v0h, ah = traj.v0[:, :2], traj.a[:, :2]
    # time of least horizontal speed inside the piece: |v| may have a kink there (velocity through zero)
    aa = np.einsum("ij,ij->i", ah, ah)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_min = np.where(aa > 0, -np.einsum("ij,ij->i", v0h, ah) / aa, 0.0)
    t_min = np.clip(np.nan_to_num(t_min), 0.0, dur)
    total = np.zeros(n)
    for lo, hi in ((np.zeros(n), t_min), (t_min, dur)):
        half = 0.5 * (hi - lo)
        tau = (lo + half)[:, None] + half[:, None] * _NODES[None, :]  # (n, 8)
        vx = traj.v0[:, 0:1] + traj.a[:, 0:1] * tau
        vy = traj.v0[:, 1:2] + traj.a[:, 1:2] * tau
        vz = traj.v0[:, 2:3] + traj.a[:, 2:3] * tau
        p = power_w(e, np.hypot(vx, vy), vz)
        total += half * (p @ _WEIGHTS)
    total[traj.phase == int(Phase.GROUND)] = 0.0
    return total


def trajectory_energy_wh(traj: Trajectory, e: EnergyParams) -> float:
    """Energy (Wh) of a whole trajectory, hovers, climb and descent included, ground time free."""
    return float(piece_energy_j(traj, e).sum() / J_PER_WH)


def energy_at(traj: Trajectory, e: EnergyParams, t_s) -> np.ndarray:
    """Cumulative energy (Wh) used by times ``t_s`` (piecewise-linear inside a piece: for reports and plots)."""
    per = piece_energy_j(traj, e)
    cum = np.concatenate([[0.0], np.cumsum(per)])
    t = np.clip(np.atleast_1d(np.asarray(t_s, float)), traj.start_s, traj.end_s)
    i = np.clip(np.searchsorted(traj.t0, t, side="right") - 1, 0, len(traj) - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(traj.dur[i] > 0, (t - traj.t0[i]) / traj.dur[i], 1.0)
    return (cum[i] + frac * per[i]) / J_PER_WH


def _argmin(f, lo: float, hi: float) -> float:
    from scipy.optimize import minimize_scalar

    return float(minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6}).x)


def max_range_speed_mps(e: EnergyParams, v_max: float = 60.0) -> float:
    """The speed of least energy per metre, argmin P(V) / V (Zeng et al.: about 18 m/s for their airframe)."""
    return _argmin(lambda v: power_w(e, v) / v, 0.5, v_max)


def max_endurance_speed_mps(e: EnergyParams, v_max: float = 60.0) -> float:
    """The speed of least power, argmin P(V)."""
    return _argmin(lambda v: power_w(e, v), 0.0, v_max)


def ramp_energy_j(e: EnergyParams, peak_mps, accel_mps2: float) -> np.ndarray:
    """Energy (J) to accelerate level from rest to ``peak_mps`` at ``accel_mps2`` (or brake from it to rest):
    the integral of P over the ramp, (1 / a) * integral_0^peak P(u) du (Gauss-Legendre in u)."""
    peak = np.asarray(peak_mps, float)
    half = 0.5 * peak
    u = half[..., None] * (1.0 + _NODES)
    return half * (power_w(e, u) @ _WEIGHTS) / np.asarray(accel_mps2, float)


def rest_to_rest_legs(e: EnergyParams, limits, dist_m) -> tuple[np.ndarray, np.ndarray]:
    """(time s, energy Wh) of level legs flown from rest to rest under ``limits`` (planner.model.kinematics
    Limits: trapezoidal profile at the cruise speed; instant acceleration when ``accel_mps2`` is None)."""
    d = np.asarray(dist_m, float)
    return chain_legs(e, limits, d, np.ones(d.size + 1, bool))


def chain_legs(e: EnergyParams, limits, dist_m, stop, cap_mps=None) -> tuple[np.ndarray, np.ndarray]:
    """(time s, energy Wh) of each level leg of a chain of straight legs flown as the kinematics fly it
    (planner.model.kinematics: at rest at the knots flagged in ``stop``, len(dist_m) + 1 of them, and past the
    others at the fastest speed that still allows every later stop and corner; ``cap_mps``: each knot's corner
    speed, planner.model.corners.corner_caps of the knots, None: no corners). A chain whose knots are all stops
    costs exactly :func:`rest_to_rest_legs`; a pass-through knot costs only the braking to its corner speed."""
    from planner.model.kinematics import knot_speeds, leg_times, ramp_accels

    d = np.asarray(dist_m, float)
    jerk = getattr(limits, "jerk_mps3", None)
    u = knot_speeds(d, np.asarray(stop, bool), limits.speed_mps, limits.accel_mps2, cap_mps, jerk)
    times = leg_times(d, u[:-1], u[1:], limits.speed_mps, limits.accel_mps2, jerk)
    t_acc, t_mid, t_brk, peak = times
    joules = power_w(e, peak) * t_mid
    if limits.accel_mps2 is not None and jerk is not None:
        # each S-curve ramp as the kinematics fly it: one constant acceleration of the same time and length
        up, down = ramp_accels(u[:-1], u[1:], times, limits.accel_mps2, jerk)
        joules = joules + (ramp_energy_j(e, peak, up) - ramp_energy_j(e, u[:-1], up)
                           + ramp_energy_j(e, peak, down) - ramp_energy_j(e, u[1:], down))
    elif limits.accel_mps2 is not None:
        a = limits.accel_mps2
        # the ramp from u to the peak is the ramp from rest to the peak less the ramp from rest to u
        joules = joules + (2.0 * ramp_energy_j(e, peak, a) - ramp_energy_j(e, u[:-1], a)
                           - ramp_energy_j(e, u[1:], a))
    return t_acc + t_mid + t_brk, joules / J_PER_WH


def braking_from(e: EnergyParams, limits, speed_mps) -> tuple[np.ndarray, np.ndarray]:
    """(time s, energy Wh) of braking level from ``speed_mps`` to rest at the template's acceleration (nothing
    with instant acceleration)."""
    from planner.model.ramps import effective_accel, ramp_s

    u = np.asarray(speed_mps, float)
    if limits.accel_mps2 is None:
        return np.zeros_like(u), np.zeros_like(u)
    jerk = getattr(limits, "jerk_mps3", None)
    if jerk is None:
        return u / limits.accel_mps2, ramp_energy_j(e, u, limits.accel_mps2) / J_PER_WH
    return (ramp_s(u, limits.accel_mps2, jerk),
            ramp_energy_j(e, u, effective_accel(u, limits.accel_mps2, jerk)) / J_PER_WH)


def climb_and_landing(e: EnergyParams, limits, altitude_m: float) -> tuple[float, float, float]:
    """(climb s, descent s, energy Wh) of the vertical take-off to ``altitude_m`` and the landing from it."""
    stages = limits.climb_stages(altitude_m)
    climb_s = limits.climb_s(altitude_m)
    high = max(0.0, altitude_m - limits.land_alt_m)
    down_s = high / limits.descent_mps + (altitude_m - high) / limits.land_mps
    joules = sum(h / v * power_w(e, 0.0, v) for h, v in stages) + down_s * power_w(e, 0.0)
    return climb_s, down_s, joules / J_PER_WH
