"""Forecast wind as users state it: "6@250" is 6 m/s blowing FROM 250° (meteorological
convention: degrees clockwise from true north, the direction the wind comes from; the
conversions are `physics.frames`'). An optional height profile ("6@250/10": measured at 10 m)
scales the speed to each leg's altitude with the power law of `physics.wind.ShearWind`
(α = 1/7, open terrain).

`--wind-margin E@D` promises every wind up to E m/s stronger than the forecast S and within D
degrees either side of its direction: speeds S..S+E, directions D0−D..D0+D — every direction
when the forecast is calm (a calm forecast has no direction to stay near) or D ≥ 180.
`WindCase.cases` samples that set for planning (the forecast first); `WindCase.worst_case`
finds the worst wind of a path over the whole set with an optimiser (see there), which `plan`
uses to verify each sortie and `score` to report it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from windscout.errors import WindscoutError
from windscout.mission.limits import MAX_WIND_MPS
from windscout.physics.frames import (
    format_speed_at,
    parse_speed_at,
    vector_from_met,
    vectors_from_met,
)
from windscout.physics.wind import ShearWind

# The margin's directions are sampled at most this far apart for planning (deg), its speeds
# at the forecast, the strongest and evenly between, at most this far apart (m/s).
MARGIN_STEP_DEG = 5.0
MARGIN_STEP_MPS = 2.0
# The worst case: a grid of WORST_GRID_DEG x WORST_GRID_MPS over the set, then a compass
# search from its WORST_STARTS worst points, to WORST_TOL_DEG and WORST_TOL_MPS.
WORST_GRID_DEG = 2.0
WORST_GRID_MPS = 0.5
WORST_STARTS = 4
WORST_TOL_DEG = 0.01
WORST_TOL_MPS = 0.001


@dataclass(frozen=True)
class Wind:
    """`speed_mps` blowing from `from_deg`; measured at `height_m` (None: at every height)."""

    speed_mps: float
    from_deg: float
    height_m: float | None = None

    @property
    def vector_mps(self) -> np.ndarray:
        """(2,) the wind in the local frame (toward +x for a westerly), m/s."""
        return vector_from_met(self.speed_mps, self.from_deg)

    def height_factor(self, z_m: float) -> float:
        """The speed at height z_m (m above home) over the speed as stated."""
        if self.height_m is None:
            return 1.0
        return float((max(z_m, 1.0) / self.height_m) ** ShearWind.exponent)

    def at_height(self, z_m: np.ndarray) -> np.ndarray:
        """(n, 2) wind (m/s) at heights `z_m` (n,) above home."""
        z = np.atleast_1d(np.asarray(z_m, float))
        factor = np.array([self.height_factor(v) for v in z])
        return factor[:, None] * self.vector_mps[None]

    def label(self) -> str:
        return format_speed_at(self.speed_mps, self.from_deg, self.height_m)


def parse_wind(text: str, option: str = "--wind") -> Wind:
    """'S@D' or 'S@D/H' (m/s, degrees from, measured at H m) -> Wind; S at most MAX_WIND_MPS."""
    speed, direction, height = parse_speed_at(text, option)
    if not 0.0 <= speed <= MAX_WIND_MPS:
        raise WindscoutError(f"{option} '{text}': speed {speed:g} m/s outside 0..{MAX_WIND_MPS:g}")
    if not 0.0 <= direction <= 360.0:
        raise WindscoutError(f"{option} '{text}': direction {direction:g} outside 0-360 (degrees "
                             "the wind blows from, clockwise from north)")
    if height is not None and not height > 0:
        raise WindscoutError(f"{option} '{text}': measurement height {height:g} m must be > 0")
    return Wind(speed + 0.0, direction % 360.0, height)  # + 0.0: -0 is calm, 0


@dataclass(frozen=True)
class WindMargin:
    """Up to `extra_mps` stronger and `off_deg` either side of the forecast."""

    extra_mps: float = 0.0
    off_deg: float = 0.0

    @property
    def none(self) -> bool:
        return self.extra_mps == 0 and self.off_deg == 0

    def label(self) -> str:
        """The margin as `--wind-margin` takes it: 'E@D'."""
        return format_speed_at(self.extra_mps, self.off_deg)


def parse_margin(text: str | None, option: str = "--wind-margin") -> WindMargin:
    """'E@D' (m/s stronger, degrees off) -> WindMargin; None -> no margin. `option` names
    where the text came from in an error (the option, or the summary.json it was read from)."""
    if text is None:
        return WindMargin()
    extra, off, _ = parse_speed_at(text, option, third=False,
                                   form="EXTRA@DEGREES, e.g. 2@20 (up to 2 m/s stronger and "
                                        "20° off the forecast)")
    if not 0.0 <= extra <= MAX_WIND_MPS:
        raise WindscoutError(f"{option} '{text}': extra speed {extra:g} outside "
                             f"0..{MAX_WIND_MPS:g} m/s")
    if not 0.0 <= off <= 180.0:
        raise WindscoutError(f"{option} '{text}': {off:g} degrees off outside 0..180")
    return WindMargin(extra + 0.0, off + 0.0)


@dataclass(frozen=True)
class WorstWind:
    """The worst wind of a set for some energy: its value (Wh), the wind, and how it was
    found (grid points, local searches)."""

    energy_wh: float
    wind: Wind
    evaluations: int


@dataclass(frozen=True)
class WindCase:
    """The forecast and the winds of its margin, as one set a plan must stay feasible in:
    its strongest wind, forecast speed plus the margin's extra, at most MAX_WIND_MPS."""

    wind: Wind
    margin: WindMargin = WindMargin()

    def __post_init__(self) -> None:
        top = self.wind.speed_mps + self.margin.extra_mps
        if top > MAX_WIND_MPS:
            raise WindscoutError(f"--wind {self.wind.label()} with --wind-margin "
                                 f"{self.margin.label()} plans for {top:g} m/s, above "
                                 f"{MAX_WIND_MPS:g} m/s")

    @property
    def all_directions(self) -> bool:
        """Whether the margin covers every direction (a calm forecast, or ±180°)."""
        return not self.margin.none and (self.wind.speed_mps == 0 or self.margin.off_deg >= 180)

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((speed lo, hi) m/s, (from-direction lo, hi) deg) of the promised set."""
        s0, s1 = self.wind.speed_mps, self.wind.speed_mps + self.margin.extra_mps
        if self.all_directions:
            return (s0, s1), (0.0, 360.0)
        d = self.wind.from_deg
        return (s0, s1), (d - self.margin.off_deg, d + self.margin.off_deg)

    @property
    def cases(self) -> list[Wind]:
        """The forecast first, then the margin's winds sampled for planning: speeds from the
        forecast to the strongest (at most MARGIN_STEP_MPS apart), directions across the
        range (at most MARGIN_STEP_DEG apart)."""
        out = [self.wind]
        if self.margin.none:
            return out
        (s0, s1), (d0, d1) = self.bounds
        n_s = max(1, math.ceil((s1 - s0) / MARGIN_STEP_MPS))
        speeds = np.linspace(s0, s1, n_s + 1) if s1 > s0 else np.array([s0])
        if self.all_directions:
            n_d = math.ceil(360.0 / MARGIN_STEP_DEG)
            dirs = np.arange(n_d) * (360.0 / n_d)
        else:
            n_d = max(1, math.ceil((d1 - d0) / MARGIN_STEP_DEG))
            dirs = np.linspace(d0, d1, n_d + 1)
        for speed in speeds:
            if speed == 0:
                continue
            for d in dirs:
                w = Wind(float(speed), float(d) % 360.0, self.wind.height_m)
                if w != self.wind:
                    out.append(w)
        return out

    def height_factor(self, z_m: float) -> float:
        return self.wind.height_factor(z_m)

    def winds_at(self, z_m: float) -> np.ndarray:
        """(m, 2) every case's wind (m/s) at height `z_m`; row 0 is the forecast."""
        factor = self.height_factor(z_m)
        cases = self.cases
        return factor * vectors_from_met(np.array([w.speed_mps for w in cases]),
                                         np.array([w.from_deg for w in cases]))

    def worst_case(self, energy: Callable[[np.ndarray], np.ndarray]) -> WorstWind:
        """The largest `energy(winds (k, 2) m/s at the reference height) -> (k,) Wh` over the
        promised set: evaluated on a grid (WORST_GRID_DEG by WORST_GRID_MPS), then climbed
        from its WORST_STARTS worst points by a compass search (steps of the grid's size,
        halved until below WORST_TOL_DEG and WORST_TOL_MPS) inside the set; the largest
        value found, which is never below the grid's."""
        (s0, s1), (d0, d1) = self.bounds
        if self.margin.none:
            return WorstWind(float(energy(self.wind.vector_mps[None])[0]), self.wind, 1)
        n_s = max(1, math.ceil((s1 - s0) / WORST_GRID_MPS))
        n_d = max(1, math.ceil((d1 - d0) / WORST_GRID_DEG))
        speeds = np.linspace(s0, s1, n_s + 1) if s1 > s0 else np.array([s0])
        dirs = np.linspace(d0, d1, n_d + 1)
        grid = np.array([(s, d) for s in speeds for d in dirs])
        values = energy(vectors_from_met(grid[:, 0], grid[:, 1]))
        evals = len(grid)
        order = np.argsort(-values)
        best = (float(values[order[0]]), *grid[order[0]])
        wrap = self.all_directions
        for i in order[:WORST_STARTS]:
            s, d = grid[i]
            value = float(values[i])
            step = np.array([(s1 - s0) / n_s if s1 > s0 else 0.0, (d1 - d0) / n_d])
            while step[0] >= WORST_TOL_MPS or step[1] >= WORST_TOL_DEG:
                trial = np.array([(s + step[0], d), (s - step[0], d), (s, d + step[1]),
                                  (s, d - step[1])])
                trial[:, 0] = np.clip(trial[:, 0], s0, s1)
                if not wrap:
                    trial[:, 1] = np.clip(trial[:, 1], d0, d1)
                got = energy(vectors_from_met(trial[:, 0], trial[:, 1]))
                evals += len(trial)
                k = int(np.argmax(got))
                if got[k] > value:
                    value, (s, d) = float(got[k]), trial[k]
                else:
                    step = step / 2.0
            if value > best[0]:
                best = (value, s, d)
        return WorstWind(best[0], Wind(float(best[1]), float(best[2]) % 360.0,
                                       self.wind.height_m), evals)
