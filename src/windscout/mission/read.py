"""Missions back from files: QGroundControl .plan (SimpleItems, and the items inside a survey
ComplexItem) and "QGC WPL 110" / "QGC WPL 120" .waypoints (row 0 is home), from windscout or
any other planner.

The items become sorties, each a path from home on the ground to where it ends (RTL: home,
then down; LAND: down where it is; a take-off after either begins the next): take-off
climbs, position items (16 waypoint, 17-19 loiters, 82 spline) are points, 206 sets the
camera trigger distance (on when > 0). Altitudes are above home (frames 3 and 6 relative to
home and the terrain frames 10 and 11 as given, frames 0 and 5 AMSL minus home's altitude);
a take-off or position item in another frame, or at or below the ground (0 m above home or
less: windscout's ground is flat at home's height), is refused. Without any 206 item the
camera is taken to trigger on every leg between two waypoints.

What a file may hold, checked before any item is used: at most MAX_INPUT_BYTES
(`mission.inputs`), at most MAX_MISSION_ITEMS items (those inside ComplexItems counted),
JSON nested at most MAX_JSON_DEPTH deep; every item a command and a frame, whole numbers
(MAVLink's uint16 and uint8), and 7 params, numbers or null (.waypoints: 12 columns).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from windscout.errors import WindscoutError
from windscout.mission.export import (
    CMD_LAND,
    CMD_RTL,
    CMD_SPEED,
    CMD_TAKEOFF,
    CMD_TRIGGER_DISTANCE,
)
from windscout.mission.inputs import parse_json, read_input

POSITION_COMMANDS = (16, 17, 18, 19, 82)
TAKEOFF_COMMANDS = (CMD_TAKEOFF, 84)
WPL_HEADERS = ("QGC WPL 110", "QGC WPL 120")
# MAV_FRAME of an item's altitude: above mean sea level, above home, above the terrain.
AMSL_FRAMES, RELATIVE_FRAMES, TERRAIN_FRAMES = (0, 5), (3, 6), (10, 11)
# Items of one mission file (inside ComplexItems counted): about twice windscout's largest
# survey (2000 lanes of 4 items, `sweep.MAX_LANES`), scored in seconds; far above what an
# autopilot stores (PX4 keeps 2000 by default).
MAX_MISSION_ITEMS = 20_000


class MissionFileError(WindscoutError):
    """A mission file windscout cannot read; the message names the file and the item."""


@dataclass(frozen=True)
class MissionItem:
    command: int
    frame: int
    params: tuple[float, ...]  # 7 numbers, NaN for null

    @property
    def lat(self) -> float:
        return self.params[4]

    @property
    def lon(self) -> float:
        return self.params[5]

    @property
    def alt(self) -> float:
        return self.params[6]


@dataclass(frozen=True)
class Mission:
    """`home` (lon, lat, alt AMSL or 0), the items in order, and the .plan's cruiseSpeed
    (None where the file has none: a .waypoints file)."""

    name: str
    home: tuple[float, float, float]
    items: tuple[MissionItem, ...]
    plan_cruise_mps: float | None = None

    @property
    def cruise_speed_mps(self) -> float | None:
        """The speed the mission flies: its first speed item's (178, param 2, when > 0),
        else the .plan's cruiseSpeed, else None."""
        for it in self.items:
            if it.command == CMD_SPEED and math.isfinite(it.params[1]) and it.params[1] > 0:
                return float(it.params[1])
        return self.plan_cruise_mps


def read_mission(path: str | Path) -> Mission:
    """A .plan or .waypoints file (by its content: JSON or a WPL header); see the module
    docstring for what is refused."""
    path = Path(path)
    where = f"mission {path.name}"
    text = read_input(path, where, MissionFileError)
    first = text.lstrip()[:1]
    if first in ("{", "["):
        return _read_plan(path, text)
    head = text.splitlines()[0].strip() if text.strip() else ""
    if head in WPL_HEADERS:
        return _read_wpl(path, text)
    raise MissionFileError(f"{where}: neither a QGroundControl .plan (JSON) nor a "
                           f"waypoint file with a header {' or '.join(WPL_HEADERS)}; got "
                           f"{head[:40]!r}")


def _number(v, where: str) -> float:
    """A JSON param: a number, NaN for null (QGroundControl writes NaN as null)."""
    if v is None:
        return math.nan
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise MissionFileError(f"{where}: expected a number, got {v!r}")
    if math.isinf(v):
        raise MissionFileError(f"{where}: {v} is not a finite number")
    return float(v)


def _whole(v, name: str, top: int, where: str) -> int:
    """An item's command (top 65535) or frame (top 255): a whole number in 0..top."""
    if v is None:
        raise MissionFileError(f"{where}: no {name}; every mission item has a {name} (a "
                               "MAVLink number)")
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise MissionFileError(f"{where}: {name} {v!r} is not a number")
    if not (math.isfinite(v) and v == int(v) and 0 <= v <= top):
        raise MissionFileError(f"{where}: {name} {v!r} is not a whole number in 0..{top}")
    return int(v)


