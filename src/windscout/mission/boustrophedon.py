"""Step 1 of a survey in cells (`mission.decompose`): the field cut into cells.

For a cut direction, the trapezoidal decomposition of where lanes run (`Field.flyable`): a
cut along the direction through every vertex, as far as the area reaches on either side
(`trapezoids`: convex cells). Trapezoids that meet along the whole of a cut are joined
(`boustrophedon_cells`, Choset's boustrophedon decomposition): every line along the cut
direction crosses a cell in one piece. A cell smaller than a given area (a lane spacing
squared), or one too many, joins the neighbour it shares the most boundary with
(`shared_boundary_m`; joined cells are one polygon, `union_cell`). The cut directions tried
(`cut_directions`): the single-heading plan's lane direction and the directions of the longest
edges at reflex corners (the sides of a notch, of a hole).

Geometry only (shapely, metres in the field's frame): no energy and no wind.
"""

from __future__ import annotations

import math

import numpy as np
from shapely import affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import polygonize, unary_union

from windscout.mission.field import Field, polygons_of

# Cut directions tried: the single-heading plan's lane direction and at most this many more.
CUT_DIRECTIONS = 2
# Vertices of a cut direction's levels closer than this (m) are one cut (rotation round-off).
SNAP_M = 1e-6


def _rings(poly: Polygon) -> list[np.ndarray]:
    """(k, 2) vertices of the exterior and each hole, open, interior on the left."""
    poly = orient(poly, 1.0)
    return [np.asarray(r.coords)[:-1] for r in [poly.exterior, *poly.interiors]]


def _snapped(poly: Polygon) -> Polygon:
    """`poly` with vertex heights (y) within SNAP_M of each other made equal."""
    rings = _rings(poly)
    ys = np.sort(np.concatenate([r[:, 1] for r in rings]))
    levels = [ys[0]]
    for y in ys[1:]:
        if y - levels[-1] > SNAP_M:
            levels.append(y)
    levels = np.asarray(levels)

    def snap(r: np.ndarray) -> np.ndarray:
        k = np.clip(np.searchsorted(levels, r[:, 1] + SNAP_M, side="right") - 1, 0,
                    len(levels) - 1)
        return np.column_stack([r[:, 0], levels[k]])

    out = Polygon(snap(rings[0]), [snap(r) for r in rings[1:]])
    return out if out.is_valid else poly


def trapezoids(poly: Polygon) -> list[Polygon]:
    """The trapezoidal decomposition of `poly` with horizontal cuts: through every vertex,
    the piece of its horizontal line inside `poly` that touches it (convex cells)."""
    poly = _snapped(poly)
    x0, _, x1, _ = poly.bounds
    verts = np.vstack(_rings(poly))
    cuts = []
    for y in np.unique(verts[:, 1]):
        xs = verts[verts[:, 1] == y, 0]
        line = LineString([(x0 - 1.0, y), (x1 + 1.0, y)]).intersection(poly)
        for piece in getattr(line, "geoms", [line]):
            if piece.geom_type != "LineString" or piece.length <= 0:
                continue
            a, b = sorted(p[0] for p in piece.coords)[::len(piece.coords) - 1]
            if np.any((xs >= a - 1e-7) & (xs <= b + 1e-7)):
                cuts.append(LineString([(a - 1e-6, y), (b + 1e-6, y)]))
    faces = polygonize(unary_union([poly.boundary, *cuts]))
    return [f for f in getattr(faces, "geoms", faces)
            if f.area > 0 and poly.contains(f.representative_point())]


def _side_m(face: Polygon, top: bool) -> tuple[float, float]:
    """(height, length) of a trapezoid's top (or bottom) side: the extent of its vertices at
    that height (0 where it ends in a point)."""
    xy = np.asarray(face.exterior.coords)
    y = xy[:, 1].max() if top else xy[:, 1].min()
    xs = xy[np.abs(xy[:, 1] - y) <= 1e-6, 0]
    return float(y), float(xs.max() - xs.min())


class _Groups:
    """Union-find over cell indices."""

    def __init__(self, n: int):
        self.up = list(range(n))

    def find(self, i: int) -> int:
        while self.up[i] != i:
            self.up[i] = self.up[self.up[i]]
            i = self.up[i]
        return i

    def join(self, i: int, j: int) -> None:
        self.up[self.find(i)] = self.find(j)


