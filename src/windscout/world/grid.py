"""The grid world of docs/model.md §1: cells, their centres, and the ten actions.

Actions run counter-clockwise from east, so lateral action a flies heading a·45°:
0 E, 1 NE, 2 N, 3 NW, 4 W, 5 SW, 6 S, 7 SE, 8 up (k+1), 9 down (k−1). Planar grids (one
altitude layer) have the 8 lateral actions, 3-D grids all 10.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from windscout.config import WorldConfig

ACTION_NAMES = ("E", "NE", "N", "NW", "W", "SW", "S", "SE", "up", "down")
ACTION_DELTAS = (
    (1, 0, 0), (1, 1, 0), (0, 1, 0), (-1, 1, 0), (-1, 0, 0), (-1, -1, 0), (0, -1, 0), (1, -1, 0),
    (0, 0, 1), (0, 0, -1),
)
UP, DOWN = 8, 9


@dataclass(frozen=True)
class Grid:
    """Cells (i, j, k) flattened as index = (k·ny + j)·nx + i."""

    shape: tuple[int, int, int]
    cell_m: tuple[float, float]
    altitudes_m: tuple[float, ...]

    @classmethod
    def from_config(cls, world: WorldConfig) -> Grid:
        return cls(world.shape, tuple(world.cell_m), tuple(world.altitudes_m))

    @property
    def n_cells(self) -> int:
        nx, ny, nz = self.shape
        return nx * ny * nz

    @property
    def n_actions(self) -> int:
        return 8 if self.shape[2] == 1 else 10

    @property
    def size_m(self) -> tuple[float, float]:
        return (self.shape[0] * self.cell_m[0], self.shape[1] * self.cell_m[1])

    def index(self, cell: tuple[int, int, int]) -> int:
        nx, ny, _ = self.shape
        i, j, k = cell
        return (k * ny + j) * nx + i

    def cell(self, index: int) -> tuple[int, int, int]:
        nx, ny, _ = self.shape
        k, rest = divmod(int(index), nx * ny)
        j, i = divmod(rest, nx)
        return (i, j, k)

    def centre_m(self, cell: tuple[int, int, int]) -> np.ndarray:
        i, j, k = cell
        return np.array([(i + 0.5) * self.cell_m[0], (j + 0.5) * self.cell_m[1],
                         self.altitudes_m[k]])

    @cached_property
    def cells(self) -> np.ndarray:
        """(n_cells, 3) int cell coordinates in index order."""
        nx, ny, nz = self.shape
        k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
        return np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)

    @cached_property
    def centres_m(self) -> np.ndarray:
        """(n_cells, 3) cell centres in metres."""
        c = self.cells
        return np.stack([(c[:, 0] + 0.5) * self.cell_m[0], (c[:, 1] + 0.5) * self.cell_m[1],
                         np.asarray(self.altitudes_m)[c[:, 2]]], axis=1)

    @cached_property
    def next_cell(self) -> np.ndarray:
        """(n_cells, n_actions) index of the cell each action reaches, −1 where it leaves."""
        c = self.cells
        deltas = np.asarray(ACTION_DELTAS[: self.n_actions])
        target = c[:, None, :] + deltas[None, :, :]
        inside = np.all((target >= 0) & (target < np.asarray(self.shape)), axis=2)
        nx, ny, _ = self.shape
        flat = (target[..., 2] * ny + target[..., 1]) * nx + target[..., 0]
        return np.where(inside, flat, -1)

    @cached_property
    def move_vectors_m(self) -> np.ndarray:
        """(n_cells, n_actions, 3) displacement of each move (zero where it leaves)."""
        dst = np.where(self.next_cell[..., None] >= 0, self.centres_m[self.next_cell], np.nan)
        vec = dst - self.centres_m[:, None, :]
        return np.nan_to_num(vec, nan=0.0)
