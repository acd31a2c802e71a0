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
        self._table: tuple[np.ndarray, np.ndarray] | None = None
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
        """Every move's detections, built once per layout (see `_build_table`)."""
        if self._table is None:
            self._table = self._build_table()
        return self._table

    def _build_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Every move's detections: `offsets` (n_cells·n_actions + 1,) into `positions` (m, 2),
        move (cell, action) owning positions[offsets[c·A + a] : offsets[c·A + a + 1]].

        Built for the compiled trainer, once per layout: all camera poses at once, each
        distinct pose rendered and detected once. A pose no ball can reach (outside the
        ground footprint widened by the largest radius) sees the plain background, detected
        once for real; every other pose goes through the renderer and the detector."""
        g = self.grid
        n_moves = g.n_cells * g.n_actions
        poses = self._all_poses()  # (n_moves, frames, 3), NaN where the move leaves
        flat = poses.reshape(-1, 3)
        inside = ~np.isnan(flat[:, 0])
        unique, inverse = np.unique(flat[inside], axis=0, return_inverse=True)
        per_pose = [self._cached_frame(p) if near else self._empty(p)
                    for p, near in zip(unique, self._may_see_a_ball(unique))]
        frame_of = np.full(len(flat), -1, np.int64)
        frame_of[inside] = inverse.ravel()
        frame_of = frame_of.reshape(n_moves, -1)
        chunks = []
        for move in range(n_moves):
            found = [per_pose[f] for f in frame_of[move] if f >= 0 and len(per_pose[f])]
            chunk = np.concatenate(found) if found else _EMPTY
            self._moves.setdefault(move, chunk)
            chunks.append(chunk)
        counts = np.array([len(ch) for ch in chunks], np.int64)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        positions = np.ascontiguousarray(np.concatenate(chunks + [_EMPTY]).reshape(-1, 2),
                                         dtype=np.float64)
        return offsets, positions

    def _all_poses(self) -> np.ndarray:
        g = self.grid
        dst = g.next_cell.reshape(-1)
        src = np.repeat(np.arange(g.n_cells), g.n_actions)
        a = g.centres_m[src][:, None, :]
        b = g.centres_m[np.maximum(dst, 0)][:, None, :]
        t = self._fractions[None, :, None]
        poses = a * (1.0 - t) + b * t  # the same arithmetic as `poses`
        poses[dst < 0] = np.nan
        return poses

    def _may_see_a_ball(self, poses: np.ndarray) -> np.ndarray:
        """bool (n,): conservative. A sphere of radius r resting on the ground can only be in
        view if its centre is within the ground footprint widened by r (the view narrows
        with height)."""
        if not len(self.balls):
            return np.zeros(len(poses), bool)
        cam = self.renderer.camera
        half_x = poses[:, 2] * (cam.cx + 0.5) / cam.fx
        half_y = poses[:, 2] * (cam.cy + 0.5) / cam.fy
        margin = float(self.balls.radii_m.max()) + 1e-6
        dx = np.abs(poses[:, None, 0] - self.balls.positions_m[None, :, 0])
        dy = np.abs(poses[:, None, 1] - self.balls.positions_m[None, :, 1])
        near = (dx <= half_x[:, None] + margin) & (dy <= half_y[:, None] + margin)
        return near.any(axis=1)

    def _empty(self, pose_m: np.ndarray) -> np.ndarray:
        if self._empty_view is None:
            self._empty_view = self.detector.detect(
                self.renderer.segmentation(pose_m, Balls.empty()), pose_m).positions_m
        return self._empty_view if not len(self._empty_view) else self.frame_detections(pose_m)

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
                found = self._empty(pose_m)
            self._poses[key] = found
        return found
