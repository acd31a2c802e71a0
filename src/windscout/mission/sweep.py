"""`best-sweep`: the lawnmower at the heading and start the wind-aware energy model finds
cheapest.

Lanes are parallel lines `spacing_m` apart across the field, clipped to where survey lanes may
run (`Field.flyable`) and stopped `EDGE_INSET_M` short of its edge, flown back and forth; the
connections between lanes go around the no-fly areas. The spacing is the camera footprint
across the track at the altitude times (1 − side overlap); the camera triggers every footprint
length along the track times (1 − forward overlap). The camera is the paper's (SPEC §3,
`ScenarioConfig().camera`: 256 × 144 px, 90° horizontal field of view, footprint 2h × 1.125h),
its image width across the track (a gimbal yawed with the drone).

The search tries every heading `HEADING_STEP_DEG` apart, the field's edge directions and the
wind's axis, each with four starts (first lane at either side, flown either way), ranks them by
the energy of the whole path, then splits the `FINALISTS` best into sorties and keeps the one
with the least total energy (transits to and from home of every sortie included).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity

from windscout.errors import WindscoutError
from windscout.mission.field import Field, segments_clear
from windscout.mission.sorties import FlightModel, Sortie, split_sorties
from windscout.vision.camera import PinholeCamera

HEADING_STEP_DEG = 5.0
EDGE_INSET_M = 1.0
FINALISTS = 6
# More lanes than this is a field too large for one plan (the grid limit of a sweep).
MAX_LANES = 2000


def paper_camera() -> PinholeCamera:
    """The scenario config's camera (SPEC §3)."""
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


def lanes(field: Field, angle_deg: float, spacing_m: float) -> list[list[np.ndarray]]:
    """Lane segments along direction `angle_deg` (counter-clockwise from east): a list per
    line, across the field in order, each of (2, 2) segments (m) ordered along the line."""
    area = affinity.rotate(field.flyable, -angle_deg, origin=(0, 0))
    x0, y0, x1, y1 = area.bounds
    n = max(1, math.ceil((y1 - y0) / spacing_m))
    if n > MAX_LANES:
        raise WindscoutError(f"the field needs {n} lanes at {spacing_m:.1f} m spacing, more than "
                             f"{MAX_LANES}; fly higher, lower the overlap or split the field")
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
    """A lawnmower: lane direction (deg ccw from east), which side it starts and which way."""

    angle_deg: float
    from_far_side: bool
    first_reversed: bool


def sweep_path(model: FlightModel, pattern: SweepPattern, spacing_m: float,
               altitude_m: float, lines: list[list[np.ndarray]] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) the whole survey from home to home and (n-1,) camera flags (on along lanes)."""
    if lines is None:
        lines = lanes(model.field, pattern.angle_deg, spacing_m)
    if pattern.from_far_side:
        lines = lines[::-1]
    segs = []
    for k, line in enumerate(lines):
        forward = (k % 2 == 0) != pattern.first_reversed
        order = line if forward else [seg[::-1] for seg in line[::-1]]
        segs.extend(order)
    if not segs:
        raise WindscoutError("no survey lane fits in the field at this spacing; fly lower or "
                             "raise the overlap")
    z = altitude_m
    home = model.home
    starts = np.array([seg[0] for seg in segs])
    ends = np.array([seg[1] for seg in segs])
    froms = np.vstack([home[None, :2], ends[:-1]])
    clear = segments_clear(model.field, froms, starts)
    pts = [home[None], np.array([[*home[:2], z]])]
    cams = [False]
    cur = np.array([*home[:2], z])
    for k in range(len(segs)):
        a = np.array([*starts[k], z])
        if clear[k]:
            pts.append(a[None])
            cams.append(False)
        else:
            route = model.route(cur, a, False)
            pts.append(route[1:])
            cams.extend([False] * (len(route) - 1))
        cur = np.array([*ends[k], z])
        pts.append(cur[None])
        cams.append(True)
    ret = model.return_path(cur)
    pts.append(ret[1:])
    cams.extend([False] * (len(ret) - 1))
    return np.vstack(pts), np.array(cams, bool)


@dataclass(frozen=True)
class SweepPlan:
    pattern: SweepPattern
    xyz: np.ndarray
    camera: np.ndarray
    sorties: list[Sortie]
    energy_wh: float
    candidates: int


def candidate_angles(field: Field, wind_vector: np.ndarray) -> list[float]:
    """Lane directions to try (deg ccw from east, [0, 180)): every HEADING_STEP_DEG, the
    eight longest edges and the wind's axis, without near-duplicates."""
    angles = list(np.arange(0.0, 180.0, HEADING_STEP_DEG))
    angles += list(field.edge_headings_deg()[:8])
    if np.hypot(*wind_vector) > 0:
        angles.append(math.degrees(math.atan2(wind_vector[1], wind_vector[0])) % 180.0)
    out: list[float] = []
    for a in angles:
        if all(min(abs(a - b), 180 - abs(a - b)) > 0.25 for b in out):
            out.append(float(a))
    return out


def _paths_wh(model: FlightModel, paths: list[np.ndarray]) -> list[float]:
    """Forecast energy (Wh) of each path, the legs of all of them in one evaluation."""
    if model.vehicle.turn_wh_per_90deg > 0:
        return [float(model.path_wh(xyz)[0]) for xyz in paths]
    legs = model.segments_wh(np.vstack([p[:-1] for p in paths]),
                             np.vstack([p[1:] for p in paths]))[:, 0]
    starts = np.cumsum([0] + [len(p) - 1 for p in paths[:-1]])
    return [float(v) for v in np.add.reduceat(legs, starts)]


def best_sweep(model: FlightModel, altitude_m: float, spacing_m: float) -> SweepPlan:
    """The cheapest lawnmower over `model.field` (see the module docstring)."""
    ranked = []
    tried = 0
    for angle in candidate_angles(model.field, model.wind_at(altitude_m)[0]):
        lines = lanes(model.field, angle, spacing_m)
        if not lines:
            continue
        for far in (False, True):
            for rev in (False, True):
                pattern = SweepPattern(angle, far, rev)
                xyz, cam = sweep_path(model, pattern, spacing_m, altitude_m, lines)
                ranked.append([0.0, tried, pattern, xyz, cam])
                tried += 1
    if not ranked:
        raise WindscoutError("no survey lane fits in the field at this spacing; fly lower or "
                             "raise the overlap")
    for r, energy in zip(ranked, _paths_wh(model, [r[3] for r in ranked])):
        r[0] = energy
    ranked.sort(key=lambda r: (r[0], r[1]))
    best = None
    for _, _, pattern, xyz, cam in ranked[:FINALISTS]:
        sorties = split_sorties(model, xyz, cam)
        total = float(sum(model.path_wh(s.xyz)[0] for s in sorties))
        if best is None or (total, len(sorties)) < (best.energy_wh, len(best.sorties)):
            best = SweepPlan(pattern, xyz, cam, sorties, total, tried)
    return best
