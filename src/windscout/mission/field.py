"""A field from GeoJSON, in a local metric frame centred on it.

The file holds `Polygon`/`MultiPolygon` features (or bare geometries): those with the property
`"no_fly": true` are no-fly areas, the others the field; a polygon's holes are no-fly areas too.
A `Point` feature with `"home": true` is the launch point (or `--home LAT,LON`); other points
are points of interest (drawn, not planned). `no_fly` and `home` are JSON booleans (a string
such as "false" is refused, not read as true). Longitudes and latitudes in degrees (WGS 84),
numbers (not booleans); a ring has at least 3 distinct positions and does not cross itself.
At most MAX_FIELD_VERTICES positions in the whole file, and the file within
`mission.inputs`' bounds (bytes, nesting), both checked before any geometry is built.

The frame is an azimuthal equidistant projection centred on the field: x east, y north,
metres. It keeps north up (UTM rotates its grid off north away from the central meridian)
and distances from the centre exact; over `MAX_FIELD_SPAN_M` its scale error stays below
1e-6, so areas and leg lengths are the geodesic ones for planning. A field across the
antimeridian (±180° longitude) is whole in it: longitudes are read relative to the file's
first position (179.9 and -179.9 are 0.2° apart), and every longitude written back is in
[-180, 180].
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import shapely
from pyproj import CRS, Transformer
from shapely.geometry import MultiPolygon, Point, Polygon
from shapely.ops import unary_union
from shapely.validation import explain_validity

from windscout.errors import WindscoutError
from windscout.mission.inputs import parse_json, read_input

# Largest east-west or north-south extent of a field (and its home) windscout plans, metres.
MAX_FIELD_SPAN_M = 10_000.0
# Legs keep this far from every no-fly area (m); lanes stop this short of it.
NO_FLY_CLEARANCE_M = 5.0
# Positions (ring vertices and points) of a field file: a field drawn in a GIS has tens to
# hundreds; planning with this many takes seconds.
MAX_FIELD_VERTICES = 10_000


class FieldError(WindscoutError):
    """The field file is unreadable or its geometry unusable; the message says where."""


@dataclass(frozen=True)
class Field:
    """A field in the local frame (x east, y north, m).

    `area`: the field (holes already cut out); `no_fly`: every no-fly area (holes and
    `no_fly` polygons); `home_xy`: (2,) the launch point; `pois`: named (2,) points.
    """

    name: str
    area: Polygon | MultiPolygon
    no_fly: tuple[Polygon, ...]
    home_xy: np.ndarray
    centre_lonlat: tuple[float, float]
    pois: tuple[tuple[str, np.ndarray], ...] = field(default=())

    @cached_property
    def _to_xy(self) -> Transformer:
        return Transformer.from_crs(CRS.from_epsg(4326), _aeqd(*self.centre_lonlat),
                                    always_xy=True)

    @cached_property
    def _to_lonlat(self) -> Transformer:
        return Transformer.from_crs(_aeqd(*self.centre_lonlat), CRS.from_epsg(4326),
                                    always_xy=True)

    def to_xy(self, lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
        """(n, 2) local metres of longitudes and latitudes (n,) in degrees."""
        x, y = self._to_xy.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.stack([np.atleast_1d(x), np.atleast_1d(y)], axis=1)

    def to_lonlat(self, xy: np.ndarray) -> np.ndarray:
        """(n, 2) (lon, lat) degrees of local points (n, 2) in metres."""
        xy = np.atleast_2d(np.asarray(xy, float))
        lon, lat = self._to_lonlat.transform(xy[:, 0], xy[:, 1])
        return np.stack([np.atleast_1d(lon), np.atleast_1d(lat)], axis=1)

    @cached_property
    def no_fly_union(self):
        """All no-fly areas as one shapely geometry (empty when there are none)."""
        return unary_union(list(self.no_fly)) if self.no_fly else Polygon()

    @cached_property
    def target(self):
        """What the camera should see: the field minus the no-fly areas."""
        return self.area.difference(self.no_fly_union) if self.no_fly else self.area

    @cached_property
    def flyable(self):
        """Where survey lanes run: the target kept `NO_FLY_CLEARANCE_M` from no-fly areas."""
        if not self.no_fly:
            return self.area
        return self.area.difference(self.no_fly_union.buffer(NO_FLY_CLEARANCE_M))

    def edge_headings_deg(self) -> np.ndarray:
        """Directions (deg, counter-clockwise from east, in [0, 180)) of the field's outer
        edges, longest first."""
        edges = []
        for poly in polygons_of(self.area):
            xy = np.asarray(poly.exterior.coords)
            d = np.diff(xy, axis=0)
            edges.append(np.column_stack([np.hypot(d[:, 0], d[:, 1]),
                                          np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 180.0]))
        table = np.vstack(edges)
        return table[np.argsort(-table[:, 0]), 1]


def _aeqd(lon0: float, lat0: float) -> CRS:
    return CRS.from_proj4(f"+proj=aeqd +lat_0={lat0:.9f} +lon_0={lon0:.9f} +datum=WGS84 "
                          "+units=m +no_defs")


def polygons_of(geom) -> list[Polygon]:
    """The polygons of a shapely Polygon or MultiPolygon (a collection's parts), [] if empty."""
    if geom.is_empty:
        return []
    return list(geom.geoms) if hasattr(geom, "geoms") else [geom]


def parse_home(text: str) -> tuple[float, float]:
    """'LAT,LON' in degrees -> (lon, lat), longitude in -180..180."""
    parts = text.split(",")
    try:
        lat, lon = (float(p) for p in parts)
    except ValueError:
        raise FieldError(f"--home '{text}': expected LAT,LON in degrees, e.g. "
                         "--home 52.0712,5.0931") from None
    _check_lonlat(lon, lat, "--home")
    return lon, lat


def _check_lonlat(lon, lat, where: str) -> None:
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (lon, lat))
    if not numbers or not (math.isfinite(lon) and math.isfinite(lat)):
        raise FieldError(f"{where}: coordinates must be two finite numbers [lon, lat] "
                         f"(not true/false, NaN or infinity), got {[lon, lat]}")
    if not -180.0 <= lon <= 180.0:
        raise FieldError(f"{where}: longitude {lon} outside -180..180 (GeoJSON positions are "
                         "[lon, lat])")
    if not -90.0 <= lat <= 90.0:
        raise FieldError(f"{where}: latitude {lat} outside -90..90 (GeoJSON positions are "
                         "[lon, lat])")


