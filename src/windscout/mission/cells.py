"""Steps 2 and 3 of a survey in cells (`mission.decompose`): each cell laid out, the cells
ordered.

**Cells.** Each cell is laid out as `best_sweep` lays out a field (`CellPlanner.cell`): every
candidate heading (`sweep.candidate_angles` of the cell), the fewest lanes whose footprints
span the cell's width across them or one more (`sweep.lane_counts`: the lanes fitted to the
cell, spread evenly about its middle) and the four starts; the energy of its lanes and the
connections between them (`FlightModel`, in the forecast wind) picks the `CELL_HEADINGS` best
headings, each with its four starts (entry and exit corners). Lanes run up to a cut and stop
`EDGE_INSET_M` short of the area's edge, as in one field. A cell's lanes see at least what the
single-heading plan's lanes cut to the cell see of it, less `CELL_COVERAGE_SLACK`.

**Order.** The survey's energy is the take-off and outbound to the first cell's entry, each
cell's lanes, the transit from each exit to the next entry (around the no-fly areas,
`FlightModel.route`) and the return from the last exit (`CellPlanner.ends`,
`CellPlanner.transits`): an exact Held–Karp search over (cells flown, pattern flown last)
finds the cheapest orders of the cells and their corners (`order_cells`, `order_exact`).
Yaws at the joins between cells are left out here (free for a vehicle that does not yaw, such
as the M100's profile); the whole path's split counts them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.ops import unary_union

from windscout.mission.field import NO_FLY_CLEARANCE_M, segments_clear
from windscout.mission.sorties import FlightModel, swath
from windscout.mission.sweep import (
    EDGE_INSET_M,
    STARTS,
    SweepPattern,
    candidate_angles,
    lane_counts,
    lane_path,
    lane_width_m,
    lanes,
    paths_legs_wh,
)
from windscout.mission.wind import WindCase

# A cell's headings: every CELL_STEP_DEG, its CELL_EDGES longest edges, least width, the wind;
# then +-each CELL_REFINE_DEG around its best CELL_HEADINGS.
CELL_STEP_DEG = 15.0
CELL_EDGES = 4
CELL_REFINE_DEG = (3.0,)
# A cell's own lanes see at least what the single-heading plan's lanes in the cell see of it
# less CELL_COVERAGE_SLACK of the cell (and of the clearance beside it).
CELL_COVERAGE_SLACK = 0.005
# Headings kept per cell for the order search (each with its four starts).
CELL_HEADINGS = 2


# -- 2. cells --------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class CellPattern:
    """One way to fly a cell: its lawnmower, the path (k, 3) from the first lane's start to
    the last lane's end with camera flags (k-1,), its energy (Wh, forecast wind), and
    whether its lanes are the single-heading plan's cut to the cell (`grid`)."""

    pattern: SweepPattern
    xyz: np.ndarray
    camera: np.ndarray
    energy_wh: float
    grid: bool = False


@dataclass(frozen=True, eq=False)
class Cell:
    """A cell (m, the field's frame) and the ways to fly it, cheapest heading first; `grid`:
    which of them fly the single-heading plan's lanes cut to the cell (its four starts);
    `beside_no_fly`: whether it borders a no-fly area's clearance."""

    polygon: Polygon
    patterns: tuple[CellPattern, ...]
    grid: tuple[int, ...]
    beside_no_fly: bool