def _item(command, frame, params: tuple[float, ...], home_alt: float, where: str
          ) -> MissionItem:
    """One item, checked: its command and frame, and a take-off or position item's
    coordinates, frame and height above the ground."""
    item = MissionItem(_whole(command, "command", 65535, where),
                       _whole(frame, "frame", 255, where), params)
    if item.command not in POSITION_COMMANDS + TAKEOFF_COMMANDS + (CMD_LAND,):
        return item
    lat, lon, alt = item.lat, item.lon, item.alt
    if item.command in POSITION_COMMANDS and not (math.isfinite(lat) and math.isfinite(lon)):
        raise MissionFileError(f"{where}: waypoint without a latitude and longitude")
    if math.isfinite(lat) and not -90 <= lat <= 90:
        raise MissionFileError(f"{where}: latitude {lat} outside -90..90")
    if math.isfinite(lon) and not -180 <= lon <= 180:
        raise MissionFileError(f"{where}: longitude {lon} outside -180..180")
    if item.command == CMD_LAND:
        return item
    if not math.isfinite(alt):
        raise MissionFileError(f"{where}: no altitude")
    frames = AMSL_FRAMES + RELATIVE_FRAMES + TERRAIN_FRAMES
    if item.frame not in frames:
        raise MissionFileError(f"{where}: frame {item.frame} is not a global frame; windscout "
                               f"reads altitudes in frames {', '.join(map(str, frames))}")
    height = _height(item, home_alt)
    if not height > 0:
        stated = (f"{alt:g} m AMSL, {height:g} m above home ({home_alt:g} m AMSL)"
                  if item.frame in AMSL_FRAMES else
                  f"{alt:g} m above {'home' if item.frame in RELATIVE_FRAMES else 'the terrain'}")
        raise MissionFileError(f"{where}: altitude {stated} is at or below the ground; a "
                               "mission flies above it (give altitudes > 0 m above home)")
    return item


def _height(item: MissionItem, home_alt: float) -> float:
    """An item's altitude above home (m): AMSL frames less home's altitude, others as given."""
    return item.alt - home_alt if item.frame in AMSL_FRAMES else item.alt


def _read_plan(path: Path, text: str) -> Mission:
    where = f"mission {path.name}"
    doc = parse_json(text, where, MissionFileError)
    if not isinstance(doc, dict):
        kind = "an array" if isinstance(doc, list) else f"a {type(doc).__name__}"
        raise MissionFileError(f"{where}: the JSON is {kind}, not a QGroundControl plan (an "
                               "object with fileType 'Plan')")
    if doc.get("fileType") != "Plan":
        raise MissionFileError(f"{where}: not a QGroundControl plan (fileType must be 'Plan', "
                               f"got {doc.get('fileType')!r})")
    mission = doc.get("mission")
    if not isinstance(mission, dict) or not isinstance(mission.get("items"), list):
        raise MissionFileError(f"{where}: no mission.items list")
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) >= 2):
        raise MissionFileError(f"{where}: mission.plannedHomePosition must be [lat, lon, alt]")
    lat, lon = _number(home[0], f"{where} home"), _number(home[1], f"{where} home")
    alt = _number(home[2], f"{where} home") if len(home) > 2 else 0.0
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise MissionFileError(f"{where}: plannedHomePosition {home[:2]} out of range")
    home_alt = 0.0 if math.isnan(alt) else alt
    raw_items = list(_simple_items(mission["items"], where))
    if len(raw_items) > MAX_MISSION_ITEMS:
        raise MissionFileError(f"{where}: {len(raw_items):,} items, more than the "
                               f"{MAX_MISSION_ITEMS:,} windscout reads from a mission; split it")
    items = []
    for k, raw in enumerate(raw_items):
        label = f"{where} item {k}"
        params = raw.get("params")
        if not isinstance(params, list) or len(params) != 7:
            raise MissionFileError(f"{label}: needs exactly 7 params")
        items.append(_item(raw.get("command"), raw.get("frame"),
                           tuple(_number(p, label) for p in params), home_alt, label))
    cruise = mission.get("cruiseSpeed")
    if cruise is not None and (isinstance(cruise, bool) or not isinstance(cruise, int | float)
                               or not math.isfinite(cruise) or cruise < 0):
        raise MissionFileError(f"{where}: mission.cruiseSpeed {cruise!r} is not a speed (m/s "
                               ">= 0)")
    return Mission(path.name, (lon, lat, home_alt), tuple(items),
                   float(cruise) if cruise else None)


def _simple_items(items: list, where: str):
    for k, it in enumerate(items):
        if not isinstance(it, dict):
            raise MissionFileError(f"{where} item {k}: not an object")
        if it.get("type") == "ComplexItem":
            inner = it.get("TransectStyleComplexItem")
            inner = inner.get("Items") if isinstance(inner, dict) else None
            if not isinstance(inner, list):
                raise MissionFileError(f"{where} item {k}: a ComplexItem "
                                       f"({it.get('complexItemType')}) without its Items; "
                                       "export it from QGroundControl as a .waypoints file")
            yield from _simple_items(inner, where)
        else:
            yield it