def _unwrap(lon: float, lon_ref: float) -> float:
    """`lon` as the longitude within 180° of `lon_ref` (so a field across ±180° is whole)."""
    return lon_ref + (lon - lon_ref + 180.0) % 360.0 - 180.0


def _ring(coords, where: str, lon_ref: float) -> list[tuple[float, float]]:
    if not isinstance(coords, list):
        raise FieldError(f"{where}: a ring is an array of [lon, lat] positions, got {coords!r}")
    if len(coords) < 4:
        raise FieldError(f"{where}: a ring needs at least 4 positions (closed), got "
                         f"{len(coords)}")
    out = []
    for k, pos in enumerate(coords):
        if not isinstance(pos, list) or len(pos) < 2:
            raise FieldError(f"{where} position {k}: expected [lon, lat], got {pos!r}")
        _check_lonlat(pos[0], pos[1], f"{where} position {k}")
        out.append((_unwrap(float(pos[0]), lon_ref), float(pos[1])))
    if out[0] != out[-1]:
        raise FieldError(f"{where}: the ring is not closed (first and last positions differ)")
    distinct = len(set(out[:-1]))
    if distinct < 3:
        raise FieldError(f"{where}: a ring needs at least 3 distinct positions, got {distinct}")
    return out


def _flag(props: dict, key: str, where: str) -> bool:
    """A boolean property (`no_fly`, `home`): true, false, or absent (null) for false."""
    value = props.get(key)
    if value is None or isinstance(value, bool):
        return bool(value)
    raise FieldError(f"{where}: \"{key}\" must be true or false (JSON booleans), got "
                     f"{json.dumps(value)}" + (" (a string)" if isinstance(value, str) else ""))


def _positions(coords) -> int:
    """How many positions a Polygon's or MultiPolygon's coordinates hold (arrays of arrays
    of positions, counted without reading them)."""
    if not isinstance(coords, list):
        return 0
    if coords and isinstance(coords[0], list) and coords[0] and isinstance(coords[0][0], list):
        return sum(_positions(c) for c in coords)
    return len(coords)