class CellPlanner:
    """What every cut direction and join shares: the models, the layout and caches."""

    def __init__(self, model: FlightModel, altitude_m: float, spacing_m: float,
                 footprint_m: float):
        self.model = model
        self.field = model.field
        # the order search ranks in the forecast wind (the split checks every case)
        self.forecast = model.in_winds(WindCase(model.winds.wind))
        self.altitude_m = altitude_m
        self.spacing_m = spacing_m
        self.footprint_m = footprint_m
        self.wind = model.wind_at(altitude_m)[0]
        # the clearance around the no-fly areas: no lane runs there, the cells beside it see it
        self.ring = model.field.target.difference(model.field.flyable)
        self.grid: tuple[float, list] = (0.0, [])  # the single-heading plan's direction, lanes
        self._cells: dict[bytes, Cell | None] = {}
        self._transits: dict[tuple[bytes, bytes], np.ndarray] = {}
        self._ends: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.patterns_tried = 0

    def cell(self, polygon: Polygon, cut_deg: float) -> Cell | None:
        """The cell's best ways to fly it (None: no lane fits); `cut_deg` the direction it
        was cut along (lanes along it are unbroken)."""
        key = shapely.normalize(polygon).wkb
        if key not in self._cells:
            self._cells[key] = self._lay_out(polygon, cut_deg)
        return self._cells[key]

    def _lay_out(self, polygon: Polygon, cut_deg: float) -> Cell | None:
        own = dataclasses.replace(self.field, area=polygon, no_fly=())
        # lanes run up to the cuts: the cell grown by the inset, within where lanes run
        grown = dataclasses.replace(
            self.field, no_fly=(),
            area=polygon.buffer(EDGE_INSET_M, join_style="mitre").intersection(
                self.field.flyable))
        target = unary_union([polygon, polygon.buffer(
            NO_FLY_CLEARANCE_M + EDGE_INSET_M).intersection(self.ring)])
        found: dict[tuple[float, int], list[CellPattern]] = {}
        covered: dict[tuple[float, int], float] = {}
        laid: dict[tuple[float, int], list] = {}

        def evaluate(angles, counts=(0, 1)) -> None:
            todo = []  # (key, [(pattern, xyz, camera)])
            for angle in angles:
                angle = float(angle) % 180.0
                fewest = lane_counts(lane_width_m(own, angle), self.spacing_m,
                                     self.footprint_m)
                for count in (fewest[c] for c in counts):
                    key = (round(angle, 6), count)
                    if key in found:
                        continue
                    found[key] = []
                    lines = lanes(grown, angle, self.spacing_m, count)
                    if lines:
                        laid[key] = lines
                        todo.append((key, _four_starts(self.model, lines, angle, count,
                                                       self.altitude_m)))
            if not todo:
                return
            paths = [xyz for _, ways in todo for _, xyz, _ in ways]
            energies = iter(float(e[:, 0].sum()) for e in paths_legs_wh(self.forecast, paths))
            for key, ways in todo:
                found[key] = [CellPattern(pat, xyz, cam, next(energies)) for pat, xyz, cam in ways]
            self.patterns_tried += 4 * len(todo)

        def coverage(key) -> float:
            if key not in covered:
                legs = [(seg[0], seg[1]) for line in laid[key] for seg in line]
                seen = swath(legs, [self.footprint_m] * len(legs)).intersection(target)
                covered[key] = seen.area / target.area
            return covered[key]


        def ranked() -> list[list[CellPattern]]:
            """The headings (with their four starts) that cover the cell, cheapest first."""
            order = sorted((k for k, ps in found.items() if ps),
                           key=lambda k: (min(p.energy_wh for p in found[k]), k))
            out = []
            for k in order:
                if coverage(k) >= need:
                    out.append(found[k])
                    if len(out) == CELL_HEADINGS:
                        break
            return out

        # the single-heading plan's own lanes, cut to the cell: what the cell's lanes must see
        angle, lines = self.grid
        mine = _clipped(lines, polygon)
        need, grid_key = 0.0, None
        if mine:
            grid_key = (round(angle, 6), -len(mine))
            laid[grid_key] = mine
            ways = _four_starts(self.model, mine, angle, len(mine), self.altitude_m)
            energies = paths_legs_wh(self.forecast, [xyz for _, xyz, _ in ways])
            found[grid_key] = [CellPattern(pat, xyz, cam, float(e[:, 0].sum()), True)
                               for (pat, xyz, cam), e in zip(ways, energies)]
            self.patterns_tried += 4
            need = coverage(grid_key) - CELL_COVERAGE_SLACK
        evaluate(candidate_angles(own, self.wind, CELL_STEP_DEG, CELL_EDGES, (cut_deg,), 1.0),
                 (0,))
        for ps in ranked():  # the best headings with one lane more, then finer headings
            evaluate([ps[0].pattern.angle_deg], (1,))
        for step in CELL_REFINE_DEG:
            for ps in ranked():
                pat = ps[0].pattern
                if ps[0].grid:
                    continue
                which = int(pat.lanes != lane_counts(lane_width_m(own, pat.angle_deg),
                                                     self.spacing_m, self.footprint_m)[0])
                evaluate([pat.angle_deg - step, pat.angle_deg + step], (which,))
        best = ranked()
        if grid_key is not None and all(ps is not found[grid_key] for ps in best):
            best.append(found[grid_key])
        if not best:
            return None
        patterns = tuple(p for ps in best for p in ps)
        grid = tuple(k for k, p in enumerate(patterns) if p.grid)
        beside = bool(self.ring.area > 0 and polygon.buffer(1e-3).intersects(self.ring))
        return Cell(polygon, patterns, grid, beside)

    # -- energies between cells (forecast wind, Wh) ----------------------------------------
    def ends(self, cell: Cell) -> tuple[np.ndarray, np.ndarray]:
        """(k,) energies of the way out from home to each pattern's entry and of the way
        home from each pattern's exit."""
        key = shapely.normalize(cell.polygon).wkb
        if key not in self._ends:
            m = self.forecast
            out = [m.outbound_path(p.xyz[0]) for p in cell.patterns]
            exits = np.array([p.xyz[-1] for p in cell.patterns])
            incoming = [_last_direction(p.xyz) for p in cell.patterns]
            self._ends[key] = (np.array([float(e[:, 0].sum())
                                         for e in paths_legs_wh(m, out)]),
                               m.returns_wh(exits, incoming)[:, 0])
        return self._ends[key]

    def transits(self, pairs: list[tuple[Cell, Cell]]) -> list[np.ndarray]:
        """For each pair (a, b), (ka, kb) energies of the transits from each exit of `a` to
        each entry of `b` (those not yet known in one energy evaluation)."""
        keys = [(shapely.normalize(a.polygon).wkb, shapely.normalize(b.polygon).wkb)
                for a, b in pairs]
        todo = {k: ab for k, ab in zip(keys, pairs) if k not in self._transits}
        if todo:
            m = self.forecast
            src, dst, shapes = [], [], []
            for a, b in todo.values():
                exits = np.array([p.xyz[-1] for p in a.patterns])
                entries = np.array([p.xyz[0] for p in b.patterns])
                src.append(np.repeat(exits, len(entries), axis=0))
                dst.append(np.tile(entries, (len(exits), 1)))
                shapes.append((len(exits), len(entries)))
            src, dst = np.vstack(src), np.vstack(dst)
            clear = segments_clear(self.field, src, dst)
            legs_a, legs_b, owner = [], [], []
            for i in range(len(src)):
                route = (np.array([src[i], dst[i]]) if clear[i]
                         else m.route(src[i], dst[i], False))
                legs_a.append(route[:-1])
                legs_b.append(route[1:])
                owner.append(np.full(len(route) - 1, i))
            wh = m.segments_wh(np.vstack(legs_a), np.vstack(legs_b))[:, 0]
            out = np.zeros(len(src))
            np.add.at(out, np.concatenate(owner), wh)
            start = 0
            for k, (ka, kb) in zip(todo, shapes):
                self._transits[k] = out[start:start + ka * kb].reshape(ka, kb)
                start += ka * kb
        return [self._transits[k] for k in keys]


