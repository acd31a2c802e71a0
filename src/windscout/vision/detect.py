"""The paper's detector: colour range, connected components, pixel-to-ground (docs/model.md §3).

segmentation image -> cv2.inRange mask -> cv2.connectedComponentsWithStats (8-connectivity)
-> components with area >= min_area_px -> centroid and bounding box -> ground position by
O_x = X + (u − c_x)·Z/f_x, O_y = Y − (v − c_y)·Z/f_y. Small balls vanish at high altitude
because they cover fewer than min_area_px pixels, not because of any rule written here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from windscout.vision.camera import PinholeCamera, as_camera_xyz

# Beyond this many row bands one whole-image labelling (~100 µs) is cheaper than one small
# labelling per band (~8 µs each).
MAX_BANDS = 12


@dataclass(frozen=True, eq=False)
class Detections:
    """Detections of one frame, m of them; arrays are aligned row by row."""

    centroids_px: np.ndarray  # (m, 2) float64 (u, v), sub-pixel component centroids
    boxes_px: np.ndarray  # (m, 4) int64 (x, y, w, h), as cv2's stats (left, top, width, height)
    areas_px: np.ndarray  # (m,) int64 pixel counts
    positions_m: np.ndarray  # (m, 2) float64 ground positions (O_x, O_y) from the paper's formula

    @classmethod
    def empty(cls) -> Detections:
        """No detections."""
        return cls(
            centroids_px=np.zeros((0, 2)),
            boxes_px=np.zeros((0, 4), dtype=np.int64),
            areas_px=np.zeros(0, dtype=np.int64),
            positions_m=np.zeros((0, 2)),
        )

    def __len__(self) -> int:
        return int(self.areas_px.shape[0])


class Detector(Protocol):
    """What the environment needs from a detector."""

    def detect(self, segmentation: np.ndarray, camera_xyz: ArrayLike,
               rotation: ArrayLike | None = None) -> Detections: ...


def _rgb_triple(name: str, value: ArrayLike) -> tuple[int, int, int]:
    triple = tuple(np.asarray(value).reshape(-1).tolist())
    if len(triple) != 3 or any(not isinstance(c, int) or not 0 <= c <= 255 for c in triple):
        raise ValueError(f"{name} must be three integers in 0..255 (R, G, B), got {value!r}")
    return triple  # type: ignore[return-value]


class ColourDetector:
    """Colour-segmentation detector of the paper (docs/model.md §3).

    `lower_rgb`, `upper_rgb`: inclusive per-channel colour range, RGB (the segmentation image
    is RGB); the default contains `Palette().ball_seg` = (255, 120, 0) and excludes the ground.
    `min_area_px`: components with fewer pixels are dropped (default 4).
    `connectivity`: 8 (the paper) or 4.
    """

    def __init__(
        self,
        camera: PinholeCamera,
        lower_rgb: ArrayLike = (200, 80, 0),
        upper_rgb: ArrayLike = (255, 160, 60),
        min_area_px: int = 4,
        connectivity: int = 8,
    ) -> None:
        lower = _rgb_triple("lower_rgb", lower_rgb)
        upper = _rgb_triple("upper_rgb", upper_rgb)
        if any(lo > hi for lo, hi in zip(lower, upper, strict=True)):
            raise ValueError(
                f"lower_rgb {lower} must be <= upper_rgb {upper} in every channel; swap them"
            )
        if isinstance(min_area_px, bool) or not isinstance(min_area_px, int | np.integer) \
                or min_area_px < 1:
            raise ValueError(f"min_area_px must be an integer >= 1 pixel, got {min_area_px!r}")
        if connectivity not in (4, 8):
            raise ValueError(
                f"connectivity must be 4 or 8 (the paper uses 8), got {connectivity!r}"
            )
        self.camera = camera
        self.lower_rgb = lower
        self.upper_rgb = upper
        self.min_area_px = int(min_area_px)
        self.connectivity = int(connectivity)
        self._lower = np.array(lower, dtype=np.uint8)
        self._upper = np.array(upper, dtype=np.uint8)
        self._shape = (camera.height_px, camera.width_px, 3)

    def __repr__(self) -> str:
        return (
            f"ColourDetector(lower_rgb={self.lower_rgb}, upper_rgb={self.upper_rgb}, "
            f"min_area_px={self.min_area_px}, connectivity={self.connectivity})"
        )

    def _check_image(self, segmentation: np.ndarray) -> None:
        if not isinstance(segmentation, np.ndarray):
            raise ValueError(f"segmentation must be a numpy array, got {type(segmentation)}")
        if segmentation.shape != self._shape or segmentation.dtype != np.uint8:
            raise ValueError(
                f"segmentation must be a {self._shape} uint8 RGB image for this camera, got "
                f"{segmentation.shape} {segmentation.dtype}; render it with the same camera"
            )

    def colours_inside(self, rgb: ArrayLike) -> np.ndarray:
        """For each RGB colour of `rgb` (..., 3) uint8, whether it lies inside the range: the
        rule `mask` applies to every pixel (cv2.inRange, bounds included), in numpy, for
        checks that should not load cv2."""
        rgb = np.asarray(rgb)
        return np.all((rgb >= self._lower) & (rgb <= self._upper), axis=-1)

    def mask(self, segmentation: np.ndarray) -> np.ndarray:
        """Pixels inside the colour range, (H, W) uint8 (255 inside, 0 outside): cv2.inRange."""
        import cv2  # here, not at the top: most commands never detect (cv2 is 0.5 s, 30 MB)

        self._check_image(segmentation)
        return cv2.inRange(segmentation, self._lower, self._upper)

    def detect(self, segmentation: np.ndarray, camera_xyz: ArrayLike,
               rotation: ArrayLike | None = None) -> Detections:
        """Detect balls in a segmentation image taken from `camera_xyz` (X, Y, Z) metres
        (`rotation` (3, 3): a tilted camera's, for geolocation; see `camera.as_rotation`).

        Fast path: connected components are labelled per band of consecutive mask rows (a
        component never spans an empty row), inside the band's bounding box only. Same
        detections as `detect_reference` (which labels the whole image at once), listed band by
        band from the top.
        """
        import cv2

        xyz = as_camera_xyz(camera_xyz)
        mask = self.mask(segmentation)
        points = cv2.findNonZero(mask)  # (u, v) of set pixels in raster order, None if empty
        if points is None:
            return Detections.empty()
        points = points.reshape(-1, 2)  # OpenCV 4 returns (k, 1, 2), OpenCV 5 (k, 2)
        rows = points[:, 1]
        # A band of consecutive rows ends where the next set pixel is >= 2 rows further down.
        cuts = (np.flatnonzero(rows[1:] - rows[:-1] > 1) + 1).tolist()
        if len(cuts) >= MAX_BANDS:
            return self._components(mask, xyz, rotation)
        all_stats, all_centroids = [], []
        for first, end in zip([0, *cuts], [*cuts, len(rows)], strict=True):
            x, y, w, h = cv2.boundingRect(points[first:end])
            _n, _labels, stats, centroids = cv2.connectedComponentsWithStats(
                mask[y : y + h, x : x + w], connectivity=self.connectivity, ltype=cv2.CV_32S
            )
            stats, centroids = stats[1:], centroids[1:]  # label 0 is the background
            stats[:, :2] += (x, y)  # CC_STAT_LEFT, CC_STAT_TOP back to image coordinates
            centroids += (x, y)
            all_stats.append(stats)
            all_centroids.append(centroids)
        if len(all_stats) > 1:
            return self._detections(np.concatenate(all_stats), np.concatenate(all_centroids), xyz,
                                    rotation)
        return self._detections(all_stats[0], all_centroids[0], xyz, rotation)

    def detect_reference(self, segmentation: np.ndarray, camera_xyz: ArrayLike,
                         rotation: ArrayLike | None = None) -> Detections:
        """The plain pipeline, connected components over the whole mask; same as `detect`
        up to the order of the detections."""
        xyz = as_camera_xyz(camera_xyz)
        return self._components(self.mask(segmentation), xyz, rotation)

    def _components(self, mask: np.ndarray, xyz: np.ndarray,
                    rotation: ArrayLike | None = None) -> Detections:
        import cv2

        _n, _labels, stats, centroids = cv2.connectedComponentsWithStats(
            mask, connectivity=self.connectivity, ltype=cv2.CV_32S
        )
        # label 0 is the background
        return self._detections(stats[1:], centroids[1:], xyz, rotation)

    def _detections(self, stats: np.ndarray, centroids: np.ndarray, xyz: np.ndarray,
                    rotation: ArrayLike | None = None) -> Detections:
        """Drop components under min_area_px; ground positions by the paper's formula."""
        import cv2

        keep = stats[:, cv2.CC_STAT_AREA] >= self.min_area_px
        if not keep.all():
            if not keep.any():
                return Detections.empty()
            stats, centroids = stats[keep], centroids[keep]
        stats = stats.astype(np.int64)
        centroids = np.ascontiguousarray(centroids, dtype=np.float64)
        return Detections(
            centroids_px=centroids,
            boxes_px=np.ascontiguousarray(stats[:, :4]),
            areas_px=stats[:, cv2.CC_STAT_AREA],
            positions_m=self.camera.pixel_to_ground(centroids[:, 0], centroids[:, 1], xyz,
                                                    rotation),
        )
