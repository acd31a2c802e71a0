"""`best-sweep`: the lawnmower at the heading and start the wind-aware energy model finds
cheapest.

Lanes are parallel lines `spacing_m` apart across the field, clipped to where survey lanes may
run (`Field.flyable`) and stopped `EDGE_INSET_M` short of its edge, flown back and forth; the
connections between lanes go around the no-fly areas. The spacing is the camera footprint
across the track at the altitude times (1 − side overlap); the camera triggers every footprint
length along the track times (1 − forward overlap). The camera is the paper's (docs/model.md §3,
`ScenarioConfig().camera`: 256 × 144 px, 90° horizontal field of view, footprint 2h × 1.125h),
its image width across the track (a gimbal yawed with the drone).

How many lanes: the fewest whose footprints span the field's width across them
(`lane_counts`), or one more — the other parity, so that the last lane ends at the other end
of the field (the way home can then be short or downwind) and the outer lanes run closer to
the edge.

The search tries every heading `HEADING_STEP_DEG` apart, the field's edge directions, the
exact direction of least width (`min_width_angles_deg`, from the convex hull) and the wind's
axis, each with both lane counts and four starts (first lane at either side, flown either
way), and ranks them by the energy of the whole path from home to home split into sorties
with straight ways home and back out (`split_estimates_wh`; the energies are those of
`FlightModel`, the one energy model `score` uses). Around the `REFINE_ANGLES` best headings
it searches finer, in steps of `REFINE_STEPS_DEG` (down to 0.1°). It then splits the
`FINALISTS` best patterns into sorties exactly (`split_sorties`) and keeps the one with the
least total energy, transits to and from home of every sortie included. Either lane count
spans the field's width with the footprint, so the choice trades no coverage across the lanes
for energy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity

from windscout.errors import WindscoutError
from windscout.mission.field import Field, segments_clear
from windscout.mission.sorties import CUT_TOLERANCE_WH, FlightModel, Sortie, split_sorties
from windscout.physics.frames import wind_axis_deg
from windscout.vision.camera import PinholeCamera

HEADING_STEP_DEG = 5.0
# The local search around the best headings: each step tries +-1 and +-2 steps around the
# REFINE_ANGLES best headings found so far (at least 2.5 steps apart).
REFINE_STEPS_DEG = (1.0, 0.25, 0.1)
REFINE_ANGLES = 3
EDGE_INSET_M = 1.0
FINALISTS = 8
# The ranking's sorties are cut at one of this many points per leg.
CUT_SAMPLES = 16
# (from_far_side, first_reversed): the four starts of a lawnmower.
STARTS = ((False, False), (False, True), (True, False), (True, True))
# More lanes than this is a field too large for one plan (the grid limit of a sweep).
MAX_LANES = 2000


def paper_camera() -> PinholeCamera:
    """The scenario config's camera (docs/model.md §3)."""
    from windscout.config import ScenarioConfig

    cam = ScenarioConfig.model_fields["camera"].default
    return PinholeCamera(width_px=cam.width_px, height_px=cam.height_px, hfov_deg=cam.hfov_deg)


def check_overlap(value: float, option: str) -> float:
    if not (math.isfinite(value) and 0.0 <= value < 1.0):
        raise WindscoutError(f"{option} {value:g}: allowed 0 <= overlap < 1 (a fraction)")
    return float(value)


def check_altitude(value: float) -> float:
    if not (math.isfinite(value) and 0.0 < value <= 500.0):
        raise WindscoutError(f"--altitude {value:g}: allowed 0 < altitude <= 500 m above home")
    return float(value)


def lane_spacing_m(altitude_m: float, side_overlap: float, camera: PinholeCamera) -> float:
    """Distance between lanes (m): the footprint across the track times (1 − overlap)."""
    return camera.footprint_m(altitude_m)[0] * (1.0 - side_overlap)


def trigger_distance_m(altitude_m: float, forward_overlap: float,
                       camera: PinholeCamera) -> float:
    """Distance between photos (m): the footprint along the track times (1 − overlap)."""
    return camera.footprint_m(altitude_m)[1] * (1.0 - forward_overlap)


def lane_counts(width_m: float, spacing_m: float, footprint_m: float) -> tuple[int, int]:
    """(fewest, fewest + 1) lanes across a width (m): the fewest lanes `spacing_m` apart whose
    footprints (`footprint_m` wide across the track) span `width_m`, and one more."""
    if footprint_m <= 0 or spacing_m <= 0:
        raise WindscoutError(f"lane spacing {spacing_m:g} m and footprint {footprint_m:g} m "
                             "must be positive; check the altitude and the camera")
    fewest = 1 + max(0, math.ceil((width_m - footprint_m) / spacing_m - 1e-9))
    return fewest, fewest + 1


