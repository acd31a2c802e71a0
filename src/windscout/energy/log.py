"""One flight as every log reader yields it: the table `energy fit` and `energy check` take.

A reader (the M100 data set's CSV or Parquet, a PX4 ULog, an ArduPilot DataFlash log, a MAVLink
telemetry log) turns its file into `FlightLog`s, one per flight: samples in time order with

- `time_s` (n,) s from the record's start;
- `position_m` (n, 3) east, north, up (m) from the record's first sample, in a local tangent
  plane (`local_enu`; `energy.phases` finds the ground's height before take-off and after
  landing);
- `velocity_mps` (n, 3) ground velocity east, north, up (m/s);
- `power_w` (n,) electrical power Σ V·I over the battery instances (W);
- `wind_mps` (n, 2) the log's own wind estimate (toward east, north, m/s), or None;
- `airspeed_mps` (n,) a measured airspeed (the M100's anemometer), or None;
- `yaw_deg` (n,) compass heading of the vehicle, or None;
- `airborne` (n,) the flight controller's land detector or armed state, or None;

and `meta`, what the log says of the flight (route, commanded speed and altitude, payload,
vehicle type, cumulative energy counters, the uploaded mission).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from windscout.errors import DataFileError

# WGS84
_A_M = 6378137.0
_E2 = 6.69437999014e-3


def _radii_m(lat0_deg: float) -> tuple[float, float]:
    """(east, north) metres per radian of longitude and latitude at the origin."""
    phi = math.radians(lat0_deg)
    w = 1.0 - _E2 * math.sin(phi) ** 2
    return _A_M / math.sqrt(w) * math.cos(phi), _A_M * (1.0 - _E2) / w**1.5


def local_enu(lat_deg: np.ndarray, lon_deg: np.ndarray, lat0_deg: float, lon0_deg: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """(east m, north m) of points from an origin on the WGS84 ellipsoid, in the tangent
    plane (meridian and prime-vertical radii at the origin: under 1 mm over a 2 km flight)."""
    east_r, north_r = _radii_m(lat0_deg)
    dlon = (np.asarray(lon_deg, float) - lon0_deg + 180.0) % 360.0 - 180.0
    return (np.radians(dlon) * east_r,
            np.radians(np.asarray(lat_deg, float) - lat0_deg) * north_r)


def latlon_from_enu(east_m: np.ndarray, north_m: np.ndarray, lat0_deg: float, lon0_deg: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(lat deg, lon deg) of local (east, north) metres: the inverse of `local_enu`."""
    east_r, north_r = _radii_m(lat0_deg)
    return (lat0_deg + np.degrees(np.asarray(north_m, float) / north_r),
            lon0_deg + np.degrees(np.asarray(east_m, float) / east_r))


