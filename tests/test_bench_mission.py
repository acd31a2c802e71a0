"""bench_mission's own pieces: the pattern writer, the random fields, the target checks.

opencoverage itself is not installed here (the benchmark makes its own venv); these tests
cover what the benchmark computes around it.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink import mavwp
from pyproj import Geod, Transformer
from shapely.geometry import LineString, Point, Polygon

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_mission  # noqa: E402
import mission_patterns  # noqa: E402
import random_fields  # noqa: E402

GEOD = Geod(ellps="WGS84")
N_FIELDS = 10


def _load(path: Path) -> list:
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    return [loader.wp(i) for i in range(loader.count())]


latlon = st.tuples(st.floats(-80, 80), st.floats(-179.9, 179.9))


@given(home=latlon, offsets=st.lists(st.tuples(st.floats(-0.01, 0.01), st.floats(-0.01, 0.01)),
                                     min_size=1, max_size=30),
       altitude=st.floats(5, 120), trigger=st.one_of(st.none(), st.floats(1, 50)))
def test_waypoints_round_trip_through_pymavlink(tmp_path_factory, home, offsets, altitude,
                                                trigger):
    path = np.array([(home[0] + a, home[1] + b) for a, b in offsets])
    file = mission_patterns.write_waypoints(tmp_path_factory.mktemp("wp") / "p.waypoints",
                                            home, path, altitude, speed_mps=22.0,
                                            trigger_m=trigger)
    raw = file.read_bytes().decode()
    assert raw.startswith("QGC WPL 110\r\n")
    assert all(len(line.split("\t")) == 12 for line in raw.splitlines()[1:])  # QGC: tabs only
    items = _load(file)
    assert [w.seq for w in items] == list(range(len(items)))
    assert (items[0].command, items[0].frame) == (16, 0)  # home, absolute
    assert (items[1].command, items[1].z) == (22, pytest.approx(altitude, abs=1e-6))
    assert items[-1].command == 20  # return to launch
    nav = [w for w in items[2:] if w.command == 16]
    assert len(nav) == len(path)
    for w, (lat, lon) in zip(nav, path):
        assert w.frame == 3 and w.z == pytest.approx(altitude, abs=1e-6)
        assert GEOD.inv(lon, lat, w.y, w.x)[2] <= 0.1  # metres after the round trip
    triggers = [w.param1 for w in items if w.command == 206]
    assert triggers == ([] if trigger is None else [pytest.approx(trigger, rel=1e-7), 0.0])


def test_waypoints_reject_coordinates_out_of_range():
    with pytest.raises(ValueError, match="latitude"):
        mission_patterns.waypoints_text((0.0, 0.0), np.array([[91.0, 0.0]]), 30.0)
    with pytest.raises(ValueError, match="shape"):
        mission_patterns.waypoints_text((0.0, 0.0), np.zeros((0, 2)), 30.0)


def test_drop_repeats_and_line_bearing():
    path = np.array([[0, 0], [0, 0.001], [0, 100], [50, 100], [50, 100], [50, 0]], float)
    kept = mission_patterns.drop_repeats(path)
    assert kept.tolist() == [[0, 0], [0, 100], [50, 100], [50, 0]]
    assert mission_patterns.line_bearing_deg(kept) == pytest.approx(0.0)
    diag = np.array([[0, 0], [300, 300], [310, 290]], float)
    assert mission_patterns.line_bearing_deg(diag) == pytest.approx(45.0)


def _local(doc_ring: list, centre: tuple[float, float]) -> np.ndarray:
    t = Transformer.from_crs("EPSG:4326", random_fields._local_crs(*centre), always_xy=True)
    ring = np.asarray(doc_ring)
    return np.column_stack(t.transform(ring[:, 0], ring[:, 1]))


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("fields")
    return random_fields.write_random_fields(out, N_FIELDS, seed=0)


def test_random_fields_are_valid_farm_fields(written):
    kinds = set()
    for i, path in enumerate(written):
        field = random_fields.random_field(0, i)
        doc = json.loads(path.read_text())
        polys = [f for f in doc["features"] if f["geometry"]["type"] == "Polygon"]
        homes = [f for f in doc["features"] if f["properties"].get("home")]
        assert len(homes) == 1
        rings = polys[0]["geometry"]["coordinates"]
        exterior = _local(rings[0], field.centre_latlon)
        holes = [_local(r, field.centre_latlon) for r in rings[1:]]
        poly = Polygon(exterior, holes)
        assert poly.is_valid, path
        signed = [Polygon(r).exterior.is_ccw for r in [exterior, *holes]]
        assert signed == [True] + [False] * len(holes)  # RFC 7946 winding
        no_fly = [Polygon(_local(f["geometry"]["coordinates"][0], field.centre_latlon))
                  for f in polys[1:] if f["properties"].get("no_fly")]
        no_fly += [Polygon(h) for h in holes]
        area_ha = (Polygon(exterior).area - sum(z.area for z in no_fly)) / 1e4
        assert 5.0 <= area_ha <= 50.0, (path, area_ha)
        # the area in the local frame is the geodesic one
        lon, lat = np.asarray(rings[0]).T
        assert abs(abs(GEOD.polygon_area_perimeter(lon, lat)[0])
                   - Polygon(exterior).area) < 1e-4 * Polygon(exterior).area
        concave = Polygon(exterior).convex_hull.area > 1.05 * Polygon(exterior).area
        assert concave == (i % 2 == 1)
        home = Point(_local([homes[0]["geometry"]["coordinates"]] * 2, field.centre_latlon)[0])
        assert not Polygon(exterior).contains(home)
        assert 10.0 <= Polygon(exterior).exterior.distance(home) <= 45.0
        for zone in no_fly:
            assert Polygon(exterior).buffer(-random_fields.HOLE_MARGIN_M + 1).contains(zone)
        kinds.add((concave, bool(holes), len(no_fly) > len(holes)))
    # convex and concave, a hole in the polygon and a separate no-fly polygon all occur
    assert {(False, False, False), (True, False, False), (False, True, False),
            (True, False, True)} <= kinds


def test_random_fields_are_seeded_per_index(written):
    again = random_fields.to_geojson(random_fields.random_field(0, 3))
    assert json.loads(written[3].read_text()) == json.loads(json.dumps(again))
    assert again != random_fields.to_geojson(random_fields.random_field(1, 3))


def test_pattern_reader_sees_what_the_generator_wrote(written):
    for i, path in enumerate(written):
        field = random_fields.random_field(0, i)
        geo = mission_patterns.read_field(path)
        assert len(geo.holes) == (field.no_fly is not None and not field.hole_as_feature)
        assert len(geo.no_fly) == (field.no_fly is not None and field.hole_as_feature)
        hx, hy = _local([geo.home_lonlat] * 2, field.centre_latlon)[0]
        assert math.hypot(hx - field.home_xy_m[0], hy - field.home_xy_m[1]) < 0.01


def test_pattern_reader_rejects_a_field_without_home(tmp_path):
    doc = random_fields.to_geojson(random_fields.random_field(0, 0))
    doc["features"] = [f for f in doc["features"] if not f["properties"].get("home")]
    path = tmp_path / "f.geojson"
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="home point"):
        mission_patterns.read_field(path)


def _rows(ws_wh: float, ws_cov: float) -> list[dict]:
    base = {"field": "f", "wind": "8@90", "sorties": 1, "flight_time_s": 1.0}
    return [dict(base, planner="windscout", energy_wh=ws_wh, coverage=ws_cov),
            dict(base, planner="long-edge", energy_wh=100.0, coverage=0.99),
            dict(base, planner="wind-aligned", energy_wh=150.0, coverage=1.0)]


def test_targets_judge_each_case():
    met = bench_mission.targets(bench_mission.comparisons(_rows(95.0, 0.995)))
    assert met["coverage"]["met"] and met["energy_vs_best"]["met"]
    assert met["energy_vs_wind_aligned_8mps"]["met"]  # 95 / 150 = 0.63 <= 0.70
    assert met["energy_vs_best"]["worst_ratio"] == pytest.approx(0.95)
    worse = bench_mission.targets(bench_mission.comparisons(_rows(110.0, 0.98)))
    assert not worse["coverage"]["met"]  # 0.98 < 1.0 - 0.01
    assert not worse["energy_vs_best"]["met"]  # 110 > 100
    assert not worse["energy_vs_wind_aligned_8mps"]["met"]  # 110 / 150 = 0.73 > 0.70


def test_random_fields_load_in_windscout(written):
    field_module = pytest.importorskip("windscout.mission.field")  # the plan/score branch
    for i, path in enumerate(written):
        field = random_fields.random_field(0, i)
        loaded = field_module.load_field(path)
        assert len(loaded.no_fly) == (field.no_fly is not None)
        assert loaded.target.area == pytest.approx(field.area_ha * 1e4, rel=1e-3)


def test_detour_goes_around_the_no_fly_area_and_keeps_the_ends():
    pond = Point(0, 0).buffer(50.0, 16)
    barn = Polygon([(200, -20), (240, -20), (240, 20), (200, 20)])
    zone = pond.union(barn).buffer(5.0)
    path = np.array([[-100, 0], [300, 0], [300, 100], [-100, 100]], float)
    out = mission_patterns.detour(path, zone)
    assert out[0].tolist() == path[0].tolist() and out[-1].tolist() == path[-1].tolist()
    legs = [LineString(out[i:i + 2]) for i in range(len(out) - 1)]
    assert all(leg.intersection(zone.buffer(-0.01)).length < 1e-6 for leg in legs)
    # around each part the shorter way: at most half of each grown ring on top of the line
    extra = sum(leg.length for leg in legs) - 800.0
    assert 0 < extra <= 0.5 * (pond.buffer(5).length + barn.buffer(5).length)
    assert np.array_equal(mission_patterns.detour(path[2:], zone), path[2:])  # clear: kept
    assert np.array_equal(mission_patterns.detour(path, None), path)


def test_waypoints_way_out_and_back_fly_with_the_camera_off(tmp_path):
    lead, survey, back = (np.array([[52.0 + d, 5.0]]) for d in (0.001, 0.002, 0.003))
    survey = np.vstack([survey, survey + [0.0, 0.001]])
    file = mission_patterns.write_waypoints(tmp_path / "m.waypoints", (52.0, 5.0), survey, 30.0,
                                            trigger_m=10.0, lead_latlon=lead,
                                            return_latlon=back)
    items = _load(file)
    order = [(w.command, round(w.x, 3)) for w in items[2:]]
    assert order == [(16, 52.001), (16, 52.002), (206, 0.0), (16, 52.002), (206, 0.0),
                     (16, 52.003), (20, 0.0)]
    assert [w.param1 for w in items if w.command == 206] == [10.0, 0.0]


def _cell_rows(plan_wh: float, plan_cov: float, field: str = "l-farmstead") -> list[dict]:
    base = {"field": field, "wind": "4@90", "sorties": 2, "flight_time_s": 1.0, "plan_s": 1.0}
    return [dict(base, planner="windscout", energy_wh=plan_wh, coverage=plan_cov,
                 lanes="per-cell", cells=2),
            dict(base, planner=bench_mission.SINGLE, energy_wh=100.0, coverage=0.995)]


def test_cell_targets_judge_the_plan_against_its_single_heading_plan():
    cells = bench_mission.cell_comparisons(_cell_rows(96.0, 0.99), {"l-farmstead": False})
    assert cells[0]["saving"] == pytest.approx(0.04)
    met = bench_mission.cell_targets(cells)
    assert met["non_convex_mean_saving"]["met"] and met["never_worse"]["met"]
    assert met["coverage"]["met"]  # 0.99 >= 0.995 - 0.01
    worse = bench_mission.cell_targets(bench_mission.cell_comparisons(
        _cell_rows(100.5, 0.98), {"l-farmstead": False}))
    assert not worse["never_worse"]["met"] and not worse["coverage"]["met"]
    assert not worse["non_convex_mean_saving"]["met"]
    convex = bench_mission.cell_targets(bench_mission.cell_comparisons(
        _cell_rows(100.0, 0.995, "strip"), {"strip": True}))
    assert convex["convex_mean_saving"] == 0.0 and convex["non_convex_mean_saving"]["cases"] == 0


def test_the_shapes_are_what_their_names_say(tmp_path):
    paths = random_fields.write_shaped_fields(tmp_path)
    assert [p.stem for p in paths] == list(random_fields.SHAPES)
    for path in paths:
        field = random_fields.shaped_field(path.stem)
        assert field.polygon.is_valid
        assert not field.polygon.buffer(1.0).contains(Point(field.home_xy_m))
        if field.no_fly is not None:
            assert field.polygon.contains(field.no_fly)
        outline = Polygon(field.polygon.exterior)
        assert (outline.convex_hull.area <= 1.001 * outline.area) == (path.stem != "l-farmstead")
    holes = random_fields.shaped_field("two-holes").polygon.interiors
    assert len(holes) == 2


def test_patterns_fly_the_plans_camera_spacing_and_speed():
    # the M100 names its Zenmuse X3: at 30 m its footprint is 6.17 x 30 / 3.61 m across and
    # 4.6275 x 30 / 3.61 m along; 50 % side and 70 % front overlap; one photo per 2 s at most
    job = bench_mission.camera_job("dji-m100")
    across, along = 6.17 * 30 / 3.61, 4.6275 * 30 / 3.61
    assert job["camera"] == "zenmuse-x3"
    assert job["footprint_across_m"] == pytest.approx(across, rel=1e-12)
    assert job["footprint_along_m"] == pytest.approx(along, rel=1e-12)
    assert job["lane_spacing_m"] == pytest.approx(0.5 * across, rel=1e-12)
    assert job["trigger_distance_m"] == pytest.approx(0.3 * along, rel=1e-12)
    assert job["speed_mps"] == pytest.approx(math.floor(1000 * 0.3 * along / 2.0) / 1000)
    assert job["speed_mps"] < 12.0  # below the M100's cruise speed: the camera caps it
    # a vehicle that names no camera flies the paper's (2h x 1.125h), at its cruise speed
    paper = bench_mission.camera_job("paper-drone")
    assert paper["camera"] == "paper"
    assert (paper["footprint_across_m"], paper["footprint_along_m"]) == \
        (pytest.approx(60.0), pytest.approx(33.75))
    assert paper["speed_mps"] == 22.0


def test_a_mission_flown_unlike_the_job_stops_the_benchmark():
    job = bench_mission.camera_job("dji-m100")
    bench_mission.check_like("same", job, "zenmuse-x3", job["speed_mps"], job["lane_spacing_m"])
    for camera, speed, spacing in (("paper", job["speed_mps"], None),
                                   ("zenmuse-x3", 12.0, None),
                                   ("zenmuse-x3", job["speed_mps"], 30.0)):
        with pytest.raises(RuntimeError, match="the benchmark's job"):
            bench_mission.check_like("other", job, camera, speed, spacing)


def test_opencoverage_distances_must_be_windscouts():
    job = {"field": "f.geojson", "lane_spacing_m": 25.6, "trigger_distance_m": 11.5}
    mission_patterns.check_distances(job, 25.6, 11.5)
    with pytest.raises(ValueError, match="line spacing is 30.000000 m, windscout's 25.6"):
        mission_patterns.check_distances(job, 30.0, 11.5)
    with pytest.raises(ValueError, match="photo distance"):
        mission_patterns.check_distances(job, 25.6, 10.125)


def test_an_unknown_vehicle_exits_2_before_anything_is_made(tmp_path):
    bench = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_mission.py"
    out = subprocess.run([sys.executable, str(bench), "--vehicle", "nope", "--out",
                          str(tmp_path / "run"), "--opencoverage-env", str(tmp_path / "venv")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.splitlines()[-1].startswith(
        "bench_mission.py: error: --vehicle nope: unknown vehicle 'nope'")
    assert not (tmp_path / "run").exists() and not (tmp_path / "venv").exists()
