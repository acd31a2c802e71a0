"""Camera, renderer, detector and drawing: the paper's computer vision module (docs/model.md §3)."""

from windscout.vision.camera import PinholeCamera
from windscout.vision.detect import ColourDetector, Detections, Detector
from windscout.vision.draw import draw_detections
from windscout.vision.render import Balls, Frame, NumpyRenderer, Palette, Renderer

__all__ = [
    "Balls", "ColourDetector", "Detections", "Detector", "Frame", "NumpyRenderer", "Palette",
    "PinholeCamera", "Renderer", "draw_detections",
]
