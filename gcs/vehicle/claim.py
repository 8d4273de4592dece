"""Keep two ground-station processes on one machine from writing one vehicle's mission at the same time.

Every MAVSDK instance is system 245, component 190 by default, so a vehicle cannot tell two ``gcs upload``
processes apart: the second's MISSION_COUNT restarts the first's transfer as if the first had retried, each
one's verifying download then finds the other's mission, uploads again, and both end reporting success
(measured on ``gcs sitl``: 12 uploads each, two "verified" lines, one mission left on the vehicle). Two
defences, both here:

- ``claim_ground_id``: each process's MAVSDK gets a MAVLink system id no other live gcs process on this
  machine holds (MAVSDK's 245 first, then 246-254, then 244 down to 200; never 255, QGroundControl's). The
  mission protocol keeps one transfer partner (system id, component id), and a vehicle answers a
  MISSION_COUNT from another partner during a transfer with MAV_MISSION_DENIED (``gcs sitl`` does, as
  ArduPilot's MissionItemProtocol does; PX4's MavlinkMissionManager ignores it as "busy", so there the later
  upload retries within its --timeout and, once the first has ended, replaces it: serialised, not
  interleaved), so with distinct ids the vehicle itself keeps overlapping uploads apart, whatever
  connection they come through. A distinct component id is not
  enough: MAVSDK drops messages addressed to another system id but takes those addressed to another
  component of its own system, so the vehicle's DENIED for one process ended the other's upload too
  (measured: both refused).
- ``claim_vehicle``: one mission transfer per (connection, system id) on this machine; a second one is
  refused at once with one line naming the vehicle, the connection and the process holding it.

Both are ``fcntl.flock`` locks on small files in ``$GCS_LOCK_DIR`` (default: a per-user folder in the
temporary directory): the kernel drops a lock when its process ends, however it ends, so nothing goes stale.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import socket
import tempfile
from pathlib import Path

from gcs.vehicle.link import VehicleError

__all__ = ["VehicleBusyError", "claim_ground_id", "claim_vehicle", "connection_key", "lock_dir",
           "GCS_SYSTEM_IDS"]

#: MAVLink system ids a gcs ground station may take: MAVSDK's default 245 first (what a vehicle configured for
#: MAVSDK expects), then 246-254 and 244-200, away from vehicles (1, 2, ...) and QGroundControl (255).
GCS_SYSTEM_IDS = (245, *range(246, 255), *range(244, 199, -1))


class VehicleBusyError(VehicleError):
    """Another gcs process on this machine is transferring a mission to the same vehicle."""


def lock_dir() -> Path:
    """``$GCS_LOCK_DIR``, or ``<tmp>/gcs-locks-<uid>``; created on first use."""
    path = Path(os.environ.get("GCS_LOCK_DIR") or Path(tempfile.gettempdir()) / f"gcs-locks-{os.getuid()}")
    path.mkdir(parents=True, exist_ok=True)
    return path


def _try_lock(path: Path):
    """The open, exclusively locked file, or None when another process holds it."""
    handle = open(path, "a+", encoding="utf-8")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return None
    handle.seek(0)
    handle.truncate()
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    return handle


def _holder(path: Path) -> str:
    try:
        pid = path.read_text(encoding="utf-8").strip()
    except OSError:
        pid = ""
    return f"gcs process {pid}" if pid.isdigit() else "another gcs process"


def claim_ground_id():
    """(system id, lock handle): the first of ``GCS_SYSTEM_IDS`` no live process holds. Keep the handle open
    as long as MAVSDK runs with the id; closing it (or the process ending) frees the id. With all 55 in use
    the last one is shared (no worse than MAVSDK's default)."""
    folder = lock_dir()
    for sys_id in GCS_SYSTEM_IDS:
        handle = _try_lock(folder / f"ground-{sys_id}.lock")
        if handle is not None:
            return sys_id, handle
    return GCS_SYSTEM_IDS[-1], None


def connection_key(url: str) -> str:
    """The vehicle end of a MAVSDK connection URL, for naming a lock: ``udpout``/``tcpout`` host (resolved) and
    port, a serial device's real path, or a ``udpin``/``tcpin`` local port (one process can bind it)."""
    scheme, _, rest = url.strip().partition("://")
    scheme = scheme.lower()
    if scheme == "serial":
        device = rest.split(":", 1)[0]
        return f"serial:{os.path.realpath(device)}"
    host, _, port = rest.rpartition(":")
    if scheme in ("udpin", "tcpin"):
        return f"{scheme}:{port}"
    with contextlib.suppress(OSError, UnicodeError):
        host = socket.gethostbyname(host)
    return f"{scheme}:{host}:{port}"


@contextlib.contextmanager
def claim_vehicle(connection: str, sys_id: int):
    """Hold vehicle ``sys_id`` on ``connection`` for one mission transfer; ``VehicleBusyError`` (one line) at
    once when another process holds it."""
    name = re.sub(r"[^A-Za-z0-9.]+", "_", connection_key(connection))
    path = lock_dir() / f"vehicle-{name}-{int(sys_id)}.lock"
    handle = _try_lock(path)
    if handle is None:
        raise VehicleBusyError(f"vehicle {sys_id}: {_holder(path)} is uploading a mission to it through "
                               f"{connection}; wait for it to finish (two uploads would overwrite each other)")
    try:
        yield
    finally:
        handle.close()
