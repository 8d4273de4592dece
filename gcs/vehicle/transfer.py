"""A verified transfer of one mission list (mission or fence) through MAVSDK ``mission_raw``, over a lossy link.

What MAVSDK 4.1 does (``mavlink_mission_transfer_client.cpp``) and why this module wraps it:

- Upload: MAVSDK answers each MISSION_REQUEST_INT with the item. While it waits for the next request it
  sends nothing; each of its timeouts (``mavsdk_set_timeout_s``, 0.5 s by default) and each repeated request
  for an item already sent costs one of ``retries`` = 5, reset only when the vehicle asks for a new item.
  Recovery is the vehicle's alone: it re-requests a missing item after its own interval (ArduPilot 1 s, PX4
  250 ms), so at 20 % loss each way (an exchange fails with 1 - 0.8^2 = 0.36, 0.56 failed exchanges per
  item) a 200-item upload takes about 200 x 0.56 x 1 s = 110 s on ArduPilot and 30 s on PX4 whatever the
  ground station does. With a timeout shorter than the gap a lost re-request leaves (2 s on ArduPilot),
  every lost datagram either way costs a retry, an item fails with about 0.36^5 and a 200-item upload
  finishes in about 30 % of the attempts; with ``UPLOAD_WAIT_S`` = 2.5 s a lost re-request costs nothing,
  only lost items count (0.2^5 per item) and most attempts finish (measured: 8 uploads in 8 runs against 11
  at 1.5 s, ``gcs bench link``).
- MAVSDK never sends the last item again and waits for the final MISSION_ACK through all its retries
  (5 x 2.5 s): when the last item has gone out and nothing more is asked for ``ACK_WAIT_S``, the upload is
  cancelled here and the verifying download decides.
- Download: MAVSDK requests each item, on timeout again, at most 5 times: 0.36^5 = 0.6 % per item, so a
  200-item download completes in about 30 % of the attempts whatever its timeout. The timeout (the link's
  retry timeout, ``--retry-timeout``) sets the pace: each lost exchange costs one, so it is kept short, just
  above the radio's round trip.
- The vehicle's final MISSION_ACK may be lost: MAVSDK then reports TIMEOUT for a mission the vehicle holds.

So a transfer here is: upload, then verify by downloading (downloads repeated until one completes), compare
item by item; if the vehicle does not hold exactly what was sent, upload again; all within one deadline. An
upload that MAVSDK reports failed but the download proves complete counts (the ACK was lost); an upload
MAVSDK reports successful but the download contradicts does not. Only a vehicle's explicit refusal
(MISSION_ACK NO_SPACE, DENIED, UNSUPPORTED...) ends the transfer early. Nothing else claims success.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass
from typing import Callable

from gcs.vehicle.link import VehicleError, message_fields
from gcs.vehicle.transfer_watch import ACK_WAIT_S, UploadWatch, wait_call

__all__ = ["DEFAULT_RETRY_TIMEOUT_S", "DEFAULT_LINK_TIMEOUT_S", "ITEM_FIELDS", "UPLOAD_WAIT_S", "MISSION", "FENCE",
           "Kind", "TransferError", "Transfer", "first_difference", "send_verified", "download_items", "wait_call",
           "mission_result_name", "ACK_WAIT_S"]

_log = logging.getLogger(__name__)

#: Default MAVSDK timeout (s) of the verifying download (``gcs upload --retry-timeout``): each lost request or
#: item costs one, so it sets the download's pace over loss; it must stay above the link's round trip.
DEFAULT_RETRY_TIMEOUT_S = 0.25

#: A vehicle heard from (HEARTBEAT at 1 Hz, position, landed state: ``VehicleState.silent_s``) not at all for
#: this long (s) is gone: the transfer ends with that said, instead of at ``--timeout`` (600 s by default) as
#: an unexplained timeout. At 30 % loss each way 15 heartbeats in a row are lost with 0.3^15 = 1e-8; a serial
#: radio's queue delays telemetry by at most a couple of seconds (``gcs sitl --baud``: 2 s).
DEFAULT_LINK_TIMEOUT_S = 15.0

#: MAVSDK's timeout during uploads (s): longer than the 2 s gap one lost ArduPilot re-request leaves (1 s
#: interval), so only lost items count against MAVSDK's 5 retries (module docstring).
UPLOAD_WAIT_S = 2.5

#: A failed verifying download's MAVSDK timeout is multiplied by this for the next attempt (up to
#: ``--retry-timeout``): 50, 75, 110, 170, 250 ms (``download_items``).
WAIT_GROWTH = 1.5

#: Pause (s) before a transfer starts again, so that a vehicle answering each attempt at once with the same
#: error is not flooded, and its own timeouts can end the failed attempt on its side.
RETRY_PAUSE_S = 0.5

#: MISSION_ITEM_INT fields compared after the download (``current`` and ``seq`` are the vehicle's own).
ITEM_FIELDS = ("command", "frame", "autocontinue", "param1", "param2", "param3", "param4", "x", "y", "z")


@dataclass(frozen=True)
class Kind:
    """How one MAV_MISSION_TYPE travels through ``MissionRaw``."""

    name: str
    mission_type: int
    upload: Callable  # (mission_raw, items, callback)
    download: Callable  # (mission_raw, callback)
    cancel_upload: Callable
    cancel_download: Callable


def _mission_plan(items):
    from mavsdk.plugins.mission_raw import MissionPlan

    return MissionPlan(items)


MISSION = Kind("mission", 0, lambda m, items, cb: m.upload_mission_with_progress_async(_mission_plan(items), cb),
               lambda m, cb: m.download_mission_async(cb), lambda m: m.cancel_mission_upload(),
               lambda m: m.cancel_mission_download())
FENCE = Kind("fence", 1, lambda m, items, cb: m.upload_geofence_async(items, cb),
             lambda m, cb: m.download_geofence_async(cb), lambda m: m.cancel_mission_upload(),
             lambda m: m.cancel_mission_download())


class TransferError(VehicleError):
    """The transfer failed; ``str()`` is one line. ``rejected`` when the vehicle refused it explicitly."""

    def __init__(self, message: str, rejected: bool = False):
        self.rejected = rejected
        super().__init__(message)


@dataclass(frozen=True)
class Transfer:
    uploads: int  # upload attempts
    downloads: int  # download attempts
    upload_s: float
    verify_s: float
    download_wait_s: float = DEFAULT_RETRY_TIMEOUT_S  # the verifying download's MAVSDK timeout (_UploadWatch)


def mission_result_name(code: int) -> str:
    from pymavlink.dialects.v20 import common

    entry = common.enums["MAV_MISSION_RESULT"].get(code)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {code}"


def _same(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        a, b = float(a), float(b)
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-6)  # both went through float32
    return a == b


def first_difference(expected, actual, *, home_at_seq0: bool) -> str | None:
    """Describe the first item where ``actual`` (downloaded) differs from ``expected``; None if equal.

    ``home_at_seq0`` (ArduPilot missions): item 0 is the vehicle's home, which it overwrites: not compared.
    """
    if len(actual) != len(expected):
        return f"vehicle holds {len(actual)} items, {len(expected)} were sent"
    for seq, (want, got) in enumerate(zip(expected, actual)):
        if home_at_seq0 and seq == 0:
            continue
        for name in ITEM_FIELDS:
            w, g = getattr(want, name), getattr(got, name)
            if not _same(w, g):
                return f"item {seq}: {name} is {g!r} on the vehicle, {w!r} in the plan"
    return None


class AckWatch:
    """The last error MISSION_ACK the vehicle sent for one mission type (mission_raw folds them into its own
    results), read with MAVSDK's ``mavlink_direct`` plugin."""

    def __init__(self, system, sys_id: int, mission_type: int = 0):
        from mavsdk.plugins.mavlink_direct import MavlinkDirect

        self.error: int | None = None
        self.seen = threading.Event()
        self._sys_id, self._type = sys_id, mission_type
        self._plugin = MavlinkDirect(system)
        self._handle = self._plugin.subscribe_message("MISSION_ACK", self._on_ack)

    def _on_ack(self, message, _user_data) -> None:
        fields = message_fields(message, self._sys_id)
        if fields is not None and fields.get("mission_type", 0) == self._type and fields.get("type", 0) != 0:
            self.error = int(fields["type"])
            self.seen.set()

    def reset(self) -> None:
        self.error = None
        self.seen.clear()

    def settle(self, wait_s: float = 0.3) -> None:
        """MAVSDK may report a failed transfer before this plugin's callback for the same ACK has run."""
        self.seen.wait(wait_s)

    def close(self) -> None:
        self._plugin.unsubscribe_message(self._handle)


