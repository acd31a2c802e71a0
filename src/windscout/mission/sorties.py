"""What a flight path costs, how it splits into sorties, and each leg's point of no return.

A path is (n, 3) points in the field's frame (x east, y north, z above home, m) starting and
ending at home on the ground, with a camera flag per leg. Every point is a stop: each leg is
flown rest to rest (`VehicleProfile.legs`, the one energy model: level flight at the survey's
ground speed capped by the maximum airspeed in the wind, accelerating and braking, the dwell
at its end, climbs and descents by time, take-off and landing), at the wind of its mean
altitude, and each heading change is yawed at the stop before the leg (`turn_wh`).

`split_sorties` flies the path greedily: a leg is flown while the energy spent plus the
return home from its end (around the no-fly areas) stays within the budget (the usable
battery) in every wind of the `WindCase`; otherwise the leg is cut where that stops being
true, the drone stops there, returns, swaps the battery and a new sortie flies from home to
the cut. `windscout plan` and `windscout score --split` split with this one function, so a
mission written by `plan` scores to the energy it was planned with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from shapely.geometry import LineString

from windscout.errors import WindscoutError
from windscout.mission.field import (
    NO_FLY_CLEARANCE_M,
    Field,
    point_blocked,
    polygons_of,
    segment_clear,
    segments_clear,
)
from windscout.mission.wind import WindCase
from windscout.physics.frames import compass_deg
from windscout.physics.vehicle import VehicleProfile

# A cut keeps this much of the budget unspent (Wh), so that rounding the cut's coordinates
# to 1e-7° in the files never tips the sortie over when it is read back.
CUT_TOLERANCE_WH = 0.005
# Shorter pieces of a leg (m) are not worth a sortie of their own; points closer are one.
MIN_PIECE_M = 0.5
_SAME_M = 1e-6


@dataclass(frozen=True)
class Sortie:
    """One battery: `xyz` (k, 3) m from home (ground) to home (ground), `camera` (k-1,);
    `turn_back`: the vertex where it leaves the path to return because going on would not
    leave the return home with the reserve (its point of no return; None: the path's end)."""

    xyz: np.ndarray
    camera: np.ndarray
    turn_back: np.ndarray | None = None


def _direction(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    d = b[:2] - a[:2]
    n = math.hypot(d[0], d[1])
    return None if n < _SAME_M else d / n


def _dedupe(xyz: np.ndarray, camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = [0]
    cams: list[bool] = []
    for i in range(1, len(xyz)):
        if np.linalg.norm(xyz[i] - xyz[keep[-1]]) < _SAME_M:
            if cams:
                cams[-1] = cams[-1] or bool(camera[i - 1])
            continue
        keep.append(i)
        cams.append(bool(camera[i - 1]))
    return xyz[keep], np.array(cams, bool)


class FlightModel:
    """The energy and time of legs and paths over `field` for `vehicle` in every wind of
    `winds`, at the survey's ground speed `speed_mps` (default the vehicle's cruise speed)
    carrying `payload_kg`.

    Energies are (m,) arrays, one per wind case (row 0 the forecast)."""

    def __init__(self, vehicle: VehicleProfile, field: Field, winds: WindCase,
                 speed_mps: float | None = None, payload_kg: float = 0.0):
        self.vehicle = vehicle
        self.field = field
        self.winds = winds
        self.speed_mps = float(vehicle.cruise_speed_mps if speed_mps is None else speed_mps)
        self.payload_kg = float(payload_kg)
        # What a split may plan to spend (Wh): the usable battery, less the guard the plan's
        # worst-case check found it needs between the sampled wind cases (`plan_mission`).
        self.budget_wh = vehicle.usable_wh
        self._wind_cache: dict[float, np.ndarray] = {}
        self.m = len(winds.cases)

    # the routing caches around the no-fly areas: the field's alone, not the wind's
    ROUTING_CACHES = ("_nodes", "_node_edges", "_node_paths", "_routes", "_seen")

    def in_winds(self, winds: WindCase) -> FlightModel:
        """The same vehicle, field, speed and payload in other wind cases, sharing this
        model's routing around the no-fly areas (which depends on the field alone)."""
        other = FlightModel(self.vehicle, self.field, winds, self.speed_mps, self.payload_kg)
        for name in self.ROUTING_CACHES:
            other.__dict__[name] = getattr(self, name)
        return other

    def wind_at(self, z_m: float) -> np.ndarray:
        """(m, 2) the wind cases at height z_m (m/s)."""
        key = round(float(z_m), 3)
        if key not in self._wind_cache:
            self._wind_cache[key] = self.winds.winds_at(key)
        return self._wind_cache[key]

    @property
    def home(self) -> np.ndarray:
        return np.array([*self.field.home_xy, 0.0])

    @property
    def turns_cost(self) -> bool:
        """Whether heading changes cost anything (the vehicle yaws at its stops)."""
        return self.vehicle.yaw_s_per_90deg > 0

    def segment_legs(self, a: np.ndarray, b: np.ndarray, winds: np.ndarray | None = None):
        """`VehicleProfile.legs` of the rest-to-rest legs a[i] -> b[i] ((k, 3) m) in every
        wind case (or in `winds` (w, 2) m/s at the reference height), each at the wind of its
        mean altitude: arrays (k, m) (or (k, w)), no yaw at the start."""
        a = np.atleast_2d(np.asarray(a, float))
        b = np.atleast_2d(np.asarray(b, float))
        k = len(a)
        z_mid = np.round((a[:, 2] + b[:, 2]) / 2, 3)
        if winds is None:
            wind = np.stack([self.wind_at(z) for z in z_mid]) if k else np.zeros((0, self.m, 2))
        else:
            scale = np.array([self.winds.height_factor(z) for z in z_mid])
            wind = scale[:, None, None] * np.asarray(winds, float)[None]
        m = wind.shape[1]
        legs = self.vehicle.legs(np.repeat(a, m, axis=0), np.repeat(b, m, axis=0),
                                 wind.reshape(-1, 2), None, self.speed_mps, self.payload_kg)
        return legs, (k, m)

    def commanded_speeds_mps(self, xyz: np.ndarray) -> np.ndarray:
        """(n-1,) the ground speed each leg of the (n, 3) points is commanded at in the
        forecast wind: the survey's, or less where the wind would need more than the maximum
        airspeed along the leg (`VehicleProfile.max_ground_speed_mps`, the cap `legs` flies);
        NaN for a leg that does not move across (a climb or descent)."""
        xyz = np.asarray(xyz, float)
        d = xyz[1:, :2] - xyz[:-1, :2]
        dist = np.hypot(d[:, 0], d[:, 1])
        moving = dist > 1e-9
        unit = d / np.where(moving, dist, 1.0)[:, None]
        z_mid = np.round((xyz[:-1, 2] + xyz[1:, 2]) / 2, 3)
        wind = np.array([self.wind_at(z)[0] for z in z_mid]).reshape(-1, 2)
        cap = self.vehicle.max_ground_speed_mps(unit, wind)
        return np.where(moving, np.minimum(self.speed_mps, cap), np.nan)

    def segments_wh(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(k, m) energy (Wh) of the rest-to-rest legs a[i] -> b[i] ((k, 3) m): level flight,
        climb or descent, the stop at the end (or the landing), the take-off when it leaves
        the ground; no yaw at the start (`turn_wh`)."""
        legs, shape = self.segment_legs(a, b)
        return legs.energy_wh.reshape(shape)

    def segments_s(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(k, m) time (s) of the same legs."""
        legs, shape = self.segment_legs(a, b)
        return legs.time_s.reshape(shape)

    def legs_wh(self, xyz: np.ndarray) -> np.ndarray:
        """(n-1, m) energy (Wh) of each leg of (n, 3) points, without the yaws."""
        xyz = np.asarray(xyz, float)
        return self.segments_wh(xyz[:-1], xyz[1:])

    def turn_wh(self, before: np.ndarray | None, after: np.ndarray | None) -> float:
        """Energy (Wh) of yawing from direction `before` to `after` at a stop (None: no
        turn)."""
        if before is None or after is None or not self.turns_cost:
            return 0.0
        cos = float(np.clip(before @ after, -1.0, 1.0))
        return float(self.vehicle.yaw_wh(np.array([math.degrees(math.acos(cos))]),
                                         self.payload_kg)[0])

    def turn_s(self, before: np.ndarray | None, after: np.ndarray | None) -> float:
        """Time (s) of that yaw."""
        if before is None or after is None or not self.turns_cost:
            return 0.0
        cos = float(np.clip(before @ after, -1.0, 1.0))
        return float(self.vehicle.yaw_s(np.array([math.degrees(math.acos(cos))]))[0])

    def _turns(self, xyz: np.ndarray, first: np.ndarray | None = None) -> np.ndarray:
        """(n-1,) the yaw energy into each leg of the points (from direction `first`)."""
        out = np.zeros(max(len(xyz) - 1, 0))
        if not self.turns_cost:
            return out
        last = first
        for i in range(len(xyz) - 1):
            u = _direction(xyz[i], xyz[i + 1])
            out[i] = self.turn_wh(last, u)
            last = u if u is not None else last
        return out

    def path_legs_wh(self, xyz: np.ndarray) -> np.ndarray:
        """(n-1, m) each leg's energy (Wh) including the yaw into it; they sum to the path's."""
        return self.legs_wh(xyz) + self._turns(xyz)[:, None]

    def path_wh(self, xyz: np.ndarray) -> np.ndarray:
        """(m,) energy (Wh) of flying the (n, 3) points in order."""
        if len(xyz) < 2:
            return np.zeros(self.m)
        return self.path_legs_wh(xyz).sum(axis=0)

    def path_wh_in(self, xyz: np.ndarray, winds: np.ndarray) -> np.ndarray:
        """(w,) energy (Wh) of flying the points in each wind of `winds` (w, 2) m/s (at the
        reference height of the forecast; sheared to each leg's altitude as it is)."""
        xyz = np.asarray(xyz, float)
        if len(xyz) < 2:
            return np.zeros(len(winds))
        legs, shape = self.segment_legs(xyz[:-1], xyz[1:], winds)
        return legs.energy_wh.reshape(shape).sum(axis=0) + self._turns(xyz).sum()

    # -- routing around the no-fly areas ----------------------------------------------------
    @cached_property
    def _nodes(self) -> np.ndarray:
        """(k, 2) corners of the no-fly areas grown by the clearance: the detour waypoints."""
        if not self.field.no_fly:
            return np.zeros((0, 2))
        grown = self.field.no_fly_union.buffer(NO_FLY_CLEARANCE_M, join_style="mitre")
        pts = []
        for poly in polygons_of(grown):
            for ring in [poly.exterior, *poly.interiors]:
                pts.extend(np.asarray(ring.coords)[:-1])
        return np.asarray(pts)

    @cached_property
    def _node_edges(self) -> dict[int, list[tuple[int, float]]]:
        nodes = self._nodes
        edges: dict[int, list[tuple[int, float]]] = {i: [] for i in range(len(nodes))}
        for i in range(len(nodes)):
            for j in range(i + 1, len(nodes)):
                if segment_clear(self.field, nodes[i], nodes[j]):
                    d = float(np.linalg.norm(nodes[j] - nodes[i]))
                    edges[i].append((j, d))
                    edges[j].append((i, d))
        return edges

    def route(self, a: np.ndarray, b: np.ndarray, clear: bool | None = None) -> np.ndarray:
        """(k, 3) a -> b (both (3,) or (2,) m) at a's altitude: straight when that keeps out
        of the no-fly areas, else the shortest detour through their grown corners."""
        z = float(a[2]) if len(a) > 2 else 0.0
        a2, b2 = np.asarray(a[:2], float), np.asarray(b[:2], float)
        if clear if clear is not None else segment_clear(self.field, a2, b2):
            return np.array([[*a2, z], [*b2, z]])
        key = (tuple(np.round(a2, 6)), tuple(np.round(b2, 6)))
        cache = self._routes
        if key in cache:
            xy = cache[key]
        elif key[::-1] in cache:
            xy = cache[key[::-1]][::-1]  # shortest paths are the same both ways
        else:
            xy = cache[key] = self._detour(a2, b2)
        return np.column_stack([xy, np.full(len(xy), z)])

    @cached_property
    def _routes(self) -> dict:
        return {}

    @cached_property
    def _node_paths(self) -> tuple[np.ndarray, np.ndarray]:
        """(k, k) the shortest distances (m) between the detour waypoints through each other
        and (k, k) each one's predecessor on the way (Dijkstra over `_node_edges`)."""
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra

        n = len(self._nodes)
        edges = [(i, j, d) for i, nbrs in self._node_edges.items() for j, d in nbrs]
        rows, cols, vals = (np.array(v) for v in zip(*edges)) if edges else ([], [], [])
        graph = csr_matrix((vals, (rows, cols)), shape=(n, n))
        return dijkstra(graph, directed=True, return_predecessors=True)

    @cached_property
    def _seen(self) -> dict:
        return {}

    def _sees(self, p2: np.ndarray) -> np.ndarray:
        """(k,) which detour waypoints the straight leg from p2 ((2,) m) reaches clear of the
        no-fly areas. A mission scored from another planner may put a point inside a no-fly
        area (or its clearance): it leaves by the cheapest way, as it would fly."""
        key = tuple(np.round(p2, 6))
        if key not in self._seen:
            n = len(self._nodes)
            self._seen[key] = (np.ones(n, bool) if point_blocked(self.field, p2)
                               else segments_clear(self.field, np.tile(p2, (n, 1)), self._nodes))
        return self._seen[key]

    def _detour(self, a2: np.ndarray, b2: np.ndarray) -> np.ndarray:
        """(k, 2) the shortest way a2 -> b2 through the grown no-fly corners: the least of
        a2 to a corner it sees, the shortest way between corners, a corner b2 sees to b2."""
        nodes = self._nodes
        n = len(nodes)
        from_a, to_b = self._sees(a2), self._sees(b2)
        dist, pred = self._node_paths
        da = np.where(from_a, np.linalg.norm(nodes - a2, axis=1), math.inf)
        db = np.where(to_b, np.linalg.norm(nodes - b2, axis=1), math.inf)
        total = da[:, None] + dist + db[None, :]
        i, j = divmod(int(np.argmin(total)), n)
        if not math.isfinite(total[i, j]):
            raise WindscoutError(f"no way around the no-fly areas from ({a2[0]:.0f}, "
                                 f"{a2[1]:.0f}) m to ({b2[0]:.0f}, {b2[1]:.0f}) m of the field "
                                 "centre; check that they leave a gap")
        chain = [j]
        while chain[-1] != i:
            chain.append(int(pred[i, chain[-1]]))
        return np.asarray([a2] + [nodes[k] for k in reversed(chain)] + [b2])

    def return_path(self, p: np.ndarray, clear: bool | None = None) -> np.ndarray:
        """(k, 3) from p (3,) home at its altitude around the no-fly areas, then down
        (`clear`: whether the straight line home is known to be clear)."""
        p = np.asarray(p, float)
        if np.linalg.norm(p[:2] - self.field.home_xy) < _SAME_M and p[2] <= 0:
            return p[None]
        path = self.route(p, self.home, clear)
        if p[2] > 0:
            path = np.vstack([path, self.home])
        return path

    def outbound_path(self, p: np.ndarray) -> np.ndarray:
        """(k, 3) from home on the ground up to p's altitude and across to p (3,)."""
        p = np.asarray(p, float)
        up = np.array([*self.field.home_xy, p[2]])
        return np.vstack([self.home[None], self.route(up, p)])

    def return_wh(self, p: np.ndarray, incoming: np.ndarray | None) -> np.ndarray:
        """(m,) energy (Wh) of `return_path(p)` after arriving along `incoming`."""
        return self.returns_wh(np.asarray(p, float)[None], [incoming])[0]

    def returns_wh(self, points: np.ndarray, incoming: list) -> np.ndarray:
        """(k, m) `return_wh` of each of the (k, 3) points, in one energy evaluation."""
        points = np.asarray(points, float)
        clear = segments_clear(self.field, points, np.tile(self.field.home_xy, (len(points), 1)))
        paths = [self.return_path(p, bool(c)) for p, c in zip(points, clear)]
        a = [q[:-1] for q in paths if len(q) > 1]
        out = np.zeros((len(paths), self.m))
        if a:
            b = [q[1:] for q in paths if len(q) > 1]
            legs = self.segments_wh(np.vstack(a), np.vstack(b))
            owner = np.concatenate([np.full(len(q) - 1, i) for i, q in enumerate(paths)
                                    if len(q) > 1])
            np.add.at(out, owner, legs)
        if self.turns_cost:
            for i, q in enumerate(paths):
                out[i] += self._turns(q, incoming[i]).sum()
        return out


def _first_direction(path: np.ndarray) -> np.ndarray | None:
    for i in range(len(path) - 1):
        u = _direction(path[i], path[i + 1])
        if u is not None:
            return u
    return None


def _last_direction(path: np.ndarray) -> np.ndarray | None:
    for i in range(len(path) - 1, 0, -1):
        u = _direction(path[i - 1], path[i])
        if u is not None:
            return u
    return None


def _incoming(xyz: np.ndarray) -> list:
    """The last horizontal direction on arriving at each vertex (None before any)."""
    out: list = [None]
    for i in range(len(xyz) - 1):
        u = _direction(xyz[i], xyz[i + 1])
        out.append(u if u is not None else out[-1])
    return out


def _same(u, v) -> bool:
    return (u is None and v is None) or (u is not None and v is not None and np.allclose(u, v))


def split_sorties(model: FlightModel, xyz: np.ndarray, camera: np.ndarray,
                  budget_wh: float | None = None, strict: bool = True) -> list[Sortie]:
    """Split the path (n, 3) from home to home into sorties within `budget_wh` (default the
    model's planning budget, `FlightModel.budget_wh`) in every wind case; see the module
    docstring.

    `strict` (planning): raise WindscoutError when even a fresh battery cannot fly a piece of
    the path and back; otherwise (scoring another tool's survey) fly that leg anyway, in a
    sortie of its own that overruns the budget, and go on.
    """
    budget = model.budget_wh if budget_wh is None else float(budget_wh)
    xyz, camera = _dedupe(np.asarray(xyz, float), np.asarray(camera, bool))
    if np.linalg.norm(xyz[-1] - model.home) > _SAME_M:
        ret = model.return_path(xyz[-1])
        xyz = np.vstack([xyz, ret[1:]])
        camera = np.r_[camera, np.zeros(len(ret) - 1, bool)]
    legs = model.legs_wh(xyz)
    incoming = _incoming(xyz)
    returns = model.returns_wh(xyz, incoming)
    sorties: list[Sortie] = []
    pts: list[np.ndarray] = [xyz[0]]
    cams: list[bool] = []
    spent = np.zeros(model.m)
    last: np.ndarray | None = None
    fresh = True  # nothing of the path flown on this battery yet
    cur = xyz[0]
    i = 0
    while i < len(xyz) - 1:
        b = xyz[i + 1]
        u = _direction(cur, b)
        whole = np.array_equal(cur, xyz[i])
        leg = (legs[i] if whole else model.segments_wh(cur[None], b[None])[0])
        leg = leg + model.turn_wh(last, u)
        arrive = u if u is not None else last
        back = (returns[i + 1] if _same(arrive, incoming[i + 1])
                else model.return_wh(b, arrive))
        fits = (spent + leg + back).max() <= budget
        t = 1.0
        if not fits:
            t = _furthest(model, cur, b, spent, last, budget - CUT_TOLERANCE_WH)
            if t * float(np.linalg.norm(b - cur)) < MIN_PIECE_M:
                t = 0.0
        if fits or (t == 0.0 and fresh and not strict):  # (not strict: the report shows it)
            pts.append(b)
            cams.append(bool(camera[i]))
            spent = spent + leg
            last = arrive
            cur = b
            fresh = False
            i += 1
            continue
        if t == 0.0 and fresh:
            where = f"({b[0]:.0f}, {b[1]:.0f}) m from the field centre"
            raise WindscoutError(
                f"a full battery cannot fly to {where} and back with the reserve "
                f"({budget:.1f} Wh usable) in this wind; bring home closer or use a vehicle "
                "with a larger battery")
        cut = cur + t * (b - cur)
        if t > 0:
            pts.append(cut)
            cams.append(bool(camera[i]))
        ret = model.return_path(cut)
        pts.extend(ret[1:])
        cams.extend([False] * (len(ret) - 1))
        sorties.append(_sortie(pts, cams, cut))
        out = model.outbound_path(cut)
        pts = list(out)
        cams = [False] * (len(out) - 1)
        spent = model.path_wh(out)
        last = _last_direction(out)
        cur = cut
        fresh = True
    sorties.append(_sortie(pts, cams))
    return sorties


def _sortie(pts, cams, turn_back=None) -> Sortie:
    xyz, camera = _dedupe(np.asarray(pts, float), np.asarray(cams, bool))
    return Sortie(xyz=xyz, camera=camera, turn_back=turn_back)


def _first_break(model: FlightModel, a, b, lo: float, hi: float, spent, last, budget: float,
                 rounds: int = 2, samples: int = 65) -> float:
    """Largest t in [lo, hi] (to (hi-lo)/64^rounds) with every point of the leg a -> b up to
    t within budget: spent + leg to t + the return from there (all wind cases)."""
    u = _direction(a, b)
    turn = model.turn_wh(last, u)
    for _ in range(rounds):
        ts = np.linspace(lo, hi, samples)
        pts = a[None] + ts[:, None] * (b - a)[None]
        inc = [u if (t > 0 and u is not None) else last for t in ts]
        # to the cut and stop there: rest to rest, so not t times the whole leg
        part = (model.segments_wh(np.tile(a, (samples, 1)), pts)
                + np.where(ts > 0, turn, 0.0)[:, None])
        need = spent[None] + part + model.returns_wh(pts, inc)
        bad = np.flatnonzero(need.max(axis=1) > budget)
        if not len(bad):
            return hi
        if bad[0] == 0:
            return lo
        lo, hi = ts[bad[0] - 1], ts[bad[0]]
    return lo


def _furthest(model: FlightModel, a, b, spent, last, budget: float) -> float:
    """Largest t in [0, 1] with the leg a -> a + t(b - a) and the return within budget."""
    return _first_break(model, a, b, 0.0, 1.0, spent, last, budget)


@dataclass(frozen=True)
class LegReport:
    """One leg of a sortie: ends (3,) m, `energy_wh` (forecast, yaw into it included),
    `worst_wh` (the costliest wind case), distance, time (forecast, yaw included), the peak
    ground speed and whether the maximum airspeed lowered it (forecast), compass heading,
    camera, and the
    point of no return: the fraction along the leg past which the energy spent plus the
    return home from there exceeds the budget in some wind case, or the end of the leg
    where the split sortie turns back (None: not on this leg), with the margin (Wh) the
    return from the leg's end would leave."""

    sortie: int
    index: int
    start: np.ndarray
    end: np.ndarray
    kind: str
    camera: bool
    distance_m: float
    time_s: float
    ground_speed_mps: float
    capped: bool
    heading_deg: float | None
    energy_wh: float
    worst_wh: float
    pnr_fraction: float | None
    pnr_xy: np.ndarray | None
    margin_at_end_wh: float
    passed_before: bool


def leg_reports(model: FlightModel, sortie: Sortie, number: int,
                budget_wh: float | None = None) -> list[LegReport]:
    """The legs of `sortie` with energy, time and point of no return (see `LegReport`)."""
    budget = model.vehicle.usable_wh if budget_wh is None else float(budget_wh)
    xyz = sortie.xyz
    legs, shape = model.segment_legs(xyz[:-1], xyz[1:])
    turns = model._turns(xyz)
    energies = legs.energy_wh.reshape(shape) + turns[:, None]
    forecast = np.arange(len(xyz) - 1) * shape[1]  # row 0 of each leg's wind cases
    incoming = _incoming(xyz)
    spent_at = np.vstack([np.zeros(model.m), np.cumsum(energies, axis=0)])
    margins = (budget - spent_at - model.returns_wh(xyz, incoming)).min(axis=1)
    out = []
    for i in range(len(xyz) - 1):
        a, b = xyz[i], xyz[i + 1]
        u = _direction(a, b)
        dist = float(np.hypot(*(b[:2] - a[:2])))
        if u is None:
            kind = "climb" if b[2] > a[2] else "descend"
        else:
            kind = "survey" if sortie.camera[i] else "transit"
        frac = pnr = None
        if (sortie.turn_back is not None and u is not None
                and np.linalg.norm(b - sortie.turn_back) < _SAME_M):
            frac, pnr = 1.0, b
        elif margins[i] >= 0 > margins[i + 1]:
            frac = _first_break(model, a, b, 0.0, 1.0, spent_at[i], incoming[i], budget)
            pnr = a + frac * (b - a)
        out.append(LegReport(
            sortie=number, index=i, start=a, end=b, kind=kind, camera=bool(sortie.camera[i]),
            distance_m=dist,
            time_s=float(legs.time_s[forecast[i]]) + model.turn_s(incoming[i], u),
            ground_speed_mps=float(legs.ground_speed_mps[forecast[i]]),
            capped=bool(legs.capped[forecast[i]]),
            heading_deg=None if u is None else compass_deg(u),
            energy_wh=float(energies[i, 0]), worst_wh=float(energies[i].max()),
            pnr_fraction=frac, pnr_xy=pnr, margin_at_end_wh=float(margins[i + 1]),
            passed_before=bool(margins[i] < 0)))
    return out


def swath(sortie_legs: list[tuple[np.ndarray, np.ndarray]], width_m: list[float]):
    """The ground the camera sees along legs ((a, b) pairs, m) with footprint widths (m)."""
    from shapely.ops import unary_union

    parts = [LineString([tuple(a[:2]), tuple(b[:2])]).buffer(w / 2, cap_style="flat")
             for (a, b), w in zip(sortie_legs, width_m) if np.linalg.norm(b[:2] - a[:2]) > 0]
    return unary_union(parts) if parts else LineString().buffer(0)
