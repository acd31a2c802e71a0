"""Segment and detect many camera poses at once (docs/model.md §3): the fast twin of
`NumpyRenderer.segmentation` followed by `ColourDetector.detect`, in numba.

Per pose, only the pixels a ball can cover are cast: the renderer's pixel boxes, from its
arrays (`NumpyRenderer.pixel_cast`) with the same float operations, and inside them the same
discriminant test, so a pixel is set here exactly when the renderer paints it `ball_seg`.
Every other pixel is the plain background, which `batch_applies` has checked, for real, the
detector reads as nothing. The mask is then read as `ColourDetector.detect` reads it: row bands
(a band ends at an empty row), each band's bounding box, connected components inside it, the
centroid as cv2 computes it (sum of band-local coordinates over the area, then the band's
origin added), components under `min_area_px` dropped, the paper's pixel-to-ground formula.

A pose is left *undecided* (the caller renders and detects it live) where the order of the
detections would be cv2's labelling order rather than the bands' top-to-bottom order: a band
holding more than one component, or so many bands that the detector labels the whole image at
once. tests/test_env.py checks that the two give the same detections, bit for bit, on every
pose of random layouts.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from windscout.vision.detect import MAX_BANDS, ColourDetector
from windscout.vision.render import Balls, NumpyRenderer


def batch_applies(renderer: NumpyRenderer, detector: ColourDetector) -> bool:
    """True when `detect_poses` gives what `detector.detect(renderer.segmentation(...))` gives:
    the plain numpy renderer and colour detector on the same camera, no pixel of the
    background inside the detector's colour range (rendered once, for real) and the ball
    colour inside it."""
    if type(renderer) is not NumpyRenderer or type(detector) is not ColourDetector:
        return False
    if detector.camera != renderer.camera:
        return False
    background = renderer.segmentation(np.array([0.0, 0.0, 1.0]), Balls.empty())
    if detector.colours_inside(background).any():
        return False
    return bool(detector.colours_inside(renderer.palette.ball_seg))


def detect_poses(renderer: NumpyRenderer, detector: ColourDetector, poses_m: np.ndarray,
                 balls: Balls) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Detections of every pose in `poses_m` (n, 3) metres: `counts` (n,) int64, `positions`
    (n, cap, 2) float64 ground positions (the first counts[i] rows of pose i), `undecided`
    (n,) bool (poses to render and detect live; their counts are 0 here).

    Call only where `batch_applies(renderer, detector)` and every pose is above every ball
    (Z > 2 r_max, as the renderer demands)."""
    return PoseReader(renderer, detector, balls).detect(poses_m)


