"""Wind fields behind one interface, `velocity(positions_m, t_s) -> (n, 2) m/s` (docs/model.md §2).

Like rotorpy's wind models, each field is a small class; swapping one for another changes one
line. Positions are (n, 3) metres (x east, y north, z up); the result is the horizontal wind
(w_x, w_y) blowing toward +x for positive w_x. `steady` fields do not change with time, so
step costs can be tabulated per cell and action.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from windscout.config import WindConfig
from windscout.errors import DataFileError
from windscout.physics.frames import units_from_angles, vector_from_level


class WindField(Protocol):
    steady: bool

    def velocity(self, positions_m: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        """(n, 2) horizontal wind (m/s) at (n, 3) positions and time t (s)."""
        ...


@dataclass(frozen=True)
class ConstantWind:
    """The paper's wind: one vector everywhere, always."""

    vector_mps: tuple[float, float]
    steady: bool = True

    def velocity(self, positions_m: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        n = np.asarray(positions_m).reshape(-1, 3).shape[0]
        return np.broadcast_to(np.asarray(self.vector_mps, float), (n, 2)).copy()


@dataclass(frozen=True)
class ShearWind:
    """Power-law height profile w(z) = w_ref · (z / z_ref)^α (α = 1/7 over open terrain)."""

    vector_mps: tuple[float, float]
    reference_height_m: float = 30.0
    exponent: float = 1.0 / 7.0
    steady: bool = True

    def velocity(self, positions_m: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        z = np.maximum(np.asarray(positions_m, float).reshape(-1, 3)[:, 2], 0.0)
        factor = (z / self.reference_height_m) ** self.exponent
        return factor[:, None] * np.asarray(self.vector_mps, float)


@dataclass(frozen=True)
class GriddedWind:
    """A measured or simulated field on a regular x-y grid, bilinear, clamped at the edges,
    scaled by `scale` (the episode's normalised level)."""

    x_m: np.ndarray  # (nx,)
    y_m: np.ndarray  # (ny,)
    u_mps: np.ndarray  # (ny, nx)
    v_mps: np.ndarray  # (ny, nx)
    scale: float = 1.0
    steady: bool = True

    @classmethod
    def from_file(cls, path: str | Path, scale: float = 1.0) -> GriddedWind:
        path = Path(path)
        if not path.is_file():
            raise DataFileError(f"wind grid file {path} does not exist")
        try:
            with np.load(path) as data:
                arrays = {k: np.asarray(data[k], float) for k in ("x_m", "y_m", "u_mps", "v_mps")}
        except KeyError as exc:
            raise DataFileError(
                f"wind grid file {path}: missing array {exc}; needs x_m, y_m, u_mps, v_mps"
            ) from None
        except (OSError, ValueError) as exc:
            raise DataFileError(f"wind grid file {path}: not a readable .npz ({exc})") from None
        nx, ny = len(arrays["x_m"]), len(arrays["y_m"])
        for k in ("u_mps", "v_mps"):
            if arrays[k].shape != (ny, nx):
                raise DataFileError(
                    f"wind grid file {path}: {k} has shape {arrays[k].shape}, expected "
                    f"(len(y_m), len(x_m)) = ({ny}, {nx})"
                )
        for k in ("x_m", "y_m"):
            if len(arrays[k]) < 2 or np.any(np.diff(arrays[k]) <= 0):
                raise DataFileError(f"wind grid file {path}: {k} must rise, with >= 2 points")
        return cls(scale=scale, **arrays)

    def velocity(self, positions_m: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        p = np.asarray(positions_m, float).reshape(-1, 3)
        out = np.empty((p.shape[0], 2))
        for c, grid in enumerate((self.u_mps, self.v_mps)):
            ix, tx = _cell(self.x_m, p[:, 0])
            iy, ty = _cell(self.y_m, p[:, 1])
            top = grid[iy, ix] * (1 - tx) + grid[iy, ix + 1] * tx
            bottom = grid[iy + 1, ix] * (1 - tx) + grid[iy + 1, ix + 1] * tx
            out[:, c] = top * (1 - ty) + bottom * ty
        return self.scale * out


def _cell(axis: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.clip(x, axis[0], axis[-1])
    i = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, len(axis) - 2)
    return i, (x - axis[i]) / (axis[i + 1] - axis[i])


@dataclass(frozen=True)
class GustWind:
    """A mean wind plus seeded gusts: a sum of travelling sinusoidal modes with random
    wave-vectors, periods, phases and directions, drawn once from `rng` (so an episode's gusts
    replay bit for bit from its seed). RMS gust speed ≈ amplitude / √2."""

    vector_mps: tuple[float, float]
    amplitude_mps: float
    period_s: float
    length_m: float
    rng: np.random.Generator = field(repr=False, compare=False, default=None)  # type: ignore
    n_modes: int = 4
    steady: bool = False

    def __post_init__(self) -> None:
        rng = self.rng if self.rng is not None else np.random.default_rng(0)
        n = self.n_modes
        angle = rng.uniform(0, 2 * np.pi, n)
        wavelength = self.length_m * rng.uniform(0.5, 1.5, n)
        k = (2 * np.pi / wavelength)[:, None] * units_from_angles(angle)
        omega = 2 * np.pi / (self.period_s * rng.uniform(0.5, 1.5, n))
        phase = rng.uniform(0, 2 * np.pi, n)
        gust_dir = rng.uniform(0, 2 * np.pi, n)
        direction = units_from_angles(gust_dir)
        object.__setattr__(self, "_modes", (k, omega, phase, direction))

    def velocity(self, positions_m: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        k, omega, phase, direction = self._modes  # type: ignore[attr-defined]
        p = np.asarray(positions_m, float).reshape(-1, 3)[:, :2]
        arg = p @ k.T - omega * t_s + phase  # (n, modes)
        gust = np.sin(arg) @ direction * (self.amplitude_mps / np.sqrt(self.n_modes / 2))
        return np.asarray(self.vector_mps, float) + gust


def wind_vector(cfg: WindConfig, level: float) -> tuple[float, float]:
    """The mean wind vector (m/s) of a normalised level (`physics.frames.vector_from_level`)."""
    vx, vy = vector_from_level(level, cfg.max_mps, cfg.direction_deg)
    return (float(vx), float(vy))


def make_wind(cfg: WindConfig, level: float, rng: np.random.Generator | None = None) -> WindField:
    """The episode's wind field for a normalised `level` (gusts draw from `rng`)."""
    vec = wind_vector(cfg, level)
    if cfg.kind == "constant":
        return ConstantWind(vec)
    if cfg.kind == "shear":
        return ShearWind(vec, cfg.reference_height_m, cfg.shear_exponent)
    if cfg.kind == "gridded":
        return GriddedWind.from_file(cfg.grid_file or "", scale=level)
    return GustWind(vec, cfg.gust_mps, cfg.gust_period_s, cfg.gust_length_m,
                    rng if rng is not None else np.random.default_rng(0))