def _first_lon(features: list) -> float:
    """The longitude positions are unwrapped around: the file's first valid one (0 when
    there is none; the reading then refuses the file)."""
    for geom, _, _ in features:
        coords = geom.get("coordinates")
        while isinstance(coords, list) and coords and isinstance(coords[0], list):
            coords = coords[0]
        if (isinstance(coords, list) and coords and isinstance(coords[0], int | float)
                and not isinstance(coords[0], bool) and math.isfinite(coords[0])
                and -180 <= coords[0] <= 180):
            return float(coords[0])
    return 0.0


def _geometries(doc, where: str):
    """(geometry dict, properties dict, label) of every feature in a GeoJSON document."""
    if not isinstance(doc, dict) or "type" not in doc:
        raise FieldError(f"{where}: not GeoJSON (expected an object with a 'type')")
    kind = doc["type"]
    if kind == "FeatureCollection":
        features = doc.get("features")
        if not isinstance(features, list):
            raise FieldError(f"{where}: FeatureCollection without a 'features' list")
        for i, feat in enumerate(features):
            yield from _geometries(feat, f"{where} feature {i}")
    elif kind == "Feature":
        geom = doc.get("geometry")
        props = doc.get("properties") or {}
        if not isinstance(geom, dict) or not isinstance(props, dict):
            raise FieldError(f"{where}: a Feature needs a 'geometry' and 'properties' objects")
        yield geom, props, where
    else:
        yield doc, {}, where


def load_field(path: str | Path, home: str | None = None) -> Field:
    """Read a GeoJSON field (see the module docstring); `home` 'LAT,LON' overrides the file's.

    Raises FieldError naming the feature, ring and position of any problem.
    """
    path = Path(path)
    where = f"field {path.name}"
    doc = parse_json(read_input(path, where, FieldError), where, FieldError)
    features = list(_geometries(doc, where))
    count = sum(1 if geom.get("type") == "Point" else _positions(geom.get("coordinates"))
                for geom, _, _ in features)
    if count > MAX_FIELD_VERTICES:
        raise FieldError(f"{where}: {count:,} positions, more than the {MAX_FIELD_VERTICES:,} "
                         "windscout plans with; simplify the outline in a GIS (e.g. to 1 m)")
    lon_ref = _first_lon(features)
    fields_ll: list[tuple[Polygon, str]] = []
    no_fly_ll: list[tuple[Polygon, str]] = []
    homes: list[tuple[float, float]] = []
    pois: list[tuple[str, tuple[float, float]]] = []
    for geom, props, label in features:
        kind = geom.get("type")
        coords = geom.get("coordinates")
        if kind == "Point":
            if not isinstance(coords, list) or len(coords) < 2:
                raise FieldError(f"{label}: a Point needs [lon, lat], got {coords!r}")
            _check_lonlat(coords[0], coords[1], label)
            lonlat = (_unwrap(float(coords[0]), lon_ref), float(coords[1]))
            if _flag(props, "home", label):
                homes.append(lonlat)
            else:
                pois.append((str(props.get("name", f"point {len(pois)}")), lonlat))
            continue
        if kind == "Polygon":
            polys = [coords]
        elif kind == "MultiPolygon":
            if not isinstance(coords, list):
                raise FieldError(f"{label}: MultiPolygon coordinates must be a list")
            polys = coords
        else:
            raise FieldError(f"{label}: a {kind} is neither a Polygon, a MultiPolygon nor a "
                             "Point")
        for p, rings in enumerate(polys):
            here = label if kind == "Polygon" else f"{label} polygon {p}"
            if not isinstance(rings, list) or not rings:
                raise FieldError(f"{here}: a polygon needs at least its outer ring")
            shells = [_ring(r, f"{here} ring {k}", lon_ref) for k, r in enumerate(rings)]
            poly = Polygon(shells[0], shells[1:])
            if not poly.is_valid:
                raise FieldError(f"{here}: {_validity(poly)}; fix the ring in a GIS")
            (no_fly_ll if _flag(props, "no_fly", label) else fields_ll).append((poly, here))
    if not fields_ll:
        raise FieldError(f"{where}: no field polygon (a Polygon or MultiPolygon feature "
                         "without \"no_fly\": true)")
    if home is not None:
        lon, lat = parse_home(home)
        homes = [(_unwrap(lon, lon_ref), lat)]
    if not homes:
        raise FieldError(f"{where}: no home point; add a Point feature with \"home\": true "
                         "or pass --home LAT,LON")
    if len(homes) > 1:
        raise FieldError(f"{where}: {len(homes)} Point features have \"home\": true; keep one")
    all_ll = unary_union([p for p, _ in fields_ll])
    b = all_ll.bounds
    lon0, lat0 = _unwrap((b[0] + b[2]) / 2, 0.0), (b[1] + b[3]) / 2
    frame = Field(name=path.stem, area=Polygon(), no_fly=(), home_xy=np.zeros(2),
                  centre_lonlat=(lon0, lat0))

    def local(poly: Polygon) -> Polygon:
        shell = frame.to_xy(*np.asarray(poly.exterior.coords).T)
        holes = [frame.to_xy(*np.asarray(r.coords).T) for r in poly.interiors]
        return Polygon(shell, holes)

    outer, no_fly = [], []
    for poly, _ in fields_ll:
        loc = local(poly)
        outer.append(Polygon(loc.exterior))
        no_fly.extend(Polygon(r) for r in loc.interiors)
    no_fly.extend(local(p) for p, _ in no_fly_ll)
    area = unary_union(outer)
    if no_fly:
        area = area.difference(unary_union(no_fly))
    if area.is_empty or area.area <= 0:
        raise FieldError(f"{where}: the no-fly areas cover the whole field")
    home_xy = frame.to_xy([homes[0][0]], [homes[0][1]])[0]
    x0, y0, x1, y1 = unary_union([area, Point(home_xy)]).bounds
    span = max(x1 - x0, y1 - y0)
    if span > MAX_FIELD_SPAN_M:
        raise FieldError(f"{where}: the field and home span {span / 1000:.1f} km, more than "
                         f"the {MAX_FIELD_SPAN_M / 1000:g} km windscout plans; split it into "
                         "smaller fields")
    for k, nf in enumerate(no_fly):
        if nf.buffer(NO_FLY_CLEARANCE_M / 2).contains(Point(home_xy)):
            lon, lat = _unwrap(homes[0][0], 0.0), homes[0][1]
            raise FieldError(f"{where}: home (lat {lat:.6f}, lon {lon:.6f}) lies in no-fly area "
                             f"{k} (or within {NO_FLY_CLEARANCE_M / 2:g} m of it); move home")
    poi_xy = tuple((name, frame.to_xy([lon], [lat])[0]) for name, (lon, lat) in pois)
    return Field(name=path.stem, area=area, no_fly=tuple(no_fly), home_xy=home_xy,
                 centre_lonlat=(lon0, lat0), pois=poi_xy)


