"""Forecast wind as users state it: "6@250" is 6 m/s blowing FROM 250° (meteorological
convention: degrees clockwise from true north, the direction the wind comes from).

In the local frame (x east, y north) a wind from θ blows toward θ + 180°, so its vector is
−S·(sin θ, cos θ): "5@270" (a westerly) is (+5, 0) m/s. An optional height profile
("6@250/10": measured at 10 m) scales the speed to each leg's altitude with the power law of
`windscout.physics.wind.ShearWind` (α = 1/7, open terrain).

`--wind-margin S@D` plans against every wind up to S m/s stronger and D degrees either side
of the forecast: `WindCase.winds_at` returns the forecast first, then those cases.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from windscout.errors import WindscoutError
from windscout.physics.wind import ShearWind

MAX_WIND_MPS = 40.0
# The margin's directions are sampled at most this far apart (deg).
MARGIN_STEP_DEG = 5.0

_WIND = re.compile(r"^\s*([-+0-9.eE]+)\s*@\s*([-+0-9.eE]+)\s*(?:/\s*([-+0-9.eE]+)\s*)?$")


@dataclass(frozen=True)
class Wind:
    """`speed_mps` blowing from `from_deg`; measured at `height_m` (None: at every height)."""

    speed_mps: float
    from_deg: float
    height_m: float | None = None

    @property
    def vector_mps(self) -> np.ndarray:
        """(2,) the wind in the local frame (toward +x for a westerly), m/s."""
        t = math.radians(self.from_deg)
        return np.array([-self.speed_mps * math.sin(t), -self.speed_mps * math.cos(t)])

    def at_height(self, z_m: np.ndarray) -> np.ndarray:
        """(n, 2) wind (m/s) at heights `z_m` (n,) above home."""
        z = np.atleast_1d(np.asarray(z_m, float))
        if self.height_m is None:
            return np.broadcast_to(self.vector_mps, (len(z), 2)).copy()
        shear = ShearWind(tuple(self.vector_mps), reference_height_m=self.height_m)
        return shear.velocity(np.column_stack([np.zeros((len(z), 2)), np.maximum(z, 1.0)]))

    def label(self) -> str:
        text = f"{self.speed_mps:g}@{self.from_deg:g}"
        return text if self.height_m is None else f"{text}/{self.height_m:g}"


def parse_wind(text: str, option: str = "--wind") -> Wind:
    """'S@D' or 'S@D/H' (m/s, degrees from, measured at H m) -> Wind."""
    match = _WIND.match(str(text))
    if not match:
        raise WindscoutError(f"{option} '{text}': expected SPEED@FROM in m/s and degrees, e.g. "
                             "6@250 (6 m/s from 250°), optionally /HEIGHT (6@250/10)")
    speed, direction = float(match[1]), float(match[2])
    height = None if match[3] is None else float(match[3])
    if not (math.isfinite(speed) and 0.0 <= speed <= MAX_WIND_MPS):
        raise WindscoutError(f"{option} '{text}': speed {speed:g} m/s outside 0..{MAX_WIND_MPS:g}")
    if not (math.isfinite(direction) and 0.0 <= direction <= 360.0):
        raise WindscoutError(f"{option} '{text}': direction {direction:g} outside 0-360 (degrees "
                             "the wind blows from, clockwise from north)")
    if height is not None and not (math.isfinite(height) and height > 0):
        raise WindscoutError(f"{option} '{text}': measurement height {height:g} m must be > 0")
    return Wind(speed, direction % 360.0, height)


@dataclass(frozen=True)
class WindMargin:
    """Up to `extra_mps` stronger and `off_deg` either side of the forecast."""

    extra_mps: float = 0.0
    off_deg: float = 0.0

    def label(self) -> str:
        return f"+{self.extra_mps:g} m/s, ±{self.off_deg:g}°"


def parse_margin(text: str | None) -> WindMargin:
    """'S@D' (m/s stronger, degrees off) -> WindMargin; None -> no margin."""
    if text is None:
        return WindMargin()
    match = _WIND.match(str(text))
    if not match or match[3] is not None:
        raise WindscoutError(f"--wind-margin '{text}': expected EXTRA@DEGREES, e.g. 2@20 "
                             "(up to 2 m/s stronger and 20° off the forecast)")
    extra, off = float(match[1]), float(match[2])
    if not (math.isfinite(extra) and 0.0 <= extra <= MAX_WIND_MPS):
        raise WindscoutError(f"--wind-margin '{text}': extra speed {extra:g} outside "
                             f"0..{MAX_WIND_MPS:g} m/s")
    if not (math.isfinite(off) and 0.0 <= off <= 180.0):
        raise WindscoutError(f"--wind-margin '{text}': {off:g} degrees off outside 0..180")
    return WindMargin(extra, off)


@dataclass(frozen=True)
class WindCase:
    """The forecast and the winds of its margin, as one set a plan must stay feasible in."""

    wind: Wind
    margin: WindMargin = WindMargin()

    @property
    def cases(self) -> list[Wind]:
        """The forecast first, then the margin's strongest and most-off winds."""
        out = [self.wind]
        if self.margin.extra_mps == 0 and self.margin.off_deg == 0:
            return out
        n = max(1, math.ceil(self.margin.off_deg / MARGIN_STEP_DEG))
        offs = np.linspace(-self.margin.off_deg, self.margin.off_deg, 2 * n + 1)
        for speed in sorted({self.wind.speed_mps, self.wind.speed_mps + self.margin.extra_mps}):
            for off in offs:
                if speed == self.wind.speed_mps and off == 0:
                    continue
                out.append(Wind(speed, (self.wind.from_deg + off) % 360.0, self.wind.height_m))
        return out

    def winds_at(self, z_m: float) -> np.ndarray:
        """(m, 2) every case's wind (m/s) at height `z_m`; row 0 is the forecast."""
        return np.vstack([w.at_height([z_m]) for w in self.cases])
