"""``gcs bench link``: uploads, verification and fly start over a lossy, slow telemetry radio.

Each run starts one ``gcs sitl`` vehicle (in-process, its own UDP port and radio: ``sitl.radio_link``, loss each
way, seeded per run) and a fresh MAVSDK ground station, writes an N-item mission folder, and measures:

- ``ours``: ``gcs upload``'s verified transfer (``gcs.vehicle.upload.upload_all``, whole transfers repeated
  within the timeout, verified by download); success means the vehicle holds exactly the mission.
- ``mavsdk``: MAVSDK's own defaults: one ``upload_mission`` and one ``download_mission`` at its 0.5 s
  timeout, no repeats; success only when both finish and the download matches.
- ``false_ok``: runs that reported success although the vehicle's stored mission differs (must be 0).
- ``start``: time to arm and start the mission (COMMAND_ACKs, repeated while lost), per run.

Rows: one per (method, loss, items, baud) with runs, successes, false successes, median and worst seconds, and
the upload and download attempts the verified transfers took.

A run waits on timeouts and on the byte-limited radio, not on the CPU (about 2 s of CPU in a 60 s run), so runs
go in parallel (``jobs``): each run in its own process with its own vehicle, radio, ports and MAVSDK; run r's
radio is seeded with ``seed + r`` whichever process runs it. ``via="relay"`` replaces the simulator's radio by
an external UDP relay that drops datagrams (``gcs.bench.link_relay``: loss only, no byte limit).
"""

from __future__ import annotations

import json
import socket
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from gcs.bench.link_methods import mavsdk_defaults, start_once
from gcs.vehicle.upload import DEFAULT_RETRY_TIMEOUT_S

__all__ = ["LinkCase", "LinkRow", "RunOutcome", "run_link_bench", "DEFAULT_GRID", "DEFAULT_JOBS", "VIAS"]

HOME = (47.397742, 8.545594)

#: The default grid (under 10 minutes on 2 cores): loss each way x mission items x baud.
DEFAULT_GRID = dict(losses=(0.0, 0.1, 0.2, 0.3), items=(10, 50), bauds=(57600,))

#: What carries the loss: the simulator's telemetry radio, or an external UDP relay.
VIAS = ("radio", "relay")

#: A fresh ground-station port is taken this many times when another run grabbed it first.
_BIND_TRIES = 5

#: New worker pools after a worker crash before the benchmark gives up.
_POOL_RESTARTS = 3

#: Runs at a time by default: each mostly waits (about 2 s of CPU in a 60 s run).
DEFAULT_JOBS = 4


@dataclass(frozen=True)
class LinkCase:
    loss: float
    items: int
    baud: int | None
    firmware: str = "ardupilot"


@dataclass(frozen=True)
class LinkRow:
    method: str  # "ours", "mavsdk", "start"
    case: LinkCase
    runs: int
    ok: int
    false_ok: int
    median_s: float | None
    worst_s: float | None
    uploads: int = 0  # upload attempts over all runs (ours, start)
    downloads: int = 0  # verifying download attempts over all runs

    @property
    def success_rate(self) -> float:
        return self.ok / self.runs if self.runs else 0.0