def _validity(poly: Polygon) -> str:
    """shapely's reason, with its location as lat/lon."""
    reason = explain_validity(poly)
    if "[" in reason and reason.endswith("]"):
        head, loc = reason[:-1].split("[", 1)
        try:
            lon, lat = (float(v) for v in loc.split()[:2])
            return f"{head.strip().lower()} at lat {lat:.6f}, lon {_unwrap(lon, 0.0):.6f}"
        except ValueError:
            pass
    return reason.lower()


def segments_clear(field_: Field, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k,) True where the straight leg a[i] -> b[i] ((k, 2) m) keeps out of every no-fly
    area (by half the clearance: detours run at the full clearance)."""
    a = np.atleast_2d(np.asarray(a, float))[:, :2]
    b = np.atleast_2d(np.asarray(b, float))[:, :2]
    if not field_.no_fly or not len(a):
        return np.ones(len(a), bool)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    return ~shapely.intersects(_blocker(field_), lines)


def point_blocked(field_: Field, p: np.ndarray) -> bool:
    """True when the point p ((2,) m) lies in a no-fly area or within half its clearance."""
    return bool(field_.no_fly) and bool(_blocker(field_).contains(Point(p[0], p[1])))


def segment_clear(field_: Field, a: np.ndarray, b: np.ndarray) -> bool:
    """True when the straight leg a -> b ((2,) m) keeps out of every no-fly area."""
    if not field_.no_fly:
        return True
    return bool(segments_clear(field_, a, b)[0])


def _blocker(field_: Field):
    cached = field_.__dict__.get("_blocker")
    if cached is None:
        cached = field_.no_fly_union.buffer(NO_FLY_CLEARANCE_M / 2)
        shapely.prepare(cached)
        field_.__dict__["_blocker"] = cached
    return cached
