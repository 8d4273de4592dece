"""One straight leg of a simulated flight, as ``sitl.flight.Flight`` flies it (its own module: the flight's
state machine and the leg's bookkeeping are separate jobs)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["Leg"]


@dataclass
class Leg:
    """A straight leg being flown: where it starts, how long it is, how it ends, how far it has got."""

    lat0: float
    lon0: float
    azimuth_deg: float
    length_m: float
    stop: bool
    cruise_mps: float | None = None  # None: the current cruise speed
    radius_m: float = 0.0  # PX4: the item counts as reached this far before the point
    end_mps: float = math.inf  # not a stop: the fastest it may pass the end (its corner, the next stop)
    done_m: float = 0.0
    arrived: bool = False
    reached_s: float | None = None
    marks: tuple = field(default=())
    profile: object = None  # sitl.scurve.LegProfile once a jerk-limited leg has started
    t_s: float = 0.0  # seconds since the jerk-limited leg started
