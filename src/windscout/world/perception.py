"""What the camera detects along each move (SPEC §3): frames along the move, each rendered
by the renderer and read by the detector; detections are credited to the move.

The world is static within a goal layout, so `MovePerception(cache=True)` runs the real
renderer and detector once per camera pose and layout and reuses the result; `cache=False`
renders and detects on every call. Both give the same detections: the renderer is a pure
function of the pose and the layout.
"""

from __future__ import annotations

import numpy as np

from windscout.vision import Balls, ColourDetector, NumpyRenderer
from windscout.world.grid import Grid

_EMPTY = np.zeros((0, 2))


class MovePerception:
    """Detections along the moves of one goal layout."""

    def __init__(
        self,
        grid: Grid,
        renderer: NumpyRenderer,
        detector: ColourDetector,
        balls: Balls,
        frames_per_move: int = 3,
        cache: bool = True,
    ) -> None:
        self.grid = grid
        self.renderer = renderer
        self.detector = detector
        self.balls = balls
        self.frames_per_move = frames_per_move
        self.cache = cache
        self._moves: dict[int, np.ndarray] = {}
        self._poses: dict[tuple[float, float, float], np.ndarray] = {}
        self._empty_view: np.ndarray | None = None
        n = frames_per_move
        self._fractions = np.array([1.0]) if n == 1 else np.linspace(0.0, 1.0, n)

    def poses(self, cell: int, action: int) -> np.ndarray:
        """(frames, 3) camera positions along the move; empty if the move leaves the grid."""
        dst = self.grid.next_cell[cell, action]
        if dst < 0:
            return np.zeros((0, 3))
        a, b = self.grid.centres_m[cell], self.grid.centres_m[dst]
        t = self._fractions[:, None]
        return a * (1.0 - t) + b * t

    def frame_detections(self, pose_m: np.ndarray) -> np.ndarray:
        """(m, 2) ground positions detected in the frame taken at `pose_m` (rendered now)."""
        seg = self.renderer.segmentation(pose_m, self.balls)
        return self.detector.detect(seg, pose_m).positions_m

    def move(self, cell: int, action: int) -> np.ndarray:
        """(m, 2) ground positions of everything detected along the move, frame by frame."""
        if not self.cache:
            return self._detect_move(cell, action, self.frame_detections)
        key = cell * self.grid.n_actions + action
        found = self._moves.get(key)
        if found is None:
            found = self._detect_move(cell, action, self._cached_frame)
            self._moves[key] = found
        return found

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """Every move's detections: `offsets` (n_cells·n_actions + 1,) into `positions` (m, 2),
        move (cell, action) owning positions[offsets[c·A + a] : offsets[c·A + a + 1]]."""
        n_actions = self.grid.n_actions
        chunks = [self.move(c, a) for c in range(self.grid.n_cells) for a in range(n_actions)]
        counts = np.array([len(ch) for ch in chunks], np.int64)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        positions = np.concatenate(chunks + [_EMPTY]).reshape(-1, 2)
        return offsets, positions

    def _detect_move(self, cell: int, action: int, per_frame) -> np.ndarray:
        found = [per_frame(pose) for pose in self.poses(cell, action)]
        found = [f for f in found if len(f)]
        return np.concatenate(found) if found else _EMPTY

    def _cached_frame(self, pose_m: np.ndarray) -> np.ndarray:
        key = (float(pose_m[0]), float(pose_m[1]), float(pose_m[2]))
        found = self._poses.get(key)
        if found is None:
            if len(self.balls) and self.renderer.balls_in_view(pose_m, self.balls).any():
                found = self.frame_detections(pose_m)
            else:
                # Nothing can cover a pixel: the frame is the plain background, the same image
                # for every such pose; detect it once for real and reuse the answer.
                if self._empty_view is None:
                    self._empty_view = self.detector.detect(
                        self.renderer.segmentation(pose_m, Balls.empty()), pose_m).positions_m
                found = self._empty_view if not len(self._empty_view) else (
                    self.frame_detections(pose_m))
            self._poses[key] = found
        return found
