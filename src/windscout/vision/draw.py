"""Detections drawn on the scene stream, as in the paper's simulation figure (docs/model.md §3)."""

from __future__ import annotations

import numpy as np

from windscout.vision.detect import Detections

_FONT_SCALE = 0.6


def draw_detections(
    scene: np.ndarray,
    detections: Detections,
    colour: tuple[int, int, int] = (255, 0, 0),
    thickness: int = 1,
    label: bool = True,
) -> np.ndarray:
    """A copy of `scene` ((H, W, 3) uint8 RGB) with each detection's box drawn around it.

    The rectangle is drawn just outside the component's pixels (so the ball stays visible),
    `thickness` px wide, in `colour` (RGB). With `label`, the detection's ground position
    (O_x, O_y), rounded to metres, is written above the box (below it at the top edge).
    The input is left untouched.
    """
    if not isinstance(scene, np.ndarray) or scene.ndim != 3 or scene.shape[2] != 3 \
            or scene.dtype != np.uint8:
        shape = getattr(scene, "shape", None)
        raise ValueError(f"scene must be an (H, W, 3) uint8 RGB image, got {shape}")
    if len(colour) != 3 or any(not 0 <= int(c) <= 255 for c in colour):
        raise ValueError(f"colour must be three integers in 0..255 (R, G, B), got {colour!r}")
    if isinstance(thickness, bool) or int(thickness) != thickness or thickness < 1:
        raise ValueError(f"thickness must be an integer >= 1 px, got {thickness!r}")
    import cv2  # here, not at the top: importing windscout should not load cv2 (0.5 s)

    out = np.ascontiguousarray(scene).copy()
    rgb = tuple(int(c) for c in colour)  # cv2 writes the values as given: RGB stays RGB
    for i in range(len(detections)):
        x, y, w, h = (int(k) for k in detections.boxes_px[i])
        cv2.rectangle(out, (x - 1, y - 1), (x + w, y + h), rgb, int(thickness))
        if label:
            ox, oy = detections.positions_m[i]
            _put_label(out, f"{ox:.0f},{oy:.0f}", x - 1, y - 1, y + h, rgb)
    return out


def _put_label(image: np.ndarray, text: str, left: int, top: int, bottom: int,
               colour: tuple[int, ...]) -> None:
    import cv2

    font = cv2.FONT_HERSHEY_PLAIN
    (_tw, th), _baseline = cv2.getTextSize(text, font, _FONT_SCALE, 1)
    y = top - 2 if top - 2 - th >= 0 else bottom + 2 + th
    cv2.putText(image, text, (max(left, 0), y), font, _FONT_SCALE, colour, 1, cv2.LINE_8)
