"""`--planner agent`: a trained agent's greedy flight, mapped from its grid onto the field.

The agent's scenario grid (`size_cells` x `cell_m`, its start cell, altitude layers) is laid
over the field, turned so that the scenario's wind direction (`wind.direction_deg`, toward,
from +x) points where the forecast wind blows, and centred on the field; the field must fit
inside it (the grid limit). The forecast speed over the scenario's Wmax, rounded to the
nearest of the paper's five levels, is the level the agent flies at (`agents.evaluate`, with
the perception cache). Its cell centres become waypoints: the drone flies from home to the
first, the agent's moves, and home; cells in a no-fly area are skipped and the legs around
them routed like every other transit; the camera triggers on the legs between two cells
inside the field. The path is then split into sorties by the vehicle profile like any other.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from shapely import affinity

from windscout.config import PAPER_WIND_LEVELS
from windscout.mission.field import FieldError, point_blocked
from windscout.mission.sorties import FlightModel


def agent_path(model: FlightModel, run: str | Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """(n, 3) path from home to home, (n-1,) camera flags and what the mapping chose."""
    from windscout.agents.evaluate import evaluate
    from windscout.agents.io import load_agent
    from windscout.world.grid import Grid

    saved = load_agent(run)
    cfg = saved.cfg
    wind = model.winds.wind
    speed = wind.speed_mps
    ratio = speed / cfg.wind.max_mps
    if ratio > 1.0 + 1e-9:
        raise FieldError(f"wind {speed:g} m/s is above the agent's scenario Wmax "
                         f"{cfg.wind.max_mps:g} m/s; use --planner best-sweep")
    level = min(PAPER_WIND_LEVELS, key=lambda v: (abs(v - ratio), -v))
    toward = wind.vector_mps
    turn_rad = ((math.atan2(toward[1], toward[0]) if speed > 0 else 0.0)
                - math.radians(cfg.wind.direction_deg))
    nx, ny = cfg.world.size_cells
    cx, cy = cfg.world.cell_m
    grid_w, grid_h = nx * cx, ny * cy
    area = affinity.rotate(model.field.area, -turn_rad, origin=(0, 0), use_radians=True)
    x0, y0, x1, y1 = area.bounds
    if x1 - x0 > grid_w or y1 - y0 > grid_h:
        raise FieldError(
            f"the field spans {x1 - x0:.0f} x {y1 - y0:.0f} m along the agent's grid, larger "
            f"than its scenario '{cfg.name}' ({nx} x {ny} cells of {cx:g} x {cy:g} m = "
            f"{grid_w:g} x {grid_h:g} m, the grid limit); train on a larger scenario or use "
            "--planner best-sweep")
    origin = np.array([(x0 + x1 - grid_w) / 2, (y0 + y1 - grid_h) / 2])
    flight = evaluate(saved.agent, cfg, level, live=False)
    centres = Grid.from_config(cfg.world).centres_m[np.asarray(flight.path, int)]
    c, s = math.cos(turn_rad), math.sin(turn_rad)
    rot = np.array([[c, -s], [s, c]])
    xy = (centres[:, :2] + origin) @ rot.T
    z = centres[:, 2]
    field = model.field
    home = model.home
    pts = [home[None], np.array([[*home[:2], z[0]]])]
    cams = [False]
    cur = pts[-1][0]
    inside = [bool(field.area.covers(_pt(p))) for p in xy]
    was_inside = False
    skipped = 0
    for p, zp, ok in zip(xy, z, inside):
        if point_blocked(field, p):
            skipped += 1
            was_inside = False
            continue
        target = np.array([*p, zp])
        route = model.route(cur, target)
        route[-1] = target  # a layer change climbs or descends on the last leg
        direct = len(route) == 2
        pts.append(route[1:])
        cams.extend([False] * (len(route) - 2) + [bool(direct and ok and was_inside)])
        cur = target
        was_inside = ok
    ret = model.return_path(cur)
    pts.append(ret[1:])
    cams.extend([False] * (len(ret) - 1))
    info = {"agent": str(run), "scenario": cfg.name, "wind_level": level,
            "grid_turn_deg": round(math.degrees(turn_rad) % 360.0, 3),
            "cells_flown": len(flight.path), "cells_in_no_fly_skipped": skipped,
            "agent_termination": flight.termination}
    return np.vstack(pts), np.array(cams, bool), info


def _pt(p):
    from shapely.geometry import Point

    return Point(float(p[0]), float(p[1]))
