"""The energy of flying is stated once, in world/dynamics.py: the grid's move costs and the
backends' percent <-> joules call it, and no module under flight/ or mission/ restates the
cost rule or a unit conversion of its own (the mission's watt-hours come from the vehicle
profile, physics/vehicle.py)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from windscout.config import load_scenario
from windscout.world.dynamics import (
    JOULES_PER_WH,
    battery_pct,
    joules_to_pct,
    pct_to_joules,
    straight_costs,
)
from windscout.world.grid import DOWN, UP
from windscout.world.model import SurveyModel

SRC = Path(__file__).resolve().parents[1] / "src" / "windscout"


def _restatements(path: Path) -> list[str]:
    """Calls of the power model's lateral cost, uses of FULL_BATTERY_PCT and arithmetic with
    3600 (J per Wh) in one module's code (docstrings and comments aside)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "lateral_cost":
            found.append(f"{path.name}:{node.lineno} lateral_cost(...)")
        elif isinstance(node, ast.Name) and node.id == "FULL_BATTERY_PCT":
            found.append(f"{path.name}:{node.lineno} FULL_BATTERY_PCT")
        elif isinstance(node, ast.BinOp) and any(
                isinstance(side, ast.Constant) and side.value == 3600
                for side in (node.left, node.right)):
            found.append(f"{path.name}:{node.lineno} arithmetic with 3600")
    return found


@pytest.mark.parametrize("folder", ["flight", "mission"])
def test_no_module_outside_world_restates_the_energy(folder):
    found = [hit for path in sorted((SRC / folder).glob("*.py")) for hit in _restatements(path)]
    assert found == []


def test_percent_and_joules_are_one_statement_both_ways():
    assert JOULES_PER_WH == 3600.0
    for pct, wh in ((0.0, 89.2), (1.3784166124131945, 89.2), (100.0, 50.0), (37.5, 1.0)):
        j = pct_to_joules(pct, wh)
        assert j == pct / 100.0 * (wh * 3600.0)
        assert joules_to_pct(j, wh) == pytest.approx(pct, rel=1e-15)


@pytest.mark.parametrize("name", ["planar-5x5", "altitude-3d"])
def test_the_move_costs_are_the_straight_costs_of_the_moves(name):
    """`SurveyModel.move_costs` is `straight_costs` of each move (its vector, the wind at its
    midpoint, ±1 layer up or down) in battery percent, bit for bit."""
    model = SurveyModel(load_scenario(name))
    g = model.grid
    wind = model.wind_field(1.0)
    cells, acts = np.divmod(np.arange(g.n_cells * g.n_actions), g.n_actions)
    vec = g.move_vectors_m[cells, acts]
    mid = g.centres_m[cells] + 0.5 * vec
    inside = g.next_cell[cells, acts] >= 0
    layers = np.where((acts == UP) & inside, 1.0, np.where((acts == DOWN) & inside, -1.0, 0.0))
    cost = straight_costs(model.power, vec, lambda m: wind.velocity(mid[m]), layers,
                          model.climb_cost, model.cfg.power.descend_factor)
    table = battery_pct(cost, model.capacity).reshape(g.n_cells, g.n_actions)
    np.testing.assert_array_equal(table, model.move_costs(wind))
    if g.n_actions > 8:  # a climb costs the climb cost, a descent descend_factor of it
        up = model.move_costs(wind)[g.index((0, 0, 0)), UP]
        assert up == battery_pct(model.climb_cost, model.capacity)
