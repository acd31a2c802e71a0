"""Label matching (docs/model.md §3): the paper's segmentation process labels each detection
with its ground position; a detection within `radius_m` of an existing label is the same object,
otherwise it is a new label and earns the detection reward."""

from __future__ import annotations

import numpy as np


class LabelSet:
    """The labels found so far in an episode, in the order they were found."""

    def __init__(self, radius_m: float) -> None:
        self.radius_m = radius_m
        self._r2 = radius_m * radius_m
        self.positions: list[tuple[float, float]] = []

    def __len__(self) -> int:
        return len(self.positions)

    def clear(self) -> None:
        self.positions.clear()

    def add(self, detections_m: np.ndarray) -> int:
        """Match (m, 2) detected ground positions in order; return how many are new labels."""
        new = 0
        r2, positions = self._r2, self.positions
        for x, y in detections_m.tolist():
            for lx, ly in positions:
                # dx·dx, not dx ** 2: libm's pow is not always correctly rounded, and the
                # compiled trainer (agents/compiled.py) must make the same decision bit for bit.
                dx, dy = x - lx, y - ly
                if not dx * dx + dy * dy > r2:
                    break  # within radius_m of a label: the same object
            else:
                positions.append((x, y))
                new += 1
        return new

    def as_array(self) -> np.ndarray:
        return np.array(self.positions, float).reshape(-1, 2)
