"""The drone's nadir pinhole camera and the paper's pixel-to-ground formula (docs/model.md §3).

World axes: x east, y north, z up, metres. The camera looks straight down (gimbal pitch 270°,
yaw 0); image column u grows with +x, row v grows with −y. A pixel (u, v) is sampled at its
centre and looks along the (unnormalised) ray d = ((u − c_x)/f_x, −(v − c_y)/f_y, −1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike


def as_camera_xyz(camera_xyz: ArrayLike) -> np.ndarray:
    """Validate a camera position (X, Y, Z) in metres; returns a (3,) float64 array.

    Raises ValueError unless it has three finite numbers and Z > 0 (the camera must be above
    the ground plane z = 0).
    """
    xyz = np.asarray(camera_xyz, dtype=np.float64)
    if xyz.shape != (3,):
        raise ValueError(
            f"camera_xyz must be three numbers (X, Y, Z) in metres, got shape {xyz.shape}"
        )
    x, y, z = xyz.tolist()
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise ValueError(f"camera_xyz must be finite, got {(x, y, z)}")
    if z <= 0.0:
        raise ValueError(
            f"camera height Z must be > 0 m (above the ground z = 0), got Z = {z} m; "
            "fly the camera higher"
        )
    return xyz


def as_rotation(rotation: ArrayLike) -> np.ndarray:
    """Validate a camera rotation: (3, 3) float64, orthonormal with determinant +1, from the
    nadir camera's frame (x east, y north, looking down −z at yaw 0) to the world. A
    body-fixed camera's is the body's attitude (body to world); the identity is nadir."""
    r = np.asarray(rotation, dtype=np.float64)
    if r.shape != (3, 3) or not np.isfinite(r).all():
        raise ValueError(f"rotation must be a finite (3, 3) matrix, got shape {r.shape}")
    if not (np.allclose(r @ r.T, np.eye(3), atol=1e-6) and np.linalg.det(r) > 0):
        raise ValueError("rotation must be a proper rotation matrix (R Rᵀ = I, det R = +1)")
    return r


@dataclass(frozen=True)
class PinholeCamera:
    """Nadir pinhole camera; the default is the paper's 256×144 px, 90° horizontal FOV.

    Square pixels: f_y = f_x = (width_px / 2) / tan(hfov / 2); the principal point is the
    image centre c_x = (width_px − 1) / 2, c_y = (height_px − 1) / 2 (pixel-centre convention).
    """

    width_px: int = 256
    height_px: int = 144
    hfov_deg: float = 90.0

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"PinholeCamera.{name} must be a positive integer, got {value!r}")
        if not 0.0 < float(self.hfov_deg) < 180.0:
            raise ValueError(
                f"PinholeCamera.hfov_deg must be in (0, 180) degrees, got {self.hfov_deg!r}"
            )

    @cached_property
    def fx(self) -> float:
        """Horizontal focal length, px."""
        fx = (self.width_px / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)
        return round(fx, 9)  # drop tan's round-off (1e-9 px): 90° gives exactly 128

    @property
    def fy(self) -> float:
        """Vertical focal length, px (square pixels: equal to fx)."""
        return self.fx

    @property
    def cx(self) -> float:
        """Principal point column, px."""
        return (self.width_px - 1) / 2.0

    @property
    def cy(self) -> float:
        """Principal point row, px."""
        return (self.height_px - 1) / 2.0

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape (height_px, width_px)."""
        return (self.height_px, self.width_px)

    def footprint_m(self, height_m: float) -> tuple[float, float]:
        """Ground footprint (width along x, height along y) in metres at `height_m` above z = 0.

        docs/model.md §3: 2h × 1.125h for the default camera.
        """
        if not height_m > 0.0:
            raise ValueError(f"height_m must be > 0 m, got {height_m!r}")
        return (self.width_px * height_m / self.fx, self.height_px * height_m / self.fy)

    def pixel_to_ground(self, u: ArrayLike, v: ArrayLike, camera_xyz: ArrayLike,
                        rotation: ArrayLike | None = None) -> np.ndarray:
        """The paper's label formula: ground point (O_x, O_y) seen at pixel (u, v), metres.

        O_x = X + (u − c_x)·Z / f_x,  O_y = Y − (v − c_y)·Z / f_y  (docs/model.md §3, scales 1).
        `u`, `v` are broadcastable arrays of (sub-)pixel coordinates; returns (..., 2) float64.
        With `rotation` (3, 3) (a tilted camera, see `as_rotation`), the pixel's ray
        d = R·((u − c_x)/f_x, −(v − c_y)/f_y, −1) meets z = 0 at C + (Z / −d_z)·d; NaN where
        the ray points at or above the horizon. The identity gives the formula above.
        """
        x, y, z = as_camera_xyz(camera_xyz).tolist()
        u = np.asarray(u, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        shape = u.shape if u.shape == v.shape else np.broadcast_shapes(u.shape, v.shape)
        out = np.empty(shape + (2,))
        if rotation is not None:
            r = as_rotation(rotation)
            cam = np.stack(np.broadcast_arrays((u - self.cx) / self.fx, -(v - self.cy) / self.fy,
                                               -np.ones(shape)), axis=-1)
            d = cam @ r.T
            down = d[..., 2] < 0.0
            t = np.where(down, z / np.where(down, -d[..., 2], 1.0), np.nan)
            out[..., 0] = x + t * d[..., 0]
            out[..., 1] = y + t * d[..., 1]
            return out
        out[..., 0] = x + (u - self.cx) * (z / self.fx)
        out[..., 1] = y - (v - self.cy) * (z / self.fy)
        return out

    def ground_to_pixel(self, xy: ArrayLike, camera_xyz: ArrayLike) -> np.ndarray:
        """Inverse of `pixel_to_ground` for points on z = 0: (..., 2) metres -> (..., 2) (u, v) px.

        The result may lie outside the image; pixel centres are at integer (u, v).
        """
        x, y, z = as_camera_xyz(camera_xyz).tolist()
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape[-1:] != (2,):
            raise ValueError(f"xy must have shape (..., 2) (x, y in metres), got {xy.shape}")
        u = self.cx + (xy[..., 0] - x) * self.fx / z
        v = self.cy - (xy[..., 1] - y) * self.fy / z
        return np.stack([u, v], axis=-1)

    @cached_property
    def _rays(self) -> np.ndarray:
        cols = (np.arange(self.width_px, dtype=np.float64) - self.cx) / self.fx
        rows = -(np.arange(self.height_px, dtype=np.float64) - self.cy) / self.fy
        rays = np.empty((self.height_px, self.width_px, 3), dtype=np.float64)
        rays[..., 0] = cols[None, :]
        rays[..., 1] = rows[:, None]
        rays[..., 2] = -1.0
        rays.setflags(write=False)
        return rays

    def rays(self) -> np.ndarray:
        """Per-pixel ray directions d = ((u − c_x)/f_x, −(v − c_y)/f_y, −1), (H, W, 3) float64.

        Not normalised (z component −1). Computed once per camera; the array is read-only.
        """
        return self._rays
