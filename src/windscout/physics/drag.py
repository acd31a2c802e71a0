"""The drone's drag coefficient c_d(θ, V) from the paper's CFD table (docs/model.md §2).

θ is the angle between the flight direction and the wind (0° tailwind, 180° headwind), V the
airspeed. Interpolation is linear in θ on the periodic 45° grid and linear in V, with V clamped
to the table's range (an index never wraps). Missing cells are filled by linear extrapolation
along their row; with no wind θ is undefined and the mean over the angles is used.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from windscout.errors import DataFileError

REQUIRED_COLUMNS = ("angle_deg", "airspeed_mps", "cd")


@dataclass(frozen=True)
class DragTable:
    """c_d on a grid: `angles_deg` (n_a,) equally spaced over 360°, `airspeeds_mps` (n_v,)."""

    angles_deg: np.ndarray
    airspeeds_mps: np.ndarray
    cd: np.ndarray  # (n_a, n_v)

    @classmethod
    def paper(cls) -> DragTable:
        """The table shipped with windscout (the paper's drone)."""
        path = resources.files("windscout") / "data" / "drag_coefficients.csv"
        return cls.from_csv(Path(str(path)))

    @classmethod
    def from_csv(cls, path: str | Path) -> DragTable:
        """Read `angle_deg, airspeed_mps, cd` rows ('#' comments allowed; empty cd = missing)."""
        path = Path(path)
        if not path.is_file():
            raise DataFileError(f"drag file {path} does not exist")
        text = path.read_text().splitlines()
        lines = [ln for ln in text if ln.strip() and not ln.startswith("#")]
        reader = csv.DictReader(lines, skipinitialspace=True)
        rows = [{(k or "").strip(): v for k, v in r.items()} for r in reader]
        header = tuple(h.strip() for h in (reader.fieldnames or ()))
        missing = [c for c in REQUIRED_COLUMNS if c not in header]
        if missing:
            raise DataFileError(
                f"drag file {path}: missing column(s) {', '.join(missing)}; "
                f"needs columns {', '.join(REQUIRED_COLUMNS)}, found {', '.join(header) or 'none'}"
            )
        try:
            angles = sorted({float(r["angle_deg"]) for r in rows})
            speeds = sorted({float(r["airspeed_mps"]) for r in rows})
        except (TypeError, ValueError):
            raise DataFileError(
                f"drag file {path}: angle_deg and airspeed_mps must be numbers") from None
        table = np.full((len(angles), len(speeds)), np.nan)
        for r in rows:
            value = (r["cd"] or "").strip()
            if value:
                try:
                    cd = float(value)
                except ValueError:
                    raise DataFileError(f"drag file {path}: cd {value!r} is not a number") from None
                a = angles.index(float(r["angle_deg"]))
                table[a, speeds.index(float(r["airspeed_mps"]))] = cd
        return cls.from_grid(np.array(angles), np.array(speeds), table, source=str(path))

    @classmethod
    def from_grid(
        cls, angles_deg: np.ndarray, airspeeds_mps: np.ndarray, cd: np.ndarray, source: str = "grid"
    ) -> DragTable:
        angles_deg = np.asarray(angles_deg, float)
        airspeeds_mps = np.asarray(airspeeds_mps, float)
        step = 360.0 / len(angles_deg)
        if len(angles_deg) < 2 or not np.allclose(angles_deg, np.arange(len(angles_deg)) * step):
            raise DataFileError(
                f"drag table {source}: angles must be equally spaced from 0 over 360°, "
                f"got {angles_deg.tolist()}"
            )
        if len(airspeeds_mps) < 2 or np.any(np.diff(airspeeds_mps) <= 0):
            raise DataFileError(f"drag table {source}: needs at least two rising airspeeds")
        cd = _fill_missing(np.array(cd, float), airspeeds_mps, source)
        if np.any(cd <= 0):
            raise DataFileError(f"drag table {source}: every c_d must be positive")
        return cls(angles_deg, airspeeds_mps, cd)

    def coefficient(self, theta_deg: np.ndarray, airspeed_mps: np.ndarray) -> np.ndarray:
        """c_d at angles θ (degrees, any range: periodic) and airspeeds (clamped to the table)."""
        theta = np.mod(np.asarray(theta_deg, float), 360.0)
        step = 360.0 / len(self.angles_deg)
        pos = theta / step
        i0 = np.floor(pos).astype(np.int64) % len(self.angles_deg)
        i1 = (i0 + 1) % len(self.angles_deg)
        t = pos - np.floor(pos)
        c0 = self._along_speed(i0, airspeed_mps)
        c1 = self._along_speed(i1, airspeed_mps)
        return c0 + t * (c1 - c0)

    def mean_coefficient(self, airspeed_mps: np.ndarray) -> np.ndarray:
        """Mean of c_d over the table's angles: the no-wind rule (θ undefined)."""
        v = np.asarray(airspeed_mps, float)
        rows = [self._along_speed(np.full(v.shape, i), v) for i in range(len(self.angles_deg))]
        return np.mean(rows, axis=0)

    def _along_speed(self, row: np.ndarray, airspeed_mps: np.ndarray) -> np.ndarray:
        v = np.clip(np.asarray(airspeed_mps, float), self.airspeeds_mps[0], self.airspeeds_mps[-1])
        j = np.clip(np.searchsorted(self.airspeeds_mps, v, side="right") - 1, 0,
                    len(self.airspeeds_mps) - 2)
        v0, v1 = self.airspeeds_mps[j], self.airspeeds_mps[j + 1]
        t = (v - v0) / (v1 - v0)
        c0, c1 = self.cd[row, j], self.cd[row, j + 1]
        return c0 + t * (c1 - c0)


def _fill_missing(cd: np.ndarray, speeds: np.ndarray, source: str) -> np.ndarray:
    """Fill NaN cells by linear extrapolation (or interpolation) along their angle's row."""
    for a in range(cd.shape[0]):
        row = cd[a]
        known = ~np.isnan(row)
        if known.sum() < 2:
            raise DataFileError(f"drag table {source}: angle row {a} has fewer than 2 values")
        for j in np.flatnonzero(~known):
            k = np.flatnonzero(known)
            if j > k[-1]:  # beyond the last known: extend the last segment
                j0, j1 = k[-2], k[-1]
            elif j < k[0]:
                j0, j1 = k[0], k[1]
            else:
                j0, j1 = k[k < j][-1], k[k > j][0]
            slope = (row[j1] - row[j0]) / (speeds[j1] - speeds[j0])
            row[j] = row[j1] + slope * (speeds[j] - speeds[j1])
    return cd