class PoseReader:
    """`detect_poses` for one renderer, detector and ball set, its arguments gathered once
    and its scratch buffers kept, so that many small calls (live vision: the frames of one
    move per step) pay neither the lookups nor the allocations. Not for concurrent use."""

    def __init__(self, renderer: NumpyRenderer, detector: ColourDetector, balls: Balls) -> None:
        cam = renderer.camera
        cast = renderer.pixel_cast
        h, w = cast.ray_sq.shape
        k = len(balls)
        self.cap = k + 4
        self.floor_m = 2.0 * balls.max_radius_m  # poses must be above (the renderer's rule)
        self.args = (
            balls.box_extents_m, balls.positions_m, balls.radii_m, *cast, float(cam.cx),
            float(cam.cy), float(cam.fx), float(cam.fy), int(detector.min_area_px),
            detector.connectivity == 8, int(MAX_BANDS))
        # mask (H, W) all zero between calls (each pose clears what it set); boxes (k, 4)
        # and which (k,) the balls in view; rows (3, H) per row count, first column, sum of
        # columns; stack (H·W,) the flood fill's.
        self.scratch = (np.zeros((h, w), np.uint8), np.empty((max(k, 1), 4), np.int64),
                        np.empty(max(k, 1), np.int64), np.zeros((3, h), np.int64),
                        np.empty(h * w, np.int64))

    def detect(self, poses_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`detect_poses(renderer, detector, poses_m, balls)`."""
        poses = np.ascontiguousarray(poses_m, dtype=np.float64).reshape(-1, 3)
        n = len(poses)
        counts = np.zeros(n, np.int64)
        found = np.empty((n, self.cap, 2))
        undecided = np.zeros(n, np.bool_)
        _detect_into(poses, *self.args, counts, found, undecided, *self.scratch)
        return counts, found, undecided

    def move(self, cell: int, action: int, next_cell: np.ndarray, centres_m: np.ndarray,
             fractions: np.ndarray) -> np.ndarray | None:
        """(m, 2) ground positions detected in the frames of move (cell, action) of a grid
        (`next_cell` (n, A), −1 where the move leaves; `centres_m` (n, 3) metres), taken at
        `fractions` (frames,) of the way, frame after frame, as `MovePerception.poses` places
        them; empty for a move that leaves the grid; None if a frame is undecided or not above
        every ball (Z <= 2 r_max: the renderer's error, which the caller's reference raises)."""
        return _read_move(cell, action, next_cell, centres_m, fractions, self.floor_m,
                          *self.args, self.cap, *self.scratch)


@njit(cache=True)
def _read_move(cell, action, next_cell, centres, fractions, floor, extents, ball_xy, radii,
               wants_max, box_sign, box_centre, box_scale, box_min, box_max, dx, dy, ray_sq, cx,
               cy, fx, fy, min_area, eight, max_cuts, cap, mask, boxes, which, rows, stack):
    dst = next_cell[cell, action]
    if dst < 0:
        return np.empty((0, 2))
    n = fractions.shape[0]
    poses = np.empty((n, 3))
    for i in range(n):  # a·(1 − t) + b·t, as MovePerception.poses (numpy) computes it
        t = fractions[i]
        for d in range(3):
            poses[i, d] = centres[cell, d] * (1.0 - t) + centres[dst, d] * t
        if not poses[i, 2] > floor:
            return None
    counts = np.zeros(n, np.int64)
    found = np.empty((n, cap, 2))
    undecided = np.zeros(n, np.bool_)
    _detect_into(poses, extents, ball_xy, radii, wants_max, box_sign, box_centre, box_scale,
                 box_min, box_max, dx, dy, ray_sq, cx, cy, fx, fy, min_area, eight, max_cuts,
                 counts, found, undecided, mask, boxes, which, rows, stack)
    total = 0
    for i in range(n):
        if undecided[i]:
            return None
        total += counts[i]
    out = np.empty((total, 2))
    row = 0
    for i in range(n):
        for d in range(counts[i]):
            out[row, 0] = found[i, d, 0]
            out[row, 1] = found[i, d, 1]
            row += 1
    return out


@njit(cache=True)
def _detect_into(poses, extents, ball_xy, radii, wants_max, box_sign, box_centre, box_scale,
                 box_min, box_max, dx, dy, ray_sq, cx, cy, fx, fy, min_area, eight, max_cuts,
                 counts, found, undecided, mask, boxes, which, rows, stack):
    """`detect_poses` into `counts`, `found`, `undecided` (zeroed, of n = len(poses) rows),
    with the scratch buffers of `PoseReader` (mask all zero, and left so)."""
    n = poses.shape[0]
    k = radii.shape[0]
    cap = found.shape[1]
    h, w = ray_sq.shape
    row_n = rows[0]
    row_lo = rows[1]
    row_su = rows[2]
    for p in range(n):
        x = poses[p, 0]
        y = poses[p, 1]
        z = poses[p, 2]
        # Pixel boxes as NumpyRenderer._pixel_boxes computes them, ball by ball. A ball more
        # than `reach` beyond the camera in x or y projects (at depth Z, the depth of its
        # near side) over 2 px outside the image: its clipped box is empty, skip it early.
        reach_x = z * (cx + 2.0) / fx
        reach_y = z * (cy + 2.0) / fy
        m = 0
        wu0, wu1, wv0, wv1 = w, -1, h, -1
        for j in range(k):
            if (extents[j, 0] - x > reach_x or x - extents[j, 1] > reach_x
                    or y - extents[j, 2] > reach_y or extents[j, 3] - y > reach_y):
                continue
            if _pixel_box(boxes[m], j, x, y, z, extents, radii, wants_max, box_sign,
                          box_centre, box_scale, box_min, box_max):
                which[m] = j
                wu0 = min(wu0, boxes[m, 0])
                wu1 = max(wu1, boxes[m, 1])
                wv0 = min(wv0, boxes[m, 2])
                wv1 = max(wv1, boxes[m, 3])
                m += 1
        if m == 0:
            continue  # the plain background: nothing detected
        # Ray casting inside each box, as NumpyRenderer._ray_boxes does.
        for q in range(m):
            j = which[q]
            _cast_rays(mask, boxes[q], x, y, z, ball_xy[j, 0], ball_xy[j, 1], radii[j], dx, dy,
                       ray_sq)
        # Rows of the window: pixel count, first column, sum of columns; each set pixel
        # counted once (marked 3) though boxes may overlap.
        for v in range(wv0, wv1 + 1):
            row_n[v] = 0
            row_lo[v] = w
            row_su[v] = 0
        for q in range(m):
            for v in range(boxes[q, 2], boxes[q, 3] + 1):
                for u in range(boxes[q, 0], boxes[q, 1] + 1):
                    if mask[v, u] == 1:
                        mask[v, u] = 3
                        row_n[v] += 1
                        row_su[v] += u
                        row_lo[v] = min(row_lo[v], u)
        # Bands of consecutive non-empty rows, top to bottom, as ColourDetector.detect reads.
        n_found = 0
        bands = 0
        ok = True
        v = wv0
        while v <= wv1 and ok:
            if row_n[v] == 0:
                v += 1
                continue
            top = v
            x0 = w
            area = 0
            sum_u = 0
            sum_v = 0
            while v <= wv1 and row_n[v] > 0:
                x0 = min(x0, row_lo[v])
                area += row_n[v]
                sum_u += row_su[v]
                sum_v += (v - top) * row_n[v]
                v += 1
            bands += 1
            # One component in the band, or the order would be cv2's labelling order.
            reached = 1
            mask[top, row_lo[top]] = 2
            stack[0] = top * w + row_lo[top]
            size = 1
            while size > 0:
                size -= 1
                sv = stack[size] // w
                su_ = stack[size] - sv * w
                for dv in range(-1, 2):
                    nv = sv + dv
                    if nv < wv0 or nv > wv1:
                        continue
                    for du in range(-1, 2):
                        nu = su_ + du
                        if nu < wu0 or nu > wu1 or (not eight and dv != 0 and du != 0):
                            continue
                        if mask[nv, nu] == 3:
                            mask[nv, nu] = 2
                            stack[size] = nv * w + nu
                            size += 1
                            reached += 1
            if reached != area or n_found >= cap:
                ok = False
                break
            if area >= min_area:
                # cv2's centroid in the band's box, then the box origin (ColourDetector.detect),
                # then the paper's formula as PinholeCamera.pixel_to_ground computes it.
                cu = sum_u - x0 * area
                cen_u = cu / area + x0
                cen_v = sum_v / area + top
                found[p, n_found, 0] = x + (cen_u - cx) * (z / fx)
                found[p, n_found, 1] = y - (cen_v - cy) * (z / fy)
                n_found += 1
        if bands - 1 >= max_cuts:
            ok = False  # the detector labels the whole image at once here
        if ok:
            counts[p] = n_found
        else:
            undecided[p] = True
        for q in range(m):
            for vv in range(boxes[q, 2], boxes[q, 3] + 1):
                for uu in range(boxes[q, 0], boxes[q, 1] + 1):
                    mask[vv, uu] = 0


@njit(cache=True, inline="always")
def _pixel_box(box, j, x, y, z, extents, radii, wants_max, box_sign, box_centre, box_scale,
               box_min, box_max):
    """`NumpyRenderer._pixel_boxes` for ball j seen from (x, y, z), bound by bound, into
    `box` (4,) int64 [u0, u1, v0, v1]; True when the box is not empty (the ball in view)."""
    for i in range(4):
        e = extents[j, i] - (x if i < 2 else y)
        depth = z - 2.0 * radii[j] if (e > 0.0) == wants_max[i] else z
        pix = box_centre[i] + box_scale[i] * (e / depth)
        bound = box_sign[i] * np.floor(box_sign[i] * pix + 1e-6)
        bound = min(max(bound, box_min[i]), box_max[i])
        box[i] = int(bound)
    return box[0] <= box[1] and box[2] <= box[3]


@njit(cache=True, inline="always")
def _cast_rays(mask, box, x, y, z, bx, by, r, dx, dy, ray_sq):
    """`NumpyRenderer._ray_boxes` inside `box`: where the pixel-centre ray from (x, y, z)
    hits the ball at (bx, by, r) of radius r (b = d·(C − S), hit iff b² − |d|² c >= 0),
    `mask[v, u]` (H, W) uint8 becomes 1."""
    oc0 = x - bx
    oc1 = y - by
    oc2 = z - r
    c = oc0 * oc0 + oc1 * oc1 + oc2 * oc2 - r * r
    for v in range(box[2], box[3] + 1):
        bv = dy[v] * oc1 - oc2
        for u in range(box[0], box[1] + 1):
            b = bv + dx[u] * oc0
            if b * b - ray_sq[v, u] * c >= 0.0:
                mask[v, u] = 1


def draws_like_renderer(renderer: object) -> bool:
    """True when `segmentation_frame` draws this renderer's frames: the plain
    `NumpyRenderer` (a subclass may draw differently)."""
    return type(renderer) is NumpyRenderer


def segmentation_frame(renderer: NumpyRenderer, pose_m: np.ndarray, balls: Balls,
                       out: np.ndarray | None = None) -> np.ndarray:
    """The segmentation frame (H, W, 3) uint8 of `renderer.segmentation(pose_m, balls)` for
    a nadir camera at `pose_m` (X, Y, Z) metres, bit for bit, drawn in numba into `out` when
    given (an (H, W, 3) uint8 array, e.g. a shared-memory slot) or a new array: the
    background, then each ball's pixel box cast as `detect_poses` casts it. ValueError, as
    the renderer's, when the camera is not above every ball."""
    x, y, z = renderer.camera_position(pose_m, balls)
    if out is None:
        out = renderer.background_seg.copy()
    else:
        np.copyto(out, renderer.background_seg)
    _paint_frame(out, x, y, z, balls.box_extents_m, balls.positions_m, balls.radii_m,
                 *renderer.pixel_cast, renderer.ball_seg)
    return out


@njit(cache=True)
def _paint_frame(out, x, y, z, extents, ball_xy, radii, wants_max, box_sign, box_centre,
                 box_scale, box_min, box_max, dx, dy, ray_sq, ball):
    box = np.empty(4, np.int64)
    mask = np.zeros(ray_sq.shape, np.uint8)
    for j in range(radii.shape[0]):
        if _pixel_box(box, j, x, y, z, extents, radii, wants_max, box_sign, box_centre,
                      box_scale, box_min, box_max):
            _cast_rays(mask, box, x, y, z, ball_xy[j, 0], ball_xy[j, 1], radii[j], dx, dy,
                       ray_sq)
            for v in range(box[2], box[3] + 1):  # the hits painted, the mask cleared
                for u in range(box[0], box[1] + 1):
                    if mask[v, u]:
                        out[v, u, 0] = ball[0]
                        out[v, u, 1] = ball[1]
                        out[v, u, 2] = ball[2]
                        mask[v, u] = 0
