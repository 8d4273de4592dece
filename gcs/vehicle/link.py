"""Connect to vehicles through MAVSDK and find them by MAVLink system id.

One ``Link`` is one MAVSDK instance (a ground station, MAVLink 2) with one connection URL, which may carry
any number of vehicles (``gcs sitl`` sends all of its vehicles to one UDP port). ``Link.wait_for`` returns
MAVSDK ``System`` objects by system id or raises ``VehicleNotFoundError`` naming the ids that were seen.

MAVSDK's mission and command timeout (0.5 s by default, 5 retries) is set through the C API's
``mavsdk_set_timeout_s``: the 4.1 Python wrapper does not wrap it, but the bundled ``libcmavsdk.so``
exports it, so it is called through ctypes. Slow, high-latency links need a longer one.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import logging
import threading
import time

__all__ = [
    "DEFAULT_CONNECTION",
    "VehicleError",
    "VehicleNotFoundError",
    "ConnectionUrlError",
    "Link",
    "VehicleState",
    "connect",
    "route_mavsdk_log",
]

#: Where ``gcs sitl`` (and PX4 SITL) send their MAVLink by default: MAVSDK's usual ground-station port.
DEFAULT_CONNECTION = "udpin://0.0.0.0:14540"

_log = logging.getLogger(__name__)
_mavsdk_log = logging.getLogger("gcs.mavsdk")

#: MAVSDK's own retry timeout (s); the spec's mission micro-service uses 1.5 s, MAVSDK 0.5 s.
MAVSDK_DEFAULT_TIMEOUT_S = 0.5

#: A system whose HEARTBEAT was heard this long ago and that still names neither PX4 nor ArduPilot is taken as
#: a generic autopilot. MAVSDK lists a system from any message but learns the autopilot type only from its
#: HEARTBEAT (1 Hz), and the type decides how a .plan is imported (ArduPilot gets home as item 0): over a lossy
#: radio the first heartbeats may all be lost (at 20 % loss two in a row 4 % of the time), and an ArduPilot
#: taken as generic gets a mission without home at seq 0 that no upload can make it hold. So a system heard
#: without any heartbeat waits for one until ``wait_for``'s deadline, and only then counts as generic.
HEARTBEAT_WAIT_S = 0.5


class VehicleError(RuntimeError):
    """A vehicle could not be reached or refused what was asked. ``str()`` is one line for the user."""


class ConnectionUrlError(VehicleError, ValueError):
    """The connection URL is not one MAVSDK understands (bad input, not a vehicle problem)."""


class VehicleNotFoundError(VehicleError):
    """No vehicle with the wanted system id was heard within the timeout."""

    def __init__(self, missing, seen, timeout_s: float):
        self.missing = sorted(missing)
        self.seen = sorted(seen)
        self.timeout_s = timeout_s
        ids = ", ".join(map(str, self.missing))
        seen_txt = ", ".join(map(str, self.seen)) if self.seen else "none"
        plural = "s" if len(self.missing) > 1 else ""
        super().__init__(
            f"no vehicle with system id{plural} {ids} within {timeout_s:g} s (system ids seen: {seen_txt})"
        )


def route_mavsdk_log() -> None:
    """Send MAVSDK's C++ log lines to Python logging (``gcs.mavsdk``) instead of its coloured stdout.

    MAVSDK keeps one process-wide log callback; calling this again just replaces it with an equal one.
    """
    from mavsdk import LogLevel, log_subscribe

    # One level down: MAVSDK's "info" is chatty (a line per discovered component), and its warnings and
    # errors (bind errors, timeouts) reach the user as gcs's own one-line errors; -v shows them.
    levels = {
        LogLevel.DEBUG: logging.DEBUG,
        LogLevel.INFO: logging.DEBUG,
        LogLevel.WARN: logging.INFO,
        LogLevel.ERROR: logging.INFO,
    }

    def on_log(level, message, file, line):
        _mavsdk_log.log(levels.get(level, logging.DEBUG), "%s", message)
        return True  # suppress MAVSDK's own printing

    log_subscribe(on_log)


def _set_mavsdk_timeout(sdk, timeout_s: float) -> None:
    from mavsdk.cmavsdk_loader import _cmavsdk_lib as lib

    fn = lib.mavsdk_set_timeout_s
    fn.argtypes = [ctypes.c_void_p, ctypes.c_double]
    fn.restype = None
    fn(sdk._handle, float(timeout_s))


_MAV_MODE_FLAG_SAFETY_ARMED = 128
_MAV_LANDED_STATE_IN_AIR = 2

#: An armed vehicle this high above home (m) counts as flying when it sends no EXTENDED_SYS_STATE.
FLYING_ALTITUDE_M = 1.0


def message_fields(message, sys_id: int) -> dict | None:
    """The fields of a MavlinkDirect message if it comes from ``sys_id``, else None. Several vehicles share one
    link, so every subscriber must drop the others' messages."""
    if message.system_id != sys_id:
        return None
    try:
        return json.loads(message.fields_json)
    except ValueError:
        return None


