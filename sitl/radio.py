"""The sensors' radio as the simulated drones hear it: link budget, small-scale fading, slow shadowing.

This is the simulator's own implementation of the physical link, written from the paper (Qin et al. 2019,
Section 3.1 and Table 3), not a copy of the planner's model: the planner averages the fading analytically
(Gauss-Hermite quadrature of the ergodic capacity); here the fading is *drawn*, one Rician |g|^2 per
coherence interval and per drone-sensor link, and the rate of each interval is integrated over time.

Link budget (Table 3): sensor transmit power p = 10 dBm, channel power gain beta0 = -50 dB at 1 m, path-loss
exponent alpha = 2.6, noise power -110 dBm, bandwidth B = 1 MHz, Rician factor K = 2, 2.4 GHz, unit antenna
gains, receiver sensitivity p_min = -84 dBm. With d the 3-D drone-sensor distance:

    SNR(d)    = p beta0 d^-alpha / noise                              (Eqs. (4)-(6))
    rate      = B log2(1 + SNR(d) |g|^2 10^(S/10))                    (Eq. (9) without interference)
    g         = sqrt(K/(K+1)) + sqrt(1/(K+1)) CN(0, 1)                (Eq. (7))
    range     = lambda / (4 pi) sqrt(p / p_min) = 498.2 m             (Eq. (12), free space)

S is the sensor's shadowing in dB, drawn once per sensor per flight from N(0, sigma^2) (``shadowing_db``;
0 reproduces the paper's model, which has none). The planner never sees S. A sensor farther than the range
(plus ``RANGE_SLACK_M`` of position noise) cannot be decoded at all; within it the rate formula holds. The
range gate uses the free-space budget without shadowing, as Eq. (12) defines the radius the plan relies on;
shadowing acts on the rate.

Coherence time (``coherence_s``): by default Tc = 0.423 / f_D with the maximum Doppler shift
f_D = v f_c / c (the usual rule of thumb, the geometric mean of the two classic definitions; Rappaport,
*Wireless Communications*, Eq. (5.40.c)), v the drone's speed. A hovering drone is not still: it sways
and the scatterers around the sensor move, so v is floored at ``MIN_DOPPLER_SPEED_MPS`` (1 m/s, Tc = 53 ms).
At 10 m/s Tc = 5.3 ms, so a transmission of seconds spans hundreds of independent intervals and the
small-scale fading averages out, as the issue expects; what remains is the shadowing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pyproj import Geod

__all__ = ["LinkBudget", "Fading", "SensorField", "coherence_time_s", "RANGE_SLACK_M", "MIN_DOPPLER_SPEED_MPS"]

_C = 299_792_458.0
_GEOD = Geod(ellps="WGS84")

#: Position noise allowed at the edge of the range (GPS-level, and the planner's own frame conversion).
RANGE_SLACK_M = 0.5

#: Speed floor (m/s) for the default coherence time of a hovering drone.
MIN_DOPPLER_SPEED_MPS = 1.0


def _db(x: float) -> float:
    return 10 ** (x / 10)


@dataclass(frozen=True)
class LinkBudget:
    """Table 3 of the paper (values as printed there; units in the names)."""

    tx_power_dbm: float = 10.0
    beta0_db: float = -50.0
    noise_dbm: float = -110.0
    path_loss_exp: float = 2.6
    bandwidth_hz: float = 1e6
    rician_k: float = 2.0
    carrier_hz: float = 2.4e9
    p_min_dbm: float = -84.0

    @property
    def snr_1m(self) -> float:
        """Linear mean SNR at 1 m: p beta0 / noise."""
        return _db(self.tx_power_dbm + self.beta0_db - self.noise_dbm)

    @property
    def range_m(self) -> float:
        """3-D distance at which the free-space received power falls to p_min (Eq. (12), unit gains)."""
        wavelength = _C / self.carrier_hz
        return wavelength / (4 * math.pi) * math.sqrt(_db(self.tx_power_dbm - self.p_min_dbm))

    def mean_snr(self, dist3d_m) -> np.ndarray:
        d = np.maximum(np.asarray(dist3d_m, dtype=float), 1.0)  # the model holds from the 1 m reference on
        return self.snr_1m * d ** (-self.path_loss_exp)

    def in_range(self, dist3d_m) -> np.ndarray:
        return np.asarray(dist3d_m, dtype=float) <= self.range_m + RANGE_SLACK_M


def coherence_time_s(speed_mps: float, carrier_hz: float = 2.4e9) -> float:
    """0.423 / f_D, f_D = v f_c / c, v floored at ``MIN_DOPPLER_SPEED_MPS`` (see the module docstring)."""
    doppler = max(float(speed_mps), MIN_DOPPLER_SPEED_MPS) * carrier_hz / _C
    return 0.423 / doppler


class Fading:
    """Rician |g|^2 per coherence interval for the links of one drone.

    Intervals run back to back on the drone's clock; each link (sensor) gets an independent draw in each
    interval, drawn when first needed. ``bits(sensor, snr, t, dt, tc)`` integrates B log2(1 + snr |g|^2)
    over [t, t + dt], cutting at interval boundaries, with whole intervals drawn in one vectorised batch.
    """

    def __init__(self, budget: LinkBudget, rng: np.random.Generator):
        self.budget = budget
        self.rng = rng
        self._end_s = -math.inf  # end of the current interval
        self._gain: dict[int, float] = {}

    def draw(self, size=None):
        k = self.budget.rician_k
        re = self.rng.standard_normal(size) / math.sqrt(2)
        im = self.rng.standard_normal(size) / math.sqrt(2)
        return (math.sqrt(k / (k + 1)) + math.sqrt(1 / (k + 1)) * re) ** 2 + (1 / (k + 1)) * im**2

    def _roll(self, t: float, tc: float) -> None:
        if t >= self._end_s - 1e-12:
            self._end_s = t + tc
            self._gain = {}

    def gain(self, sensor: int, t: float, tc: float) -> float:
        """|g|^2 of ``sensor``'s link in the interval containing ``t``."""
        self._roll(t, tc)
        if sensor not in self._gain:
            self._gain[sensor] = float(self.draw())
        return self._gain[sensor]

    def bits(self, sensor: int, snr: float, t: float, dt: float, tc: float) -> float:
        """Bits delivered by ``sensor`` at mean SNR ``snr`` (shadowing included) over [t, t + dt]."""
        b = self.budget.bandwidth_hz
        total, end = 0.0, t + dt
        self._roll(t, tc)
        first = min(dt, self._end_s - t)
        total += b * math.log2(1 + snr * self.gain(sensor, t, tc)) * first
        t += first
        if t >= end - 1e-12:
            return total
        whole = int((end - t) / tc)
        if whole:
            total += b * tc * float(np.sum(np.log2(1 + snr * self.draw(whole))))
            t += whole * tc
        if t < end - 1e-12:
            self._end_s = -math.inf
            total += b * math.log2(1 + snr * self.gain(sensor, t, tc)) * (end - t)
        return total


