"""A numpy ray caster standing in for AirSim's three camera streams (docs/model.md §3).

The world is the ground plane z = 0 plus orange balls resting on it. For every ball that may be
in view, a conservative pixel box is found by projecting the 8 corners of the ball's bounding
cube; inside that box each pixel-centre ray is intersected with the sphere (discriminant test).

* segmentation: hard class colours, no anti-aliasing (AirSim's segmentation view);
* depth: metres along the ray to the first hit (AirSim's DepthPerspective), float32;
* scene: a Lambert-shaded ball over a procedural field texture, for people only.

The ground texture is a function of the world ground point, so it moves with the camera. Its
colours keep red <= 140, far from any orange, so a colour detector never fires on the ground.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike

from windscout.vision.camera import PinholeCamera, as_camera_xyz, as_rotation

RGB = tuple[int, int, int]


def _check_rgb(name: str, colour: RGB) -> None:
    if len(colour) != 3 or any(not isinstance(c, int | np.integer) or not 0 <= c <= 255
                               for c in colour):
        raise ValueError(f"{name} must be three integers in 0..255 (R, G, B), got {colour!r}")


@dataclass(frozen=True, eq=False)
class Balls:
    """Goal balls resting on z = 0: `positions_m` (n, 2) ground contact points (x, y), metres;
    `radii_m` (n,) metres. A ball's centre is at (x, y, r). Arrays are copied and read-only.

    Derived on construction: `max_radius_m` (0 when empty) and `box_extents_m` (n, 4), the
    bounding square (x − r, x + r, y + r, y − r) the renderer culls with.
    """

    positions_m: np.ndarray
    radii_m: np.ndarray
    max_radius_m: float = field(init=False, repr=False)
    box_extents_m: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        positions = np.array(self.positions_m, dtype=np.float64)
        if positions.size == 0:
            positions = positions.reshape(0, 2)
        radii = np.array(self.radii_m, dtype=np.float64).reshape(-1)
        if positions.ndim != 2 or positions.shape[1] != 2:
            raise ValueError(f"Balls.positions_m must have shape (n, 2), got {positions.shape}")
        if radii.shape != (positions.shape[0],):
            raise ValueError(
                f"Balls.radii_m must have shape (n,) = ({positions.shape[0]},) to match "
                f"positions_m, got {radii.shape}"
            )
        if not (np.isfinite(positions).all() and np.isfinite(radii).all()):
            raise ValueError("Balls positions_m and radii_m must be finite")
        if (radii <= 0.0).any():
            raise ValueError(f"Balls.radii_m must be > 0 m, got min {radii.min()} m")
        # Bounding-square extents in pixel-box order (x − r, x + r, y + r, y − r), for culling.
        extents = positions[:, [0, 0, 1, 1]] + radii[:, None] * np.array([-1.0, 1.0, 1.0, -1.0])
        for array in (positions, radii, extents):
            array.setflags(write=False)
        object.__setattr__(self, "positions_m", positions)
        object.__setattr__(self, "radii_m", radii)
        object.__setattr__(self, "max_radius_m", float(radii.max()) if radii.size else 0.0)
        object.__setattr__(self, "box_extents_m", extents)

    @classmethod
    def empty(cls) -> Balls:
        """No balls."""
        return cls(np.zeros((0, 2)), np.zeros(0))

    def __len__(self) -> int:
        return int(self.radii_m.shape[0])


@dataclass(frozen=True)
class Palette:
    """Colours of the rendered streams, RGB uint8 triples.

    Segmentation colours are class labels (one colour per class, as AirSim assigns them); the
    default detector range (200..255, 80..160, 0..60) contains `ball_seg` and excludes
    `ground_seg`. `ball_scene` is the unlit albedo of the balls in the scene image.
    """

    ground_seg: RGB = (34, 139, 34)
    ball_seg: RGB = (255, 120, 0)
    ball_scene: RGB = (255, 110, 20)
    sky_scene: RGB = (135, 180, 225)

    def __post_init__(self) -> None:
        for name in ("ground_seg", "ball_seg", "ball_scene", "sky_scene"):
            _check_rgb(f"Palette.{name}", getattr(self, name))
        if tuple(self.ground_seg) == tuple(self.ball_seg):
            raise ValueError("Palette.ground_seg and Palette.ball_seg must differ (class labels)")


@dataclass(frozen=True, eq=False)
class Frame:
    """The three camera streams of one frame (H, W = camera height_px, width_px)."""

    segmentation: np.ndarray  # (H, W, 3) uint8 RGB, hard class colours
    depth: np.ndarray  # (H, W) float32, metres along the ray (DepthPerspective)
    scene: np.ndarray  # (H, W, 3) uint8 RGB, for people


class Renderer(Protocol):
    """What the environment needs from a renderer."""

    def segmentation(self, camera_xyz: ArrayLike, balls: Balls,
                     rotation: ArrayLike | None = None) -> np.ndarray: ...

    def render(self, camera_xyz: ArrayLike, balls: Balls,
               rotation: ArrayLike | None = None) -> Frame: ...


def _constant(values: list[float] | list[bool], dtype: type = np.float64) -> np.ndarray:
    array = np.array(values, dtype=dtype)
    array.setflags(write=False)
    return array


# Scene lighting: light mostly from above, a little from the south-west, plus ambient.
_LIGHT_DIR = _constant([-0.25, -0.35, 1.0]) / math.sqrt(0.25**2 + 0.35**2 + 1.0)
_LIGHT_DIR.setflags(write=False)
_AMBIENT = 0.3
# Ground texture colours (RGB). Red stays <= 135 after the brightness factor (<= 1.1), so no
# ground pixel can enter an orange colour range (R >= 200).
_GRASS_DARK = _constant([44, 86, 32], np.float32)
_GRASS_LIGHT = _constant([96, 146, 56], np.float32)
_SOIL = _constant([122, 98, 66], np.float32)
_MAX_BRIGHTNESS = 1.1
_LATTICE = 256  # value-noise lattice size (power of two: indices wrap with a bit mask)
# Pixel boxes are (u0, u1, v0, v1): which bounds are maxima, and the rounding sign (+1 floor).
_BOX_WANTS_MAX = _constant([False, True, True, False], bool)
_BOX_SIGN = _constant([-1.0, 1.0, -1.0, 1.0])


class PixelCast(NamedTuple):
    """What `NumpyRenderer` casts a ball's pixels with (`NumpyRenderer.pixel_cast`): pixel
    boxes are (u0, u1, v0, v1); `box_wants_max` (4,) which bounds are maxima, `box_sign` (4,)
    the rounding sign (+1 floor), `box_centre`/`box_scale` (4,) the principal point and focal
    lengths in box order, `box_min`/`box_max` (4,) the image's clip bounds; `dx` (W,) and `dy`
    (H,) each pixel-centre ray's x per column and y per row, `ray_sq` (H, W) |d|²."""

    box_wants_max: np.ndarray
    box_sign: np.ndarray
    box_centre: np.ndarray
    box_scale: np.ndarray
    box_min: np.ndarray
    box_max: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    ray_sq: np.ndarray