#: What a user can do about a vehicle's refusal (MAV_MISSION_RESULT): DENIED is how a vehicle answers an upload
#: while another ground station's transfer is in progress (gcs.vehicle.claim); NO_SPACE is its storage.
_REFUSAL_HINTS = {
    14: " (another ground station is transferring a mission to it: wait for it to finish, then upload again)",
    4: " (the vehicle's storage holds fewer items: plan with fewer waypoints or a fence with fewer vertices, "
       "or raise its capacity)",
}


def _ack_behind(result) -> int | None:
    """The MISSION_ACK result behind a MAVSDK result only a vehicle's ACK produces (if the ACK was missed)."""
    from mavsdk.plugins.mission_raw import MissionRawResult
    from pymavlink.dialects.v20 import common

    return {MissionRawResult.TOO_MANY_MISSION_ITEMS: common.MAV_MISSION_NO_SPACE,
            MissionRawResult.DENIED: common.MAV_MISSION_DENIED}.get(result)


def _refused(result, ack_error: int | None) -> int | None:
    """The vehicle's explicit refusal (a MAV_MISSION_RESULT) behind a failed upload, None if it may pass when
    tried again (lost messages: MAVSDK TIMEOUT; items reordered: INVALID_SEQUENCE; ACK seen but not ours)."""
    from mavsdk.plugins.mission_raw import MissionRawResult
    from pymavlink.dialects.v20 import common

    error = ack_error if ack_error is not None else _ack_behind(result)
    if error in (None, common.MAV_MISSION_INVALID_SEQUENCE, common.MAV_MISSION_OPERATION_CANCELLED):
        return None
    if result in (MissionRawResult.TIMEOUT, MissionRawResult.INVALID_SEQUENCE) and ack_error is None:
        return None
    return error


