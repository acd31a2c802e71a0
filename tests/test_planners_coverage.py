"""The complete-coverage baseline (paper §4): a boustrophedon sweep through every cell centre,
flown through the same environment, and its lawnmower variant."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from windscout.config import load_scenario
from windscout.errors import ConfigError
from windscout.planners.coverage import (
    fly_coverage,
    lawnmower_cells,
    lawnmower_lines,
    plan_actions,
    sweep_cells,
)
from windscout.vision import PinholeCamera
from windscout.world.grid import Grid


def _grid(nx, ny, nz, cell=62.0):
    return Grid((nx, ny, nz), (cell, cell), tuple(30.0 + 15.0 * k for k in range(nz)))


@given(st.integers(1, 7), st.integers(1, 7), st.integers(1, 3), st.sampled_from("xy"),
       st.data())
def test_sweep_visits_every_cell_of_its_layer_once(nx, ny, nz, axis, data):
    grid = _grid(nx, ny, nz)
    layer = data.draw(st.integers(0, nz - 1))
    corner = data.draw(st.sampled_from([(0, 0), (nx - 1, 0), (0, ny - 1), (nx - 1, ny - 1)]))
    start = (*corner, data.draw(st.integers(0, nz - 1)))
    cells = sweep_cells(grid, axis, layer, start)
    assert sorted(cells) == [grid.index((i, j, layer)) for j in range(ny) for i in range(nx)]
    actions = plan_actions(grid, grid.index(start), cells)
    # From a corner: climb or descend to the layer, then one move per new cell.
    assert len(actions) == abs(start[2] - layer) + nx * ny - 1
    lateral = [a for a in actions if a < 8]
    assert all(a in (0, 2, 4, 6) for a in lateral)  # straight lines, straight turns


def test_sweep_on_planar_5x5_is_24_moves_and_flies_them_all_when_nothing_stops_it():
    cfg = load_scenario("planar-5x5", {"goals.cells": [[4, 4]]})  # the sweep's last cell
    grid = Grid.from_config(cfg.world)
    cells = sweep_cells(grid, "x", 0, (0, 0, 0))
    assert len(plan_actions(grid, 0, cells)) == 24  # 25 cells (the paper counts 29 steps)
    ro = fly_coverage(cfg, 0.0)
    assert ro.termination == "all_found" and ro.steps == 24
    assert ro.path == cells and len(set(ro.path)) == 25  # every cell exactly once
    assert ro.battery_end > 0


def test_sweep_on_the_planar_preset():
    cfg = load_scenario("planar-5x5")
    calm = fly_coverage(cfg, 0.0)
    # The last goal, (3, 4), is the 24th cell of the sweep: it ends there, all found.
    assert calm.termination == "all_found" and calm.steps == 23 and calm.detected == 4


@pytest.mark.parametrize("level", [-1.0, 1.0])
def test_sweep_stops_when_the_battery_is_empty(level):
    cfg = load_scenario("planar-5x5")
    grid = Grid.from_config(cfg.world)
    ro = fly_coverage(cfg, level)
    assert ro.termination == "battery_empty" and ro.battery_end == 0.0
    assert ro.steps < 24
    assert ro.path == [0] + sweep_cells(grid)[1:ro.steps + 1]  # a prefix of the plan
    assert ro.detected == 1  # the paper: the naive planner runs dry after the first ball


def test_sweep_along_y_and_at_a_higher_layer():
    cfg = load_scenario("planar-5x5", {"world.altitudes_m": [30.0, 45.0, 60.0]})
    ro = fly_coverage(cfg, 0.0, axis="y", layer=2)
    assert ro.path[1] == Grid.from_config(cfg.world).index((0, 0, 1))  # climbs first
    assert ro.steps >= 2


def test_lawnmower_spacing_comes_from_the_footprint_and_overlap():
    camera = PinholeCamera()  # footprint 2h x 1.125h
    grid = _grid(21, 21, 5, cell=30.0)  # exploration-630, layers 30 ... 90 m
    assert lawnmower_lines(grid, camera, "x", 0, 0.5) == list(range(21))  # 33.75·0.5 < 30
    # At 90 m the footprint is 101.25 m along y: 50 % overlap -> every 50.6 m -> 1 line in 1
    assert lawnmower_lines(grid, camera, "x", 4, 0.5) == list(range(21))
    # Along y the footprint is 180 m across: 40 % overlap -> 108 m -> every 3rd column (90 m)
    lines = lawnmower_lines(grid, camera, "y", 4, 0.4)
    assert lines == [0, 3, 6, 9, 12, 15, 18]  # column 18 (555 m) sees to 645 m > 630
    cells = lawnmower_cells(grid, camera, "y", 4, 0.4)
    assert len(cells) == len(lines) * 21
    with pytest.raises(ConfigError, match="overlap"):
        lawnmower_lines(grid, camera, "x", 0, 1.2)


@given(st.integers(2, 30), st.floats(0.0, 0.9), st.sampled_from([0, 1, 2]))
def test_lawnmower_lines_cover_the_field(n, overlap, layer):
    camera = PinholeCamera()
    grid = _grid(n, n, 3, cell=30.0)
    lines = lawnmower_lines(grid, camera, "y", layer, overlap)
    half = camera.footprint_m(grid.altitudes_m[layer])[0] / 2
    centres = [(c + 0.5) * 30.0 for c in lines]
    gaps = [b - a for a, b in zip(centres, centres[1:])]
    assert all(g <= 2 * half + 1e-9 or g == 30.0 for g in gaps)  # footprints meet
    assert centres[-1] + half >= n * 30.0 or lines[-1] == n - 1


def test_bad_sweep_arguments():
    grid = _grid(3, 3, 1)
    with pytest.raises(ConfigError, match="axis"):
        sweep_cells(grid, "z")
    with pytest.raises(ConfigError, match="layer"):
        sweep_cells(grid, "x", 2)
