"""The exact optimum with known goals (planners.optimum): equal to brute force over action
sequences flown through `dynamics.step`, replayed to its own energy, never worse than the
sweep, and the `optimum` command."""

from __future__ import annotations

import json
import math
import subprocess
from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.cli_run import cli
from windscout.config import PAPER_WIND_LEVELS, load_scenario
from windscout.errors import WindscoutError
from windscout.planners.coverage import fly_coverage
from windscout.planners.goal_sets import goal_sets
from windscout.planners.optimum import (
    EXTRA_KEYS,
    _search_compiled,
    label_setting,
    sighting_bounds,
    solve_optimum,
)
from windscout.world.dynamics import Termination, initial_state, step
from windscout.world.model import SurveyModel
from windscout.world.rollout import Rollout, fly


def brute_force(tables, max_depth: int) -> float:
    """The least energy of any action sequence of at most `max_depth` moves that the
    environment ends `all_found` (depth-first through `dynamics.step`, bounded by the best
    found so far); inf if none."""
    best = [math.inf]

    def search(state, depth):
        if depth == max_depth:
            return
        for a in np.flatnonzero(state.valid_actions):
            if tables.next_cell[state.cell, a] < 0:
                continue  # leaving the grid ends the flight (left_domain)
            if state.energy + tables.costs[state.cell, a] > best[0]:
                continue
            nxt = state.copy()
            t = step(tables, nxt, int(a))
            if t.termination is Termination.all_found:
                best[0] = min(best[0], nxt.energy)
            elif t.termination is Termination.running:
                search(nxt, depth + 1)

    search(initial_state(tables), 0)
    return best[0]


@lru_cache(maxsize=64)
def tiny_model(nx: int, ny: int, goals: tuple, start: tuple, charger: tuple | None,
               capacity: float) -> SurveyModel:
    cfg = load_scenario("planar-5x5", {
        "world.size_cells": [nx, ny], "goals.cells": [list(g) for g in goals],
        "world.start": [*start, 0], "world.charger": None if charger is None else [*charger, 0],
        "battery.capacity": capacity})
    return SurveyModel(cfg)


@st.composite
def tiny_grids(draw):
    nx, ny = draw(st.integers(2, 3)), draw(st.integers(2, 3))
    cell = st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1))
    goals = tuple(draw(st.lists(cell, min_size=1, max_size=2, unique=True)))
    start = draw(cell)
    charger = draw(st.one_of(st.none(), cell.filter(lambda c: c != start)))
    # 100: the battery never binds; 12 and 8: a move costs 23-49 %, so it does
    capacity = draw(st.sampled_from([100.0, 12.0, 8.0]))
    wind = draw(st.sampled_from(PAPER_WIND_LEVELS))
    return tiny_model(nx, ny, goals, start, charger, capacity), wind


@given(tiny_grids())
def test_the_optimum_equals_brute_force_over_action_sequences(case):
    model, wind = case
    tables = model.tables(wind)
    try:
        o = solve_optimum(model, wind)
    except WindscoutError:
        # no plan: brute force finds none either (a plan of energy E has at most E/min cost
        # moves; with no plan, search a generous depth)
        assert brute_force(tables, 9) == math.inf
        return
    c_min = tables.costs[tables.next_cell >= 0].min()
    depth = int(o.energy / c_min) + 1
    assert brute_force(tables, depth) == pytest.approx(o.energy, abs=1e-9)
    assert o.proven and o.lower_bound == o.energy
    replay = fly(tables, o.actions, policy="optimum")
    assert replay.termination == "all_found" and replay.energy == o.energy
    # the search under the pruning rule (used pairs as a resource, rule 8) agrees wherever
    # the optimum flies no pair twice
    gs = goal_sets(tables)
    pruned = label_setting(tables, gs, sighting_bounds(tables, gs), prune=True)
    assert o.relaxed_energy is None and pruned.energy == pytest.approx(o.energy, abs=1e-9)


@given(st.integers(2, 4), st.integers(2, 4), st.integers(0, 2**16), st.sampled_from(
    PAPER_WIND_LEVELS))
