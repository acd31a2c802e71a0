"""The complete-coverage baseline (paper §4, SPEC §5): a boustrophedon sweep.

`sweep_cells` visits every cell centre of one altitude layer once, line by line along x (or
y), reversing direction on every line, starting from the corner of the start cell. The
`lawnmower_cells` variant keeps only every n-th line, n from the camera footprint at that
layer and a side overlap (the paper's 40–80 %, §4.1): line spacing = footprint across the
lines · (1 − overlap), in whole cells, at least one. Both plans are flown through the same
`SurveyEnv` as the learned planner — same energy, battery, camera and detector — so they
stop where the environment stops them: an empty battery, or all goals found.

Moves between cells that are not neighbours (climbing to the layer, reaching the first
corner, or stepping to the next lawnmower line) are flown as single-cell moves: vertical
first, then diagonal, then straight.
"""

from __future__ import annotations

import math

import numpy as np

from windscout.agents.evaluate import rollout
from windscout.config import ScenarioConfig
from windscout.env.survey import SurveyEnv
from windscout.errors import ConfigError
from windscout.vision import PinholeCamera
from windscout.world.grid import ACTION_DELTAS, Grid
from windscout.world.rollout import Rollout

AXES = ("x", "y")


def _check(grid: Grid, axis: str, layer: int) -> None:
    if axis not in AXES:
        raise ConfigError(f"sweep axis {axis!r}: allowed are 'x' (lines along x) or 'y'")
    nz = grid.shape[2]
    if not 0 <= layer < nz:
        raise ConfigError(f"layer {layer} is not an altitude layer; allowed 0..{nz - 1}")


def _lines(grid: Grid, axis: str, start: tuple[int, int, int], lines: list[int] | None
           ) -> list[tuple[int, int]]:
    """(i, j) of a serpentine over the chosen lines, from the start cell's corner."""
    nx, ny, _ = grid.shape
    n_along, n_across = (nx, ny) if axis == "x" else (ny, nx)
    s_along, s_across = (start[0], start[1]) if axis == "x" else (start[1], start[0])
    along = list(range(n_along))
    if s_along >= n_along / 2:  # begin at the nearer end of the line
        along.reverse()
    across = sorted(set(range(n_across) if lines is None else lines))
    if s_across >= n_across / 2:
        across.reverse()
    out = []
    for n, line in enumerate(across):
        for p in along if n % 2 == 0 else reversed(along):
            out.append((p, line) if axis == "x" else (line, p))
    return out


def sweep_cells(grid: Grid, axis: str = "x", layer: int = 0,
                start: tuple[int, int, int] = (0, 0, 0)) -> list[int]:
    """Cell indices of the boustrophedon sweep of layer `layer`: every cell once."""
    _check(grid, axis, layer)
    return [grid.index((i, j, layer)) for i, j in _lines(grid, axis, start, None)]


def lawnmower_lines(grid: Grid, camera: PinholeCamera, axis: str, layer: int,
                    overlap: float) -> list[int]:
    """Indices of the lines (rows for axis x, columns for y) a lawnmower flies: every
    `stride`-th, stride = ⌊footprint across · (1 − overlap) / cell⌋ ≥ 1, and the last line
    if the footprint of the one before does not reach the far edge."""
    _check(grid, axis, layer)
    if not 0.0 <= overlap < 1.0:
        raise ConfigError(f"side overlap {overlap}: allowed 0 <= overlap < 1 "
                          "(the paper's range is 0.4 to 0.8)")
    width_m, height_m = camera.footprint_m(grid.altitudes_m[layer])
    nx, ny, _ = grid.shape
    across_m, cell_m, n = (height_m, grid.cell_m[1], ny) if axis == "x" else (
        width_m, grid.cell_m[0], nx)
    stride = max(1, int(math.floor(across_m * (1.0 - overlap) / cell_m + 1e-9)))
    lines = list(range(0, n, stride))
    if (lines[-1] + 0.5) * cell_m + across_m / 2 < n * cell_m and lines[-1] != n - 1:
        lines.append(n - 1)
    return lines


def lawnmower_cells(grid: Grid, camera: PinholeCamera, axis: str = "x", layer: int = 0,
                    overlap: float = 0.5, start: tuple[int, int, int] = (0, 0, 0)) -> list[int]:
    """Cell indices of the lawnmower plan (see `lawnmower_lines`)."""
    lines = lawnmower_lines(grid, camera, axis, layer, overlap)
    return [grid.index((i, j, layer)) for i, j in _lines(grid, axis, start, lines)]


def plan_actions(grid: Grid, start: int, cells: list[int]) -> list[int]:
    """The actions that fly from `start` through `cells` in order (transits included)."""
    if grid.n_actions == 8:
        deltas = {d: a for a, d in enumerate(ACTION_DELTAS[:8])}
    else:
        deltas = {d: a for a, d in enumerate(ACTION_DELTAS)}
    actions = []
    here = np.array(grid.cell(start))
    for target in cells:
        goal = np.array(grid.cell(target))
        while (here != goal).any():
            d = goal - here
            if d[2]:
                step = (0, 0, int(np.sign(d[2])))
            else:
                step = (int(np.sign(d[0])), int(np.sign(d[1])), 0)
            actions.append(deltas[step])
            here = here + np.array(step)
    return actions


def fly_coverage(cfg: ScenarioConfig, wind_level: float, layout: int = 0, axis: str = "x",
                 layer: int = 0, overlap: float | None = None, live: bool = True) -> Rollout:
    """Fly the sweep (or, with `overlap`, the lawnmower) through the environment."""
    env = SurveyEnv(config=cfg, perception_cache=not live)
    grid = env.model.grid
    start = tuple(cfg.world.start)
    if overlap is None:
        cells = sweep_cells(grid, axis, layer, start)
        name = "coverage"
    else:
        cells = lawnmower_cells(grid, env.model.camera, axis, layer, overlap, start)
        name = "lawnmower"
    actions = iter(plan_actions(grid, grid.index(start), cells))
    return rollout(env, lambda obs, info: next(actions, None), wind_level, layout, policy=name)