def shared_boundary_m(a: Polygon, b: Polygon) -> float:
    """Length (m) of the boundary two cells share."""
    return float(a.boundary.intersection(b.boundary).length)


def boustrophedon_cells(area, angle_deg: float, min_area_m2: float = 0.0,
                        max_cells: int | None = None) -> list[Polygon]:
    """`area` (a Polygon or MultiPolygon, m) cut along the direction `angle_deg` (ccw from
    east) into cells every line along that direction crosses in one piece: its trapezoids
    joined across every cut they meet along its whole length; then the smallest cell joined
    to the neighbour it shares the most boundary with while one is smaller than
    `min_area_m2` or there are more than `max_cells` (those cells may break some lines)."""
    turned = affinity.rotate(area, -angle_deg, origin=(0, 0))
    cells: list[Polygon] = []
    for poly in polygons_of(turned):
        faces = trapezoids(poly)
        groups = _Groups(len(faces))
        tops = [_side_m(f, True) for f in faces]
        bottoms = [_side_m(f, False) for f in faces]
        for i, fi in enumerate(faces):
            for j, fj in enumerate(faces):
                if i == j or abs(tops[i][0] - bottoms[j][0]) > 1e-6 or tops[i][1] <= 1e-6:
                    continue
                shared = shared_boundary_m(fi, fj)
                if abs(shared - tops[i][1]) < 1e-6 and abs(shared - bottoms[j][1]) < 1e-6:
                    groups.join(i, j)
        joined: dict[int, list[Polygon]] = {}
        for i, f in enumerate(faces):
            joined.setdefault(groups.find(i), []).append(f)
        cells.extend(union_cell(fs) for fs in joined.values())
    cells = _merge_small(cells, min_area_m2, max_cells)
    return [affinity.rotate(c, angle_deg, origin=(0, 0)) for c in cells]


def union_cell(parts: list[Polygon]) -> Polygon:
    """The cells `parts` joined into one polygon (the largest piece where they touch only at
    a point)."""
    u = unary_union(parts)
    if u.geom_type != "Polygon":  # touching only at a point: keep the largest piece whole
        u = u.buffer(0)
    return u if u.geom_type == "Polygon" else max(polygons_of(u), key=lambda p: p.area)


def _merge_small(cells: list[Polygon], min_area_m2: float, max_cells: int | None
                 ) -> list[Polygon]:
    cells = list(cells)
    while len(cells) > 1:
        many = max_cells is not None and len(cells) > max_cells
        small = [i for i, c in enumerate(cells) if c.area < min_area_m2 or many]
        joins = [(cells[i].area, -length, i, j) for i in small
                 for j, c in enumerate(cells) if j != i
                 for length in [shared_boundary_m(cells[i], c)] if length > 1e-6]
        if not joins:
            break
        _, _, i, j = min(joins)
        merged = union_cell([cells[i], cells[j]])
        cells = [c for k, c in enumerate(cells) if k not in (i, j)] + [merged]
    return cells


def cut_directions(field: Field, lane_deg: float, count: int = CUT_DIRECTIONS) -> list[float]:
    """Cut directions (deg ccw from east, [0, 180)) to try: `lane_deg` first, then up to
    `count` directions of the edges at reflex corners of `field.flyable` (every corner of a
    hole is one), longest first (edges within 2° summed), at least 5° apart."""
    weight: dict[float, float] = {}
    for poly in polygons_of(field.flyable):
        for ring in _rings(poly):
            d_in = ring - np.roll(ring, 1, axis=0)  # edge into each vertex
            d_out = np.roll(ring, -1, axis=0) - ring
            reflex = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0] < 0
            for d in (d_in[reflex], d_out[reflex]):
                for (dx, dy) in d:
                    a = round(math.degrees(math.atan2(dy, dx)) % 180.0, 6)
                    weight[a] = weight.get(a, 0.0) + math.hypot(dx, dy)

    def close(a: float, b: float, tol: float) -> bool:
        return min(abs(a - b), 180.0 - abs(a - b)) <= tol

    summed = {a: sum(w for b, w in weight.items() if close(a, b, 2.0)) for a in weight}
    out = [float(lane_deg) % 180.0]
    for a in sorted(summed, key=lambda a: (-summed[a], a)):
        if len(out) > count:
            break
        if all(not close(a, b, 5.0) for b in out):
            out.append(a)
    return out