def _clipped(lines: list[list[np.ndarray]], polygon: Polygon) -> list[list[np.ndarray]]:
    """`lanes`' lines cut to the pieces inside `polygon` (longer than EDGE_INSET_M), each
    piece ordered along its line as before."""
    out = []
    for line in lines:
        pieces = []
        for seg in line:
            cut = LineString(seg).intersection(polygon)
            u = (seg[1] - seg[0]) / np.linalg.norm(seg[1] - seg[0])
            for g in getattr(cut, "geoms", [cut]):
                if g.geom_type != "LineString" or g.length <= EDGE_INSET_M:
                    continue
                ends = np.asarray(g.coords)[[0, -1]]
                pieces.append(ends if (ends[1] - ends[0]) @ u > 0 else ends[::-1])
        pieces.sort(key=lambda p: float(p[0] @ u) if len(pieces) else 0.0)
        if pieces:
            out.append(pieces)
    return out


def _four_starts(model: FlightModel, lines, angle_deg: float, count: int,
                 altitude_m: float
                 ) -> list[tuple[SweepPattern, np.ndarray, np.ndarray]]:
    """The lawnmower over `lines` from each of its four starts (`STARTS`): two laid out
    (`lane_path`), the other two the same paths flown backwards."""
    out = {}
    for rev in (False, True):
        xyz, cam = lane_path(model, lines, False, rev, altitude_m)
        out[False, rev] = (xyz, cam)
        # backwards: from the last line's end; its first line is flown reversed when the
        # forward path flew the last line forward
        last_forward = ((len(lines) - 1) % 2 == 0) != rev
        out[True, last_forward] = (xyz[::-1].copy(), cam[::-1].copy())
    return [(SweepPattern(angle_deg, far, rev, count), *out[far, rev]) for far, rev in STARTS]


