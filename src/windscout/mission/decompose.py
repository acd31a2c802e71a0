"""Per-cell lane headings: the field cut into cells, each flown at the heading and start the
energy model finds cheapest in the wind, the cells in the order that costs least.

A field with a notch or a hole flown at one heading has short lanes in one arm, or lanes
broken by the hole, each break a detour around it. `decomposed_sweep` plans it in cells:

1. **Cut.** For a cut direction, the trapezoidal decomposition of where lanes run
   (`Field.flyable`): a cut along the direction through every vertex, as far as the area
   reaches on either side (`trapezoids`: convex cells). Trapezoids that meet along the
   whole of a cut are joined (`boustrophedon_cells`, Choset's boustrophedon decomposition):
   every line along the cut direction crosses a cell in one piece. A cell smaller than a
   lane spacing squared joins the neighbour it shares the most boundary with. The cut directions
   tried (`cut_directions`): the single-heading plan's lane direction (its cells fly that
   heading without the breaks) and the directions of the longest edges at reflex corners
   (the sides of a notch, of a hole).
2. **Cells.** Each cell is laid out as `best_sweep` lays out a field: every candidate
   heading (`sweep.candidate_angles` of the cell), the fewest lanes whose footprints span
   the cell's width across them or one more (`sweep.lane_counts`: the lanes fitted to the
   cell, spread evenly about its middle) and the four starts; the energy of its lanes and
   the connections between them (`FlightModel`, in the forecast wind) picks the
   `CELL_HEADINGS` best headings, each with its four starts (entry and exit corners). Lanes
   run up to a cut and stop `EDGE_INSET_M` short of the area's edge, as in one field.
3. **Order.** The survey's energy is the take-off and outbound to the first cell's entry,
   each cell's lanes, the transit from each exit to the next entry (around the no-fly
   areas, `FlightModel.route`) and the return from the last exit: an exact Held–Karp search
   over (cells flown, pattern flown last) finds the cheapest order of the cells and their
   corners (`order_cells`). A cut making more than `MAX_CELLS` cells joins its smallest cell
   to a neighbour until it does not (a staircase edge makes a cell per step).
4. **Merge.** Cells are joined pairwise (neighbours only) while the joined cell, laid out
   and ordered again, makes the survey cheaper (greedy, the best join first).
5. **Split.** The `TOURS` cheapest orders over every cut direction are built into whole
   paths, ranked by their energy split into sorties (`sweep.split_estimates_wh`), and
   the `FINALISTS` best are split exactly (`split_sorties`, the same split as one heading).

Where each step lives: 1 in `mission.boustrophedon`, 2 and 3 in `mission.cells`, 4 and 5
here (`merge_cells`, `decomposed_sweep`); every public name of the three is importable from
here.

`plan_mission` keeps the single-heading plan beside it and flies whichever is cheaper, so a
decomposed plan is never more expensive than the single-heading one of the same build.
Yaws at the joins between cells are left out of steps 3–4 (free for a vehicle that does not
yaw, such as the M100's profile) and counted in step 5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from windscout.mission.boustrophedon import (
    CUT_DIRECTIONS,
    SNAP_M,
    boustrophedon_cells,
    cut_directions,
    shared_boundary_m,
    trapezoids,
    union_cell,
)
from windscout.mission.cells import (
    CELL_COVERAGE_SLACK,
    CELL_EDGES,
    CELL_HEADINGS,
    CELL_REFINE_DEG,
    CELL_STEP_DEG,
    Cell,
    CellPattern,
    CellPlanner,
    Order,
    order_cells,
    order_exact,
)
from windscout.mission.limits import LANE_MODES
from windscout.mission.sorties import FlightModel, Sortie, split_sorties, swath
from windscout.mission.sweep import SweepPattern, SweepPlan, lanes, split_estimates_wh
from windscout.physics.frames import compass_deg

# The whole plan sees at least the single-heading plan's coverage less COVERAGE_SLACK of the
# field.
COVERAGE_SLACK = 0.005
# A cut making more cells than this joins its smallest cell to a neighbour until it does not
# (the exact order search and the joins grow fast with the number of cells).
MAX_CELLS = 7
# The PARTITIONS cheapest cell sets of each cut direction are ordered three ways (free
# headings, the single heading beside the no-fly areas, the single heading everywhere), the
# VARIANT_TOURS cheapest orders of each; the TOURS cheapest of all are built into whole
# paths and ranked by the split estimate; the FINALISTS best that see enough split exactly.
PARTITIONS = 3
VARIANT_TOURS = (6, 3, 3)
TOURS = 24
FINALISTS = 3

__all__ = [
    "CELL_COVERAGE_SLACK", "CELL_EDGES", "CELL_HEADINGS", "CELL_REFINE_DEG", "CELL_STEP_DEG",
    "COVERAGE_SLACK", "CUT_DIRECTIONS", "FINALISTS", "LANE_MODES", "MAX_CELLS", "PARTITIONS",
    "SNAP_M", "TOURS", "VARIANT_TOURS", "Cell", "CellPattern", "CellPlan", "CellPlanner",
    "DecomposedPlan", "Order", "assemble", "boustrophedon_cells", "cells_document",
    "cut_directions", "decomposed_sweep", "merge_cells", "order_cells", "order_exact",
    "shared_boundary_m", "trapezoids", "union_cell",
]


# -- 4. merge --------------------------------------------------------------------------------

def _joined(base: list[Polygon], part: frozenset[int]) -> Polygon:
    return union_cell([base[i] for i in sorted(part)])


def merge_cells(planner: CellPlanner, base: list[Polygon], cut_deg: float
                ) -> list[tuple[float, list[Cell]]]:
    """Join neighbouring cells of `base` pairwise while the survey gets cheaper (the best
    join of each round first): every set of cells ordered on the way, as (its cheapest
    order's energy, the cells), cheapest first; empty when some cell cannot be flown even
    joined."""
    near = {frozenset((i, j)) for i in range(len(base)) for j in range(i + 1, len(base))
            if shared_boundary_m(base[i], base[j]) > 1e-6}
    parts = [frozenset([i]) for i in range(len(base))]
    # a cell no lane fits joins a neighbour first
    while True:
        empty = [p for p in parts if planner.cell(_joined(base, p), cut_deg) is None]
        if not empty:
            break
        p = empty[0]
        nbrs = [q for q in parts if q != p and any(frozenset((i, j)) in near
                                                   for i in p for j in q)]
        if not nbrs:
            return []
        q = max(nbrs, key=lambda q: shared_boundary_m(_joined(base, p), _joined(base, q)))
        parts = [r for r in parts if r not in (p, q)] + [p | q]
    seen: dict[frozenset, tuple[float, list[Cell]]] = {}

    def solve(ps: list[frozenset[int]]) -> float:
        key = frozenset(ps)
        if key not in seen:
            cells = [planner.cell(_joined(base, p), cut_deg) for p in ps]
            if any(c is None for c in cells):
                return math.inf
            seen[key] = (order_cells(planner, cells)[0].energy_wh, cells)
        return seen[key][0]

    current = solve(parts)
    while len(parts) > 1:
        best = None
        for a in range(len(parts)):
            for b in range(a + 1, len(parts)):
                if not any(frozenset((i, j)) in near for i in parts[a] for j in parts[b]):
                    continue
                trial = [p for k, p in enumerate(parts) if k not in (a, b)]
                trial.append(parts[a] | parts[b])
                wh = solve(trial)
                if wh < (current if best is None else best[0]) - 1e-9:
                    best = (wh, trial)
        if best is None:
            break
        current, parts = best
    return sorted(seen.values(), key=lambda v: v[0])


# -- 5. the plan ---------------------------------------------------------------------------

@dataclass(frozen=True)
class CellPlan:
    """A cell in flight order: its polygon (m), its lawnmower and whether its lanes are the
    single-heading plan's cut to the cell."""

    polygon: Polygon
    pattern: SweepPattern
    single_heading_lanes: bool = False


@dataclass(frozen=True)
class DecomposedPlan:
    """The survey in cells: the cells in flight order, the whole path (n, 3) from home to
    home with camera flags, its sorties and their energy (Wh, forecast: `split_sorties`),
    the cut direction (deg ccw from east), the order's energy unsplit (Wh) and how the order
    was found (`Order.solver`, `bound_wh`), patterns laid out and cell sets ordered."""

    cells: tuple[CellPlan, ...]
    xyz: np.ndarray
    camera: np.ndarray
    sorties: list[Sortie]
    energy_wh: float
    cut_deg: float
    order_wh: float
    solver: str
    bound_wh: float
    candidates: int
    cell_sets: int


def assemble(model: FlightModel, patterns: list[CellPattern]) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) the survey from home to home flying the cells' patterns in order, and (n-1,)
    camera flags: out to the first entry, each cell's lanes, a transit from each exit to the
    next entry (around the no-fly areas), home from the last exit."""
    pts = [model.outbound_path(patterns[0].xyz[0])]
    cams = [np.zeros(len(pts[0]) - 1, bool)]
    for k, p in enumerate(patterns):
        if k:
            hop = model.route(patterns[k - 1].xyz[-1], p.xyz[0])
            pts.append(hop[1:])
            cams.append(np.zeros(len(hop) - 1, bool))
        pts.append(p.xyz[1:])
        cams.append(p.camera)
    back = model.return_path(patterns[-1].xyz[-1])
    pts.append(back[1:])
    cams.append(np.zeros(len(back) - 1, bool))
    return np.vstack(pts), np.concatenate(cams)


def decomposed_sweep(model: FlightModel, altitude_m: float, spacing_m: float,
                     footprint_m: float, single: SweepPlan, single_coverage: float
                     ) -> DecomposedPlan | None:
    """The cheapest survey of `model.field` in cells (see the module docstring) that sees
    at least `single_coverage` (the single-heading plan's coverage of the field) less
    COVERAGE_SLACK of the field; None when the field is one cell at every cut direction (a
    convex field without holes) or no plan in cells sees enough."""
    from windscout.errors import WindscoutError

    planner = CellPlanner(model, altitude_m, spacing_m, footprint_m)
    angle = single.pattern.angle_deg
    planner.grid = (angle, lanes(model.field, angle, spacing_m, single.pattern.lanes))
    found: dict[tuple, tuple[float, float, list[Cell], Order]] = {}
    sets = 0
    for cut in cut_directions(model.field, angle):
        base = boustrophedon_cells(model.field.flyable, cut, spacing_m ** 2, MAX_CELLS)
        if len(base) < 2:
            continue
        visited = merge_cells(planner, base, cut)
        sets += len(visited)
        for _, cells in visited[:PARTITIONS]:
            # free headings; the single heading's lanes beside the no-fly areas; everywhere
            variants = [None,
                        [c.grid if c.beside_no_fly and c.grid else None for c in cells],
                        [c.grid or None for c in cells]]
            for only, count in zip(variants, VARIANT_TOURS):
                for o in order_cells(planner, cells, count, only):
                    key = (round(cut, 6), tuple(shapely.normalize(cells[c].polygon).wkb
                                                for c in o.cells), o.patterns)
                    found.setdefault(key, (o.energy_wh, cut, cells, o))
    if not found:
        return None
    ranked = sorted(found.values(), key=lambda f: f[0])[:TOURS]
    paths = [assemble(model, [cells[c].patterns[p] for c, p in zip(o.cells, o.patterns)])
             for _, _, cells, o in ranked]
    estimates = split_estimates_wh(model, [xyz for xyz, _ in paths])
    best = None
    split = 0
    target = model.field.target
    for k in sorted(range(len(ranked)), key=lambda k: (estimates[k], k)):
        if split == FINALISTS or estimates[k] >= single.energy_wh:
            break
        xyz, cam = paths[k]
        legs = [(xyz[i], xyz[i + 1]) for i in np.flatnonzero(cam)]
        seen = swath(legs, [footprint_m] * len(legs)).intersection(target).area / target.area
        if seen < single_coverage - COVERAGE_SLACK:
            continue
        try:
            sorties = split_sorties(model, xyz, cam)
        except WindscoutError:
            continue
        split += 1
        total = float(sum(model.path_wh(s.xyz)[0] for s in sorties))
        if best is None or (total, len(sorties)) < best[:2]:
            best = (total, len(sorties), k, sorties)
    if best is None:
        return None
    total, _, k, sorties = best
    _, cut, cells, order = ranked[k]
    plans = tuple(CellPlan(cells[c].polygon, cells[c].patterns[p].pattern,
                           cells[c].patterns[p].grid)
                  for c, p in zip(order.cells, order.patterns))
    return DecomposedPlan(plans, paths[k][0], paths[k][1], sorties, total, cut,
                          order.energy_wh, order.solver, order.bound_wh,
                          planner.patterns_tried, sets)


def cells_document(plan: DecomposedPlan, single_heading_wh: float | None) -> dict:
    """summary.json's account of a plan in cells: each cell in flight order (its compass
    lane heading in [0, 180), lanes, start, area) and how the order was found."""
    cells = []
    for c in plan.cells:
        p = c.pattern
        a = math.radians(p.angle_deg)
        cells.append({
            "lane_heading_deg": round(compass_deg(np.array([math.cos(a), math.sin(a)]))
                                      % 180.0, 3),
            "lanes": p.lanes, "single_heading_lanes": c.single_heading_lanes,
            "from_far_side": p.from_far_side, "first_lane_reversed": p.first_reversed,
            "area_m2": round(c.polygon.area, 1)})
    doc = {"cells": cells, "decomposition": {
        "cut_heading_deg": round(compass_deg(np.array([math.cos(math.radians(plan.cut_deg)),
                                                       math.sin(math.radians(plan.cut_deg))]))
                                 % 180.0, 3),
        "order_solver": plan.solver, "order_energy_wh": round(plan.order_wh, 6),
        "order_bound_wh": round(plan.bound_wh, 6), "cell_sets_ordered": plan.cell_sets}}
    if single_heading_wh is not None:
        doc["single_heading_energy_wh"] = round(single_heading_wh, 6)
    return doc
