"""What a drone's battery said during ``gcs fly``: the energy it used (BATTERY_STATUS) and its failsafe.

``energy_consumed`` (hJ, 100 J) is the precise figure MAVLink carries (ArduPilot and PX4 fill it from their
power monitor; gcs sitl from its simulated pack); the drone's share is counted from the arming command. The
failsafe is recognised from the vehicle's STATUSTEXT (gcs sitl: "battery failsafe: RTL ..."; ArduPilot:
"Battery 1 is low ..."; PX4: "Low battery level! ...", "Critical battery ...").
"""

from __future__ import annotations

import re
import time

__all__ = ["EnergyWatch"]


class EnergyWatch:
    """BATTERY_STATUS ``energy_consumed`` (hJ) from the arming command on, and the battery failsafe's text.

    The share is counted from the last reading before the arming command (a reading after it may come late);
    a reading that drops below that is a fresh pack (swapped between sorties): counted from 0. Once the sortie
    has used some, a reading that drops is the next swap (after its touchdown) and is not counted.
    Called under the watch's lock."""

    _FAILSAFE = re.compile(r"battery.*(failsafe|low|critical|empty)|(failsafe|low|critical).*battery", re.I)

    def __init__(self, fresh_pack: bool = False):
        #: A later sortie's pack is new (swapped on the ground): counted from 0, whatever the old one read before.
        self.fresh_pack = fresh_pack
        self.pre_hj: float | None = 0.0 if fresh_pack else None
        self.base_hj: float | None = None
        self.last_hj: float | None = None
        self.last_wall_s: float | None = None
        self.landed_wall_s: float | None = None
        self.failsafe: str | None = None

    def sample(self, f: dict, commanded: bool) -> None:
        hj = f.get("energy_consumed", -1)
        if hj is None or hj < 0:
            return
        if not commanded:  # on the pad: the reading the flight's share is counted from
            if not self.fresh_pack:
                self.pre_hj = float(hj)
            return
        if self.last_hj is not None and self.base_hj is not None and self.base_hj < self.last_hj and hj < self.last_hj:
            return  # the pack was swapped after this sortie used some (after its touchdown): it used what it last said
        if self.base_hj is None:
            self.base_hj = self.pre_hj if self.pre_hj is not None and self.pre_hj <= hj else float(hj)
        elif hj < self.base_hj:
            self.base_hj = 0.0
        self.last_hj, self.last_wall_s = float(hj), time.monotonic()

    def text(self, text: str) -> None:
        if self.failsafe is None and self._FAILSAFE.search(text):
            self.failsafe = text.strip()

    def settled(self, grace_s: float = 2.0) -> bool:
        """After the touchdown, wait (at most ``grace_s``) for a battery report sent after it."""
        now = time.monotonic()
        if self.landed_wall_s is None:
            self.landed_wall_s = now
        if self.last_wall_s is None:
            return True
        return self.last_wall_s > self.landed_wall_s + 0.3 or now - self.landed_wall_s > grace_s

    @property
    def used_wh(self) -> float | None:
        if self.last_hj is None or self.base_hj is None:
            return None
        return (self.last_hj - self.base_hj) * 100.0 / 3600.0
