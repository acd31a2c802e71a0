"""CP-SAT on the sighting graph (planners.cpsat): its plans replay to what they report, never
beat the exact optimum, its bounds stay below it, the time limit holds, the fallback of
`solve_optimum` above the state cap, the ceiling, and `optimum --ceiling`."""

from __future__ import annotations

import json
import subprocess
import time
from itertools import combinations

import numpy as np
import pytest

from tests.cli_run import cli
from windscout.config import load_scenario
from windscout.errors import WindscoutError
from windscout.planners import optimum as optimum_module
from windscout.planners.cpsat import CEILING_KEYS, solve_ceiling, solve_cpsat
from windscout.planners.goal_sets import GoalSets, goal_sets
from windscout.planners.optimum import label_setting, solve_optimum
from windscout.world.model import SurveyModel
from windscout.world.rollout import Rollout, fly

SMALL_EXPLORATION = {"world.size_cells": [7, 7], "world.altitudes_m": [30.0, 45.0],
                     "goals.count": 4}


def _check_against_exact(model, wind):
    exact = solve_optimum(model, wind)
    c = solve_cpsat(model, wind, time_limit_s=10)
    replay = fly(model.tables(wind), c.actions, policy="optimum")
    assert replay.termination == "all_found" and replay.energy == c.energy
    assert c.rollout.path == replay.path and c.solver == "cp-sat"
    assert c.energy >= exact.energy - 1e-9  # CP-SAT plans are upper bounds
    assert c.lower_bound <= exact.energy + 1e-9  # ...and its bound is a grid lower bound
    assert c.proven == (c.energy <= c.lower_bound + 1e-9)
    return exact, c


@pytest.mark.parametrize("wind", [-1.0, 0.5])
def test_cpsat_on_planar_5x5_replays_and_meets_the_exact_optimum(wind):
    exact, c = _check_against_exact(SurveyModel(load_scenario("planar-5x5")), wind)
    # every sighting move is kept on 5x5: the graph is exact for first sightings
    assert c.energy == pytest.approx(exact.energy, abs=1e-6)


@pytest.mark.parametrize("wind", [-1.0, 1.0])
def test_cpsat_on_a_small_exploration_variant(wind):
    _check_against_exact(SurveyModel(load_scenario("exploration-630", SMALL_EXPLORATION)),
                         wind)


def test_solve_optimum_falls_back_to_cpsat_above_the_state_cap(monkeypatch):
    model = SurveyModel(load_scenario("planar-5x5"))
    exact = solve_optimum(model, 0.0)
    monkeypatch.setattr(optimum_module, "MAX_STATES", 10)
    o = solve_optimum(model, 0.0, time_limit_s=10)
    assert o.solver == "cp-sat" and o.lower_bound <= exact.energy <= o.energy + 1e-9
    assert "clustered-goal relaxation" in o.note
    charging = SurveyModel(load_scenario("sparse-charging"))
    with pytest.raises(WindscoutError, match="does not model the charger"):
        solve_optimum(charging, 1.0)


def test_a_tiny_time_limit_is_respected():
    model = SurveyModel(load_scenario("exploration-630", {"goals.count": 6}))
    t0 = time.perf_counter()
    try:
        o = solve_cpsat(model, 0.0, time_limit_s=0.05)
    except WindscoutError as e:
        assert "time-limit" in str(e)
    else:
        assert not o.proven or o.energy <= o.lower_bound + 1e-9
    assert time.perf_counter() - t0 < 15.0  # graph + one replay, no search to speak of


def _exact_ceiling(tables) -> int:
    """The most goals of any one-battery flight, by the exact search on each goal subset."""
    gs = goal_sets(tables)
    best = 0
    for k in range(1, gs.n_goals + 1):
        for subset in combinations(range(gs.n_goals), k):
            bits = sum(1 << g for g in subset)
            found = gs.found & bits
            # renumber the subset's goals 0..k-1
            sub = np.zeros_like(found)
            for i, g in enumerate(subset):
                sub |= ((found >> g) & 1) << i
            if label_setting(tables, GoalSets(sub, k, gs.exact)).actions is not None:
                best = k
                break
    return best


@pytest.mark.parametrize("capacity", [100.0, 30.0, 12.0])
def test_the_ceiling_on_planar_5x5_equals_the_exact_search(capacity):
    model = SurveyModel(load_scenario("planar-5x5", {"battery.capacity": capacity}))
    c = solve_ceiling(model, 0.0, time_limit_s=10)
    exact = _exact_ceiling(model.tables(0.0))
    assert c.found == exact and c.found <= c.upper_bound <= c.goals == 4
    assert c.energy < 100.0 and c.rollout.battery_end > 0.0
    replay = fly(model.tables(0.0), c.actions)
    assert replay.detected == c.found and replay.energy == c.energy
    assert solve_ceiling(model, 0.0, time_limit_s=10) is c  # cached


def test_the_ceiling_on_exploration_630_where_all_ten_fit_one_battery():
    model = SurveyModel(load_scenario("exploration-630"))
    exact = solve_optimum(model, 1.0)
    assert exact.proven and exact.energy < 100.0  # the exact search: all 10 fit
    c = solve_ceiling(model, 1.0, time_limit_s=8)
    assert c.found == c.goals == c.upper_bound == 10 and c.proven
    assert c.energy >= exact.energy - 1e-9


def _cli(*args: str) -> subprocess.CompletedProcess:
    return cli(*args)


def test_ceiling_cli_writes_rollouts_that_round_trip(tmp_path):
    out = tmp_path / "c.json"
    result = _cli("optimum", "planar-5x5", "--ceiling", "--wind", "0", "--time-limit", "5",
                  "--json", str(out))
    assert result.returncode == 0, result.stderr
    assert "most goals on one battery" in result.stdout and "4/4" in result.stdout
    (record,) = json.loads(out.read_text())["rollouts"]
    extra = {k: record.pop(k) for k in CEILING_KEYS}
    assert extra["found"] == 4 and extra["upper_bound"] == 4 and extra["proven"] is True
    ro = Rollout.from_dict(record)
    assert ro.policy == "ceiling" and ro.detected == 4 and ro.termination == "all_found"


@pytest.mark.parametrize("args, message", [
    (("--layout", "-1"), "layout -1"),
    (("--set", "goals.radii_m=[0.01,0.01,0.01,0.01]"), "never detected"),
])
def test_ceiling_cli_bad_input_exits_2_with_one_line(args, message):
    result = _cli("optimum", "planar-5x5", "--ceiling", *args)
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
