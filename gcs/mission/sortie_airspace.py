"""The legs battery sorties add, routed around the keep-out zones.

Cutting a drone's route into sorties (gcs.mission.sorties) adds legs the planner never saw: from the pad to the
first stop of each later sortie and from the last stop of each earlier one back to the pad. The fitted route's
own legs are clear (planner.airspace_fit); these new ones run straight, so a zone between the pad and the
field was crossed. Here each such leg is the airspace's shortest clear polyline (planner.model.airspace: a
visibility graph round the buffered zones, inside the fence), its inner vertices flown as pass-through
waypoints, and its cost, time and energy, is the sum of its pieces flown rest to rest (conservative: the flight
passes those vertices at speed, as the split prices the legs between stops, gcs.mission.sorties._costs).
Without an airspace both are the straight leg.
"""

from __future__ import annotations

import numpy as np

__all__ = ["HomeLegs"]


class HomeLegs:
    """Pad <-> point legs of one drone's sorties: their clear polylines and their rest-to-rest costs, each
    polyline computed once per point (a hover cut into parts repeats its point)."""

    def __init__(self, airspace, pad, e, limits):
        self.airspace = None if airspace is None or airspace.empty else airspace
        self.pad = np.asarray(pad, float)
        self.e, self.limits = e, limits
        self._via: dict[tuple[float, float], np.ndarray] = {}

    def via(self, x: float, y: float) -> np.ndarray:
        """(p, 2) inner vertices of the clear way pad -> (x, y) (none when the straight leg is clear)."""
        key = (float(x), float(y))
        if key not in self._via:
            inner = np.zeros((0, 2))
            if self.airspace is not None and not self.airspace.leg_clear(self.pad, key):
                try:
                    inner = self.airspace.path(self.pad, key)[1:-1]
                except ValueError:  # no clear way: the straight leg stays, and the airspace check refuses it
                    inner = np.zeros((0, 2))
            self._via[key] = inner
        return self._via[key]

    def pieces(self, x: float, y: float) -> np.ndarray:
        """Lengths (m) of the pieces of the way pad -> (x, y)."""
        pts = np.vstack([self.pad, self.via(x, y), [float(x), float(y)]])
        return np.hypot(*np.diff(pts, axis=0).T)

    def length(self, x: float, y: float) -> float:
        return float(self.pieces(x, y).sum())

    def cost(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """(time s, energy Wh) of the way pad -> each point of ``xy`` ((m, 2)), flown rest to rest."""
        from planner.model.energy import rest_to_rest_legs

        xy = np.asarray(xy, float).reshape(-1, 2)
        if self.airspace is None:
            return rest_to_rest_legs(self.e, self.limits, np.hypot(*(xy - self.pad).T))
        t, wh = np.zeros(len(xy)), np.zeros(len(xy))
        for n, (x, y) in enumerate(xy):
            lt, le = rest_to_rest_legs(self.e, self.limits, self.pieces(x, y))
            t[n], wh[n] = float(np.sum(lt)), float(np.sum(le))
        return t, wh

    def out_and_back(self, stops) -> tuple[list, list]:
        """Pass-through stops for the way out to ``stops[0]`` and for the way back from ``stops[-1]``."""
        from planner.model.plan import Stop

        if not stops:
            return [], []
        first, last = stops[0], stops[-1]
        out = [Stop(float(a), float(b), 0.0) for a, b in self.via(first.x, first.y)]
        back = [Stop(float(a), float(b), 0.0) for a, b in self.via(last.x, last.y)[::-1]]
        return out, back