def _under(sdk_timeout, seconds: float, start: Callable) -> Callable:
    """``start`` run with MAVSDK's timeout set to ``seconds`` (MAVSDK reads it when the transfer starts)."""
    def run(callback):
        with sdk_timeout(seconds):
            start(callback)
    return run


def download_items(mission, kind: Kind, deadline: float, sdk_timeout, download_wait_s: float,
                   ceiling_s: float | None = None, pace=None, gone: Callable[[], bool] | None = None):
    """Download until one attempt completes; (items or None at the deadline, attempts).

    After each failed attempt the MAVSDK timeout grows by ``WAIT_GROWTH``, up to ``ceiling_s``: a timeout
    measured on a quiet link may be too short once the machine or the radio is loaded, and 5 spurious
    timeouts in a row fail a download as surely as 5 lost exchanges. With ``pace`` (a
    ``transfer_watch.DownloadPace`` fed with the items as they arrive) the first attempt waits
    ``download_wait_s`` and each later one the round trips measured so far (at most ``download_wait_s``).
    ``gone()`` True (the vehicle went silent) ends the download at once, as the deadline does."""
    from mavsdk.plugins.mission_raw import MissionRawResult

    attempts = 0
    wait_s = download_wait_s
    while time.monotonic() < deadline and not (gone is not None and gone()):
        attempts += 1
        outcome = wait_call(_under(sdk_timeout, wait_s, lambda cb: kind.download(mission, cb)),
                            deadline - time.monotonic(), lambda: kind.cancel_download(mission), stalled=gone)
        if outcome is None or outcome[0] is None:  # the deadline, or the vehicle went silent
            break
        result, items = outcome
        if result == MissionRawResult.SUCCESS:
            return list(items or []), attempts
        _log.info("%s download attempt %d at %.3f s: %s; again", kind.name, attempts, wait_s, result.name)
        if pace is not None:
            wait_s = pace.download_wait(download_wait_s)
        elif ceiling_s is not None and wait_s < ceiling_s:
            wait_s = min(ceiling_s, wait_s * WAIT_GROWTH)
    return None, attempts


