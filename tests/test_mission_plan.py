"""Planning a field: the frame, the wind convention, best-sweep against the wind, sorties
that fit the battery, and scoring other tools' missions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink import mavwp
from pyproj import Geod
from shapely.geometry import LineString

from tests.cli_run import cli, table_rows
from tests.mission_fields import EXAMPLE, run_main, small_field
from windscout.energy.route import yaw_into_legs_deg
from windscout.errors import WindscoutError
from windscout.mission import sweep
from windscout.mission.field import load_field
from windscout.mission.plan import plan_mission
from windscout.mission.sorties import FlightModel, split_sorties
from windscout.mission.sweep import SweepPattern, best_sweep, sweep_path
from windscout.mission.wind import Wind, WindCase, parse_margin, parse_wind
from windscout.physics.vehicle import load_vehicle, with_terms

PAPER = load_vehicle("paper-drone")  # the drag table: wind changes what a heading costs


def test_wind_is_the_direction_it_blows_from():
    assert np.allclose(parse_wind("5@270").vector_mps, [5, 0])  # a westerly blows east
    assert np.allclose(parse_wind("5@0").vector_mps, [0, -5])
    assert np.allclose(parse_wind("5@360").vector_mps, parse_wind("5@0").vector_mps)
    assert np.allclose(parse_wind("4@135").vector_mps, [-4 / math.sqrt(2), 4 / math.sqrt(2)])
    shear = parse_wind("6@250/10")
    assert np.hypot(*shear.at_height([10.0])[0]) == pytest.approx(6.0)
    assert np.hypot(*shear.at_height([30.0])[0]) == pytest.approx(6.0 * 3 ** (1 / 7))


@given(st.floats(0, 40), st.floats(0, 360))
def test_wind_vector_has_the_speed(speed, direction):
    w = parse_wind(f"{speed!r}@{direction!r}")
    assert np.hypot(*w.vector_mps) == pytest.approx(speed, abs=1e-9)


def test_the_margin_covers_stronger_and_turned_winds():
    case = WindCase(Wind(6, 250), parse_margin("2@20"))
    speeds = {w.speed_mps for w in case.cases}
    dirs = {round(w.from_deg, 6) for w in case.cases}
    assert speeds == {6, 8} and {230, 250, 270} <= dirs
    assert case.cases[0] == Wind(6, 250) and len(WindCase(Wind(6, 250)).cases) == 1


def test_the_frame_keeps_geodesic_distances_and_north_up():
    field = load_field(EXAMPLE)
    lon0, lat0 = field.centre_lonlat
    geod = Geod(ellps="WGS84")
    for poly_xy in [np.asarray(field.area.exterior.coords)]:
        lonlat = field.to_lonlat(poly_xy)
        _, _, dist = geod.inv(np.full(len(lonlat), lon0), np.full(len(lonlat), lat0),
                              lonlat[:, 0], lonlat[:, 1])
        assert np.allclose(np.hypot(*poly_xy.T), dist, rtol=1e-9, atol=1e-6)
    north = field.to_xy([lon0], [lat0 + 0.005])[0]
    assert abs(north[0]) < 1e-6 and north[1] > 500
    back = field.to_xy(*field.to_lonlat(poly_xy).T)
    assert np.max(np.abs(back - poly_xy)) < 1e-6


def _field(tmp_path, name="f", **kwargs):
    return load_field(small_field(tmp_path / f"{name}.geojson", **kwargs))


def _plan(field, wind: str, margin: str | None = None, vehicle=PAPER):
    return plan_mission(field, vehicle, WindCase(parse_wind(wind), parse_margin(margin)), 30.0,
                        0.5, 0.7)


def test_an_upwind_field_needs_at_least_the_sorties_of_calm_air(tmp_path, monkeypatch):
    """Home 1.5-2.5 km downwind (east) of a field under a westerly: every transit out flies
    into the wind. (Headings every 15° to keep the test quick.)"""
    monkeypatch.setattr(sweep, "HEADING_STEP_DEG", 15.0)
    more = False
    for k, east_m in enumerate((1500.0, 2500.0)):
        field = _field(tmp_path, f"f{k}", width_m=600, height_m=400, home_m=(east_m, 0.0))
        calm, windy = _plan(field, "0@0"), _plan(field, "8@270")
        assert windy.report["sorties"] >= calm.report["sorties"]
        more |= windy.report["sorties"] > calm.report["sorties"]
        for p in (calm, windy):
            assert all(s["energy_wh"] <= s["usable_wh"] for s in p.report["sortie_figures"])
    assert more  # and at some distance strictly more


def test_best_sweep_flies_across_the_wind_at_8_mps(tmp_path):
    """The drag model makes an along-wind line cost about twice a cross-wind one at 8 m/s:
    best-sweep must find a heading at least 30 % cheaper than the wind-aligned sweep."""
    field = _field(tmp_path, width_m=900, height_m=500, home_m=(0.0, -260.0))
    model = FlightModel(PAPER, field, WindCase(parse_wind("8@270")))
    best = best_sweep(model, 30.0, 30.0)
    aligned = []
    for far in (False, True):
        for rev in (False, True):
            xyz, cam = sweep_path(model, SweepPattern(0.0, far, rev), 30.0, 30.0)
            aligned.append(sum(float(model.path_wh(s.xyz)[0])
                               for s in split_sorties(model, xyz, cam)))
    assert best.energy_wh <= 0.7 * min(aligned)
    off_wind = min(best.pattern.angle_deg, 180.0 - best.pattern.angle_deg)
    assert off_wind >= 45.0  # across the east-west wind (the model's best is 60-75° off)


def test_a_wind_margin_plans_for_the_worst_wind(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep, "HEADING_STEP_DEG", 15.0)
    field = _field(tmp_path, width_m=700, height_m=500, home_m=(0.0, -300.0))
    plain = _plan(field, "6@250")
    robust = _plan(field, "6@250", margin="3@30")
    assert robust.report["sorties"] >= plain.report["sorties"]
    for s in robust.report["sortie_figures"]:
        assert s["worst_case_wh"] <= s["usable_wh"] and s["energy_wh"] <= s["worst_case_wh"]
    assert max(s["worst_case_wh"] for s in robust.report["sortie_figures"]) > max(
        s["energy_wh"] for s in plain.report["sortie_figures"]) * 0.9


small_battery = with_terms(PAPER, {"battery_wh": 30.0, "endurance_min": 20.0 * 30.0 / 89.2},
                           name="small")


@settings(max_examples=8, deadline=None)
@given(angle=st.floats(0, 180, exclude_max=True), speed=st.floats(0, 10),
       direction=st.floats(0, 360), far=st.booleans(), rev=st.booleans())
def test_sorties_fit_the_battery_and_fly_all_of_the_survey(angle, speed, direction, far, rev):
    field = load_field(EXAMPLE)
    model = FlightModel(small_battery, field, WindCase(Wind(speed, direction)))
    xyz, cam = sweep_path(model, SweepPattern(angle, far, rev), 60.0, 30.0)
    sorties = split_sorties(model, xyz, cam)
    home = model.home
    survey = 0.0
    for s in sorties:
        assert np.allclose(s.xyz[0], home) and np.allclose(s.xyz[-1], home)
        assert model.path_wh(s.xyz).max() <= small_battery.usable_wh + 1e-9
        d = np.hypot(*np.diff(s.xyz[:, :2], axis=0).T)
        survey += d[s.camera].sum()
        for a, b in zip(s.xyz[:-1], s.xyz[1:]):
            if np.hypot(*(b[:2] - a[:2])) > 0:
                leg = LineString([a[:2], b[:2]])
                assert not any(leg.relate_pattern(nf, "T********") for nf in field.no_fly)
    d = np.hypot(*np.diff(xyz[:, :2], axis=0).T)
    assert survey == pytest.approx(d[cam].sum(), rel=1e-9)  # no lane lost or flown twice
    assert len(sorties) >= 2


def test_a_battery_too_small_for_the_trip_is_a_clear_error(tmp_path):
    field = _field(tmp_path, home_m=(4000.0, 0.0))
    with pytest.raises(WindscoutError, match="cannot fly to .* and back with the reserve"):
        _plan(field, "0@0", vehicle=small_battery)


def _foreign_mission(tmp_path, field, header="QGC WPL 110"):
    """Another tool's mission: pymavlink's writer, take-off, four waypoints, no camera
    commands, no return (score brings it home)."""
    home_lon, home_lat = field.to_lonlat(field.home_xy)[0]
    xy = np.array([[-100.0, -80.0], [100.0, -80.0], [100.0, 0.0], [-100.0, 0.0]])
    lonlat = field.to_lonlat(xy)
    loader = mavwp.MAVWPLoader()
    loader.add_latlonalt(home_lat, home_lon, 0)
    loader.add_latlonalt(home_lat, home_lon, 30)
    loader.wp(1).command = 22
    for lon, lat in lonlat:
        loader.add_latlonalt(lat, lon, 30)
    path = tmp_path / "foreign.waypoints"
    loader.save(str(path))
    text = path.read_text()
    assert text.startswith("QGC WPL 110")
    path.write_text(text.replace("QGC WPL 110", header, 1))
    return path


@pytest.mark.parametrize("header", ["QGC WPL 110", "QGC WPL 120"])
def test_score_of_another_tools_mission_is_the_vehicle_model(header, tmp_path):
    field_file = small_field(tmp_path / "f.geojson")
    field = load_field(field_file)
    wpl = _foreign_mission(tmp_path, field, header)
    out = tmp_path / "score.json"
    assert run_main("score", str(wpl), "--field", str(field_file), "--wind", "6@200",
                    "--json", str(out)) == 0
    doc = json.loads(out.read_text())
    as110 = tmp_path / "as110.waypoints"  # pymavlink reads 110 only
    as110.write_text(wpl.read_text().replace(header, "QGC WPL 110", 1))
    loader = mavwp.MAVWPLoader()
    loader.load(str(as110))  # pymavlink writes 6 decimals: score the coordinates as written
    ll = np.array([[loader.wp(i).y, loader.wp(i).x] for i in range(loader.count())])
    xy = field.to_xy(ll[:, 0], ll[:, 1])
    # home on the ground, the climb there, the four waypoints, home at altitude and down: the
    # track `score` must fly (it brings a mission without a return home)
    track = np.array([[*xy[0], 0.0], [*xy[1], 30.0], *[[*p, 30.0] for p in xy[2:]],
                      [*xy[0], 30.0], [*xy[0], 0.0]])
    default = load_vehicle()  # score's default: the M100 fitted on real flights
    # each heading change is yawed at the stop before its leg (from the last horizontal
    # heading; none into the first leg or a vertical one)
    legs = default.legs(track[:-1], track[1:], parse_wind("6@200").vector_mps,
                        yaw_deg=yaw_into_legs_deg(track))
    assert doc["sorties"] == 1
    assert doc["energy_wh"] == pytest.approx(legs.energy_wh.sum(), rel=1e-6)
    assert doc["flight_time_s"] == pytest.approx(legs.time_s.sum(), abs=1e-3)
    survey = [g for g in doc["legs"] if g["camera"]]
    assert len(survey) == 3  # the legs between waypoints; no trigger commands in the file
    assert [round(g["heading_deg"]) % 360 for g in survey] == [90, 0, 270]
    # 200 m x 80 m flown with a 60 m footprint over a 300 m x 200 m field
    assert 0.2 < doc["coverage"] < 0.5


def test_two_fields_with_a_no_fly_strip_between_them(tmp_path, monkeypatch):
    """A MultiPolygon field: every transit between its parts goes around the no-fly strip."""
    monkeypatch.setattr(sweep, "HEADING_STEP_DEG", 15.0)
    ky = 111_200.0
    kx = ky * np.cos(np.radians(52.0))

    def rect(x0, y0, x1, y1):
        pts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
        return [[5.0 + x / kx, 52.0 + y / ky] for x, y in pts]

    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPolygon", "coordinates": [
            [rect(-450, -150, -150, 150)], [rect(150, -150, 450, 150)]]}},
        {"type": "Feature", "properties": {"no_fly": True}, "geometry": {
            "type": "Polygon", "coordinates": [rect(-60, -400, 60, 300)]}},
        {"type": "Feature", "properties": {"home": True}, "geometry": {
            "type": "Point", "coordinates": [5.0 - 300 / kx, 52.0 - 200 / ky]}}]}
    path = tmp_path / "two.geojson"
    path.write_text(json.dumps(doc))
    field = load_field(path)
    assert len(field.no_fly) == 1 and field.area.geom_type == "MultiPolygon"
    planned = _plan(field, "5@180")
    assert planned.report["coverage"] > 0.97
    east = False
    for s in planned.sorties:
        for a, b in zip(s.xyz[:-1], s.xyz[1:]):
            if np.hypot(*(b[:2] - a[:2])) > 0:
                leg = LineString([a[:2], b[:2]])
                assert not leg.relate_pattern(field.no_fly[0], "T********")
        east |= bool((s.xyz[:, 0] > 150).any())
    assert east  # the far field is surveyed, so the strip was flown around


def _stepped_band(tmp_path, turn_deg: float, home_m: tuple[float, float]):
    """A 24 ha band whose long sides are staircases (four 200 m treads, 20 m risers) turned
    `turn_deg` counter-clockwise from east: its least width runs along the line over the
    steps' tips, atan(20/200) off every edge of the field."""
    lower = []
    for k in range(4):
        lower += [(200.0 * k, 20.0 * k), (200.0 * (k + 1), 20.0 * k)]
    upper = [(x - 40.0, y + 300.0) for x, y in lower[::-1]]
    local = np.array(lower + upper + lower[:1]) - [400.0, 190.0]
    c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
    ring_m = local @ np.array([[c, s], [-s, c]])
    ky = 111_200.0
    kx = ky * np.cos(np.radians(52.0))
    ll = [[5.0 + x / kx, 52.0 + y / ky] for x, y in ring_m]
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {},
         "geometry": {"type": "Polygon", "coordinates": [ll]}},
        {"type": "Feature", "properties": {"home": True}, "geometry": {
            "type": "Point", "coordinates": [5.0 + home_m[0] / kx, 52.0 + home_m[1] / ky]}}]}
    path = tmp_path / "stepped.geojson"
    path.write_text(json.dumps(doc))
    return path, (turn_deg + math.degrees(math.atan2(20.0, 200.0))) % 180.0


