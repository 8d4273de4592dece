"""What a payload tells the ground station, in messages any ground station understands.

- NAMED_VALUE_FLOAT ``RX_MBIT`` (Mbit received by this drone), ``RX_PLAN`` (Mbit its schedule plans),
  ``RX_XTRA_S`` (adaptive hold seconds so far), every wall second;
- NAMED_VALUE_FLOAT ``S<i>`` = Mbit this drone received from sensor i (the index in plan.json's
  ``collection.sensors``) over all its battery sorties: when a transmission from it ends, at the end of the
  mission, and in the round-robin; ``D<i>`` = mission time (s since this drone's first sortie's start) when
  sensor i's last bit arrived, sent by the drone that received it;
- STATUSTEXT ``rx <id> complete t=<s> s`` and ``hold <s> s for <n> sensor(s) at <where>`` for the operator.

Values and texts are queued when they happen and sent three times, 0.3 s (wall) apart, so a lossy link
loses few; every wall second a summary (``RX_MBIT``, ``RX_PLAN``, ``RX_XTRA_S``) and a round-robin batch of
eight ``S<i>`` values go out too. ``time_boot_ms`` is the simulated clock.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = ["Reports"]

_REPEATS_S = (0.0, 0.3, 0.6)
_BATCH = 8


class Reports:
    def __init__(self):
        self._fresh: list[tuple[float, tuple]] = []  # (delay after the next send, message)
        self._outbox: list[tuple[float, tuple]] = []  # (wall time due, message)
        self._next_summary_wall = 0.0
        self._rr = 0

    def value(self, name: str, value: float) -> None:
        self._fresh += [(delay, ("value", name, float(value))) for delay in _REPEATS_S]

    def text(self, text: str) -> None:
        self._fresh += [(delay, ("text", text)) for delay in _REPEATS_S]

    def due(self, sim_s: float, wall_s: float, got_bits, planned_bits: float, extra_s: float) -> list:
        """The MAVLink messages to send now."""
        boot_ms = int(sim_s * 1000) & 0xFFFFFFFF
        self._outbox += [(wall_s + delay, what) for delay, what in self._fresh]
        self._fresh = []
        out = [_message(what, boot_ms) for when, what in self._outbox if when <= wall_s + 1e-9]
        self._outbox = [(when, what) for when, what in self._outbox if when > wall_s + 1e-9]
        if wall_s >= self._next_summary_wall:
            self._next_summary_wall = wall_s + 1.0
            for name, value in (("RX_MBIT", sum(got_bits) / 1e6), ("RX_PLAN", planned_bits / 1e6),
                                ("RX_XTRA_S", extra_s)):
                out.append(_message(("value", name, value), boot_ms))
            got = [j for j, b in enumerate(got_bits) if b > 0]
            for n in range(min(_BATCH, len(got))):
                j = got[(self._rr + n) % len(got)]
                out.append(_message(("value", f"S{j}", got_bits[j] / 1e6), boot_ms))
            self._rr += _BATCH
        return out


def _message(what, boot_ms: int):
    if what[0] == "value":
        return mavlink.MAVLink_named_value_float_message(boot_ms, what[1].encode()[:10], what[2])
    return mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_INFO, what[1].encode()[:50])
