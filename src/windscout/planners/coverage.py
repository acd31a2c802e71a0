"""The complete-coverage baselines (paper §4, docs/model.md §5): a boustrophedon sweep and
the lawnmower.

`sweep_cells` visits every cell centre of one altitude layer once, line by line along x (or
y), reversing direction on every line, starting from the corner of the start cell. The
`lawnmower_cells` variant keeps only every n-th line, n from the camera footprint at that
layer and a side overlap (the paper's 40–80 %, §4.1): line spacing = footprint across the
lines · (1 − overlap), in whole cells, at least one.

`coverage_plan(tables, axis, layer, overlap)` turns either into the actions of a `CoveragePlan`.
With `axis="best"` it plans both axes and keeps the one whose planned energy (the sum of
`tables.costs` over its actions, nothing flown) is lower — the axis the energy model says is
cheaper for this wind (ties: x). The plan is flown by `world.rollout.fly`, through the same
`world.dynamics.step` as every planner — same energy, battery, camera and detector — so it
stops where the rules stop it: an empty battery, or all goals found.

Moves between cells that are not neighbours (climbing to the layer, reaching the first
corner, or stepping to the next lawnmower line) are flown as single-cell moves: vertical
first, then diagonal, then straight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.planners.names import AXES, AXIS_CHOICES
from windscout.vision import PinholeCamera
from windscout.world import ACTION_DELTAS, Grid, Rollout, SurveyModel, WorldTables, fly


def check_axis(axis: str, choices: tuple[str, ...] = AXES) -> None:
    if axis not in choices:
        allowed = ", ".join(repr(a) for a in choices)
        raise ConfigError(f"sweep axis {axis!r}: allowed are {allowed} (lines along x or y"
                          f"{', or the cheaper for the wind' if 'best' in choices else ''})")


def check_layer(grid: Grid, layer: int) -> None:
    nz = grid.shape[2]
    if not 0 <= layer < nz:
        raise ConfigError(f"layer {layer} is not an altitude layer; allowed 0..{nz - 1}")


def check_overlap(overlap: float) -> None:
    if not 0.0 <= overlap < 1.0:
        raise ConfigError(f"side overlap {overlap}: allowed 0 <= overlap < 1 "
                          "(the paper's range is 0.4 to 0.8)")


def _check(grid: Grid, axis: str, layer: int) -> None:
    check_axis(axis)
    check_layer(grid, layer)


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
    check_overlap(overlap)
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
    deltas = {d: a for a, d in enumerate(ACTION_DELTAS[:grid.n_actions])}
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


def planned_energy(tables: WorldTables, actions: list[int]) -> float:
    """Battery percent the plan would draw if flown to its end, from the start cell, on an
    endless battery: the sum of the moves' costs (`tables.move_cost` at the flight time each
    would be flown), nothing flown. Summed in flight order, as a flight sums its energy."""
    cell, t_s, total = tables.start, 0.0, 0.0
    for a in actions:
        dst = int(tables.next_cell[cell, a])
        if dst < 0:  # a move off the grid flies nothing (and ends a flight)
            break
        total += tables.move_cost(cell, a, t_s)
        t_s += float(tables.distance_m[cell, a]) / tables.ground_speed_mps
        cell = dst
    return total


@dataclass(frozen=True)
class CoveragePlan:
    """A sweep or lawnmower plan and the choices that made it. `axis_energy` is each axis's
    planned energy (battery percent) when `axis="best"` chose between them, else None."""

    policy: str  # the Rollout.policy of its flight: "coverage" (the sweep) or "lawnmower"
    actions: list[int]
    axis: str
    layer: int
    altitude_m: float
    overlap: float | None
    axis_energy: dict[str, float] | None = field(default=None)

    def choices(self) -> dict[str, Any]:
        """The choices as JSON-ready data (the `baselines` metadata of a flight file)."""
        return {"policy": self.policy, "axis": self.axis,
                "axis_choice": "best" if self.axis_energy is not None else "given",
                "axis_energy": self.axis_energy, "layer": self.layer,
                "altitude_m": self.altitude_m, "overlap": self.overlap}

    def label(self) -> str:
        """The choices as printed beside the result: 'axis y (x would cost 106.0 %, y 54.9 %),
        layer 0 (30 m), every line'."""
        axis = f"axis {self.axis}"
        if self.axis_energy is not None:
            x, y = self.axis_energy["x"], self.axis_energy["y"]
            axis += f" (x would cost {x:.1f} %, y {y:.1f} %)"
        lines = "every line" if self.overlap is None else f"overlap {self.overlap:g}"
        return f"{axis}, layer {self.layer} ({self.altitude_m:g} m), {lines}"


def _axis_plan(tables: WorldTables, axis: str, layer: int, overlap: float | None) -> list[int]:
    grid = tables.grid
    start = grid.cell(tables.start)
    if overlap is None:
        cells = sweep_cells(grid, axis, layer, start)
    else:
        cells = lawnmower_cells(grid, tables.perception.renderer.camera, axis, layer, overlap,
                                start)
    return plan_actions(grid, tables.start, cells)


def coverage_plan(tables: WorldTables, axis: str = "best", layer: int = 0,
                  overlap: float | None = None) -> CoveragePlan:
    """The sweep of layer `layer` (with `overlap`, the lawnmower) along `axis` — "x", "y", or
    "best": the axis of lower planned energy for this wind (see the module docstring)."""
    check_axis(axis, AXIS_CHOICES)
    check_layer(tables.grid, layer)
    if overlap is not None:
        check_overlap(overlap)
    policy = "coverage" if overlap is None else "lawnmower"
    altitude_m = float(tables.grid.altitudes_m[layer])
    if axis != "best":
        return CoveragePlan(policy, _axis_plan(tables, axis, layer, overlap), axis, layer,
                            altitude_m, overlap)
    plans = {a: _axis_plan(tables, a, layer, overlap) for a in AXES}
    energy = {a: planned_energy(tables, plans[a]) for a in AXES}
    best = min(AXES, key=lambda a: energy[a])  # ties: x, the first
    return CoveragePlan(policy, plans[best], best, layer, altitude_m, overlap, energy)


def fly_coverage(cfg: ScenarioConfig, wind_level: float, layout: int = 0, axis: str = "x",
                 layer: int = 0, overlap: float | None = None, live: bool = True) -> Rollout:
    """Fly the sweep (or, with `overlap`, the lawnmower) through `world.dynamics.step`:
    the same record as the plan flown through the Gymnasium env. `live` renders and detects
    every frame (the detections are the same either way). A gust wind is the model's field
    of that level (`SurveyModel.tables`), not a draw from an env seed."""
    tables = SurveyModel(cfg).tables(wind_level, layout, live=live)
    plan = coverage_plan(tables, axis, layer, overlap)
    return fly(tables, plan.actions, plan.policy)