@dataclass(frozen=True)
class FlightMeta:
    """What a log says of its flight beyond the samples (None: the log does not say).

    `commanded_speed_mps` and `commanded_altitude_m` are the mission's cruise speed and
    altitude above take-off; `payload_g` the payload carried; `vehicle_type` "multirotor",
    "fixed-wing", ...; `energy_counter_wh` the flight controller's own cumulative energy over
    the record (a check of ∫V·I); `mission_m` (k, 3) the uploaded mission's waypoints in the
    log's local frame; `origin` (lat, lon, alt) of the frame; `climb_speed_mps` and
    `descent_speed_mps` the vertical speeds the flight controller was set to; `notes` what
    the reader noticed (a battery instance without current, a low battery rate)."""

    route: str | None = None
    commanded_speed_mps: float | None = None
    commanded_altitude_m: float | None = None
    payload_g: float | None = None
    vehicle_type: str | None = "multirotor"
    current_measured: bool = True
    energy_counter_wh: float | None = None
    mission_m: np.ndarray | None = None
    origin: tuple[float, float, float] | None = None
    battery_rate_hz: float | None = None
    climb_speed_mps: float | None = None
    descent_speed_mps: float | None = None
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class FlightLog:
    """One flight's samples (see the module text) and its metadata."""

    flight: str
    source: str
    format: str
    time_s: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray
    power_w: np.ndarray
    wind_mps: np.ndarray | None = None
    airspeed_mps: np.ndarray | None = None
    yaw_deg: np.ndarray | None = None
    airborne: np.ndarray | None = None
    meta: FlightMeta = field(default_factory=FlightMeta)

    def __post_init__(self) -> None:
        n = len(self.time_s)
        for name, shape in (("position_m", (n, 3)), ("velocity_mps", (n, 3)),
                            ("power_w", (n,))):
            if np.shape(getattr(self, name)) != shape:
                raise DataFileError(f"{self.source}: flight {self.flight}: {name} has shape "
                                    f"{np.shape(getattr(self, name))}, expected {shape}")
        for name, shape in (("wind_mps", (n, 2)), ("airspeed_mps", (n,)), ("yaw_deg", (n,)),
                            ("airborne", (n,))):
            value = getattr(self, name)
            if value is not None and np.shape(value) != shape:
                raise DataFileError(f"{self.source}: flight {self.flight}: {name} has shape "
                                    f"{np.shape(value)}, expected {shape}")
        if n and np.any(np.diff(self.time_s) <= 0):
            raise DataFileError(f"{self.source}: flight {self.flight}: time does not rise")

    @property
    def n(self) -> int:
        return len(self.time_s)

    def energy_wh(self, i0: int = 0, i1: int | None = None) -> float:
        """∫ power dt (Wh) from sample i0 to sample i1 (inclusive; default the last), by the
        trapezoid rule."""
        i1 = self.n - 1 if i1 is None else i1
        if i1 <= i0:
            return 0.0
        return float(np.trapezoid(self.power_w[i0:i1 + 1], self.time_s[i0:i1 + 1]) / 3600.0)

    def energy_between_wh(self, t0_s: float, t1_s: float) -> float:
        """∫ power dt (Wh) from time t0 to t1 (s, between samples too), the power linear
        between samples as in the trapezoid rule (`energy_wh` on sample times); NaN where a
        sample power in between is missing (NaN), as the trapezoid over them would be."""
        e0, bad0 = self._energy_to_wh(t0_s)
        e1, bad1 = self._energy_to_wh(t1_s)
        return e1 - e0 if bad1 == bad0 else math.nan

    @cached_property
    def _cumulative_wh(self) -> tuple[np.ndarray, np.ndarray]:
        """The energy to each sample (Wh, the NaN steps left out) and the NaN steps so far."""
        t, p = self.time_s, self.power_w
        steps = 0.5 * (p[1:] + p[:-1]) * np.diff(t) / 3600.0
        bad = ~np.isfinite(steps)
        return (np.concatenate([[0.0], np.cumsum(np.where(bad, 0.0, steps))]),
                np.concatenate([[0], np.cumsum(bad)]))

    def _energy_to_wh(self, t_s: float) -> tuple[float, int]:
        """(energy from the record's start to time t_s, the NaN steps before it; NaN energy
        where t_s falls inside a NaN step)."""
        t, p = self.time_s, self.power_w
        if self.n < 2:
            return 0.0, 0
        t_s = min(max(float(t_s), float(t[0])), float(t[-1]))
        k = int(np.clip(np.searchsorted(t, t_s, side="right") - 1, 0, self.n - 2))
        dt, span = t_s - float(t[k]), float(t[k + 1] - t[k])
        energy, bad = self._cumulative_wh
        part = (float(p[k]) * dt + 0.5 * (float(p[k + 1]) - float(p[k])) / span * dt * dt)
        if dt > 0 and not math.isfinite(part):
            return math.nan, int(bad[k])
        return float(energy[k]) + (part / 3600.0 if dt > 0 else 0.0), int(bad[k])


@dataclass(frozen=True)
class Skipped:
    """A flight a reader or the phase split could not use, and why (JSON `skipped`)."""

    flight: str
    source: str
    reason: str


def check_readable(path: Path) -> Path:
    """`path` must be an existing regular file or folder (a DataFileError otherwise)."""
    path = Path(path)
    if not path.exists():
        raise DataFileError(f"{path}: no such file or folder")
    if not (path.is_file() or path.is_dir()):
        raise DataFileError(f"{path}: not a regular file or folder")
    return path
