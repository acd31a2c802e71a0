"""The greedy baseline: from the current cell, fly to the cheapest cell not yet seen.

"Cheapest" is the energy model's: the shortest path over the grid (Dijkstra), each move
weighted by its battery percent (`tables.move_cost`, i.e. `tables.costs` for a steady wind),
through the moves still valid (`state.mask`: a move already flown is pruned for the
episode, docs/model.md §4) and never off the grid.

"Seen" is defined from the camera, not from what the detector found: a ground cell (i, j) is
seen once its centre has lain inside the ground footprint of a frame taken along a flown
move — the frames at `MovePerception.poses(cell, action)`, each covering
`camera.footprint_m(z)` (2h × 1.125h for the paper's camera) around the pose. Only the
centre, not the whole cell: at the paper's 30 m the frame (60 × 33.75 m) is smaller than a
62 m cell, so no cell would ever be seen whole. A higher layer sees more cells per frame,
but small goals fall under the detector's minimum there (the greedy does not know that).

Each choice: Dijkstra from the current cell; the target is the cheapest cell (any layer)
over an unseen ground cell, other than the current one, whose path costs less than the
battery left (any, with `battery.unlimited`); ties go to the lower cell index. The drone
flies that path move by move, and chooses again on arrival or as soon as the target's
ground is seen on the way. It stops (the flight ends `plan_done`) when no unseen cell is
within the battery, and the rules end it when every goal is labelled.
"""

from __future__ import annotations

import heapq

import numpy as np

from windscout.config import ScenarioConfig
from windscout.world import EpisodeState, Rollout, SurveyModel, WorldTables, fly


def shortest_paths(tables: WorldTables, state: EpisodeState) -> tuple[np.ndarray, np.ndarray,
                                                                       np.ndarray]:
    """Dijkstra from `state.cell` over the valid moves: `energy` (n,) battery percent of the
    cheapest path to each cell (inf: unreachable), and for each cell the previous cell and
    the action of that path (−1 at the source and where unreachable)."""
    n = tables.grid.n_cells
    energy = np.full(n, np.inf)
    prev_cell = np.full(n, -1, np.int64)
    prev_action = np.full(n, -1, np.int64)
    energy[state.cell] = 0.0
    queue = [(0.0, state.cell)]
    t_s = state.flight_time_s  # a wind that changes with time: costed as if flown now
    while queue:
        e, cell = heapq.heappop(queue)
        if e > energy[cell]:
            continue
        for a in np.flatnonzero(state.mask[cell]):
            dst = int(tables.next_cell[cell, a])
            if dst < 0:
                continue
            e_dst = e + tables.move_cost(cell, int(a), t_s)
            if e_dst < energy[dst]:
                energy[dst], prev_cell[dst], prev_action[dst] = e_dst, cell, a
                heapq.heappush(queue, (e_dst, dst))
    return energy, prev_cell, prev_action


class GreedyPlanner:
    """`choose(state) -> action | None` for `world.rollout.fly` (see the module docstring).
    `actions` lists the moves chosen so far; `targets` the cells it chose to fly to."""

    def __init__(self, tables: WorldTables) -> None:
        self.tables = tables
        grid = tables.grid
        nx, ny, _ = grid.shape
        self._n_ground = nx * ny
        self._ground_xy = grid.centres_m[:self._n_ground, :2]  # layer 0 lists each (i, j) once
        self._camera = tables.perception.renderer.camera
        self.seen = np.zeros(self._n_ground, bool)
        self.actions: list[int] = []
        self.targets: list[int] = []
        self._route: list[int] = []
        self._last: tuple[int, int] | None = None

    def seen_by_move(self, cell: int, action: int) -> np.ndarray:
        """bool (nx·ny,): the ground cells whose centre a frame along the move covers."""
        out = np.zeros(self._n_ground, bool)
        for pose in self.tables.perception.poses(cell, action):
            width_m, height_m = self._camera.footprint_m(float(pose[2]))
            d = np.abs(self._ground_xy - pose[:2])
            out |= (d[:, 0] <= width_m / 2 + 1e-9) & (d[:, 1] <= height_m / 2 + 1e-9)
        return out

    def __call__(self, state: EpisodeState) -> int | None:
        if self._last is not None:
            self.seen |= self.seen_by_move(*self._last)
            self._last = None
        if not self._route or self.seen[self.targets[-1] % self._n_ground]:
            self._route = self._plan(state)
            if not self._route:
                return None
        action = self._route.pop(0)
        self._last = (state.cell, action)
        self.actions.append(action)
        return action

    def _plan(self, state: EpisodeState) -> list[int]:
        """The actions to the next target, or [] when none is left within the battery."""
        energy, prev_cell, prev_action = shortest_paths(self.tables, state)
        candidates = ~self.seen[np.arange(len(energy)) % self._n_ground]
        candidates[state.cell] = False
        if not self.tables.unlimited:
            candidates &= energy < state.battery
        candidates &= np.isfinite(energy)
        if not candidates.any():
            return []
        target = int(np.flatnonzero(candidates)[np.argmin(energy[candidates])])
        self.targets.append(target)
        route = []
        cell = target
        while cell != state.cell:
            route.append(int(prev_action[cell]))
            cell = int(prev_cell[cell])
        return route[::-1]


def fly_greedy(cfg: ScenarioConfig, wind_level: float, layout: int = 0,
               live: bool = True) -> Rollout:
    """Fly the greedy planner through `world.dynamics.step` (`live`: render and detect every
    frame; the detections are the same either way)."""
    tables = SurveyModel(cfg).tables(wind_level, layout, live=live)
    return fly(tables, GreedyPlanner(tables), "greedy")
