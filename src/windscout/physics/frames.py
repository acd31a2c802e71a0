"""The wind's conventions, stated once: grid level <-> vector <-> speed@from.

Three ways to say which way the air moves, one frame underneath (x east, y north, m/s):

- **vector** — (w_x, w_y) m/s, the direction the air blows *toward* (a westerly is +x). Every
  energy model reads this one.
- **grid level** — the paper's: a normalised level w/Wmax ∈ [−1, 1] along a math angle
  `direction_deg` (counter-clockwise from east, the direction it blows toward); level 1 at
  direction 0 is (+Wmax, 0). Scenario YAMLs and `evaluate --wind` speak it.
- **speed@from** — the forecast's: S m/s blowing *from* compass direction D (degrees clockwise
  from true north, meteorological). "5@270" is a westerly, (+5, 0). `plan --wind` speaks it.

Headings of the vehicle (compass, clockwise from north: the direction it flies toward) use the
same frame: `compass_deg` and `unit_from_compass`.

Every conversion between these conventions is written here and called elsewhere (the grid's
wind fields, the map's wind arrow, the mission's forecast, the agent's grid laid over a field,
a sweep's wind axis, a mission flown on a backend); tests/test_frames.py checks the round
trips and that the modules which convert winds hold no trigonometry of their own. The
expressions are those the callers had (numpy's `np.radians`/`np.cos` where they used numpy,
`math` where they used `math`), so each result is the same float it was.

| from → to | function |
|---|---|
| level → vector | `vector_from_level` (`physics.wind.wind_vector` reads it) |
| level → unit vector of its direction | `level_unit` (a negative level blows the other way) |
| math angles → unit vectors | `units_from_angles` (a gust field's modes) |
| vector → grid direction, Wmax at level 1 | `grid_direction_deg`, `grid_from_vector` |
| vector → the axis it blows along | `wind_axis_deg` (a sweep's candidate lane direction) |
| grid direction → vector's direction | `grid_turn` (the turn that lays a grid along a forecast) |
| S@D → vector | `parse_speed_at`, then `vector_from_met` / `vectors_from_met` |
| vector → S@D | `met_from_vector`, then `format_speed_at` |
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from windscout.errors import WindscoutError

# S@D, optionally /H (measured at H m): numbers as Python writes them, nothing else.
_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_SPEED_AT = re.compile(rf"^\s*({_NUMBER})\s*@\s*({_NUMBER})\s*(?:/\s*({_NUMBER})\s*)?$")


def vector_from_level(level: float, max_mps: float, direction_deg: float) -> np.ndarray:
    """(2,) m/s of a grid level: level·Wmax along the math angle `direction_deg`."""
    speed = level * max_mps
    a = np.radians(direction_deg)
    return np.array([speed * np.cos(a), speed * np.sin(a)])


def level_unit(level: float, direction_deg: float) -> np.ndarray:
    """(2,) the unit vector a grid wind of signed `level` (or speed) blows along: the math
    angle `direction_deg`, turned half a circle for a negative level."""
    a = np.radians(direction_deg) + (np.pi if level < 0 else 0.0)
    return np.array([np.cos(a), np.sin(a)])


def units_from_angles(angles_rad: np.ndarray) -> np.ndarray:
    """(n, 2) unit vectors along math angles (rad, counter-clockwise from east)."""
    return np.stack([np.cos(angles_rad), np.sin(angles_rad)], 1)


def grid_direction_deg(vector_mps: np.ndarray) -> float:
    """The math angle (deg ccw from east, [0, 360)) a vector blows toward; 0 for calm air."""
    vx, vy = (float(v) for v in np.asarray(vector_mps, float)[:2])
    return math.degrees(math.atan2(vy, vx)) % 360.0 if math.hypot(vx, vy) > 0 else 0.0


def grid_from_vector(vector_mps: np.ndarray) -> tuple[float, float]:
    """(speed m/s, direction deg) of a vector in the grid's convention: the `wind.max_mps`
    and `wind.direction_deg` that give it at level 1 (speed 0 and direction 0 in calm air)."""
    return float(np.hypot(*vector_mps)), grid_direction_deg(vector_mps)


def wind_axis_deg(vector_mps: np.ndarray) -> float | None:
    """The axis a wind blows along (deg ccw from east, [0, 180)); None in calm air."""
    if np.hypot(*vector_mps) > 0:
        return math.degrees(math.atan2(vector_mps[1], vector_mps[0])) % 180.0
    return None


@dataclass(frozen=True)
class GridTurn:
    """A counter-clockwise turn of a grid: `rad`, `deg` in [0, 360] and its (2, 2) `matrix`
    (grid coordinates @ matrix.T are the turned ones)."""

    rad: float

    @property
    def deg(self) -> float:
        return math.degrees(self.rad) % 360.0  # 360.0 where a turn a hair below 0 rounds up

    @property
    def matrix(self) -> np.ndarray:
        c, s = math.cos(self.rad), math.sin(self.rad)
        return np.array([[c, -s], [s, c]])


def grid_turn(vector_mps: np.ndarray, direction_deg: float) -> GridTurn:
    """The turn that makes a grid's wind direction (`direction_deg`, math angle toward) point
    where `vector_mps` blows; in calm air, the turn that brings it to east."""
    toward = math.atan2(vector_mps[1], vector_mps[0]) if np.hypot(*vector_mps) > 0 else 0.0
    return GridTurn(toward - math.radians(direction_deg))


def vector_from_met(speed_mps: float, from_deg: float) -> np.ndarray:
    """(2,) m/s of S m/s blowing from compass direction D: −S·(sin D, cos D)."""
    t = math.radians(from_deg)
    return np.array([-speed_mps * math.sin(t), -speed_mps * math.cos(t)])


def vectors_from_met(speed_mps: np.ndarray, from_deg: np.ndarray) -> np.ndarray:
    """(n, 2) m/s of arrays of speeds and from-directions (the vectorised `vector_from_met`)."""
    t = np.radians(np.asarray(from_deg, float))
    s = np.asarray(speed_mps, float)
    return np.column_stack([-s * np.sin(t), -s * np.cos(t)])


def vectors_from_north_east(north_mps: np.ndarray, east_mps: np.ndarray) -> np.ndarray:
    """(n, 2) m/s (east, north) of a wind given as north and east components of the direction
    it blows toward (PX4's wind topics and MAVLink's WIND_COV; ArduPilot's EKF wind states)."""
    return np.column_stack([np.asarray(east_mps, float), np.asarray(north_mps, float)])


def met_from_vector(vector_mps: np.ndarray) -> tuple[float, float]:
    """(speed m/s, from compass deg in [0, 360)) of a vector; calm air is (0, 0)."""
    vx, vy = (float(v) for v in np.asarray(vector_mps, float)[:2])
    speed = math.hypot(vx, vy)
    if speed == 0:
        return 0.0, 0.0
    return speed, math.degrees(math.atan2(-vx, -vy)) % 360.0


def compass_deg(unit: np.ndarray) -> float:
    """Compass heading (deg clockwise from north, [0, 360)) of an (east, north) direction."""
    return math.degrees(math.atan2(float(unit[0]), float(unit[1]))) % 360.0


def unit_from_compass(heading_deg: float) -> np.ndarray:
    """(2,) the (east, north) unit vector of a compass heading."""
    t = math.radians(heading_deg)
    return np.array([math.sin(t), math.cos(t)])


def parse_speed_at(text: str, option: str, third: bool = True, form: str | None = None
                   ) -> tuple[float, float, float | None]:
    """'S@D' or, with `third`, 'S@D/H' -> (S, D, H or None), numbers checked finite.

    Numbers are as Python's `float` reads them (decimal digits of any script, an exponent),
    spaces around them allowed. Raises WindscoutError naming `option` when the text is not of
    that form (`form` describes the form expected, default SPEED@FROM's)."""
    match = _SPEED_AT.match(str(text))
    if not match or (match[3] is not None and not third):
        form = form or "SPEED@FROM, e.g. 6@250" + (
            ", optionally /HEIGHT (6@250/10)" if third else "")
        raise WindscoutError(f"{option} '{text}': expected {form}")
    values = [None if part is None else float(part) for part in match.groups()]
    for part, v in zip(match.groups(), values):
        if v is not None and not math.isfinite(v):
            raise WindscoutError(f"{option} '{text}': {part} is too large (not a finite "
                                 "number)")
    return values[0], values[1], values[2]


def format_speed_at(speed_mps: float, from_deg: float, height_m: float | None = None) -> str:
    """The 'S@D' (or 'S@D/H') text `parse_speed_at` reads back to the same numbers."""
    text = f"{_number(speed_mps)}@{_number(from_deg)}"
    return text if height_m is None else f"{text}/{_number(height_m)}"


def _number(x: float) -> str:
    """The shortest text that reads back to the same float ('5' for 5.0)."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text