class NumpyRenderer:
    """Ray-cast segmentation, depth and scene images of balls on a ground plane (docs/model.md §3).

    Arguments: `camera` (intrinsics and image size), `palette` (segmentation class colours and
    the balls' scene albedo), `texture_seed` (fixes the scene's ground texture; the texture is
    a function of world ground coordinates, so it moves consistently with the camera).

    Every method takes `camera_xyz`, the camera centre (X, Y, Z) in metres (nadir, yaw 0), and
    the `Balls`. The camera must be above every ball (Z > 2 r_max), else ValueError.
    `rotation` (3, 3), optional: a tilted camera (a body-fixed one on a drone that pitches and
    rolls), the rotation from the nadir camera's frame to the world (`camera.as_rotation`;
    the identity is the nadir camera). It casts every pixel's ray (slower); rays that miss
    the ground (above the horizon) show `sky_scene` in the scene, ground class colour in the
    segmentation and infinite depth.

    Cost: `segmentation` is the hot path (a copy of a preallocated background plus ray casting
    inside each visible ball's pixel box, tens of µs); `depth` and `scene` are for people.

        renderer = NumpyRenderer(PinholeCamera())
        frame = renderer.render((0.0, 0.0, 30.0), Balls(np.array([[1.0, 2.0]]), np.array([0.4])))
    """

    def __init__(
        self, camera: PinholeCamera, palette: Palette = Palette(), texture_seed: int = 0  # noqa: B008
    ) -> None:
        self.camera = camera
        self.palette = palette
        self.texture_seed = int(texture_seed)
        rays = camera.rays()
        self._dx = np.ascontiguousarray(rays[0, :, 0])  # (W,) ray x per column
        self._dy = np.ascontiguousarray(rays[:, 0, 1])  # (H,) ray y per row
        self._ray_sq = self._dx[None, :] ** 2 + self._dy[:, None] ** 2 + 1.0  # |d|², (H, W)
        self._ray_norm = np.sqrt(self._ray_sq)
        self._ball_seg = np.array(palette.ball_seg, dtype=np.uint8)
        self._ball_scene = np.array(palette.ball_scene, dtype=np.float64)
        w, h = camera.width_px, camera.height_px
        self._box_centre = np.array([camera.cx, camera.cx, camera.cy, camera.cy])
        self._box_scale = np.array([camera.fx, camera.fx, -camera.fy, -camera.fy])
        self._box_min = np.array([0.0, -1.0, 0.0, -1.0])
        self._box_max = np.array([w, w - 1.0, h, h - 1.0])
        background = np.empty((camera.height_px, camera.width_px, 3), dtype=np.uint8)
        background[...] = np.array(palette.ground_seg, dtype=np.uint8)
        self._background_seg = background
        rng = np.random.default_rng(self.texture_seed)
        self._lattices = rng.random((4, _LATTICE, _LATTICE), dtype=np.float32)
        self._row_angle = float(rng.uniform(0.0, math.pi))
        self._noise_offsets_m = rng.uniform(0.0, 1e4, size=(4, 2))
        for array in (self._dx, self._dy, self._ray_sq, self._ray_norm, background,
                      self._lattices, self._box_centre, self._box_scale, self._box_min,
                      self._box_max):
            array.setflags(write=False)

    # ----- what the numba twins read (vision/batch.py) ---------------------------------------

    @property
    def pixel_cast(self) -> PixelCast:
        """The read-only arrays the pixel boxes and ray casts are computed from, in the order
        `vision.batch`'s kernels take them (the same arrays, so the same float operations)."""
        return PixelCast(_BOX_WANTS_MAX, _BOX_SIGN, self._box_centre, self._box_scale,
                         self._box_min, self._box_max, self._dx, self._dy, self._ray_sq)

    @property
    def background_seg(self) -> np.ndarray:
        """(H, W, 3) uint8, read-only: the segmentation frame without a ball in view."""
        return self._background_seg

    @property
    def ball_seg(self) -> np.ndarray:
        """(3,) uint8: the segmentation colour of a ball pixel."""
        return self._ball_seg

    # ----- geometry -------------------------------------------------------------------------

    def camera_position(self, camera_xyz: ArrayLike, balls: Balls
                        ) -> tuple[float, float, float]:
        """The camera centre (X, Y, Z) m as floats, or ValueError where it is not above every
        ball (Z <= 2 r_max): the check every method makes first."""
        x, y, z = as_camera_xyz(camera_xyz).tolist()
        if z <= 2.0 * balls.max_radius_m:
            raise ValueError(
                f"camera height Z = {z} m must be above the top of every ball "
                f"(2 r_max = {2.0 * balls.max_radius_m} m); fly higher or use smaller balls"
            )
        return x, y, z

    def _pixel_boxes(self, xyz: tuple[float, float, float], balls: Balls) -> np.ndarray:
        """Inclusive pixel boxes (u0, u1, v0, v1) per ball, (n, 4) int64, clipped to the image.

        Projects the bounding cube [x±r] × [y±r] × [0, 2r]; its projection contains the
        sphere's, and a pixel whose centre ray hits the sphere lies inside it. Empty when
        u0 > u1 or v0 > v1.
        """
        x, y, z = xyz
        # Cube extents relative to the camera, in box order: x_lo, x_hi, y_hi, y_lo.
        extents = balls.box_extents_m - np.array([x, x, y, y])
        # offset/depth is extreme at one of the cube's two depths below the camera, Z (bottom
        # face) or Z - 2r (top face): the top one when it pushes the bound outwards.
        outward = (extents > 0.0) == _BOX_WANTS_MAX
        depths = np.where(outward, z - 2.0 * balls.radii_m[:, None], z)
        pix = self._box_centre + self._box_scale * (extents / depths)
        # Lower bounds round up, upper bounds down; eps guards the box against round-off.
        boxes = _BOX_SIGN * np.floor(_BOX_SIGN * pix + 1e-6)
        # Clip to the image; an empty box then has u0 > u1 or v0 > v1.
        np.maximum(boxes, self._box_min, out=boxes)
        np.minimum(boxes, self._box_max, out=boxes)
        return boxes.astype(np.int64)

    def balls_in_view(self, camera_xyz: ArrayLike, balls: Balls) -> np.ndarray:
        """bool (n,): True for every ball that may cover a pixel centre (conservative)."""
        xyz = self.camera_position(camera_xyz, balls)
        if len(balls) == 0:
            return np.zeros(0, dtype=bool)
        boxes = self._pixel_boxes(xyz, balls)
        return (boxes[:, 0] <= boxes[:, 1]) & (boxes[:, 2] <= boxes[:, 3])

    def _ray_boxes(
        self, xyz: tuple[float, float, float], balls: Balls
    ) -> Iterator[tuple[tuple[slice, slice], np.ndarray, np.ndarray, float, tuple[float, ...]]]:
        """Per ball in view: (box slices, b, discriminant, r, oc = C − S), arrays over the box.

        Ray p(t) = C + t·d against |p − S|² = r²: a t² + 2 b t + c = 0 with a = |d|²,
        b = d·(C − S), c = |C − S|² − r², hit iff b² − a c >= 0. The camera is above the
        sphere (c > 0) and every ray points down, so a hit always has t > 0.
        """
        if len(balls) == 0:
            return
        x, y, z = xyz
        boxes = self._pixel_boxes(xyz, balls)
        visible = ((boxes[:, 0] <= boxes[:, 1]) & (boxes[:, 2] <= boxes[:, 3])).nonzero()[0]
        positions = balls.positions_m[visible].tolist()
        radii = balls.radii_m[visible].tolist()
        for (u0, u1, v0, v1), (bx, by), r in zip(boxes[visible].tolist(), positions, radii,
                                                 strict=True):
            oc = (x - bx, y - by, z - r)  # camera centre minus sphere centre
            c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - r * r
            rows, cols = slice(v0, v1 + 1), slice(u0, u1 + 1)
            b = np.add.outer(self._dy[rows] * oc[1] - oc[2], self._dx[cols] * oc[0])
            disc = np.square(b) - self._ray_sq[rows, cols] * c
            yield (rows, cols), b, disc, r, oc

    # ----- streams --------------------------------------------------------------------------

    def segmentation(self, camera_xyz: ArrayLike, balls: Balls,
                     rotation: ArrayLike | None = None) -> np.ndarray:
        """Segmentation image, (H, W, 3) uint8 RGB: `ball_seg` where a ray hits a ball, else
        `ground_seg` (hard labels, docs/model.md §3)."""
        xyz = self.camera_position(camera_xyz, balls)
        seg = self._background_seg.copy()
        if rotation is not None:
            _rays, _a, hits = self._tilted(xyz, as_rotation(rotation), balls)
            for _b, _disc, hit, _r, _oc in hits:
                seg[hit] = self._ball_seg
            return seg
        for box, _b, disc, _r, _oc in self._ray_boxes(xyz, balls):
            seg[box][disc >= 0.0] = self._ball_seg
        return seg

    def _hit_distance(self, box: tuple[slice, slice], b: np.ndarray, disc: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(hit mask, ray parameter t, metres along the normalised ray) inside a box."""
        hit = disc >= 0.0
        t = (-b - np.sqrt(np.maximum(disc, 0.0))) / self._ray_sq[box]
        return hit, t, t * self._ray_norm[box]

    def depth(self, camera_xyz: ArrayLike, balls: Balls,
              rotation: ArrayLike | None = None) -> np.ndarray:
        """Depth image, (H, W) float32: metres along each pixel's ray to the first surface."""
        xyz = self.camera_position(camera_xyz, balls)
        if rotation is not None:
            rays, a, hits = self._tilted(xyz, as_rotation(rotation), balls)
            depth, _t_ground = self._tilted_ground(xyz, rays, a)
            for b, disc, hit, _r, _oc in hits:
                dist = (-b - np.sqrt(np.maximum(disc, 0.0))) / a * np.sqrt(a)
                np.minimum(depth, dist, out=depth, where=hit)
            return depth.astype(np.float32)
        depth = xyz[2] * self._ray_norm  # ground: t = Z (d_z = −1)
        for box, b, disc, _r, _oc in self._ray_boxes(xyz, balls):
            hit, _t, dist = self._hit_distance(box, b, disc)
            np.minimum(depth[box], dist, out=depth[box], where=hit)
        return depth.astype(np.float32)

    def scene(self, camera_xyz: ArrayLike, balls: Balls,
              rotation: ArrayLike | None = None) -> np.ndarray:
        """Scene image, (H, W, 3) uint8 RGB: Lambert-shaded balls on a field texture."""
        xyz = self.camera_position(camera_xyz, balls)
        if rotation is not None:
            return self._tilted_scene(xyz, as_rotation(rotation), balls)
        scene = self._ground_texture(xyz)
        zbuf = xyz[2] * self._ray_norm
        for box, b, disc, r, oc in self._ray_boxes(xyz, balls):
            hit, t, dist = self._hit_distance(box, b, disc)
            front = hit & (dist < zbuf[box])
            if not front.any():
                continue
            zbuf[box][front] = dist[front]
            rows, cols = box
            # Unit normal at the hit point: (C + t d − S) / r = (oc + t d) / r.
            nx = (oc[0] + t * self._dx[None, cols]) / r
            ny = (oc[1] + t * self._dy[rows, None]) / r
            nz = (oc[2] - t) / r
            colour = self._shade(nx, ny, nz)
            scene[box][front] = colour[front]
        return scene

    def _shade(self, nx: np.ndarray, ny: np.ndarray, nz: np.ndarray) -> np.ndarray:
        """Lambert-shaded ball colour (..., 3) uint8 for unit normals (nx, ny, nz)."""
        lambert = np.clip(nx * _LIGHT_DIR[0] + ny * _LIGHT_DIR[1] + nz * _LIGHT_DIR[2], 0, 1)
        shade = _AMBIENT + (1.0 - _AMBIENT) * lambert
        return np.clip(shade[..., None] * self._ball_scene, 0, 255).astype(np.uint8)

    def render(self, camera_xyz: ArrayLike, balls: Balls,
               rotation: ArrayLike | None = None) -> Frame:
        """All three streams of one frame."""
        return Frame(
            segmentation=self.segmentation(camera_xyz, balls, rotation),
            depth=self.depth(camera_xyz, balls, rotation),
            scene=self.scene(camera_xyz, balls, rotation),
        )

    # ----- tilted camera (every pixel's ray) ---------------------------------------------------

    def _tilted(self, xyz: tuple[float, float, float], rotation: np.ndarray, balls: Balls
                ) -> tuple[np.ndarray, np.ndarray, list]:
        """World rays (H, W, 3) of a rotated camera, |d|² (H, W), and per ball in view
        (b, discriminant, hit mask, r, oc) over the whole image.

        Same quadratic as `_ray_boxes`, the terms summed in the same order, so the identity
        rotation gives the nadir path's numbers bit for bit. A hit needs b < 0 (in front).
        """
        rays = self.camera.rays() @ rotation.T
        dx, dy, dz = rays[..., 0], rays[..., 1], rays[..., 2]
        a = dx**2 + dy**2 + dz**2
        x, y, z = xyz
        axis = rotation @ np.array([0.0, 0.0, -1.0])
        cam = self.camera
        half_diag = math.atan(math.hypot(cam.width_px / 2, cam.height_px / 2) / cam.fx)
        hits = []
        for (bx, by), r in zip(balls.positions_m.tolist(), balls.radii_m.tolist(), strict=True):
            oc = (x - bx, y - by, z - r)
            dist = math.sqrt(oc[0] ** 2 + oc[1] ** 2 + oc[2] ** 2)
            cos_off = -(axis[0] * oc[0] + axis[1] * oc[1] + axis[2] * oc[2]) / dist
            reach = half_diag + math.asin(min(1.0, r / dist)) + 0.01  # rad off the axis
            if math.acos(max(-1.0, min(1.0, cos_off))) > reach:
                continue
            c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - r * r
            b = (dy * oc[1] + dz * oc[2]) + dx * oc[0]
            disc = np.square(b) - a * c
            hit = (disc >= 0.0) & (b < 0.0)
            if hit.any():
                hits.append((b, disc, hit, r, oc))
        return rays, a, hits

    def _tilted_ground(self, xyz: tuple[float, float, float], rays: np.ndarray, a: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
        """(depth to the ground (H, W) m, inf above the horizon; ray parameter t (H, W))."""
        down = rays[..., 2] < 0.0
        t = np.full(a.shape, np.inf)
        t[down] = xyz[2] / -rays[..., 2][down]
        return t * np.sqrt(a), t

    def _tilted_scene(self, xyz: tuple[float, float, float], rotation: np.ndarray,
                      balls: Balls) -> np.ndarray:
        rays, a, hits = self._tilted(xyz, rotation, balls)
        zbuf, t_ground = self._tilted_ground(xyz, rays, a)
        ground = np.isfinite(t_ground)
        tg = np.where(ground, t_ground, 0.0)
        scene = self._ground_colours(xyz[0] + tg * rays[..., 0], xyz[1] + tg * rays[..., 1])
        scene[~ground] = np.array(self.palette.sky_scene, dtype=np.uint8)
        norm = np.sqrt(a)
        for b, disc, hit, r, oc in hits:
            t = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
            dist = t * norm
            front = hit & (dist < zbuf)
            if not front.any():
                continue
            zbuf[front] = dist[front]
            nx = (oc[0] + t * rays[..., 0]) / r
            ny = (oc[1] + t * rays[..., 1]) / r
            nz = (oc[2] + t * rays[..., 2]) / r
            scene[front] = self._shade(nx, ny, nz)[front]
        return scene

    # ----- ground texture -------------------------------------------------------------------

    def _value_noise(self, gx: np.ndarray, gy: np.ndarray, octave: int, scale_m: float
                     ) -> np.ndarray:
        """Smooth value noise in [0, 1] at ground points gx, gy (broadcastable, e.g. (1, W)
        and (H, 1) for a nadir camera, whose ground coordinates are separable) -> (H, W)."""
        lattice = self._lattices[octave]
        ox, oy = self._noise_offsets_m[octave]
        sx, ix0 = _lattice_coords((gx + ox) / scale_m)
        sy, iy0 = _lattice_coords((gy + oy) / scale_m)
        ix1 = (ix0 + 1) & (_LATTICE - 1)
        iy1 = (iy0 + 1) & (_LATTICE - 1)
        top = lattice[iy0, ix0] * (1 - sx) + lattice[iy0, ix1] * sx
        bottom = lattice[iy1, ix0] * (1 - sx) + lattice[iy1, ix1] * sx
        return top * (1 - sy) + bottom * sy

    def _ground_texture(self, xyz: tuple[float, float, float]) -> np.ndarray:
        """Field-like RGB texture of the ground points a nadir camera's rays hit, (H, W, 3)."""
        x, y, z = xyz
        return self._ground_colours((x + z * self._dx)[None, :], (y + z * self._dy)[:, None])

    def _ground_colours(self, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
        """Field-like RGB texture at ground points gx, gy (broadcastable to (H, W)), uint8."""
        patches = 0.65 * self._value_noise(gx, gy, 0, 30.0) + 0.35 * self._value_noise(
            gx, gy, 1, 9.0
        )
        soil = _smoothstep(0.58, 0.78, patches)
        tone = self._value_noise(gx, gy, 2, 4.0)
        detail = self._value_noise(gx, gy, 3, 0.8)
        # Crop rows 2.5 m apart, stronger on grass than on soil.
        ca, sa = math.cos(self._row_angle), math.sin(self._row_angle)
        rows = 0.5 + 0.5 * np.sin(2 * math.pi / 2.5 * (gx * ca + gy * sa))
        brightness = 0.8 + 0.2 * detail + (0.1 * (1.0 - soil)) * rows
        grass = _GRASS_DARK + (_GRASS_LIGHT - _GRASS_DARK) * tone[..., None]
        rgb = grass + (_SOIL - grass) * soil[..., None]
        rgb *= np.minimum(brightness, _MAX_BRIGHTNESS)[..., None]
        return np.clip(rgb, 0, 255).astype(np.uint8)


def _lattice_coords(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smoothstep weight within the cell and the wrapped lattice index of the cell's corner."""
    cell = np.floor(t)
    frac = t - cell
    return frac * frac * (3.0 - 2.0 * frac), cell.astype(np.int64) & (_LATTICE - 1)


def _smoothstep(edge0: float, edge1: float, x: np.ndarray) -> np.ndarray:
    s = np.clip((x - edge0) / (edge1 - edge0), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)
