"""Goal layouts: where the orange balls lie (paper §4; docs/model.md §6).

A layout is a pure function of the scenario's goals config and a layout index, so relocation
every N episodes replays exactly: layout n comes from `default_rng([seed, n])`.
"""

from __future__ import annotations

import numpy as np

from windscout.config import ScenarioConfig
from windscout.vision import Balls
from windscout.world.grid import Grid


def goal_layout(cfg: ScenarioConfig, layout_index: int = 0) -> Balls:
    """The balls of layout `layout_index` (fixed layouts ignore the index)."""
    goals = cfg.goals
    grid = Grid.from_config(cfg.world)
    rng = np.random.default_rng([goals.seed, layout_index])
    lo, hi = goals.radius_m
    if goals.layout == "fixed":
        points = [grid.centre_m((i, j, 0))[:2] for i, j in goals.cells or ()]
        points += [np.asarray(p, float) for p in goals.positions_m or ()]
        positions = np.array(points, float).reshape(-1, 2)
    elif goals.on_cell_centres:
        nx, ny, _ = grid.shape
        chosen = rng.choice(nx * ny, size=goals.count, replace=False)
        positions = grid.centres_m[chosen, :2]
    else:
        width, height = grid.size_m
        margin = hi
        positions = np.stack([rng.uniform(margin, width - margin, goals.count),
                              rng.uniform(margin, height - margin, goals.count)], axis=1)
    if goals.radii_m is not None:
        radii = np.asarray(goals.radii_m, float)
    elif hi > lo:
        radii = rng.uniform(lo, hi, len(positions))
    else:
        radii = np.full(len(positions), lo)
    return Balls(positions_m=positions, radii_m=radii)
