"""`windscout plan --planner agent`: a trained agent's greedy flight laid over the field.

The agent here is written by hand: its Q-table sends it along a snake over planar-5x5, so the
mission must pass over the snake's cell centres, turned with the wind and centred on the field.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.mission_fields import run_main, small_field
from windscout.agents.io import save_agent
from windscout.agents.tabular import TabularAgent
from windscout.config import load_scenario
from windscout.mission.field import load_field
from windscout.world.grid import Grid

SNAKE = [(i if j % 2 == 0 else 4 - i, j) for j in range(5) for i in range(5)]


@pytest.fixture(scope="module")
def snake_agent(tmp_path_factory):
    cfg = load_scenario("planar-5x5")
    grid = Grid.from_config(cfg.world)
    agent = TabularAgent.create(grid.next_cell, "q", alpha=0.5, gamma=0.9, battery_bins=10,
                                leaving_q_init=-1.0)
    for a, b in zip(SNAKE, SNAKE[1:]):
        c, d = grid.index((*a, 0)), grid.index((*b, 0))
        agent.tables[0, c, ..., int(np.flatnonzero(grid.next_cell[c] == d)[0])] = 10.0
    path = tmp_path_factory.mktemp("agent") / "agent.npz"
    save_agent(path, agent, cfg, settings={}, episodes_done=0, rng_state=0)
    return path


@pytest.mark.parametrize("wind,turn_deg", [("5@270", 0.0), ("5@0", 270.0)])
def test_the_mission_flies_the_agents_cells_turned_with_the_wind(snake_agent, tmp_path, wind,
                                                                  turn_deg):
    field_file = small_field(tmp_path / "f.geojson", width_m=280, height_m=200)
    out = tmp_path / "m"
    assert run_main("plan", str(field_file), "--wind", wind, "--planner", "agent", "--agent",
                    str(snake_agent), "--out", str(out)) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["planner"] == "agent" and doc["agent"]["scenario"] == "planar-5x5"
    assert doc["agent"]["grid_turn_deg"] == pytest.approx(turn_deg)
    assert doc["agent"]["wind_level"] == 0.5  # 5 m/s over the scenario's Wmax of 10 m/s
    field = load_field(field_file)
    legs = [g for g in doc["legs"] if g["sortie"] == 1]
    lat = [g["to"][0] for g in legs]
    lon = [g["to"][1] for g in legs]
    flown = field.to_xy(lon, lat)[1:]  # after the climb at home
    # the snake's centres: 62 m cells, the 310 m grid centred on the field, turned
    t = np.radians(turn_deg)
    rot = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    grid_xy = (np.array(SNAKE, float) + 0.5) * 62.0 - 155.0
    centre = np.array(field.area.centroid.coords[0])
    expected = grid_xy @ rot.T + centre
    n = min(doc["agent"]["cells_flown"], len(SNAKE))
    assert n >= 10
    assert np.allclose(flown[:n], expected[:n], atol=0.05)
    for s in doc["sortie_figures"]:
        assert s["energy_wh"] <= s["usable_wh"]
    assert doc["coverage"] > 0.4  # the snake's 62 m steps with a 60 m footprint


def test_a_field_larger_than_the_agents_grid_is_refused(snake_agent, tmp_path, capsys):
    field_file = small_field(tmp_path / "big.geojson", width_m=500, height_m=200)
    out = tmp_path / "m"
    assert run_main("plan", str(field_file), "--wind", "5@270", "--planner", "agent",
                    "--agent", str(snake_agent), "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: the field spans 50")  # 500 m on the sphere's rounding
    assert "m along the agent's grid, larger than its scenario 'planar-5x5'" in err
    assert "310 x 310 m, the grid limit" in err
    assert err.count("\n") == 1 and not out.exists()