class VehicleState:
    """Armed and in-air state of one vehicle, kept from the moment it is first heard.

    A MAVSDK ``Telemetry`` plugin created at upload time knows nothing until the next HEARTBEAT (up to 1 s),
    so the link watches HEARTBEAT, GLOBAL_POSITION_INT and EXTENDED_SYS_STATE itself, with MAVSDK's
    ``mavlink_direct`` plugin, from discovery on.
    """

    def __init__(self, system, sys_id: int):
        from mavsdk.plugins.mavlink_direct import MavlinkDirect

        self.sys_id = sys_id
        self.armed: bool | None = None
        self.relative_alt_m: float | None = None
        self.landed_state: int | None = None
        self.first_heartbeat_s: float | None = None  # time.monotonic() of the first HEARTBEAT heard
        # time.monotonic() the vehicle was last heard (it was heard at discovery, just before this watch began)
        self.last_heard_s = time.monotonic()
        self._changed = threading.Condition()
        self._plugin = MavlinkDirect(system)
        self._subs = [self._plugin.subscribe_message(name, self._on_message)
                      for name in ("HEARTBEAT", "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE")]

    def _on_message(self, message, _user_data) -> None:
        f = message_fields(message, self.sys_id)
        if f is None:
            return
        with self._changed:
            self.last_heard_s = time.monotonic()
            if message.message_name == "HEARTBEAT":
                if self.first_heartbeat_s is None:
                    self.first_heartbeat_s = time.monotonic()
                self.armed = bool(f.get("base_mode", 0) & _MAV_MODE_FLAG_SAFETY_ARMED)
            elif message.message_name == "GLOBAL_POSITION_INT":
                self.relative_alt_m = f.get("relative_alt", 0) / 1000.0
            else:
                self.landed_state = f.get("landed_state")
            self._changed.notify_all()

    def _in_air(self) -> bool | None:
        if self.landed_state:  # 0 = undefined
            return self.landed_state >= _MAV_LANDED_STATE_IN_AIR
        if self.relative_alt_m is not None:
            return self.relative_alt_m > FLYING_ALTITUDE_M
        return None

    def flying(self, wait_s: float = 1.5) -> bool:
        """True if the vehicle reports being armed and in the air.

        Waits up to ``wait_s`` for the reports it needs: a position or landed state first, and only when
        that says "in the air" a heartbeat for the armed flag. A vehicle that reports neither counts as not
        flying (it cannot be checked).
        """
        deadline = time.monotonic() + wait_s
        with self._changed:
            while self._in_air() is None and self._changed.wait(max(0.0, deadline - time.monotonic())):
                pass
            if not self._in_air():
                return False
            while self.armed is None and self._changed.wait(max(0.0, deadline - time.monotonic())):
                pass
            return self.armed is not False

    def silent_s(self) -> float:
        """Seconds since the vehicle last sent a HEARTBEAT, GLOBAL_POSITION_INT or EXTENDED_SYS_STATE."""
        return time.monotonic() - self.last_heard_s

    def close(self) -> None:
        for handle in self._subs:
            self._plugin.unsubscribe_message(handle)
        self._plugin.destroy()


