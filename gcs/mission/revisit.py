"""``gcs plan --revisit FLY.json``: a short second mission for the sensors a flight left short.

FLY.json is ``gcs fly --json``'s output: its ``sensors`` list (id, lat, lon, required_mbit, collected_mbit,
complete) and ``home``. Each incomplete sensor is planned again for the data it still holds
(required - collected); complete ones are left out. The residual sensor file is kept in the mission folder as
``revisit-sensors.csv`` and plan.json records ``revisit`` {``fly_json``, ``sensors``, ``missing_mbit``}.
"""

from __future__ import annotations

import csv
import io
import json
import math
import tempfile
from dataclasses import replace
from pathlib import Path

from gcs.errors import GcsInputError

__all__ = ["residual_sensors", "plan_revisit", "REVISIT_FILE"]

REVISIT_FILE = "revisit-sensors.csv"


def _check_sensor(path, n: int, sid, lat: float, lon: float, required: float, collected: float) -> None:
    """One sensor of FLY.json, refused naming its index: a NaN would otherwise pass for 'complete', a bad
    position would be blamed on the temporary residual file the second pass is planned from."""
    def bad(why):
        return GcsInputError(f"sensors[{n}] ({sid!r}): {why}", file=path, field="--revisit")

    if not isinstance(sid, (str, int)) or str(sid).strip() == "":
        raise bad("id must be a non-empty string")
    if not (math.isfinite(required) and math.isfinite(collected) and required >= 0 and collected >= 0):
        raise bad(f"required_mbit {required:g} and collected_mbit {collected:g} must be finite numbers >= 0")
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise bad(f"latitude {lat:g} is outside [-90, 90]")
    if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
        raise bad(f"longitude {lon:g} is outside [-180, 180]")


def residual_sensors(fly_json) -> tuple[str, tuple[float, float] | None, list[dict]]:
    """(CSV text of the short sensors with the data they still hold, the flight's home, those sensors)."""
    path = Path(fly_json)
    try:
        doc = json.loads(path.read_text())
    except OSError as exc:
        raise GcsInputError(f"cannot read: {exc.strerror or exc}", file=path, field="--revisit") from None
    except ValueError as exc:
        raise GcsInputError(f"not JSON: {exc}", file=path, field="--revisit") from None
    sensors = doc.get("sensors") if isinstance(doc, dict) else None
    if not isinstance(sensors, list):
        if isinstance(doc, dict) and isinstance(doc.get("uavs"), list):  # a flight report without data accounting
            raise GcsInputError("no 'sensors' list: that flight measured no data (no vehicle sent payload reports; "
                                "gcs sitl --plan DIR simulates a payload radio), so nothing tells which sensors "
                                "are short", file=path, field="--revisit")
        raise GcsInputError("no 'sensors' list: give the output of gcs fly --json for a plan with a collection",
                            file=path, field="--revisit")
    short = []
    for n, s in enumerate(sensors):
        try:
            if s["complete"]:
                continue
            required, collected = float(s["required_mbit"]), float(s["collected_mbit"])
            lat, lon = float(s["lat"]), float(s["lon"])
            sid = s["id"]
        except (KeyError, TypeError, ValueError):
            raise GcsInputError(f"sensors[{n}] needs id, lat, lon, required_mbit, collected_mbit, complete",
                                file=path, field="--revisit") from None
        _check_sensor(path, n, sid, lat, lon, required, collected)
        if required - collected > 0:
            short.append({"id": sid, "lat": lat, "lon": lon, "data_mbit": required - collected, "index": n})
    if not short:
        raise GcsInputError("every sensor is complete: nothing to revisit", file=path, field="--revisit")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["id", "lat", "lon", "data_mbit"])
    w.writerows([s["id"], f"{s['lat']:.9f}", f"{s['lon']:.9f}", f"{s['data_mbit']:.6f}"] for s in short)
    home = doc.get("home") if isinstance(doc.get("home"), dict) else None
    home_pair = (float(home["lat"]), float(home["lon"])) if home and "lat" in home else None
    return buf.getvalue(), home_pair, short


def _blamed_on_flight(exc: GcsInputError, fly_json, short) -> GcsInputError:
    """``exc`` about the temporary residual file (gone once planning ends) retold about FLY.json: its CSV line
    k is ``short[k - 2]`` (line 1 is the header), which is FLY.json's ``sensors[index]``."""
    line = exc.line
    if isinstance(line, int) and 2 <= line < len(short) + 2:
        line = f"sensors[{short[line - 2]['index']}]"
    field = exc.field if exc.field and exc.field not in ("lat", "lon", "data_mbit", "id") else "--revisit"
    return GcsInputError(exc.message, file=str(fly_json), line=line, field=field)


def plan_revisit(fly_json, out_dir, options, note=None):
    """Plan the second pass into ``out_dir`` (home: the flight's, unless the options give one)."""
    from gcs import atomic
    from gcs.mission.plan_json import dumps
    from gcs.mission.planning import check_out_dir, plan_mission

    check_out_dir(out_dir)
    text, home, short = residual_sensors(fly_json)
    if options.home is None and home is not None:
        options = replace(options, home=home)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / REVISIT_FILE
        path.write_text(text)
        try:
            planned = plan_mission(path, out_dir, options, note=note)
        except GcsInputError as exc:
            if exc.file != str(path):
                raise
            raise _blamed_on_flight(exc, fly_json, short) from None
    out = Path(out_dir)
    atomic.write_bytes(out / REVISIT_FILE, text.encode())
    planned.document["input"] = str(out / REVISIT_FILE)
    planned.document["revisit"] = {"fly_json": str(fly_json), "sensors": [s["id"] for s in short],
                                   "missing_mbit": round(sum(s["data_mbit"] for s in short), 6)}
    atomic.write_bytes(out / "plan.json", dumps(planned.document).encode("utf-8"))
    return planned