def test_the_compiled_search_gives_the_reference_optimum(nx, ny, seed, wind):
    rng = np.random.default_rng(seed)
    cells = [(int(i), int(j)) for i, j in zip(rng.integers(0, nx, 3), rng.integers(0, ny, 3))]
    model = tiny_model(nx, ny, tuple(dict.fromkeys(cells)), (0, 0), None,
                       float(rng.choice([100.0, 15.0])))
    tables = model.tables(wind)
    gs = goal_sets(tables)
    reference = label_setting(tables, gs, sighting_bounds(tables, gs))
    compiled = _search_compiled(tables, gs)
    assert (reference.actions is None) == (compiled.actions is None)
    if reference.actions is not None:
        assert compiled.energy == pytest.approx(reference.energy, abs=1e-9)
        assert fly(tables, compiled.actions).energy == compiled.energy


@pytest.mark.parametrize("wind", PAPER_WIND_LEVELS)
def test_planar_5x5_is_proven_fast_replays_and_beats_the_sweep(wind):
    cfg = load_scenario("planar-5x5")
    o = solve_optimum(SurveyModel(cfg), wind)
    assert o.proven and o.seconds < 5.0
    assert o.lower_bound <= o.energy
    replay = fly(SurveyModel(cfg).tables(wind), o.actions, policy="optimum")
    assert replay.termination == "all_found" and replay.energy == o.energy
    assert replay.path == o.rollout.path
    sweep = fly_coverage(cfg, wind, live=False)
    if sweep.termination == "all_found":
        assert o.energy <= sweep.energy


def test_sparse_charging_recharges_where_one_battery_is_too_little():
    model = SurveyModel(load_scenario("sparse-charging"))
    at_wmax = solve_optimum(model, 1.0)
    assert at_wmax.proven and at_wmax.rollout.recharges >= 1 and at_wmax.energy > 100.0
    assert min(at_wmax.rollout.battery_pct) > 0.0
    calm = solve_optimum(model, -1.0)
    assert calm.proven and calm.energy < 5.0


def test_the_hand_checkable_detour_around_the_headwind():
    # tests/test_agents_learning.py: 3x3, the goal at (2, 0), wind toward −x; NE then SE
    # (2 x 12.156) beats E, E (2 x 18.5)
    cfg = load_scenario("planar-5x5", {"world.size_cells": [3, 3], "goals.cells": [[2, 0]]})
    model = SurveyModel(cfg)
    o = solve_optimum(model, -1.0)
    g = model.grid
    assert o.rollout.path == [g.index(c) for c in ((0, 0, 0), (1, 1, 0), (2, 0, 0))]
    assert o.energy == pytest.approx(2 * 12.156, abs=1e-3) and o.proven


def test_bad_inputs_name_what_is_wrong():
    model = SurveyModel(load_scenario("planar-5x5"))
    with pytest.raises(WindscoutError, match="layout -1"):
        solve_optimum(model, 0.0, layout=-1)
    tiny = SurveyModel(load_scenario("planar-5x5", {"goals.radii_m": [0.01] * 4}))
    with pytest.raises(WindscoutError, match="goal 0 .* never detected"):
        solve_optimum(tiny, 0.0)
    far = SurveyModel(load_scenario("sparse-charging", {"world.charger": None}))
    with pytest.raises(WindscoutError, match="goal 1 cannot be reached on one battery"):
        solve_optimum(far, 1.0)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return cli(*args)


def test_optimum_cli_writes_rollouts_that_round_trip(tmp_path):
    out = tmp_path / "f.json"
    result = _cli("optimum", "planar-5x5", "--wind", "1", "--json", str(out), "--png",
                  str(tmp_path / "f.png"))
    assert result.returncode == 0, result.stderr
    assert "optimum with known goals" in result.stdout and (tmp_path / "f.png").exists()
    doc = json.loads(out.read_text())
    assert doc["scenario"] == "planar-5x5" and doc["layout"] == 0
    (record,) = doc["rollouts"]
    extra = {k: record.pop(k) for k in EXTRA_KEYS}
    assert extra["proven"] is True and extra["lower_bound"] == record["energy"]
    ro = Rollout.from_dict(record)
    model = SurveyModel(load_scenario("planar-5x5"))
    assert ro.termination == "all_found" and ro.policy == "optimum"
    assert ro.energy == solve_optimum(model, 1.0).energy


@pytest.mark.parametrize("args, message", [
    (("--layout", "-1"), "layout -1"),
    (("--set", "goals.radii_m=[0.01,0.01,0.01,0.01]"), "never detected"),
    (("--wind", "3"), "wind"),
])
def test_optimum_cli_bad_input_exits_2_with_one_line(args, message):
    result = _cli("optimum", "planar-5x5", *args)
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
