"""Physics against SPEC §2: the drag table, the paper power model's reference costs, the
rotary-wing model, and the wind fields."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from windscout.config import WindConfig
from windscout.errors import DataFileError
from windscout.physics import (
    ConstantWind,
    DragTable,
    GriddedWind,
    GustWind,
    PaperPowerModel,
    RotaryWingPowerModel,
    ShearWind,
    make_wind,
)

# SPEC §2 reference step costs (V_g 22 m/s, wind along +x), actions E NE N NW W SW S SE.
REFERENCE = {
    0: [2.757, 3.899, 2.757, 3.899, 2.757, 3.899, 2.757, 3.899],
    5: [0.445, 1.036, 3.425, 7.517, 12.439, 7.517, 3.425, 1.036],
    10: [0.092, 0.603, 4.550, 12.156, 18.500, 12.156, 4.550, 0.603],
}
HEADINGS = np.stack([np.cos(np.radians(np.arange(8) * 45)), np.sin(np.radians(np.arange(8) * 45))],
                    axis=1)
DISTANCES = np.where(np.arange(8) % 2, math.sqrt(2) * 62.0, 62.0)


@pytest.fixture(scope="module")
def paper_model() -> PaperPowerModel:
    return PaperPowerModel(DragTable.paper())


@pytest.mark.parametrize("wind_mps", sorted(REFERENCE))
@pytest.mark.parametrize("action", range(8))
def test_reference_step_costs(paper_model, wind_mps, action):
    cost = paper_model.lateral_cost(HEADINGS[[action]], DISTANCES[[action]],
                                    np.array([[wind_mps, 0.0]]))[0]
    assert cost == pytest.approx(REFERENCE[wind_mps][action], abs=1e-3)


@given(heading=st.floats(0, 2 * math.pi), wind_dir=st.floats(0, 2 * math.pi),
       wind_speed=st.floats(0, 20.0), diagonal=st.booleans())
def test_costs_positive_and_finite_up_to_twice_wmax(paper_model, heading, wind_dir, wind_speed,
                                                    diagonal):
    u = np.array([[math.cos(heading), math.sin(heading)]])
    w = wind_speed * np.array([[math.cos(wind_dir), math.sin(wind_dir)]])
    d = np.array([62.0 * (math.sqrt(2) if diagonal else 1.0)])
    for model in (paper_model, RotaryWingPowerModel()):
        cost = model.lateral_cost(u, d, w)[0]
        assert math.isfinite(cost) and cost > 0


def test_missing_cells_filled_by_extrapolation_along_the_row():
    table = DragTable.paper()
    i90, i270 = list(table.angles_deg).index(90.0), list(table.angles_deg).index(270.0)
    assert table.cd[i90, -1] == pytest.approx(0.388)
    assert table.cd[i270, -1] == pytest.approx(0.388)


def test_airspeed_clamped_never_wrapped():
    table = DragTable.paper()
    assert table.coefficient(180.0, 40.0) == pytest.approx(0.54)
    assert table.coefficient(180.0, 5.0) == pytest.approx(0.14)
    assert table.coefficient(0.0, 40.0) == pytest.approx(0.182)


def test_angle_interpolation_is_periodic_and_linear():
    table = DragTable.paper()
    assert table.coefficient(360.0, 22.0) == pytest.approx(table.coefficient(0.0, 22.0))
    assert table.coefficient(337.5, 22.0) == pytest.approx((0.085 + 0.094) / 2)
    assert table.coefficient(-45.0, 22.0) == pytest.approx(0.085)


def test_calm_air_uses_the_mean_over_angles(paper_model):
    table = DragTable.paper()
    mean = table.cd[:, 2].mean()  # 22 m/s column
    assert table.mean_coefficient(22.0) == pytest.approx(mean)
    # in calm air every heading costs the same per metre
    costs = paper_model.lateral_cost(HEADINGS, np.full(8, 62.0), np.zeros((8, 2)))
    assert np.allclose(costs, costs[0])


def test_drag_file_with_a_missing_column_is_a_clear_error(tmp_path):
    path = tmp_path / "drag.csv"
    path.write_text("angle_deg,cd\n0,0.1\n45,0.2\n")
    with pytest.raises(DataFileError, match="missing column.*airspeed_mps"):
        DragTable.from_csv(path)


def test_drag_file_with_a_non_number_is_a_clear_error(tmp_path):
    path = tmp_path / "drag.csv"
    path.write_text("angle_deg,airspeed_mps,cd\n0,12,abc\n")
    with pytest.raises(DataFileError, match="not a number"):
        DragTable.from_csv(path)


def test_rotary_wing_model_published_figures():
    model = RotaryWingPowerModel()
    hover = model.power_w(np.array([0.0]))[0]
    assert hover == pytest.approx(79.8563 + 88.6279, rel=1e-6)  # P0 + Pi at V = 0
    speeds = np.linspace(0, 35, 351)
    power = model.power_w(speeds)
    v_min = speeds[np.argmin(power)]
    assert 8 < v_min < 14  # their Fig. 2: minimum-power speed about 10 m/s
    # energy = P(V) d / V_g; cost = energy / battery · 100
    energy = model.energy_j(np.array([[1.0, 0.0]]), np.array([62.0]), np.zeros((1, 2)))[0]
    assert energy == pytest.approx(model.power_w(np.array([22.0]))[0] * 62.0 / 22.0)
    cost = model.lateral_cost(np.array([[1.0, 0.0]]), np.array([62.0]), np.zeros((1, 2)))[0]
    assert cost == pytest.approx(energy / (89.2 * 3600) * 100)


def test_constant_wind_everywhere():
    w = ConstantWind((5.0, -1.0))
    assert np.allclose(w.velocity(np.random.default_rng(0).random((7, 3)) * 100), [5.0, -1.0])


def test_shear_power_law():
    w = ShearWind((10.0, 0.0), reference_height_m=30.0, exponent=1 / 7)
    v = w.velocity(np.array([[0, 0, 30.0], [0, 0, 60.0], [0, 0, 15.0]]))
    assert v[0, 0] == pytest.approx(10.0)
    assert v[1, 0] == pytest.approx(10.0 * 2 ** (1 / 7))
    assert v[2, 0] == pytest.approx(10.0 * 0.5 ** (1 / 7))


def test_gridded_wind_bilinear_and_scaled(tmp_path):
    path = tmp_path / "wind.npz"
    x, y = np.array([0.0, 100.0]), np.array([0.0, 50.0, 100.0])
    u = np.array([[0.0, 10.0], [0.0, 10.0], [0.0, 10.0]])
    np.savez(path, x_m=x, y_m=y, u_mps=u, v_mps=np.zeros_like(u))
    field = GriddedWind.from_file(path, scale=0.5)
    v = field.velocity(np.array([[50.0, 20.0, 30.0], [500.0, 20.0, 30.0]]))
    assert v[0, 0] == pytest.approx(2.5) and v[1, 0] == pytest.approx(5.0)  # clamped outside


def test_gridded_wind_bad_file(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, x_m=np.arange(3.0))
    with pytest.raises(DataFileError, match="missing array"):
        GriddedWind.from_file(path)
    with pytest.raises(DataFileError, match="does not exist"):
        GriddedWind.from_file(tmp_path / "none.npz")


def test_gusts_are_seeded_and_vary():
    cfg = WindConfig(kind="gusts", gust_mps=3.0)
    a = make_wind(cfg, 0.5, np.random.default_rng(1))
    b = make_wind(cfg, 0.5, np.random.default_rng(1))
    c = make_wind(cfg, 0.5, np.random.default_rng(2))
    p = np.array([[100.0, 200.0, 30.0]])
    assert np.array_equal(a.velocity(p, 7.0), b.velocity(p, 7.0))
    assert not np.array_equal(a.velocity(p, 7.0), c.velocity(p, 7.0))
    assert not np.array_equal(a.velocity(p, 0.0), a.velocity(p, 30.0))
    ts = np.linspace(0, 2000, 4001)
    samples = np.array([a.velocity(p, t)[0] for t in ts])
    assert samples.mean(axis=0)[0] == pytest.approx(5.0, abs=1.0)
    assert isinstance(a, GustWind) and not a.steady


def test_drag_file_header_may_have_spaces(tmp_path):
    path = tmp_path / "drag.csv"
    rows = "\n".join(f"{a}, {v}, {0.1 + a / 1000 + v / 100}" for a in range(0, 360, 45)
                     for v in (12, 32))
    path.write_text("angle_deg, airspeed_mps, cd\n" + rows + "\n")
    table = DragTable.from_csv(path)
    assert table.cd.shape == (8, 2) and table.coefficient(0.0, 12.0) == pytest.approx(0.22)
