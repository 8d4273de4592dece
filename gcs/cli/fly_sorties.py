"""What ``gcs fly`` says about battery sorties flown in turn: each sortie's start and landing on the common clock
beside plan.json's, and its lateness (gcs.vehicle.sortie_run)."""

from __future__ import annotations

from dataclasses import replace

__all__ = ["sorties_json", "sortie_lines", "whole_flight"]


def _r(value, digits=3):
    return None if value is None else round(float(value), digits)


def whole_flight(chain):
    """A drone's sorties as one target whose ``predicted_s`` is its whole flight from the common start (for the
    --timeout warning)."""
    from gcs.vehicle.targets import whole_flight_s

    total = None if len(chain) == 1 else whole_flight_s(chain)
    return chain[0] if total is None else replace(chain[-1], predicted_s=total)


def sorties_json(d) -> dict:
    """``sorties`` [{sortie, file, planned_start_s, start_s, late_s, held_s, hold, planned_end_s, end_s, predicted_s,
    measured_s, error_pct, predicted_wh, energy_wh, landed, error}] for a drone whose sorties were flown in turn
    (``held_s`` / ``hold``: held on the pad beyond its late start to keep separation, and why)."""
    if not d.sorties:
        return {}
    out = []
    for s in d.sorties:
        f = s.flight
        out.append(dict(sortie=s.sortie, file=s.file, planned_start_s=_r(s.planned_start_s), start_s=_r(s.start_s),
                        late_s=_r(s.late_s), held_s=_r(s.held_s), hold=s.hold, planned_end_s=_r(s.planned_end_s),
                        end_s=_r(s.end_s),
                        predicted_s=None if f is None else f.predicted_s, measured_s=None if f is None else f.measured_s,
                        error_pct=None if f is None or f.error_pct is None else round(f.error_pct, 3),
                        predicted_wh=None if f is None else f.predicted_wh,
                        energy_wh=None if f is None else _r(f.energy_wh), landed=f is not None and f.landed,
                        error=s.error))
    return {"sorties": out}


def _t(value) -> str:
    return "-" if value is None else f"{value:.1f} s"


def sortie_lines(drones) -> list[str]:
    """``drone 1 sortie 2 (uav-1-2.plan): start 298.3 s (planned 298.1 s, +0.2 s late), landed 662.9 s (planned
    662.5 s)`` per sortie of each drone flown in turn."""
    out = []
    for d in drones:
        for s in d.sorties:
            head = f"drone {d.uav_id} sortie {s.sortie} ({s.file}): "
            if s.start_s is None:
                out.append(head + f"not flown: {s.error}")
                continue
            late = "" if s.late_s is None else f", {s.late_s:+.1f} s late"
            held = f"; held {s.held_s:.1f} s on its pad for separation: {s.hold}" if s.held_s > 0 else ""
            out.append(head + f"start {_t(s.start_s)} (planned {_t(s.planned_start_s)}{late}), landed {_t(s.end_s)} "
                       f"(planned {_t(s.planned_end_s)}){held}")
    return out