def _last_direction(xyz: np.ndarray) -> np.ndarray | None:
    d = xyz[-1, :2] - xyz[-2, :2]
    n = float(np.hypot(*d))
    return d / n if n > 0 else None


# -- 3. order --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Order:
    """Cells and the pattern of each in flight order, its energy (Wh, forecast, unsplit,
    no yaws at the joins), how it was found (`exact`: Held–Karp) and the least energy of
    any order (the bound it proves; the first order meets it)."""

    cells: tuple[int, ...]
    patterns: tuple[int, ...]
    energy_wh: float
    solver: str
    bound_wh: float


def order_cells(planner: CellPlanner, cells: list[Cell], count: int = 1,
                only: list[tuple[int, ...] | None] | None = None) -> list[Order]:
    """The `count` cheapest orders of `cells` (flying, per cell, only the patterns `only`
    names: None, all of them), exactly (Held–Karp): the cheapest order ending at each
    pattern, best first."""
    keep = [np.arange(len(c.patterns)) if only is None or only[i] is None
            else np.asarray(only[i]) for i, c in enumerate(cells)]
    sizes = [len(k) for k in keep]
    owner = np.repeat(np.arange(len(cells)), sizes)
    first = np.cumsum([0] + sizes[:-1])
    w = np.concatenate([[c.patterns[k].energy_wh for k in ks] for c, ks in zip(cells, keep)])
    out_wh = np.concatenate([planner.ends(c)[0][ks] for c, ks in zip(cells, keep)])
    back_wh = np.concatenate([planner.ends(c)[1][ks] for c, ks in zip(cells, keep)])
    total = len(w)
    hop = np.full((total, total), math.inf)
    pairs = [(i, j) for i in range(len(cells)) for j in range(len(cells)) if i != j]
    for (i, j), block in zip(pairs, planner.transits([(cells[i], cells[j]) for i, j in pairs])):
        hop[first[i]:first[i] + sizes[i], first[j]:first[j] + sizes[j]] = \
            block[np.ix_(keep[i], keep[j])]
    orders = order_exact(owner, first, sizes, w, out_wh, back_wh, hop, count)
    return [dataclasses.replace(o, patterns=tuple(int(keep[c][p]) for c, p in
                                                  zip(o.cells, o.patterns)))
            for o in orders]


def order_exact(owner, first, sizes, w, out_wh, back_wh, hop, count) -> list[Order]:
    """Held–Karp over (cells flown, pattern flown last): f[S][q] the least energy from home
    through the cells S ending with pattern q."""
    n = len(sizes)
    total = len(w)
    full = (1 << n) - 1
    f = np.full((1 << n, total), math.inf)
    parent = np.full((1 << n, total), -1, int)
    for q in range(total):
        f[1 << owner[q], q] = out_wh[q] + w[q]
    members = [np.arange(first[j], first[j] + sizes[j]) for j in range(n)]
    for mask in range(1, full):
        fm = f[mask]
        rows = np.concatenate([members[j] for j in range(n) if mask >> j & 1])
        cand = fm[rows, None] + hop[rows]
        prev = np.argmin(cand, axis=0)
        best = cand[prev, np.arange(total)]
        for j in range(n):
            if mask >> j & 1:
                continue
            q = members[j]
            nm = mask | (1 << j)
            val = best[q] + w[q]
            better = val < f[nm, q]
            f[nm, q[better]] = val[better]
            parent[nm, q[better]] = rows[prev[q[better]]]
    ends = f[full] + back_wh
    out = []
    for q in np.argsort(ends, kind="stable")[:count]:
        if not math.isfinite(ends[q]):
            break
        seq, mask, p = [], full, int(q)
        while p >= 0:
            seq.append(p)
            p, mask = int(parent[mask, p]), mask ^ (1 << owner[p])
        seq.reverse()
        out.append(Order(tuple(int(owner[p]) for p in seq),
                         tuple(int(p - first[owner[p]]) for p in seq), float(ends[q]),
                         "exact", float(ends.min())))
    return out