def lane_width_m(field: Field, angle_deg: float) -> float:
    """The width (m) of where lanes run across the direction `angle_deg` (ccw from east)."""
    _, y0, _, y1 = affinity.rotate(field.flyable, -angle_deg, origin=(0, 0)).bounds
    return y1 - y0


def min_width_angles_deg(field: Field) -> list[float]:
    """Lane directions (deg ccw from east, [0, 180)) across which where lanes run
    (`Field.flyable`) is narrowest: exactly, since a convex polygon's least width is
    attained with a side of its hull flush against one of the two parallel lines
    (rotating calipers); the directions of every hull edge within 1 mm of the least."""
    hull = field.flyable.convex_hull
    if hull.geom_type != "Polygon":
        return []
    xy = np.asarray(hull.exterior.coords)
    d = np.diff(xy, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    d, length = d[length > 1e-9], length[length > 1e-9]
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / length[:, None]
    # the width across each edge's normal, a block of edges at a time: (vertices, edges)
    # whole would be 800 MB for a hull of 10 000 vertices
    width = np.concatenate([np.ptp(xy[:-1] @ normal[i:i + 256].T, axis=0)
                            for i in range(0, len(normal), 256)])
    best = np.flatnonzero(width <= width.min() + 1e-3)
    return sorted({float(np.degrees(np.arctan2(d[k, 1], d[k, 0])) % 180.0) for k in best})


def lanes(field: Field, angle_deg: float, spacing_m: float,
          count: int | None = None) -> list[list[np.ndarray]]:
    """Lane segments along direction `angle_deg` (counter-clockwise from east): a list per
    line, across the field in order, each of (2, 2) segments (m) ordered along the line.
    `count` lines are spread evenly across the field's width (default: one per `spacing_m`
    of the width, rounded up); a line that crosses no flyable ground is left out."""
    area = affinity.rotate(field.flyable, -angle_deg, origin=(0, 0))
    x0, y0, x1, y1 = area.bounds
    n = max(1, math.ceil((y1 - y0) / spacing_m)) if count is None else int(count)
    if n > MAX_LANES:
        raise WindscoutError(f"the field needs {n} lanes at {spacing_m:.1f} m spacing, more than "
                             f"{MAX_LANES}; fly higher, lower the overlap or split the field")
    if n < 1:
        raise WindscoutError(f"a sweep needs at least one lane, got {n}")
    offset = y0 + ((y1 - y0) - (n - 1) * spacing_m) / 2
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    rot = np.array([[c, -s], [s, c]])
    ys = offset + spacing_m * np.arange(n)
    lines = shapely.linestrings(np.stack([np.column_stack([np.full(n, x0 - 1), ys]),
                                          np.column_stack([np.full(n, x1 + 1), ys])], axis=1))
    out = []
    for y, cut in zip(ys, shapely.intersection(lines, area)):
        parts = [g for g in getattr(cut, "geoms", [cut])
                 if g.geom_type == "LineString" and not g.is_empty]
        segs = []
        for g in parts:
            xs = sorted(p[0] for p in g.coords)
            a, b = xs[0] + EDGE_INSET_M, xs[-1] - EDGE_INSET_M
            if b - a < 2 * EDGE_INSET_M:
                continue
            segs.append((a, b))
        segs.sort()
        out.append([np.array([[a, y], [b, y]]) @ rot.T for a, b in segs])
    return [line for line in out if line]


@dataclass(frozen=True)
class SweepPattern:
    """A lawnmower: lane direction (deg ccw from east), which side it starts and which way,
    and how many lanes across the field (None: `lanes`' default, one per spacing)."""

    angle_deg: float
    from_far_side: bool
    first_reversed: bool
    lanes: int | None = None


def sweep_path(model: FlightModel, pattern: SweepPattern, spacing_m: float,
               altitude_m: float, lines: list[list[np.ndarray]] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) the whole survey from home to home and (n-1,) camera flags (on along lanes)."""
    if lines is None:
        lines = lanes(model.field, pattern.angle_deg, spacing_m, pattern.lanes)
    xyz, cams = lane_path(model, lines, pattern.from_far_side, pattern.first_reversed,
                          altitude_m)
    home = model.home
    out = model.route(np.array([*home[:2], altitude_m]), xyz[0])
    ret = model.return_path(xyz[-1])
    return (np.vstack([home[None], out, xyz[1:], ret[1:]]),
            np.r_[np.zeros(len(out), bool), cams, np.zeros(len(ret) - 1, bool)])


def lane_path(model: FlightModel, lines: list[list[np.ndarray]], from_far_side: bool,
              first_reversed: bool, altitude_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) the lawnmower over `lines` (`lanes`' lists of segments) at `altitude_m`, from
    the first lane's start to the last lane's end, and (n-1,) camera flags (on along lanes):
    the lines in order (from the far side: reversed), flown back and forth (the first one
    reversed: `first_reversed`), the connections around the no-fly areas."""
    if from_far_side:
        lines = lines[::-1]
    segs = []
    for k, line in enumerate(lines):
        forward = (k % 2 == 0) != first_reversed
        order = line if forward else [seg[::-1] for seg in line[::-1]]
        segs.extend(order)
    if not segs:
        raise WindscoutError("no survey lane fits in the field at this spacing; fly lower or "
                             "raise the overlap")
    z = altitude_m
    starts = np.array([seg[0] for seg in segs])
    ends = np.array([seg[1] for seg in segs])
    clear = segments_clear(model.field, ends[:-1], starts[1:])
    cur = np.array([*starts[0], z])
    pts = [cur[None]]
    cams: list[bool] = []
    for k in range(len(segs)):
        a = np.array([*starts[k], z])
        if k > 0 and clear[k - 1]:
            pts.append(a[None])
            cams.append(False)
        elif k > 0:
            route = model.route(cur, a, False)
            pts.append(route[1:])
            cams.extend([False] * (len(route) - 1))
        cur = np.array([*ends[k], z])
        pts.append(cur[None])
        cams.append(True)
    return np.vstack(pts), np.array(cams, bool)


@dataclass(frozen=True)
class SweepPlan:
    pattern: SweepPattern
    xyz: np.ndarray
    camera: np.ndarray
    sorties: list[Sortie]
    energy_wh: float
    candidates: int


def candidate_angles(field: Field, wind_vector: np.ndarray, step_deg: float | None = None,
                     edges: int = 8, first: tuple[float, ...] = (), apart_deg: float = 0.25
                     ) -> list[float]:
    """Lane directions to try (deg ccw from east, [0, 180)): `first`, every `step_deg`
    (default HEADING_STEP_DEG), the `edges` longest edges, the directions of least width
    and the wind's axis, without those within `apart_deg` of one before."""
    step = HEADING_STEP_DEG if step_deg is None else step_deg
    angles = [*first, *np.arange(0.0, 180.0, step)]
    angles += list(field.edge_headings_deg()[:edges])
    angles += min_width_angles_deg(field)
    axis = wind_axis_deg(wind_vector)
    if axis is not None:
        angles.append(axis)
    out: list[float] = []
    for a in angles:
        if all(min(abs(a - b), 180 - abs(a - b)) > apart_deg for b in out):
            out.append(float(a))
    return out


def paths_legs_wh(model: FlightModel, paths: list[np.ndarray]) -> list[np.ndarray]:
    """(n-1, m) each path's leg energies (Wh, turns included), the legs of all of them in one
    evaluation when the vehicle's turns are free."""
    if model.turns_cost:
        return [model.path_legs_wh(xyz) for xyz in paths]
    legs = model.segments_wh(np.vstack([p[:-1] for p in paths]),
                             np.vstack([p[1:] for p in paths]))
    return np.split(legs, np.cumsum([len(p) - 1 for p in paths[:-1]]))


def _home_legs_wh(model: FlightModel, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k, m) energies (Wh) of flying straight home from each of the (k, 3) points and down,
    and of climbing at home and flying straight out to them (one energy evaluation)."""
    k = len(pts)
    above = np.column_stack([np.tile(model.field.home_xy, (k, 1)), pts[:, 2]])
    ground = np.column_stack([above[:, :2], np.zeros(k)])
    e = model.segments_wh(np.vstack([pts, above, ground, above]),
                          np.vstack([above, ground, above, pts]))
    return e[:k] + e[k:2 * k], e[2 * k:3 * k] + e[3 * k:]


def split_estimates_wh(model: FlightModel, paths: list[np.ndarray]) -> list[float]:
    """Forecast energy (Wh) of each (n, 3) path from home to home split into sorties, as
    `split_sorties` flies it but with straight ways home and back out, and each cut found
    to 1/`CUT_SAMPLES` of its leg (the ranking before the exact split of the finalists).
    A path that needs no split gets its exact energy. The cuts of every path are found
    together, one sortie at a time."""
    budget = model.budget_wh - CUT_TOLERANCE_WH
    back, _ = _home_legs_wh(model, np.vstack(paths))
    firsts = np.cumsum([0] + [len(p) for p in paths[:-1]])
    ts = np.linspace(0.0, 1.0, CUT_SAMPLES + 1)
    legs_all = paths_legs_wh(model, paths)
    cums = [np.vstack([np.zeros((1, model.m)), np.cumsum(legs, axis=0)]) for legs in legs_all]
    total = np.zeros(len(paths))
    # Per path: its sortie starts at fraction cut_t of leg cut_i, after the outbound `extra`
    # (Wh), where the path's energy so far is at_wh.
    state = {j: (0, -1.0, np.zeros(model.m), np.zeros(model.m)) for j in range(len(paths))}
    while state:
        cuts = []  # (path, leg, fractions)
        for j, (cut_i, cut_t, at_wh, extra) in list(state.items()):
            cum, b = cums[j], back[firsts[j]:firsts[j] + len(cums[j])]
            need = (cum[cut_i + 1:] - at_wh + extra + b[cut_i + 1:]).max(axis=1)
            over = np.flatnonzero(need > budget)
            if not len(over):
                total[j] += cum[-1, 0] - at_wh[0] + extra[0]
                del state[j]
                continue
            i = cut_i + int(over[0])  # the leg i -> i + 1 cannot be flown to its end
            cuts.append((j, i, ts[ts > cut_t] if i == cut_i else ts))
        if not cuts:
            break
        pts = np.vstack([paths[j][i] + t[:, None] * (paths[j][i + 1] - paths[j][i])
                         for j, i, t in cuts])
        pb, po = _home_legs_wh(model, pts)
        row = 0
        for j, i, t in cuts:
            cut_i, cut_t, at_wh, extra = state[j]
            legs, cum = legs_all[j], cums[j]
            spent = cum[i] + t[:, None] * legs[i] - at_wh + extra
            ok = np.flatnonzero((spent + pb[row:row + len(t)]).max(axis=1) <= budget)
            if not len(ok):  # a fresh battery gets no further: the exact split decides
                total[j] = math.inf
                del state[j]
            else:
                k = ok[-1]
                total[j] += spent[k, 0] + pb[row + k, 0]
                state[j] = (i, float(t[k]), cum[i] + t[k] * legs[i], po[row + k])
            row += len(t)
    return [float(v) for v in total]


def best_sweep(model: FlightModel, altitude_m: float, spacing_m: float,
               footprint_m: float | None = None) -> SweepPlan:
    """The cheapest lawnmower over `model.field` (see the module docstring); `footprint_m`:
    the camera's footprint across the track (m; default the paper camera's at altitude_m)."""
    if footprint_m is None:
        footprint_m = paper_camera().footprint_m(altitude_m)[0]
    ranked: list[list] = []  # [estimated energy Wh, order, pattern, xyz, camera]
    tried: set[tuple] = set()  # (angle, starts, which lane count)

    def evaluate(angles, starts=STARTS, counts=None) -> None:
        batch = []
        for angle in angles:
            angle = float(angle) % 180.0
            key = (round(angle, 6), starts, counts)
            if key in tried:
                continue
            tried.add(key)
            fewest = lane_counts(lane_width_m(model.field, angle), spacing_m, footprint_m)
            for count in fewest if counts is None else (fewest[counts],):
                lines = lanes(model.field, angle, spacing_m, count)
                if not lines:
                    continue
                for far, rev in starts:
                    pattern = SweepPattern(angle, far, rev, count)
                    xyz, cam = sweep_path(model, pattern, spacing_m, altitude_m, lines)
                    batch.append([0.0, len(ranked) + len(batch), pattern, xyz, cam])
        if batch:
            for r, energy in zip(batch, split_estimates_wh(model, [r[3] for r in batch])):
                r[0] = energy
            ranked.extend(batch)
            ranked.sort(key=lambda r: (r[0], r[1]))

    evaluate(candidate_angles(model.field, model.wind_at(altitude_m)[0]))
    if not ranked:
        raise WindscoutError("no survey lane fits in the field at this spacing; fly lower or "
                             "raise the overlap")
    for step in REFINE_STEPS_DEG:
        centres: list[SweepPattern] = []
        for r in ranked:
            a = r[2].angle_deg
            if all(min(abs(a - c.angle_deg), 180 - abs(a - c.angle_deg)) > 2.5 * step
                   for c in centres):
                centres.append(r[2])
            if len(centres) == REFINE_ANGLES:
                break
        for c in centres:  # the centre's start and parity (the fewest lanes or one more)
            fewest = lane_counts(lane_width_m(model.field, c.angle_deg), spacing_m,
                                 footprint_m)[0]
            evaluate([c.angle_deg + k * step for k in (-2, -1, 1, 2)],
                     ((c.from_far_side, c.first_reversed),), int(c.lanes != fewest))
    best = None
    for _, _, pattern, xyz, cam in ranked[:FINALISTS]:
        sorties = split_sorties(model, xyz, cam)
        total = float(sum(model.path_wh(s.xyz)[0] for s in sorties))
        if best is None or (total, len(sorties)) < best[:2]:
            best = (total, len(sorties), pattern, xyz, cam, sorties)
    total, _, pattern, xyz, cam, sorties = best
    return SweepPlan(pattern, xyz, cam, sorties, total, len(ranked))
