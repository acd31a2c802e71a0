"""The wind-aware baselines (planners/): the sweep along the cheaper axis, the lawnmower and
the greedy planner fly through world.dynamics.step and give the env's record; and
`windscout.evaluate_policy` flies any outside rule as `evaluate` flies an agent."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from windscout.agents.evaluate import rollout
from windscout.config import load_scenario
from windscout.env.survey import SurveyEnv
from windscout.planners.baselines import fly_baseline
from windscout.planners.coverage import AXES, coverage_plan, planned_energy
from windscout.planners.greedy import GreedyPlanner, fly_greedy
from windscout.world.model import SurveyModel
from windscout.world.rollout import fly


def _through_env(cfg, actions, level, policy):
    moves = iter(actions)
    return rollout(SurveyEnv(config=cfg, perception_cache=True),
                   lambda obs, info: next(moves, None), level, 0, policy=policy)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(level=st.floats(-1.0, 1.0), direction=st.floats(0.0, 360.0),
       scenario=st.sampled_from(["planar-5x5", "altitude-3d"]), overlap=st.sampled_from(
           [None, 0.6]))
def test_the_best_axis_is_never_costlier_than_either(level, direction, scenario, overlap):
    # One goal at the last cell of both sweeps from (0, 0): nothing ends a flight early but
    # the battery, so the flown energy is the planned energy up to a battery's worth.
    cfg = load_scenario(scenario, {"wind.direction_deg": direction, "goals.cells": [[4, 4]],
                                   "goals.radii_m": None, "goals.radius_m": [0.4, 0.4]})
    tables = SurveyModel(cfg).tables(level, 0)
    best = coverage_plan(tables, "best", 0, overlap)
    flown_best = fly(tables, best.actions).energy
    assert best.axis_energy[best.axis] == planned_energy(tables, best.actions)
    for axis in AXES:
        plan = coverage_plan(tables, axis, 0, overlap)
        assert best.axis_energy[axis] == planned_energy(tables, plan.actions)
        assert best.axis_energy[best.axis] <= best.axis_energy[axis]
        assert flown_best <= fly(tables, plan.actions).energy + 1e-9  # two empty batteries


@pytest.mark.parametrize(("scenario", "level"), [("planar-5x5", -1.0), ("planar-5x5", 0.5),
                                                 ("altitude-3d", 1.0),
                                                 ("sparse-charging", -0.5)])
@pytest.mark.parametrize("planner", ["sweep", "lawnmower", "greedy"])
def test_baselines_flown_through_fly_equal_their_actions_through_the_env(scenario, level,
                                                                         planner):
    cfg = load_scenario(scenario)
    tables = SurveyModel(cfg).tables(level, 0, live=False)
    if planner == "greedy":
        greedy = GreedyPlanner(tables)
        direct, actions = fly(tables, greedy, "greedy"), greedy.actions
    else:
        plan = coverage_plan(tables, "best", 0, None if planner == "sweep" else 0.6)
        direct, actions = fly(tables, plan.actions, plan.policy), plan.actions
    assert direct.as_dict() == _through_env(cfg, actions, level, direct.policy).as_dict()
    assert direct.as_dict() == fly_baseline(tables, planner).rollout.as_dict()


def test_live_and_cached_perception_fly_the_same_baseline():
    cfg = load_scenario("altitude-3d")
    model = SurveyModel(cfg)
    for planner in ("sweep", "greedy"):
        live = fly_baseline(model.tables(0.5, 0, live=True), planner).rollout
        assert live.as_dict() == fly_baseline(model.tables(0.5, 0), planner).rollout.as_dict()


def test_greedy_finds_every_goal_on_planar_5x5_in_calm_air():
    ro = fly_greedy(load_scenario("planar-5x5"), 0.0)
    assert ro.termination == "all_found" and ro.detected == ro.goals == 4
    assert ro.battery_end > 0


def test_greedy_sees_by_the_camera_footprint_and_stops_within_the_battery():
    cfg = load_scenario("planar-5x5")
    tables = SurveyModel(cfg).tables(1.0, 0)
    greedy = GreedyPlanner(tables)
    # At 30 m a frame (60 x 33.75 m) covers only the centre under it: a move east from (0, 0)
    # sees (0, 0) and (1, 0), and its midpoint frame sees no centre.
    assert greedy.seen_by_move(0, 0).nonzero()[0].tolist() == [0, 1]
    ro = fly(tables, greedy, "greedy")
    assert ro.termination in ("plan_done", "all_found") and ro.battery_end > 0
    # the higher layer of altitude-3d: one frame at 120 m sees 4 x 3 centres
    high = GreedyPlanner(SurveyModel(load_scenario("altitude-3d")).tables(0.0, 0))
    up_from_layer_1 = high.tables.grid.index((2, 2, 1))
    assert high.seen_by_move(up_from_layer_1, 8).sum() > 3


def test_evaluate_policy_is_fly_of_the_same_rule():
    import windscout

    def east_then_north(obs, info):  # a hand-written rule: east while it can, then north
        i, j = int(obs[0]), int(obs[1])
        for action, inside in ((0, i < 4), (2, j < 4)):
            if inside and info["action_mask"][action]:
                return action
        return None

    result = windscout.evaluate_policy(east_then_north, "planar-5x5", winds=[-1.0, 0.0],
                                       layouts=[0], name="rule", live=False)
    assert [r.wind_level for r in result.rollouts] == [-1.0, 0.0]
    model = SurveyModel(load_scenario("planar-5x5"))

    def choose(state):
        i, j, _ = model.grid.cell(state.cell)
        return east_then_north([i, j], {"action_mask": state.mask[state.cell]})

    for r in result.rollouts:
        assert r.as_dict() == fly(model.tables(r.wind_level, 0), choose, "rule").as_dict()
    table = result.table()
    assert list(table["wind_level"]) == [-1.0, 0.0] and "return" in table
    assert list(table["energy"]) == [r.energy for r in result.rollouts]