def send_verified(system, mission, items, *, kind: Kind = MISSION, sys_id: int, timeout_s: float,
                  home_at_seq0: bool, sdk_timeout, download_wait_s: float,
                  progress: Callable[[str, float], None] | None = None,
                  silent_s: Callable[[], float] | None = None,
                  link_timeout_s: float = DEFAULT_LINK_TIMEOUT_S) -> Transfer:
    """Upload ``items`` and prove the vehicle holds exactly them, within ``timeout_s``; ``TransferError``
    otherwise. ``sdk_timeout(seconds)`` is a context manager that sets MAVSDK's timeout for the transfers
    started inside it (``Link.sdk_timeout``).

    ``silent_s()`` (``VehicleState.silent_s``): seconds since the vehicle was last heard; above
    ``link_timeout_s`` the vehicle is gone and the transfer ends at once with that said. A vehicle that
    acknowledges the whole upload (MISSION_ACK ACCEPTED) twice and twice holds it changed in the same way
    (ArduPilot keeps a hold time in whole seconds: a mission planned for another firmware) can never hold it:
    that ends the transfer too, naming the item, instead of uploading again until ``timeout_s``."""
    from mavsdk.plugins.mission_raw import MissionRawResult

    report = progress or (lambda *_: None)
    deadline = time.monotonic() + timeout_s
    acks = AckWatch(system, sys_id, kind.mission_type)
    uploads = downloads = 0
    upload_s = verify_s = 0.0
    last = "no attempt finished"
    changed = None  # the difference the vehicle held after its last accepted upload

    def gone() -> bool:
        return silent_s is not None and silent_s() > link_timeout_s

    def silence(during: str) -> TransferError:
        return TransferError(f"went silent during the {kind.name} {during}: nothing heard for {silent_s():.1f} s "
                             f"(--link-timeout {link_timeout_s:g} s; {uploads} upload and {downloads} download "
                             f"attempts)")

    try:
        while time.monotonic() < deadline:
            uploads += 1
            acks.reset()
            report("upload", 0.0)
            t0 = time.monotonic()
            start = _under(sdk_timeout, max(UPLOAD_WAIT_S, download_wait_s), lambda cb: kind.upload(mission, items, cb))
            watch = UploadWatch(len(items), report)
            outcome = wait_call(start, deadline - time.monotonic(), lambda: kind.cancel_upload(mission),
                                on_next=watch.on_next, stalled=lambda: watch.stalled() or gone())
            upload_s += time.monotonic() - t0
            if gone():
                raise silence("upload")
            if outcome is None:
                if uploads == 1:
                    last = "upload attempt 1 unfinished"
                break
            result = outcome[0]
            said = "sent, its MISSION_ACK not heard" if result is None else result.name
            if result is not None and result != MissionRawResult.SUCCESS:
                acks.settle()
                if acks.error is not None:
                    said = f"{result.name} (MISSION_ACK {mission_result_name(acks.error)})"
                refused = _refused(result, acks.error)
                if refused is not None:
                    raise TransferError(f"vehicle rejected the {kind.name}: MISSION_ACK {mission_result_name(refused)}"
                                        f"{_REFUSAL_HINTS.get(refused, '')}", rejected=True)
            report("verify", 1.0)
            t1 = time.monotonic()
            wait_s = watch.download_wait(download_wait_s)
            _log.info("vehicle %d: verifying the %s by download at a %.3f s MAVSDK timeout (%s)", sys_id, kind.name,
                      wait_s, watch.describe())
            held, n = download_items(mission, kind, deadline, sdk_timeout, wait_s, download_wait_s, gone=gone)
            downloads += n
            verify_s += time.monotonic() - t1
            if gone():
                raise silence("verifying download")
            if held is None:
                last = f"upload {said}, verifying download unfinished"
                break
            diff = first_difference(items, held, home_at_seq0=home_at_seq0)
            if diff is None:
                if result != MissionRawResult.SUCCESS:
                    _log.info("vehicle %d: upload %s but the vehicle holds the whole %s (lost ACK)",
                              sys_id, said, kind.name)
                return Transfer(uploads, downloads, upload_s, verify_s, wait_s)
            if result == MissionRawResult.SUCCESS:
                if diff == changed:
                    raise TransferError(f"the vehicle accepts the {kind.name} but holds it changed: {diff} (the same "
                                        f"after two accepted uploads, {uploads} in all; a plan made for another "
                                        "firmware, or another ground station uploading to it?)", rejected=True)
                changed = diff
            last = f"upload {said}, then {diff}"
            _log.info("vehicle %d: %s attempt %d not held (%s); again", sys_id, kind.name, uploads, last)
            time.sleep(min(RETRY_PAUSE_S, max(0.0, deadline - time.monotonic())))
    finally:
        acks.close()
    raise TransferError(f"timed out: {kind.name} not verified within --timeout {timeout_s:g} s ({uploads} upload and "
                        f"{downloads} download attempts; last: {last})")