def _read_wpl(path: Path, text: str) -> Mission:
    where = f"mission {path.name}"
    lines = text.splitlines()
    if len(lines) > MAX_MISSION_ITEMS + 2:  # with the header and home
        raise MissionFileError(f"{where}: {len(lines) - 2:,} lines of items, more than the "
                               f"{MAX_MISSION_ITEMS:,} windscout reads from a mission; split it")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.startswith("#"):
            continue
        cols = line.split()
        if len(cols) != 12:
            raise MissionFileError(f"{where} line {n}: {len(cols)} columns, a waypoint line "
                                   "has 12 (tab-separated)")
        try:
            vals = [float(c) for c in cols]
        except ValueError:
            raise MissionFileError(f"{where} line {n}: not all numbers") from None
        bad = [c for c, v in zip(cols[4:11], vals[4:11]) if math.isinf(v)]
        if bad:
            raise MissionFileError(f"{where} line {n}: {bad[0]} is not a finite number")
        rows.append((n, vals))
    if not rows:
        raise MissionFileError(f"{where}: no waypoints")
    _, home = rows[0]
    if not (-90 <= home[8] <= 90 and -180 <= home[9] <= 180):
        raise MissionFileError(f"{where}: home {home[8]}, {home[9]} out of range")
    home_alt = home[10] if math.isfinite(home[10]) else 0.0
    items = [_item(v[3], v[2], tuple(v[4:11]), home_alt, f"{where} line {n}")
             for n, v in rows[1:]]
    return Mission(path.name, (home[9], home[8], home_alt), tuple(items))


def mission_sorties(mission: Mission, to_xy
                    ) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
    """The mission's sorties as written — each (n, 3) path from home on the ground (x east, y
    north by `to_xy(lon, lat)`, z above home) to where it returns to launch (home, then down)
    or lands (down where it is), or to its last item — with (n-1,) camera flags, and home
    (2,) in the same frame. A take-off after a return or landing begins the next sortie (the
    way `windscout plan` writes a whole survey in one mission.plan)."""
    home_lon, home_lat, home_alt = mission.home
    home = to_xy([home_lon], [home_lat])[0]
    triggered = any(it.command == CMD_TRIGGER_DISTANCE for it in mission.items)
    sorties = []
    items = list(mission.items)
    start = 0
    while start < len(items):
        path, camera, used = _one_sortie(mission, items[start:], home, home_alt, to_xy,
                                         triggered)
        if len(path) >= 2:
            sorties.append((path, camera))
        start += used
        if not any(it.command in TAKEOFF_COMMANDS + POSITION_COMMANDS
                   for it in items[start:]):
            break
    if not sorties:
        raise MissionFileError(f"mission {mission.name}: no take-off or waypoint items")
    return sorties, home


def _one_sortie(mission: Mission, items: list[MissionItem], home: np.ndarray, home_alt: float,
                to_xy, triggered: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """One sortie from the start of `items`: its path, camera flags and how many items it
    used (up to and with the return or landing that ends it)."""
    pts = [np.array([*home, 0.0])]
    cams: list[bool] = []
    waypoint_legs: list[bool] = []
    cam = False
    prev_waypoint = False

    def z_of(item: MissionItem) -> float:
        return _height(item, home_alt)

    def xy_of(item: MissionItem, cur: np.ndarray) -> np.ndarray:
        if (math.isfinite(item.lat) and math.isfinite(item.lon)
                and not (item.lat == 0 and item.lon == 0)):
            return to_xy([item.lon], [item.lat])[0]
        return cur[:2]

    used = 0
    for it in items:
        used += 1
        cur = pts[-1]
        if it.command in TAKEOFF_COMMANDS:
            pts.append(np.array([*xy_of(it, cur), z_of(it)]))
            cams.append(cam)
            waypoint_legs.append(False)
            prev_waypoint = False
        elif it.command in POSITION_COMMANDS:
            pts.append(np.array([*xy_of(it, cur), z_of(it)]))
            cams.append(cam)
            waypoint_legs.append(prev_waypoint)
            prev_waypoint = True
        elif it.command == CMD_TRIGGER_DISTANCE:
            cam = bool(it.params[0] > 0)
        elif it.command == CMD_RTL:
            pts.append(np.array([*home, cur[2]]))
            pts.append(np.array([*home, 0.0]))
            cams.extend([cam, False])
            waypoint_legs.extend([False, False])
            break
        elif it.command == CMD_LAND:
            xy = xy_of(it, cur)
            pts.append(np.array([*xy, cur[2]]))
            pts.append(np.array([*xy, 0.0]))
            cams.extend([cam, False])
            waypoint_legs.extend([False, False])
            break
    camera = np.array(cams if triggered else waypoint_legs, bool)
    return np.vstack(pts), camera, used
