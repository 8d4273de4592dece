"""Is a drone's pack charged enough for its next battery sortie? (``gcs fly``, before arming a later sortie.)

plan.json says what a sortie needs: its predicted energy (``sorties[].energy_wh``) out of the pack
(``energy.params.battery_wh``) above the reserve at which the firmware's failsafe turns home
(``energy.params.reserve_fraction``). The vehicle says what it has: ``battery_remaining`` (%) of BATTERY_STATUS
or SYS_STATUS, the figure ArduPilot, PX4 and gcs sitl report (ArduPilot and PX4 from their power monitor's
consumed energy, or the pack voltage). A sortie flown on less would meet the failsafe before it is done, so it
is not flown; the usual cause is a pack that was not swapped.

    needed % = 100 x (reserve_fraction + energy_wh / battery_wh)

The reading is the latest the vehicle sent when the sortie is to be armed; one must have come since the
previous sortie's telemetry was left (the swap happened meanwhile), within ``READING_WAIT_S``.

A fresh pack does not always read 100 %: a voltage-based estimate reads a few points low (PX4 counts a cell
full at BAT_V_CHARGED, 4.05 V by default, and a pack settles below its charger's 4.2 V), while a plan that fills
its sortie asks for nearly all of it (99.5 % in the README's example). So a reading short of the need by at most
``tolerance_pct`` (5 points, and never more than a quarter of the reserve) still flies: the sortie then ends at
least three quarters of its reserve above empty (15 % of the pack with the default 20 % reserve, PX4's
BAT_LOW_THR default), while a pack that was not swapped (56 % in the example) is refused.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

__all__ = ["BatteryNeed", "READING_WAIT_S", "READING_TOLERANCE_PCT", "battery_need", "charge_refusal"]

#: Wall seconds to wait for a battery reading (BATTERY_STATUS / SYS_STATUS come at 1 Hz or faster).
READING_WAIT_S = 3.0

#: Percentage points a fresh pack may read below a sortie's need and still fly (module docstring).
READING_TOLERANCE_PCT = 5.0


@dataclass(frozen=True)
class BatteryNeed:
    battery_wh: float
    reserve_fraction: float

    def needed_pct(self, energy_wh: float) -> float:
        return 100.0 * (self.reserve_fraction + energy_wh / self.battery_wh)

    @property
    def tolerance_pct(self) -> float:
        """How far below the need a reading may be (module docstring): 5 points, at most a quarter of the reserve."""
        return min(READING_TOLERANCE_PCT, 25.0 * self.reserve_fraction)


def battery_need(energy: dict | None) -> BatteryNeed | None:
    """From plan.json's ``energy`` block; None when the plan models no battery."""
    params = energy.get("params") if isinstance(energy, dict) else None
    if not isinstance(params, dict):
        return None
    wh, reserve = params.get("battery_wh"), params.get("reserve_fraction", 0.0)
    if not isinstance(wh, (int, float)) or wh <= 0 or not isinstance(reserve, (int, float)):
        return None
    return BatteryNeed(float(wh), float(reserve))


def charge_refusal(watch, need: BatteryNeed | None, who: str, halt: threading.Event,
                   wait_s: float | None = None) -> str | None:
    """None when ``watch``'s vehicle reports enough charge for its sortie (or the plan says nothing to compare);
    else one line naming ``who`` (the drone and sortie) and the reason it is not flown."""
    energy_wh = watch.target.predicted_wh
    if need is None or energy_wh is None:
        return None
    wait_s = READING_WAIT_S if wait_s is None else wait_s
    deadline = time.monotonic() + wait_s
    while watch.battery_pct is None and time.monotonic() < deadline and not halt.is_set():
        halt.wait(0.02)
    pct, needed = watch.battery_pct, need.needed_pct(energy_wh)
    if pct is None:
        return (f"{who}: no battery charge reported (BATTERY_STATUS / SYS_STATUS battery_remaining) within "
                f"{wait_s:g} s; the sortie needs {needed:.1f} %: not flown")
    if pct + need.tolerance_pct + 1e-9 < needed:
        return (f"{who}: battery at {pct:.0f} %, the sortie needs {needed:.1f} % ({energy_wh:.1f} Wh of the "
                f"{need.battery_wh:g} Wh pack above its {need.reserve_fraction:.0%} reserve); not flown: was the pack "
                "swapped?")
    return None
