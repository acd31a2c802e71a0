"""The grid backend's segmentation frames, drawn in numba: the whole (H, W, 3) frame that
`vision.render.NumpyRenderer.segmentation` draws for a nadir camera, bit for bit, at a
fraction of its Python cost (the numpy renderer spends most of a frame's time in small array
operations on the balls' pixel boxes).

The arithmetic is the renderer's, operation for operation, as `vision.batch` repeats it for
the detector's twin: the pixel box of each ball from its bounding cube (`_pixel_boxes`), and
inside it the discriminant test of every pixel-centre ray (`_ray_boxes`). A pixel is
`ball_seg` exactly where the renderer paints it, every other pixel `ground_seg`.
tests/test_flight_pipeline.py checks the frames against the renderer's on random poses and
layouts, edges and corners of the image included. The frame still goes whole through shared
memory to the vision process, which reads it with the real detector.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from windscout.vision import render as _render
from windscout.vision.render import Balls, NumpyRenderer


def draws_like_renderer(renderer: object) -> bool:
    """True when `segmentation` draws this renderer's frames: the plain `NumpyRenderer`
    (a subclass may draw differently)."""
    return type(renderer) is NumpyRenderer


def segmentation(renderer: NumpyRenderer, pose_m: np.ndarray, balls: Balls,
                 out: np.ndarray | None = None) -> np.ndarray:
    """The segmentation frame (H, W, 3) uint8 of `renderer.segmentation(pose_m, balls)` for a
    nadir camera at `pose_m` (X, Y, Z) metres, drawn into `out` when given (an (H, W, 3)
    uint8 array, e.g. a shared-memory slot) or a new array. ValueError, as the renderer's,
    when the camera is not above every ball."""
    x, y, z = renderer._camera(pose_m, balls)
    if out is None:
        out = renderer._background_seg.copy()
    else:
        np.copyto(out, renderer._background_seg)
    _draw(out, x, y, z, balls.box_extents_m, balls.positions_m, balls.radii_m,
          _render._BOX_WANTS_MAX, _render._BOX_SIGN, renderer._box_centre, renderer._box_scale,
          renderer._box_min, renderer._box_max, renderer._dx, renderer._dy, renderer._ray_sq,
          renderer._ball_seg)
    return out


@njit(cache=True)
def _draw(out, x, y, z, extents, ball_xy, radii, wants_max, box_sign, box_centre, box_scale,
          box_min, box_max, dx, dy, ray_sq, ball):
    """Paint `ball` over the background frame `out` where a pixel-centre ray hits a ball."""
    box = np.empty(4, np.int64)
    for j in range(radii.shape[0]):
        # NumpyRenderer._pixel_boxes, bound by bound.
        for i in range(4):
            e = extents[j, i] - (x if i < 2 else y)
            depth = z - 2.0 * radii[j] if (e > 0.0) == wants_max[i] else z
            pix = box_centre[i] + box_scale[i] * (e / depth)
            bound = box_sign[i] * np.floor(box_sign[i] * pix + 1e-6)
            bound = min(max(bound, box_min[i]), box_max[i])
            box[i] = int(bound)
        if box[0] > box[1] or box[2] > box[3]:
            continue  # not in view
        # NumpyRenderer._ray_boxes: b = d·(C − S), hit iff b² − |d|² c >= 0.
        r = radii[j]
        oc0 = x - ball_xy[j, 0]
        oc1 = y - ball_xy[j, 1]
        oc2 = z - r
        c = oc0 * oc0 + oc1 * oc1 + oc2 * oc2 - r * r
        for v in range(box[2], box[3] + 1):
            bv = dy[v] * oc1 - oc2
            for u in range(box[0], box[1] + 1):
                b = bv + dx[u] * oc0
                if b * b - ray_sq[v, u] * c >= 0.0:
                    out[v, u, 0] = ball[0]
                    out[v, u, 1] = ball[1]
                    out[v, u, 2] = ball[2]
