"""Mission files: QGC WPL 110 (``.waypoints``) and QGroundControl ``.plan``, read and written.

Pure text in, text out; the caller reads and writes the file. Both formats carry the home
position with the mission: in WPL 110 it is line/item 0 (as MAVProxy and Mission Planner write
it), in .plan it is ``mission.plannedHomePosition``. Errors name the line or item and the field.
Items are checked with :func:`autopilot.core.mission.items.check_item` so a file the vehicle would
refuse over MAVLink is refused here too, with the same reason.
"""

from __future__ import annotations

import json
import math

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import Mission, MissionItem, check_item

WPL_HEADER = "QGC WPL 110"


class MissionFileError(ValueError):
    """A malformed mission file; the message names the line or item."""


ITEM0_HOME_KEY = "uuvHomeItem0"  # our own key in a .plan (QGC ignores it): the mission came with the home as item 0


def load_mission_text(text: str, name: str = "mission") -> tuple[Home | None, Mission]:
    """Parse ``text`` as WPL 110 or .plan (by content); returns (home or None, mission)."""
    stripped = text.lstrip()
    if stripped.startswith("{"):
        return parse_plan(text, name)
    if stripped.startswith("QGC WPL"):
        return parse_wpl(text, name)
    raise MissionFileError(f"{name}: not a mission file (expected a '{WPL_HEADER}' header or a .plan JSON document)")


def _validate(items: list[MissionItem], name: str, offset: int, unit: str) -> Mission:
    for i, it in enumerate(items):
        err = check_item(it, i, len(items))
        if err is not None:
            raise MissionFileError(f"{name}: {unit} {i + offset}: {err.text.split(': ', 1)[1]}")
    return Mission(tuple(items))


# -- QGC WPL 110 ------------------------------------------------------------------------
def parse_wpl(text: str, name: str = "mission.waypoints") -> tuple[Home | None, Mission]:
    lines = text.splitlines()
    if not lines or lines[0].strip() != WPL_HEADER:
        raise MissionFileError(
            f"{name}: line 1: expected '{WPL_HEADER}', got {lines[0][:40]!r}" if lines else f"{name}: empty"
        )
    home: Home | None = None
    items: list[MissionItem] = []
    expected = 0
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        f = line.split("\t") if "\t" in line else line.split()
        if len(f) != 12:
            raise MissionFileError(f"{name}: line {lineno}: expected 12 fields, got {len(f)}")
        try:
            index, _current, frame, command = (int(v) for v in f[:4])
            p1, p2, p3, p4, x, y, z = (float(v) for v in f[4:11])
            autocontinue = int(float(f[11]))
        except ValueError:
            raise MissionFileError(f"{name}: line {lineno}: a field is not a number: {line.strip()[:60]!r}") from None
        if index != expected:
            raise MissionFileError(f"{name}: line {lineno}: index {index}, expected {expected}")
        expected += 1
        if index == 0:
            if not (-90.0 <= x <= 90.0 and -180.0 <= y <= 180.0):
                raise MissionFileError(f"{name}: line {lineno}: home position {x:g}, {y:g} is not a latitude/longitude")
            home = Home(x, y, z)
            continue
        items.append(MissionItem(command, frame, p1, p2, p3, p4, x, y, z, autocontinue))
    return home, _validate(items, name, 1, "item")


def format_wpl(home: Home, mission: Mission) -> str:
    rows = [WPL_HEADER, _wpl_row(0, 1, 0, 16, (0, 0, 0, 0), home.lat_deg, home.lon_deg, home.alt_m, 1)]
    for i, it in enumerate(mission.items, start=1):
        rows.append(
            _wpl_row(
                i,
                0,
                it.frame,
                it.command,
                (it.param1, it.param2, it.param3, it.param4),
                it.x,
                it.y,
                it.z,
                it.autocontinue,
            )
        )
    return "\n".join(rows) + "\n"


def _wpl_row(i, current, frame, command, params, x, y, z, autocontinue) -> str:
    vals = [f"{p:.8f}" for p in params] + [f"{x:.8f}", f"{y:.8f}", f"{z:.6f}"]
    return "\t".join([str(i), str(current), str(frame), str(command), *vals, str(autocontinue)])


# -- QGroundControl .plan --------------------------------------------------------------
def parse_plan(text: str, name: str = "mission.plan") -> tuple[Home | None, Mission]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionFileError(f"{name}: line {exc.lineno} column {exc.colno}: invalid JSON ({exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise MissionFileError(f"{name}: not a QGroundControl plan (fileType must be 'Plan')")
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise MissionFileError(f"{name}: 'mission' section missing")
    home = None
    hp = mission.get("plannedHomePosition")
    if hp is not None:
        if not (isinstance(hp, list) and len(hp) >= 2 and all(isinstance(v, (int, float)) for v in hp[:2])):
            raise MissionFileError(f"{name}: mission.plannedHomePosition: expected [lat, lon, alt]")
        alt = hp[2] if len(hp) > 2 and isinstance(hp[2], (int, float)) else 0.0
        home = Home(float(hp[0]), float(hp[1]), float(alt))
    raw = mission.get("items", [])
    if not isinstance(raw, list):
        raise MissionFileError(f"{name}: mission.items: expected a list")
    items: list[MissionItem] = []
    for i, entry in enumerate(raw):
        where = f"{name}: mission.items[{i}]"
        if not isinstance(entry, dict):
            raise MissionFileError(f"{where}: expected an object")
        if entry.get("type") != "SimpleItem":
            raise MissionFileError(
                f"{where}: type {entry.get('type')!r} not supported (only SimpleItem; "
                "complex items such as surveys must be converted to waypoints in the GCS)"
            )
        params = entry.get("params")
        if not isinstance(params, list) or len(params) != 7:
            raise MissionFileError(f"{where}.params: expected 7 values")
        try:
            p = [math.nan if v is None else float(v) for v in params]
            command, frame = int(entry["command"]), int(entry.get("frame", 2))
        except (KeyError, TypeError, ValueError):
            raise MissionFileError(f"{where}: command, frame and params must be numbers") from None
        p = [0.0 if (math.isnan(v) and j in (2, 3)) else v for j, v in enumerate(p)]  # QGC writes null yaw
        items.append(MissionItem(command, frame, *p, autocontinue=1 if entry.get("autoContinue", True) else 0))
    m = _validate(items, name, 0, "mission.items")
    item0 = mission.get(ITEM0_HOME_KEY)
    return home, Mission(m.items, home_item0=item0 if isinstance(item0, bool) else None)


def format_plan(home: Home, mission: Mission, cruise_speed: float = 1.0) -> str:
    items = []
    for i, it in enumerate(mission.items):
        items.append(
            {
                "type": "SimpleItem",
                "autoContinue": bool(it.autocontinue),
                "command": int(it.command),
                "doJumpId": i + 1,
                "frame": int(it.frame),
                "params": [_json_num(v) for v in (it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z)],
                "Altitude": it.z,
                "AltitudeMode": 1,
                "AMSLAltAboveTerrain": None,
            }
        )
    doc = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "uuv-autopilot",
        "mission": {
            "version": 2,
            "firmwareType": 0,
            "vehicleType": 12,
            "cruiseSpeed": cruise_speed,
            "hoverSpeed": cruise_speed,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [home.lat_deg, home.lon_deg, home.alt_m],
            "items": items,
            ITEM0_HOME_KEY: mission.home_item0,
        },
        "geoFence": {"version": 2, "circles": [], "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    }
    return json.dumps(doc, indent=4) + "\n"


def _json_num(v: float):
    return None if not math.isfinite(v) else v