class Link:
    """A MAVSDK ground station on one connection URL. Use as a context manager (it destroys MAVSDK)."""

    def __init__(self, url: str, *, retry_timeout_s: float = MAVSDK_DEFAULT_TIMEOUT_S):
        from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk

        from gcs.vehicle.claim import claim_ground_id

        route_mavsdk_log()
        self.url = url
        self.retry_timeout_s = retry_timeout_s
        # a system id of its own, so a vehicle tells this ground station's transfers from another's
        # (gcs.vehicle.claim)
        self.system_id, self._id_lock = claim_ground_id()
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        config.system_id = self.system_id
        self._sdk = Mavsdk(config)
        try:
            if retry_timeout_s != MAVSDK_DEFAULT_TIMEOUT_S:
                _set_mavsdk_timeout(self._sdk, retry_timeout_s)
            result = ConnectionResult(self._sdk.add_any_connection(url))
            if result == ConnectionResult.CONNECTION_URL_INVALID:
                raise ConnectionUrlError(
                    f"--connection {url}: not a MAVSDK connection URL (udpin://HOST:PORT, udpout://HOST:PORT, "
                    "tcpin://HOST:PORT, tcpout://HOST:PORT, serial://DEVICE[:BAUD])"
                )
            if result == ConnectionResult.BIND_ERROR:
                raise VehicleError(
                    f"cannot open connection {url}: the port is in use (another gcs upload/fly or ground station?)"
                )
            if result != ConnectionResult.SUCCESS:
                raise VehicleError(f"cannot open connection {url}: {result.name}")
        except BaseException:
            self._sdk.destroy()
            self._release_id()
            raise
        self._opened_s = time.monotonic()
        self._timeout_lock = threading.Lock()
        self._timeout_now = retry_timeout_s
        self._states: dict[int, VehicleState] = {}

    @contextlib.contextmanager
    def sdk_timeout(self, seconds: float):
        """MAVSDK's timeout for the transfers and commands started inside (it is one value per MAVSDK
        instance, read when a transfer starts: the lock keeps parallel vehicles' starts apart)."""
        with self._timeout_lock:
            if seconds != self._timeout_now:
                _set_mavsdk_timeout(self._sdk, seconds)
                self._timeout_now = seconds
            yield

    def __enter__(self) -> "Link":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        for state in self._states.values():
            state.close()
        self._sdk.destroy()
        self._release_id()

    def _release_id(self) -> None:
        if self._id_lock is not None:
            self._id_lock.close()
            self._id_lock = None

    def systems(self) -> dict:
        """System id -> MAVSDK ``System`` for every system heard so far that has an autopilot."""
        out = {}
        for system in self._sdk.get_systems():
            if system.has_autopilot():
                sys_id = system.get_system_id()
                out[sys_id] = system
                if sys_id not in self._states:
                    self._states[sys_id] = VehicleState(system, sys_id)
        return out

    def state(self, sys_id: int) -> VehicleState:
        """The armed/in-air watcher of a system returned by ``systems``/``wait_for``."""
        return self._states[sys_id]

    def ready_systems(self, untyped_ok: bool = False) -> dict:
        """Like ``systems`` but only those whose autopilot type is known, or whose HEARTBEAT has been heard for
        ``HEARTBEAT_WAIT_S`` without naming PX4 or ArduPilot (generic); ``untyped_ok`` also takes those never
        heard to send a heartbeat."""
        from mavsdk import Autopilot

        now = time.monotonic()
        out = {}
        for sys_id, system in self.systems().items():
            beat = self._states[sys_id].first_heartbeat_s
            if (system.autopilot_type() in (Autopilot.PX4, Autopilot.ARDUPILOT) or untyped_ok
                    or (beat is not None and now - beat >= HEARTBEAT_WAIT_S)):
                out[sys_id] = system
        return out

    def seen_ids(self) -> list[int]:
        return sorted(self.systems())

    def wait_for(self, sys_ids, timeout_s: float, poll_s: float = 0.01) -> dict:
        """Wait until every id in ``sys_ids`` is heard (an autopilot heartbeat); return id -> ``System``.

        Raises ``VehicleNotFoundError`` after ``timeout_s`` seconds, listing the ids that were seen.
        """
        wanted = set(sys_ids)
        deadline = time.monotonic() + timeout_s
        while True:
            found = self.ready_systems()
            if wanted <= found.keys():
                _log.info("discovered system ids %s in %.3f s", sorted(wanted), self.elapsed_s())
                return {i: found[i] for i in sorted(wanted)}
            if time.monotonic() >= deadline:
                found = self.ready_systems(untyped_ok=True)
                if wanted <= found.keys():  # heard, but no heartbeat through the loss: generic autopilots
                    _log.info("system ids %s heard without a heartbeat naming their autopilot", sorted(wanted))
                    return {i: found[i] for i in sorted(wanted)}
                seen = self.systems().keys()
                raise VehicleNotFoundError(wanted - seen, seen, timeout_s)
            time.sleep(poll_s)

    def elapsed_s(self) -> float:
        """Seconds since the connection was opened."""
        return time.monotonic() - self._opened_s


def connect(url: str = DEFAULT_CONNECTION, *, retry_timeout_s: float = MAVSDK_DEFAULT_TIMEOUT_S) -> Link:
    """Open a MAVSDK ground-station link on ``url`` (udpin://, udpout://, tcpin://, tcpout://, serial://)."""
    return Link(url, retry_timeout_s=retry_timeout_s)