@dataclass(frozen=True)
class RunOutcome:
    """One run: whether the vehicle holds the mission (or the start succeeded), whether the ground station
    said so, the seconds it took, and the attempts of gcs upload's transfer."""

    held: bool
    reported: bool
    seconds: float
    uploads: int = 0
    downloads: int = 0
    error: str = ""  # what the ground station said when it failed


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nothing holds right now (the OS's pick), for a private vehicle link."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _mission_folder(root: Path, n_items: int, firmware: str) -> Path:
    """A folder with one drone whose mission has ``n_items`` MAVLink items (hover points on a small grid)."""
    from gcs.mission.items import build_mission
    from gcs.mission.plan_file import write_plan
    from gcs.mission.templates import load_template

    template = load_template({"ardupilot": "ardupilot-copter", "px4": "px4-multicopter"}[firmware])
    folder = root / f"{firmware}-{n_items}"
    if not (folder / "plan.json").exists():
        folder.mkdir(parents=True, exist_ok=True)
        k = 1
        while True:  # as many points as make n_items items (take-off, speed, RTL and ArduPilot's home around)
            points = [(HOME[0] + 1e-4 * (i % 20), HOME[1] + 1e-4 * (i // 20), 1.0) for i in range(k)]
            mission = build_mission(template, HOME[0], HOME[1], points, 30.0, 8.0)
            if len(mission.items) + (1 if firmware == "ardupilot" else 0) >= n_items or k > n_items:
                break
            k += 1
        write_plan(folder / "uav-1.plan", mission, template)
        (folder / "plan.json").write_text(json.dumps({"uavs": [{"id": 1, "sys_id": 1}]}))
    return folder


def _held_matches(fleet, folder: Path) -> bool:
    """Whether the simulated vehicle stores exactly the mission of ``folder`` (the ground truth): the same
    commands, and the same positions where the plan gives one."""
    plan = json.loads((folder / "uav-1.plan").read_text())["mission"]["items"]
    held = fleet.vehicle(1).store.items()
    skip = 1 if fleet.vehicle(1).ardupilot else 0
    if len(held) - skip != len(plan):
        return False
    for h, p in zip(held[skip:], plan):
        if h.command != p["command"]:
            return False
        lat, lon = p["params"][4], p["params"][5]
        if lat and lon and (h.x, h.y) != (round(lat * 1e7), round(lon * 1e7)):
            return False
    return True


def _vehicle(case: LinkCase, seed: int, via: str):
    """(fleet, relay or None, ground-station URL): one vehicle behind the lossy link. The vehicle and the relay
    bind any free port; the ground station's port is picked free here and bound by MAVSDK (``_connect``)."""
    from gcs.bench.link_relay import UdpRelay
    from sitl.fleet import make_fleet
    from sitl.radio_link import RadioModel
    from sitl.vehicle import VehicleConfig

    config = VehicleConfig(firmware=case.firmware, home_lat_deg=HOME[0], home_lon_deg=HOME[1])
    port = free_udp_port()
    if via == "relay":
        relay = UdpRelay(("127.0.0.1", port), loss=case.loss, seed=seed).start()
        fleet = make_fleet([1], config, 50.0, targets=[("127.0.0.1", relay.port)], bind_host="127.0.0.1")
        return fleet.start(), relay, f"udpin://127.0.0.1:{port}"
    fleet = make_fleet([1], config, 50.0, targets=[("127.0.0.1", port)], bind_host="127.0.0.1",
                       radio=RadioModel(loss=case.loss, baud=case.baud, seed=seed))
    return fleet.start(), None, f"udpin://127.0.0.1:{port}"


def _connect(make, retry_timeout_s: float):
    """(fleet, relay, MAVSDK link); a fresh vehicle and port again if a parallel run bound the port first."""
    from gcs.vehicle.link import VehicleError, connect

    for attempt in range(_BIND_TRIES):
        fleet, relay, url = make()
        try:
            return fleet, relay, connect(url, retry_timeout_s=retry_timeout_s)
        except VehicleError:
            fleet.stop()
            if relay is not None:
                relay.stop()
            if attempt == _BIND_TRIES - 1:
                raise
    raise AssertionError("unreachable")


def _one_run(case: LinkCase, folder: Path, seed: int, method: str, timeout_s: float, via: str = "radio",
             retry_timeout_s: float = DEFAULT_RETRY_TIMEOUT_S) -> RunOutcome:
    """One transfer (``ours``, ``mavsdk``), or one arm + mission start (``start``), on its own vehicle."""
    from gcs.vehicle.link import MAVSDK_DEFAULT_TIMEOUT_S, VehicleError
    from gcs.vehicle.upload import upload_all

    fleet, relay, link = _connect(lambda: _vehicle(case, seed, via),
                                  retry_timeout_s if method != "mavsdk" else MAVSDK_DEFAULT_TIMEOUT_S)
    try:
        try:
            link.wait_for([1], 15.0)
        except VehicleError:  # not heard through the loss: a failed run, not a failed benchmark
            return RunOutcome(False, False, 15.0, error="vehicle not heard within 15 s")
        t0 = time.monotonic()
        if method == "mavsdk":
            reported = mavsdk_defaults(link, folder, timeout_s)
            return RunOutcome(_held_matches(fleet, folder), reported, time.monotonic() - t0, 1, 1)
        summary = upload_all(folder, link=link, timeout_s=timeout_s)
        uploads = sum(r.uploads for r in summary.results)
        downloads = sum(r.downloads for r in summary.results)
        error = "; ".join(str(f) for f in summary.failures)
        if method == "ours":
            return RunOutcome(_held_matches(fleet, folder), summary.ok, time.monotonic() - t0, uploads, downloads,
                              error)
        if not summary.ok:  # "start": the mission goes up first (not timed), then arm and start are timed
            return RunOutcome(False, False, time.monotonic() - t0, uploads, downloads, error)
        t0 = time.monotonic()
        started = start_once(link, folder, timeout_s)
        return RunOutcome(started, started, time.monotonic() - t0, uploads, downloads)
    finally:
        link.close()
        fleet.stop()
        if relay is not None:
            relay.stop()


def _run_task(task) -> RunOutcome:
    """Top-level (picklable) wrapper of ``_one_run`` for the process pool and the Dask workers."""
    case, folder, files, seed, method, timeout_s, via, retry_timeout_s = task
    return _one_run(case, _materialise(folder, files), seed, method, timeout_s, via, retry_timeout_s)


def _folder_files(folder: Path) -> tuple:
    """A mission folder as (name, bytes) pairs: sent with each run, so a worker elsewhere flies the same one."""
    return tuple((p.name, p.read_bytes()) for p in sorted(Path(folder).iterdir()) if p.is_file())


def _materialise(folder, files) -> Path:
    """``folder`` where this machine sees it; elsewhere (a Dask worker on another machine) the caller's own
    ``files``, in a folder named by their hash under the temporary directory, written once per machine and
    shared by every run that needs it. (A remote worker used to rebuild the mission from its own templates in a
    new temporary folder for every run: a folder left behind per run, the item search again each time, and a
    mission from the worker's gcs, which need not be the caller's.)"""
    import hashlib
    import os
    import shutil
    import tempfile

    folder = Path(folder)
    if (folder / "plan.json").exists():
        return folder
    digest = hashlib.sha256()
    for name, data in files:
        digest.update(f"{name}\0{len(data)}\0".encode() + data)
    target = Path(tempfile.gettempdir()) / f"gcs-bench-link-{digest.hexdigest()[:24]}"
    if not (target / "plan.json").exists():
        new = Path(tempfile.mkdtemp(prefix=f"{target.name}.new-", dir=target.parent))
        for name, data in files:
            (new / name).write_bytes(data)
        try:
            os.replace(new, target)  # whole or not at all: a run never sees a half-written folder
        except OSError:  # another process on this machine put it there first
            shutil.rmtree(new, ignore_errors=True)
    return target


def _outcomes(tasks, jobs: int | None, on_crash: Callable[[int], None] | None = None, scheduler: str | None = None):
    """(index, RunOutcome) of every task as it finishes, ``jobs`` at a time, or on the Dask cluster at
    ``scheduler`` (gcs.parallel: a worker that dies costs only its runs, which Dask runs again). Local worker
    processes are spawned, not forked: a fork would copy whatever MAVSDK threads and locks the calling process
    holds. A local worker that dies (a crash inside MAVSDK's native code) breaks the pool: the runs it left
    unfinished go to a new pool, at most ``_POOL_RESTARTS`` times, and ``on_crash(unfinished)`` says so."""
    if scheduler is not None:
        from gcs.parallel import executor

        with executor(scheduler=scheduler) as ex:
            yield from ex.map_unordered(_run_task, tasks)
        return
    if jobs <= 1:
        for i, task in enumerate(tasks):
            yield i, _run_task(task)
        return
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    from gcs.parallel import process_pool

    pending = set(range(len(tasks)))
    for restart in range(_POOL_RESTARTS + 1):
        with process_pool(jobs, spawn=True) as pool:
            futures = {pool.submit(_run_task, tasks[i]): i for i in sorted(pending)}
            try:
                for future in as_completed(futures):
                    outcome = future.result()
                    pending.discard(futures[future])
                    yield futures[future], outcome
                return
            except BrokenProcessPool:
                if on_crash is not None:
                    on_crash(len(pending))
                if restart == _POOL_RESTARTS:
                    raise


def _row(method: str, case: LinkCase, outcomes) -> LinkRow:
    good = [o for o in outcomes if o.held and o.reported]
    times = [o.seconds for o in good]
    return LinkRow(method, case, len(outcomes), len(good), sum(o.reported and not o.held for o in outcomes),
                   statistics.median(times) if times else None, max(times) if times else None,
                   sum(o.uploads for o in outcomes), sum(o.downloads for o in outcomes))


def run_link_bench(cases, *, runs: int = 3, methods=("ours", "mavsdk", "start"), timeout_s: float = 600.0,
                   seed: int = 0, workdir: Path, progress: Callable[[str], None] | None = None, jobs: int = 1,
                   via: str = "radio", retry_timeout_s: float = DEFAULT_RETRY_TIMEOUT_S,
                   scheduler: str | None = None) -> list[LinkRow]:
    """Every case ``runs`` times with each method, ``jobs`` runs at a time (or on the Dask cluster at
    ``scheduler``: each run still has its own vehicle, radio, ports and MAVSDK, in a worker); one row per
    (method, case). A run's radio draws depend only on its seed, so rows do not depend on where runs ran.

    ``retry_timeout_s`` is gcs upload's ``--retry-timeout`` (the verifying download's MAVSDK timeout) for
    ``ours`` and ``start``; ``mavsdk`` always runs at MAVSDK's own 0.5 s."""
    if via not in VIAS:
        raise ValueError(f"via must be one of {VIAS}, not {via!r}")
    tasks, keys = [], []
    for c, case in enumerate(cases):
        folder = _mission_folder(Path(workdir), case.items, case.firmware)
        files = _folder_files(folder)
        for method in methods:
            for r in range(runs):
                tasks.append((case, folder, files, seed + r, method, timeout_s, via, retry_timeout_s))
                keys.append((c, method, r))
    outcomes: dict[tuple, RunOutcome] = {}
    done = 0
    def crashed(unfinished: int) -> None:
        if progress is not None:
            progress(f"a worker process died; {unfinished} unfinished run(s) start again in new workers")

    for i, outcome in _outcomes(tasks, jobs, crashed, scheduler):
        key = keys[i]
        outcomes[key] = outcome
        done += 1
        if progress is not None:
            case = cases[key[0]]
            progress(f"[{done}/{len(tasks)}] {key[1]} loss {case.loss:g} items {case.items} baud {case.baud}: "
                     f"run {key[2] + 1}/{runs} {'ok' if outcome.held and outcome.reported else 'failed'} "
                     f"{outcome.seconds:.1f} s ({outcome.uploads} up, {outcome.downloads} down)"
                     + (f": {outcome.error}" if outcome.error else ""))
    return [_row(method, case, [outcomes[(c, method, r)] for r in range(runs)])
            for c, case in enumerate(cases) for method in methods]
