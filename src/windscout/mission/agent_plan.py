"""`--planner agent`: a trained agent's greedy flight on its grid laid over the field.

**The grid.** The agent's scenario grid (`size_cells`, altitude layers, start cell) is turned so
that the scenario's wind direction (`wind.direction_deg`, toward, from +x) points where the
forecast wind blows, then scaled along each of its axes so that it spans the field's extent
along them exactly (cells of field width / nx by field height / ny) and its layers so that
the lowest flies at the survey's altitude (`--altitude` or `--gsd`; the others in proportion).
The forecast speed over the scenario's Wmax, rounded to the nearest of the paper's five
levels, is the level the agent flies at, on its own world's tables (the steady wind, no
perception cache). Cells larger than the camera's footprint across the track at the survey
altitude would leave gaps between neighbouring cells' photos: that is refused, with the
altitude that would cover them.

**Staying on the field.** A move is open to the agent only if its straight line lies within
`buffer_m` of the field (the survey's lane spacing) and neither end is in a no-fly area; the
others are masked out before the flight, like pruned moves, so the agent's greedy choice is
the best of the open moves and its flight ends where none is left. It starts at its
scenario's start cell, or, where that cell is not open, at the open cell nearest to it on the
same layer. The drone flies from home to the first cell, the agent's moves (around no-fly
areas like every other transit) and home; the camera triggers on the moves between two cells
inside the field. The path is split into sorties by the vehicle profile like any other.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import shapely
from shapely import affinity

from windscout.config import PAPER_WIND_LEVELS
from windscout.mission.camera import SurveyGeometry
from windscout.mission.field import FieldError, point_blocked
from windscout.mission.sorties import FlightModel
from windscout.physics.frames import grid_turn


def agent_path(model: FlightModel, run: str | Path, geometry: SurveyGeometry
               ) -> tuple[np.ndarray, np.ndarray, dict]:
    """(n, 3) path from home to home, (n-1,) camera flags and what the mapping chose."""
    from windscout.agents.evaluate import check_agent_fits, greedy_choice
    from windscout.agents.io import load_agent
    from windscout.world.grid import Grid
    from windscout.world.model import SurveyModel
    from windscout.world.rollout import fly

    saved = load_agent(run)
    cfg = saved.cfg
    check_agent_fits(saved.agent, cfg)
    wind = model.winds.wind
    speed = wind.speed_mps
    ratio = speed / cfg.wind.max_mps
    if ratio > 1.0 + 1e-9:
        raise FieldError(f"wind {speed:g} m/s is above the agent's scenario Wmax "
                         f"{cfg.wind.max_mps:g} m/s; use --planner best-sweep")
    level = min(PAPER_WIND_LEVELS, key=lambda v: (abs(v - ratio), -v))
    turn = grid_turn(wind.vector_mps, cfg.wind.direction_deg)
    field = model.field
    agent_grid = Grid.from_config(cfg.world)
    nx, ny, _ = agent_grid.shape
    area = affinity.rotate(field.area, -turn.rad, origin=(0, 0), use_radians=True)
    x0, y0, x1, y1 = area.bounds
    cell = ((x1 - x0) / nx, (y1 - y0) / ny)
    footprint = geometry.footprint_m[0]
    if max(cell) > footprint:
        need = geometry.altitude_m * max(cell) / footprint
        raise FieldError(
            f"the field spans {x1 - x0:.0f} x {y1 - y0:.0f} m along the agent's grid (turned "
            f"{turn.deg:.0f}° with the wind): its {nx} x {ny} cells of "
            f"scenario '{cfg.name}' would be {cell[0]:.1f} x {cell[1]:.1f} m, larger than the "
            f"{geometry.camera.name} camera's footprint ({footprint:.1f} m across the track at "
            f"{geometry.altitude_m:.1f} m), so its photos would leave gaps; fly at least "
            f"{math.ceil(need)} m, train on a finer scenario or use --planner best-sweep")
    scale_z = geometry.altitude_m / agent_grid.altitudes_m[0]
    grid = Grid(agent_grid.shape, cell, tuple(z * scale_z for z in agent_grid.altitudes_m))
    xy = (grid.centres_m[:, :2] + np.array([x0, y0])) @ turn.matrix.T
    z = grid.centres_m[:, 2]

    tables = SurveyModel(cfg).tables(float(level), 0, live=False)
    mask, start = _open_moves(field, xy, grid.cells[:, 2], tables.next_cell,
                              geometry.spacing_m, tables.start)
    masked = int(np.count_nonzero(tables.base_mask) - np.count_nonzero(tables.base_mask & mask))
    tables = dataclasses.replace(tables, base_mask=(tables.base_mask & mask).astype(np.int8),
                                 start=start)
    flight = fly(tables, greedy_choice(saved.agent, tables), policy="rl")

    path = np.asarray(flight.path, int)
    home = model.home
    pts = [home[None], np.array([[*home[:2], z[path[0]]]])]
    cams = [False]
    cur = pts[-1][0]
    inside = shapely.covers(field.area, shapely.points(xy[path]))
    for k, (p, ok) in enumerate(zip(path, inside)):
        target = np.array([*xy[p], z[p]])
        route = model.route(cur, target)
        route[-1] = target  # a layer change climbs or descends on the last leg
        direct = len(route) == 2
        pts.append(route[1:])
        cams.extend([False] * (len(route) - 2) + [bool(direct and ok and k > 0
                                                        and inside[k - 1])])
        cur = target
    ret = model.return_path(cur)
    pts.append(ret[1:])
    cams.extend([False] * (len(ret) - 1))
    info = {"agent": str(run), "scenario": cfg.name, "wind_level": level,
            "grid_turn_deg": round(turn.deg, 3),
            "cell_m": [round(cell[0], 3), round(cell[1], 3)],
            "layers_m": [round(v, 3) for v in grid.altitudes_m],
            "start_cell": list(agent_grid.cell(start)),
            "start_moved": bool(start != agent_grid.index(tuple(cfg.world.start))),
            "moves_masked": masked, "cells_flown": len(flight.path),
            "agent_termination": flight.termination}
    return np.vstack(pts), np.array(cams, bool), info


def _open_moves(field, xy: np.ndarray, layer: np.ndarray, next_cell: np.ndarray,
                buffer_m: float, start: int) -> tuple[np.ndarray, int]:
    """(n, A) int8, 1 where the move from a cell stays within `buffer_m` of the field and
    out of no-fly areas at both ends (a move off the grid is left to the tables' own rules);
    and the start cell: `start` if a move may leave it, else the nearest such cell on its
    layer (`layer` (n,))."""
    n, n_actions = next_cell.shape
    zone = field.area.buffer(buffer_m)
    shapely.prepare(zone)
    blocked = np.array([point_blocked(field, p) for p in xy])
    src = np.repeat(np.arange(n), n_actions)
    dst = next_cell.ravel()
    real = dst >= 0
    ok = np.ones(n * n_actions, bool)
    lines = shapely.linestrings(np.stack([xy[src[real]], xy[dst[real]]], axis=1))
    ok[real] = shapely.covers(zone, lines) & ~blocked[src[real]] & ~blocked[dst[real]]
    mask = ok.reshape(n, n_actions).astype(np.int8)
    can_leave = (mask.astype(bool) & (next_cell >= 0)).any(axis=1)
    if not can_leave[start]:
        near = np.flatnonzero(can_leave & (layer == layer[start]))
        if not len(near):
            raise FieldError("no cell of the agent's grid laid over the field has a move that "
                             "stays on it; use --planner best-sweep")
        start = int(near[np.argmin(np.hypot(*(xy[near] - xy[start]).T))])
    return mask, start
