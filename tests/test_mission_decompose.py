"""Per-cell lane headings (issue 23 item 2): the cells cover the field, the plan in cells is
never dearer than the single-heading plan of the same build and sees as much, its lanes stay
where lanes may run, its transits keep out of the no-fly areas, and the order search is exact.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

from tests.mission_fields import run_main
from windscout.mission import decompose
from windscout.mission.field import NO_FLY_CLEARANCE_M, load_field, segments_clear
from windscout.mission.plan import plan_mission
from windscout.mission.wind import WindCase, parse_wind
from windscout.physics.vehicle import load_vehicle

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import random_fields  # noqa: E402

M100 = load_vehicle("dji-m100")


def _shape(tmp_path_factory, name: str) -> Path:
    out = tmp_path_factory.mktemp(name) / f"{name}.geojson"
    out.write_text(json.dumps(random_fields.to_geojson(random_fields.shaped_field(name))))
    return out


@pytest.fixture(scope="module")
def farmstead(tmp_path_factory) -> Path:
    return _shape(tmp_path_factory, "l-farmstead")


@pytest.fixture(scope="module")
def plans(farmstead):
    """The L with a farmstead in calm air, planned in cells (auto) and at one heading."""
    field = load_field(farmstead)
    winds = WindCase(parse_wind("0@0"))
    auto = plan_mission(field, M100, winds, 30.0, 0.5, 0.7)
    single = plan_mission(field, M100, winds, 30.0, 0.5, 0.7, lanes="single")
    return field, auto, single


def _cells_cover(area, cells) -> None:
    union = unary_union(cells)
    assert union.symmetric_difference(area).area <= 1e-6 * area.area
    assert sum(c.area for c in cells) == pytest.approx(area.area, rel=1e-6)  # no overlap


def _monotone(cell: Polygon, angle_deg: float) -> bool:
    """Every line along `angle_deg` crosses the cell in one piece (sampled)."""
    turned = affinity.rotate(cell, -angle_deg, origin=(0, 0))
    x0, y0, x1, y1 = turned.bounds
    for y in np.linspace(y0, y1, 23)[1:-1]:
        cut = LineString([(x0 - 1, y), (x1 + 1, y)]).intersection(turned)
        if len([g for g in getattr(cut, "geoms", [cut]) if g.length > 1e-6]) > 1:
            return False
    return True


@pytest.mark.parametrize("name", ["l-farmstead", "two-holes"])
def test_cells_cover_the_field_and_lanes_along_the_cut_are_unbroken(name, tmp_path_factory):
    field = load_field(_shape(tmp_path_factory, name))
    for cut in decompose.cut_directions(field, 17.0):
        cells = decompose.boustrophedon_cells(field.flyable, cut)
        assert len(cells) >= 2
        _cells_cover(field.flyable, cells)
        assert all(_monotone(c, cut) for c in cells)


@settings(max_examples=30, deadline=None)
@given(turn=st.floats(0, 180), notch=st.floats(0.2, 0.8), hole=st.booleans(),
       cut=st.floats(0, 180))
def test_trapezoids_are_convex_and_cells_cover_any_notched_field(turn, notch, hole, cut):
    outline = box(0, 0, 400, 300).difference(box(400 * notch, 300 * notch, 401, 301))
    if hole:
        outline = outline.difference(Point(100, 80).buffer(30, 8))
    area = affinity.rotate(outline, turn, origin=(0, 0))
    cells = decompose.boustrophedon_cells(area, cut)
    _cells_cover(area, cells)
    assert all(_monotone(c, cut) for c in cells)
    turned = affinity.rotate(area, -cut, origin=(0, 0))
    for t in decompose.trapezoids(turned):
        assert t.convex_hull.area <= t.area * (1 + 1e-9) + 1e-9


def test_a_convex_field_is_one_cell(tmp_path_factory):
    strip = load_field(_shape(tmp_path_factory, "strip-angled"))
    assert len(decompose.boustrophedon_cells(strip.flyable, 35.0)) == 1
    winds = WindCase(parse_wind("4@90"))
    auto = plan_mission(strip, M100, winds, 30.0, 0.5, 0.7)
    single = plan_mission(strip, M100, winds, 30.0, 0.5, 0.7, lanes="single")
    assert auto.decomposition is None
    assert auto.report["energy_wh"] == single.report["energy_wh"]


def test_the_plan_in_cells_is_cheaper_and_sees_as_much(plans):
    field, auto, single = plans
    assert auto.decomposition is not None and len(auto.decomposition.cells) >= 2
    assert auto.report["energy_wh"] <= single.report["energy_wh"]
    assert auto.single_heading_wh == pytest.approx(single.report["energy_wh"])
    assert auto.report["coverage"] >= single.report["coverage"] - decompose.COVERAGE_SLACK
    headings = {round(c.pattern.angle_deg) % 180 for c in auto.decomposition.cells}
    assert len(headings) >= 2  # the arms are flown along their own lengths


def test_the_plan_in_cells_stays_where_lanes_run_and_out_of_no_fly_areas(plans):
    field, auto, _ = plans
    grown = field.flyable.buffer(1e-6)
    for s in auto.sorties:
        legs = [(a, b) for a, b in zip(s.xyz[:-1], s.xyz[1:]) if np.hypot(*(b[:2] - a[:2]))]
        assert segments_clear(field, np.array([a for a, _ in legs]),
                              np.array([b for _, b in legs])).all()
        for i in np.flatnonzero(s.camera):
            assert grown.contains(LineString([s.xyz[i, :2], s.xyz[i + 1, :2]]))
            assert s.xyz[i, 2] == s.xyz[i + 1, 2] == 30.0
    # the farmstead itself is never overflown, not even its clearance's inner half
    zone = field.no_fly_union.buffer(NO_FLY_CLEARANCE_M / 2 - 1e-6)
    for s in auto.sorties:
        for a, b in zip(s.xyz[:-1], s.xyz[1:]):
            if np.hypot(*(b[:2] - a[:2])):
                assert not LineString([a[:2], b[:2]]).intersects(zone)


def test_the_same_field_and_wind_give_the_same_plan(plans, farmstead):
    field, auto, _ = plans
    again = plan_mission(load_field(farmstead), M100, WindCase(parse_wind("0@0")), 30.0, 0.5,
                         0.7)
    assert np.array_equal(auto.xyz, again.xyz) and np.array_equal(auto.camera, again.camera)
    assert [len(s.xyz) for s in auto.sorties] == [len(s.xyz) for s in again.sorties]


def test_summary_and_cli_name_the_cells(farmstead, tmp_path):
    out = tmp_path / "cells"
    assert run_main("plan", str(farmstead), "--wind", "4@90", "--out", str(out)) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["lanes"] == "per-cell" and "pattern" not in doc
    assert len(doc["cells"]) >= 2
    assert all(0 <= c["lane_heading_deg"] < 180 and c["lanes"] >= 1 for c in doc["cells"])
    assert doc["energy_wh"] < doc["single_heading_energy_wh"]
    assert doc["decomposition"]["order_solver"] == "exact"
    one = tmp_path / "single"
    assert run_main("plan", str(farmstead), "--wind", "4@90", "--lanes", "single",
                    "--out", str(one)) == 0
    doc1 = json.loads((one / "summary.json").read_text())
    assert doc1["lanes"] == "single" and "cells" not in doc1 and "pattern" in doc1
    assert doc1["energy_wh"] == pytest.approx(doc["single_heading_energy_wh"])


def test_an_unknown_lane_mode_exits_2_with_one_line(farmstead, tmp_path, capsys):
    out = tmp_path / "out"
    assert run_main("plan", str(farmstead), "--wind", "0@0", "--lanes", "two",
                    "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --lanes 'two': allowed auto, single") and err.count("\n") == 1
    assert not out.exists()


# -- the order search --------------------------------------------------------------------------

def _instance(seed: int, cells: int, patterns: int):
    rng = np.random.default_rng(seed)
    sizes = [patterns] * cells
    owner = np.repeat(np.arange(cells), sizes)
    first = np.cumsum([0] + sizes[:-1])
    total = cells * patterns
    w = rng.uniform(1, 10, total)
    out_wh, back_wh = rng.uniform(0, 5, total), rng.uniform(0, 5, total)
    hop = rng.uniform(0, 5, (total, total))
    hop[owner[:, None] == owner[None, :]] = math.inf
    return owner, first, sizes, w, out_wh, back_wh, hop


def _brute(owner, first, sizes, w, out_wh, back_wh, hop) -> float:
    best = math.inf
    for order in itertools.permutations(range(len(sizes))):
        for picks in itertools.product(*[range(sizes[c]) for c in order]):
            seq = [first[c] + p for c, p in zip(order, picks)]
            e = out_wh[seq[0]] + back_wh[seq[-1]] + sum(w[q] for q in seq) + sum(
                hop[p, q] for p, q in zip(seq, seq[1:]))
            best = min(best, e)
    return best


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), cells=st.integers(1, 4), patterns=st.integers(1, 3))
def test_the_exact_order_is_the_least_over_every_order_and_corner(seed, cells, patterns):
    inst = _instance(seed, cells, patterns)
    orders = decompose.order_exact(*inst, count=3)
    owner, first, sizes, w, out_wh, back_wh, hop = inst
    assert orders[0].energy_wh == pytest.approx(_brute(*inst), rel=1e-12)
    assert [o.energy_wh for o in orders] == sorted(o.energy_wh for o in orders)
    for o in orders:
        assert sorted(o.cells) == list(range(cells))  # every cell once
        seq = [first[c] + p for c, p in zip(o.cells, o.patterns)]
        again = out_wh[seq[0]] + back_wh[seq[-1]] + w[seq].sum() + sum(
            hop[p, q] for p, q in zip(seq, seq[1:]))
        assert o.energy_wh == pytest.approx(again, rel=1e-12)