@pytest.mark.parametrize("wind", ["0@0", "8@250"])
def test_best_sweep_is_no_dearer_than_the_least_width_lanes(tmp_path, wind):
    """On a field whose direction of least width is no edge's and off the 5° grid, the plan
    `score` reads back costs no more than the lanes at that exact heading, from any start."""
    from windscout.mission.export import mission_items, plan_document, write_json
    from windscout.mission.plan import score_mission

    def scored(name, xyz, cam, trigger_m):
        items = mission_items(field, xyz, cam, PAPER.cruise_speed_mps, trigger_m)
        file = write_json(tmp_path / f"{name}.plan",
                          plan_document(field, items, PAPER.cruise_speed_mps))
        return score_mission(file, field, PAPER, winds)

    path, steps_deg = _stepped_band(tmp_path, 37.3, home_m=(-420.0, -330.0))
    field = load_field(path)
    # The least width by brute force over 180 000 directions (opencoverage's way, finer).
    xy = np.asarray(field.flyable.exterior.coords)
    angles = np.arange(0.0, 180.0, 0.001)
    normals = np.column_stack([-np.sin(np.radians(angles)), np.cos(np.radians(angles))])
    across = xy @ normals.T
    least_deg = float(angles[np.argmin(across.max(axis=0) - across.min(axis=0))])
    assert least_deg == pytest.approx(steps_deg, abs=0.2)  # the frame turns it a little
    assert sweep.min_width_angles_deg(field) == [pytest.approx(least_deg, abs=0.002)]
    least_deg = sweep.min_width_angles_deg(field)[0]
    grid = np.arange(0.0, 180.0, sweep.HEADING_STEP_DEG)
    assert all(min(abs(least_deg - a), 180 - abs(least_deg - a)) > 1.0
               for a in [*grid, *field.edge_headings_deg()])  # the coarse search misses it
    winds = WindCase(parse_wind(wind))
    planned = plan_mission(field, PAPER, winds, 30.0, 0.5, 0.7)
    ours = scored("ours", planned.xyz, planned.camera, planned.trigger_m)
    assert ours["energy_wh"] == pytest.approx(planned.report["energy_wh"], abs=1e-3)
    assert ours["coverage"] >= 0.99
    spacing = planned.spacing_m
    width = sweep.lane_width_m(field, least_deg)
    theirs = []
    # One lane per spacing across the width (the usual count) and the fewest that cover it.
    for count in {math.ceil(width / spacing), sweep.lane_counts(width, spacing, 60.0)[0]}:
        for far in (False, True):
            for rev in (False, True):
                pattern = SweepPattern(least_deg, far, rev, count)
                xyz, cam = sweep_path(planned.model, pattern, spacing, 30.0)
                theirs.append(scored(f"least-{count}-{far}-{rev}", xyz, cam,
                                     planned.trigger_m))
    cheapest = min(theirs, key=lambda d: d["energy_wh"])
    assert ours["energy_wh"] <= cheapest["energy_wh"] + 1e-6
    assert ours["coverage"] >= cheapest["coverage"] - 0.01


def test_plan_and_score_count_one_sortie_in_the_singular(tmp_path):
    """A field one battery flies: "1 sortie", never "1 sorties"; and energy % is the share
    of the whole battery (as evaluate's and fly's), the same in plan and score."""
    field = small_field(tmp_path / "field.geojson", 80.0, 50.0, (0.0, -40.0))
    plan = cli("plan", str(field), "--wind", "6@270", "--altitude", "10", "--camera", "paper",
               "--out", str(tmp_path / "m"))
    assert plan.returncode == 0, plan.stderr
    assert "1 sortie, " in plan.stdout and "1 sorties" not in plan.stdout, plan.stdout
    score = cli("score", str(tmp_path / "m" / "mission-sortie-1.plan"), "--field", str(field),
                "--wind", "6@270", "--json", str(tmp_path / "s.json"))
    assert score.returncode == 0 and "1 sortie, " in score.stdout, score.stdout
    doc = json.loads((tmp_path / "s.json").read_text())
    for out in (plan.stdout, score.stdout):
        [row, total] = table_rows(out)
        assert row["energy %"] == f"{100 * doc['energy_wh'] / doc['battery_wh']:.1f}", out
        assert f"the share of the {doc['battery_wh']:g} Wh battery" in out
