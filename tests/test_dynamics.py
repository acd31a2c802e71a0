"""The rules stated once (world/dynamics): the plain-Python `step` and its numba twin
`compiled_step` agree bit for bit on random small scenarios; every ending is reachable; the
battery rule keeps reported energy equal to what the battery lost."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from windscout.config import FULL_BATTERY_PCT, load_scenario
from windscout.env import TERMINATIONS
from windscout.errors import InvalidActionError
from windscout.world.compiled import mask_bits, step_arrays, step_once
from windscout.world.dynamics import Termination, initial_state, step
from windscout.world.model import SurveyModel


@st.composite
def scenarios(draw):
    """A small planar or 3-D world, with or without charger, truncation and hidden exits,
    and a battery small enough to run out."""
    nx, ny = draw(st.integers(2, 4)), draw(st.integers(2, 4))
    nz = draw(st.sampled_from([1, 1, 2, 3]))
    cells = draw(st.lists(st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1)),
                          min_size=1, max_size=3, unique=True))
    overrides = {
        "world.size_cells": [nx, ny],
        "world.altitudes_m": [30.0, 45.0, 60.0][:nz],
        "goals.cells": [list(c) for c in cells],
        "battery.capacity": draw(st.sampled_from([8.0, 20.0, 100.0])),
        "world.mask_leaving": draw(st.booleans()),
    }
    if draw(st.booleans()):
        overrides["world.charger"] = [draw(st.integers(0, nx - 1)), draw(st.integers(0, ny - 1)),
                                      0]
    if draw(st.booleans()):
        overrides["world.max_steps"] = draw(st.integers(1, 12))
    return overrides, draw(st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0]))


def _compiled_episode(tables, actions):
    """Run `actions` through compiled_step; yield each step's outputs."""
    arrays = step_arrays(tables)
    bits = mask_bits(tables.base_mask)
    labels = np.zeros((max(1, arrays[3].shape[0]), 2))
    cell, battery, flight, n_labels, steps = tables.start, tables.full_battery_pct, 0.0, 0, 0
    for a in actions:
        out = step_once(tables.costs, *arrays, bits, labels, cell, battery, flight, n_labels,
                        steps, a)
        cell, battery, flight, n_labels, steps = out[:5]
        yield out, bits.copy(), labels[:n_labels].copy()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(world=scenarios(), choices=st.lists(st.integers(0, 10**6), min_size=1, max_size=60))
def test_compiled_step_equals_the_reference_step(world, choices):
    overrides, level = world
    model = SurveyModel(load_scenario("planar-5x5", overrides))
    tables = model.tables(level, 0)
    state = initial_state(tables)
    actions = []
    reference = []
    for c in choices:
        valid = np.flatnonzero(state.mask[state.cell])
        if not len(valid):
            break
        a = int(valid[c % len(valid)])
        actions.append(a)
        t = step(tables, state, a)
        reference.append((t, state.cell, state.battery, state.flight_time_s, state.steps,
                          mask_bits(state.mask), state.labels.as_array()))
        if t.termination is not Termination.running:
            break
    for ref, (out, bits, labels) in zip(reference, _compiled_episode(tables, actions)):
        t, cell, battery, flight, steps, ref_bits, ref_labels = ref
        dst, c_battery, c_flight, n_labels, c_steps, reward, term, cost, recharged = out
        assert (dst, c_steps, term, recharged) == (cell, steps, int(t.termination),
                                                    t.recharged)
        # bit for bit: the same float operations in the same order
        assert (c_battery, c_flight, reward, cost) == (battery, flight, t.reward, t.cost)
        np.testing.assert_array_equal(bits, ref_bits)
        np.testing.assert_array_equal(labels, ref_labels)


ENDINGS = {
    # ending: (overrides, wind level, actions)
    "left_domain": ({}, 0.0, [4]),
    "battery_empty": ({"battery.capacity": 5.0}, 1.0, [0, 0, 4]),
    "all_found": ({"goals.cells": [[1, 0]]}, 0.0, [0]),
    "no_valid_actions": ({"world.size_cells": [3, 1], "world.mask_leaving": True,
                          "goals.cells": [[2, 0]], "goals.radius_m": [0.01, 0.01]},
                         0.0, [0, 4]),  # east and back: the start cell has nothing left
    "truncated": ({"world.max_steps": 2}, 0.0, [2, 2]),
}


@pytest.mark.parametrize("ending", list(ENDINGS))
def test_every_ending_is_reached_by_both_steps(ending):
    overrides, level, actions = ENDINGS[ending]
    tables = SurveyModel(load_scenario("planar-5x5", overrides)).tables(level, 0)
    state = initial_state(tables)
    for a in actions:
        t = step(tables, state, a)
    assert t.termination.name == ending
    last = list(_compiled_episode(tables, actions))[-1][0]
    assert Termination(last[6]).name == ending


def test_termination_names_are_the_strings_users_see():
    assert set(TERMINATIONS) == {"all_found", "battery_empty", "left_domain",
                                 "no_valid_actions"}
    assert {t.name for t in Termination} >= set(TERMINATIONS) | {"truncated", "plan_done"}
    assert not Termination.truncated.terminal and Termination.all_found.terminal


@settings(max_examples=40, deadline=None)
@given(level=st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0]), capacity=st.sampled_from([5.0, 9.0]),
       choices=st.lists(st.integers(0, 10**6), min_size=1, max_size=40))