@dataclass
class _Sensor:
    ident: object
    lat: float
    lon: float
    data_bits: float
    shadow_db: float
    left_bits: float
    busy: list = field(default_factory=list)  # [(drone, t0, t1)] recent receptions, for exclusivity
    wanted: tuple | None = None  # (drone, time) of a scheduled slot refused because another drone held it
    complete_s: float | None = None  # simulated time the last bit arrived
    completed_by: int | None = None


class SensorField:
    """The ground sensors every simulated drone of one flight shares: position, data left, shadowing, and
    who is receiving from whom. A sensor transmits to one drone at a time: ``claim`` refuses a drone an
    interval that overlaps another drone's reception from the same sensor (the vehicles of a fleet step in
    turn on one simulated clock, so the check is on time intervals, not on who stepped first)."""

    def __init__(self, sensors, budget: LinkBudget = LinkBudget(), shadowing_db: float = 0.0, seed: int = 0):
        """``sensors``: iterable of (id, lat, lon, data_bits)."""
        self.budget = budget
        self.seed = int(seed)
        self.shadowing_db = float(shadowing_db)
        self._rows = [(i, float(a), float(b), float(c)) for i, a, b, c in sensors]
        self.lat = np.array([r[1] for r in self._rows])
        self.lon = np.array([r[2] for r in self._rows])
        self.flight = -1
        self.flying: set[int] = set()
        self._new_flight()

    def _new_flight(self) -> None:
        """Full buffers and fresh shadowing (flight 0 is the first one flown with this seed)."""
        self.flight += 1
        rng = np.random.default_rng([self.seed, 0x5AD0, self.flight])
        n = len(self._rows)
        shadow = rng.normal(0.0, self.shadowing_db, n) if self.shadowing_db > 0 else np.zeros(n)
        self.sensors = [_Sensor(i, a, b, c, float(s), c) for (i, a, b, c), s in zip(self._rows, shadow)]

    def begin(self, drone: int, later_sortie: bool = False) -> None:
        """A drone takes off on a mission. The first one after every drone has landed from an earlier
        mission starts a new flight of the field: the sensors have new data, the shadowing is drawn again;
        unless it is a drone's later battery sortie, which goes on with the flight (every drone may be on
        the ground during a battery swap)."""
        if not later_sortie and not self.flying and any(s.left_bits < s.data_bits or s.busy for s in self.sensors):
            self._new_flight()
        self.flying.add(int(drone))

    def end(self, drone: int) -> None:
        self.flying.discard(int(drone))

    def __len__(self) -> int:
        return len(self.sensors)

    def fading(self, drone: int) -> Fading:
        """The fading process of one drone's links in this flight (its own seeded stream)."""
        return Fading(self.budget, np.random.default_rng([self.seed, 0xFAD, int(drone), self.flight]))

    def distance(self, index: int, p) -> float:
        """3-D distance (m) from a drone at p = (lat, lon, alt above the sensors) to sensor ``index``."""
        s = self.sensors[index]
        return math.hypot(_GEOD.inv(p[1], p[0], s.lon, s.lat)[2], p[2])

    def in_range(self, p) -> list[tuple[int, float]]:
        """(index, 3-D distance) of every sensor a drone at p can hear (a cheap box first, then WGS84)."""
        box = self.budget.range_m / 111_000 * 1.2
        near = np.flatnonzero((np.abs(self.lat - p[0]) < box)
                              & (np.abs(self.lon - p[1]) < box / max(math.cos(math.radians(p[0])), 0.05)))
        out = [(int(j), self.distance(int(j), p)) for j in near]
        return [(j, d) for j, d in out if self.budget.in_range(d)]

    def snr(self, index: int, dist3d_m: float) -> float:
        """Mean SNR of sensor ``index`` at that distance, its shadowing included."""
        return float(self.budget.mean_snr(dist3d_m)) * _db(self.sensors[index].shadow_db)

    def free(self, index: int, drone: int, t0: float, t1: float) -> bool:
        return not any(d != drone and a < t1 - 1e-9 and t0 < b - 1e-9 for d, a, b in self.sensors[index].busy)

    def claim(self, index: int, drone: int, t0: float, t1: float, scheduled: bool = True) -> bool:
        """Reserve sensor ``index`` for ``drone`` over [t0, t1]; False if another drone holds it then. A
        refused scheduled slot is remembered (``wanted``): a drone merely waiting there gives way."""
        s = self.sensors[index]
        if not self.free(index, drone, t0, t1):
            if scheduled:
                s.wanted = (drone, t1)
            return False
        s.busy = [x for x in s.busy if x[2] > t0 - 60.0]
        if s.busy and s.busy[-1][0] == drone and abs(s.busy[-1][2] - t0) < 1e-9:
            s.busy[-1] = (drone, s.busy[-1][1], t1)
        else:
            s.busy.append((drone, t0, t1))
        return True

    def wanted_by_other(self, index: int, drone: int, t: float) -> bool:
        """Another drone's scheduled slot was refused this sensor in the interval just before ``t`` (or later)."""
        w = self.sensors[index].wanted
        return w is not None and w[0] != drone and w[1] >= t - 1e-9

    def take(self, index: int, bits: float, drone: int, t_end: float) -> float:
        """Move up to ``bits`` from the sensor's buffer to ``drone``; returns the bits actually taken."""
        s = self.sensors[index]
        got = min(bits, s.left_bits)
        s.left_bits -= got
        if s.left_bits <= 1e-6 and s.complete_s is None and s.data_bits > 0:
            s.left_bits = 0.0
            s.complete_s, s.completed_by = t_end, drone
        return got
