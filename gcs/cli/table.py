"""The terminal summary of a plan: one row per drone, then T, the bound and the safety checks."""

from __future__ import annotations

__all__ = ["plan_table"]


def _count(n: int, noun: str) -> str:
    """``1 sortie``, ``3 sorties``, ``0 battery swaps``."""
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _fmt_s(seconds: float) -> str:
    """"1372.4 s (0:22:52)": seconds as plan.json has them, and h:mm:ss for people."""
    whole = int(round(float(seconds)))
    h, rest = divmod(whole, 3600)
    m, s = divmod(rest, 60)
    return f"{seconds:.1f} s ({h:d}:{m:02d}:{s:02d})"


def _energy_cells(u: dict) -> tuple[str, str, str]:
    """(sorties, energy Wh, margin) of a drone, "-" when the energy is not modelled or it does not fly."""
    if u.get("energy_wh") is None or not u.get("sorties"):
        return "-", "-", "-"
    return str(len(u["sorties"])), f"{u['energy_wh']:.1f}", f"{u['energy_margin']:.0%}"


def plan_table(doc: dict) -> str:
    """Text for a plan.json document (so the table shows exactly what the file says)."""
    head = ("uav", "sys", "hover pts", "length km", "flying s", "hovering s", "total s", "sorties", "energy Wh",
            "margin")
    rows = [head]
    for u in doc["uavs"]:
        rows.append((str(u["id"]), str(u["sys_id"]), str(u["hover_points"]), f"{u['length_m'] / 1000:.2f}",
                     f"{u['flight_time_s']:.1f}", f"{u['hover_time_s']:.1f}", f"{u['completion_time_s']:.1f}",
                     *_energy_cells(u)))
    widths = [max(len(r[c]) for r in rows) for c in range(len(head))]
    lines = ["  ".join(cell.rjust(w) for cell, w in zip(r, widths)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))

    lb = doc.get("lower_bound_s")
    ratio = doc.get("ratio_to_bound")
    bound = f", lower bound {lb:.1f} s, T/LB {ratio:.3f}" if lb and ratio else ""
    lines.append("")
    lines.append(f"T = {_fmt_s(doc['completion_time_s'])}  [{doc['algorithm']}{bound}]")
    sep = doc["separation"]
    vertical = sep.get("d_min_vertical_m")
    rule = f"d_min {sep['d_min_m']:g} m" + (f" or {vertical:g} m vertically" if vertical else "")
    if sep["min_distance_m"] is None:
        lines.append("separation: fewer than two drones fly" if not sep.get("pairs") else
                     f"separation: no two drones are ever within {vertical:g} m of each other's height ({rule}): ok")
    else:
        a, b = sep["drones"]
        verdict = "ok" if sep["ok"] else "BELOW d_min"
        height = f", {sep['vertical_m']:.0f} m apart in height" if sep.get("vertical_m") is not None else ""
        lines.append(f"separation: closest {sep['min_distance_m']:.0f} m (drones {a} and {b} at "
                     f"{sep['time_s']:.0f} s{height}), {rule}: {verdict}")
    energy = doc.get("energy")
    if energy:
        p = energy["params"]
        lines.append(f"energy: battery {p['battery_wh']:g} Wh, {p['reserve_fraction']:.0%} reserve, usable "
                     f"{energy['usable_wh']:g} Wh per sortie; {_count(energy['sorties'], 'sortie')}, "
                     f"{_count(energy['swaps'], 'battery swap')} of {p['battery_swap_s']:g} s" + ("" if energy["ok"] else "  OVER THE BATTERY"))
    served = doc["sensors_served"]
    count = served["served"] if served["served"] is not None else "?"
    lines.append(f"sensors served: {count} of {served['total']}" + ("" if served["ok"] else "  NOT ALL SERVED"))
    checks = doc.get("checks")
    if checks is not None:  # gcs.mission.checks on the flight plan
        lines.append("checks: ok" if checks["ok"] else f"checks: {len(checks['failures'])} FAILED (written with --force)")
    air = doc.get("airspace")
    if air and (air["zones"] or air["fence"]):
        fence = ", the fence" if air["fence"] else ""
        detours = " / ".join(f"{d / 1000:.2f}" for d in air["detour_m"])
        skipped = f"; skipped: {', '.join(repr(s['id']) for s in air['skipped'])}" if air["skipped"] else ""
        used = air.get("zones_planned", len(air["zones"]))
        near = f" ({used} near the routes)" if used < len(air["zones"]) else ""
        lines.append(f"airspace: {len(air['zones'])} zone(s){near}{fence}, buffer {air['buffer_m']:g} m: "
                     f"{'every leg clear' if air['ok'] else 'LEGS CROSS: ' + ', '.join(air['violations'])}; "
                     f"detours +{detours} km per drone{skipped}")
    return "\n".join(lines)