def test_reported_energy_always_agrees_with_the_battery(level, capacity, choices):
    """The battery rule: a move that empties the battery costs what was left."""
    tables = SurveyModel(load_scenario("planar-5x5", {"battery.capacity": capacity})).tables(
        level, 0)
    state = initial_state(tables)
    for c in choices:
        valid = np.flatnonzero(state.mask[state.cell] & (tables.next_cell[state.cell] >= 0))
        if not len(valid):
            break
        before = state.battery
        t = step(tables, state, int(valid[c % len(valid)]))
        assert state.battery == pytest.approx(before - t.cost, abs=1e-9)
        assert 0.0 <= state.battery <= FULL_BATTERY_PCT
        if t.termination is not Termination.running:
            break
    assert state.energy == pytest.approx(FULL_BATTERY_PCT - state.battery, abs=1e-9)
    assert state.battery_trace[-1] == state.battery
    assert len(state.battery_trace) == len(state.path) and len(state.detections) == state.steps


def test_invalid_actions_are_refused_with_the_valid_ones_named():
    tables = SurveyModel(load_scenario("planar-5x5")).tables(0.0, 0)
    state = initial_state(tables)
    step(tables, state, 2)
    with pytest.raises(InvalidActionError, match="outside Discrete"):
        step(tables, state, 8)
    state2 = initial_state(tables)
    step(tables, state2, 0)
    step(tables, state2, 4)
    with pytest.raises(InvalidActionError, match="pruned"):
        step(tables, state2, 0)


def test_a_copied_state_branches_without_touching_the_original():
    tables = SurveyModel(load_scenario("planar-5x5")).tables(0.0, 0)
    state = initial_state(tables)
    step(tables, state, 2)
    branch = state.copy()
    step(tables, branch, 0)
    assert state.steps == 1 and branch.steps == 2
    assert state.mask[state.cell, 0] == 1 and len(state.path) == 2


def test_gusts_cost_each_move_at_the_time_it_is_flown():
    """Winds that change with time go through the same step: no cost table, the cost of a
    move is the power model's at the flight time it is flown; same seed, same gusts."""
    from windscout.env import SurveyEnv

    costs = []
    for _ in range(2):
        env = SurveyEnv("planar-5x5", {"wind.kind": "gusts"})
        env.reset(seed=5, options={"wind": 1.0})
        assert env.tables.costs is None
        run = []
        for a in (0, 0, 2, 2):
            cell, t = env.state.cell, env.state.flight_time_s
            expected = env.model.move_costs(env.wind, t, np.array([cell]), np.array([a]))[0]
            _, reward, _, _, info = env.step(a)
            assert info["energy"] == expected
            assert reward == pytest.approx(-expected + 50.0 * info["new_detections"], abs=1e-12)
            run.append(info["energy"])
        costs.append(run)
    assert costs[0] == costs[1] and len(set(costs[0])) > 1


@pytest.mark.parametrize(("scenario", "level"), [("planar-5x5", 1.0), ("sparse-charging", -1.0),
                                                 ("altitude-3d", 0.0)])
def test_a_plan_flown_on_the_tables_is_the_plan_flown_through_the_env(scenario, level):
    """world.rollout.fly (dynamics.step directly) and the env driver give one record, and
    the sweep baseline (which flies through fly) is that record."""
    from windscout.agents.evaluate import rollout
    from windscout.env.survey import SurveyEnv
    from windscout.planners.coverage import fly_coverage, plan_actions, sweep_cells
    from windscout.world.rollout import fly

    cfg = load_scenario(scenario)
    model = SurveyModel(cfg)
    grid = model.grid
    actions = plan_actions(grid, grid.index(cfg.world.start),
                           sweep_cells(grid, "x", 0, cfg.world.start))
    direct = fly(model.tables(level, 0), actions, policy="coverage")
    moves = iter(actions)
    through_env = rollout(SurveyEnv(config=cfg, perception_cache=True),
                          lambda obs, info: next(moves, None), level, 0, policy="coverage")
    assert direct.as_dict() == through_env.as_dict()
    assert fly_coverage(cfg, level, 0, live=False).as_dict() == direct.as_dict()
    assert direct.energy <= FULL_BATTERY_PCT * (direct.recharges + 1)


@settings(max_examples=12, deadline=None)
@given(st.sampled_from([("planar-5x5", None), ("sparse-charging", None), ("altitude-3d", None),
                        ("planar-5x5", 16)]),
       st.sampled_from([-1.0, 0.0, 0.5]), st.integers(0, 2**16), st.sampled_from(["q", "double-q"]),
       st.booleans())
def test_evaluate_on_the_tables_is_the_greedy_flight_through_the_env(case, level, seed, algo,
                                                                     live):
    """`evaluate` flies a steady wind on the world model's tables; the greedy policy through
    the Gymnasium env (the reference, and the path gusts take) flies the same record, for
    random Q-tables of the paper's state and of the found-set state (16 sets: 4 goals)."""
    from windscout.agents.evaluate import evaluate, greedy_policy, rollout
    from windscout.agents.tabular import TabularAgent
    from windscout.env.survey import SurveyEnv

    scenario, found_sets = case
    cfg = load_scenario(scenario)
    model = SurveyModel(cfg)
    agent = TabularAgent.create(model.grid.next_cell, algo, alpha=0.1, gamma=0.9,
                                battery_bins=3, leaving_q_init=-1e3, found_sets=found_sets)
    agent.tables[:] = np.random.default_rng(seed).normal(size=agent.tables.shape)
    env = SurveyEnv(config=cfg, perception_cache=not live)
    reference = rollout(env, greedy_policy(agent, env), level, 0, policy="rl")
    assert evaluate(agent, cfg, level, 0, live=live).as_dict() == reference.as_dict()
