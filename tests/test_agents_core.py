"""The building blocks of the learners: the twin generators, the schedules, label matching,
the Q-table's initialisation and layout."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from windscout.agents.rng import (
    SplitMix64,
    hashed_uniform,
    hashed_uniforms,
    nb_index,
    nb_uniform,
    seed_state,
)
from windscout.agents.schedules import episodic_epsilon, make_plan
from windscout.agents.settings import TrainSettings
from windscout.agents.tabular import TabularAgent, as_grid, battery_bin
from windscout.config import RewardConfig, load_scenario
from windscout.errors import ConfigError
from windscout.world.compiled import match_labels
from windscout.world.grid import Grid
from windscout.world.labels import LabelSet
from windscout.world.model import SurveyModel

_DEFAULTS = TrainSettings()
AGENT = {"alpha": _DEFAULTS.alpha, "gamma": _DEFAULTS.gamma, "battery_bins": 1,
         "leaving_q_init": RewardConfig().leaving_q_init}  # the defaults of a training run
PLAN = {"schedule": _DEFAULTS.schedule, "epsilon": _DEFAULTS.epsilon,
        "epsilon_init": _DEFAULTS.epsilon_init, "phase1_share": _DEFAULTS.phase1_share}


@given(st.integers(0, 2**64 - 1), st.integers(1, 12))
def test_numba_generator_draws_the_python_stream(state, n):
    py = SplitMix64(state)
    nb = state
    for _ in range(20):
        nb, u = nb_uniform(np.uint64(nb))  # (a returned uint64 comes back as a Python int)
        assert u == py.uniform()
        assert 0.0 <= u < 1.0
        nb, k = nb_index(np.uint64(nb), n)
        assert k == py.index(n)
        assert int(nb) == py.state


def test_splitmix64_reference_values():
    # SplitMix64 seeded with 0 (Vigna's reference implementation): first outputs.
    rng = SplitMix64(0)
    assert [rng.next_u64() for _ in range(3)] == [
        0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]


def test_seeds_and_counters_give_distinct_streams():
    assert seed_state(0) != seed_state(1) != seed_state(0, 1)
    draws = [hashed_uniform(3, 1, e) for e in range(1000)]
    assert len(set(draws)) == 1000 and 0.4 < np.mean(draws) < 0.6
    assert hashed_uniform(3, 1, 17) == draws[17]


@given(st.integers(0, 2**31), st.integers(0, 5),
       st.lists(st.integers(0, 2**40), min_size=1, max_size=20))
def test_the_batched_counter_draws_equal_the_scalar_ones(seed, stream, counters):
    batched = hashed_uniforms(seed, stream, np.array(counters, np.uint64))
    assert batched.tolist() == [hashed_uniform(seed, stream, c) for c in counters]


def test_episodic_epsilon_is_the_papers_formula():
    total = 100
    eps = episodic_epsilon(np.arange(total + 5), total, 0.1)
    assert eps[0] == 1.0  # ε_init ** 0
    e = 30
    assert eps[e] == pytest.approx(0.1 ** ((e / total) / (1 - e / total)))
    assert eps[50] == pytest.approx(0.1)  # the exponent is 1 halfway
    assert np.all(np.diff(eps[:total]) < 0)
    assert np.all(eps[total:] == 0.0)  # e/E → 1: the limit, never a division by zero


@given(st.integers(1, 400), st.floats(0.01, 0.99))
def test_episodic_epsilon_is_a_probability(total, eps_init):
    eps = episodic_epsilon(np.arange(total), total, eps_init)
    assert np.all((eps >= 0) & (eps <= 1)) and np.all(np.isfinite(eps))


def test_two_phase_plan():
    levels = (-1.0, -0.5, 0.0, 0.5, 1.0)
    plan = make_plan(1000, levels, 0, lambda e: e // 100, **PLAN)
    assert (plan.phase[:500] == 1).all() and (plan.phase[500:] == 2).all()
    for n, level in enumerate(levels):  # phase 1: one block per wind level, constant ε
        assert (plan.wind_level[n * 100:(n + 1) * 100] == level).all()
    assert (plan.epsilon[:500] == 0.1).all()
    np.testing.assert_array_equal(plan.epsilon[500:], episodic_epsilon(np.arange(500), 500, 0.1))
    assert set(plan.wind_level[500:]) == set(levels)  # phase 2: all winds, drawn per episode
    np.testing.assert_array_equal(plan.layout, np.arange(1000) // 100)
    again = make_plan(1000, levels, 0, lambda e: e // 100, **PLAN)
    np.testing.assert_array_equal(plan.wind_level, again.wind_level)
    with pytest.raises(ConfigError, match="schedule"):
        make_plan(10, levels, 0, lambda e: 0, **{**PLAN, "schedule": "linear"})


@given(st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20)), max_size=30),
       st.floats(0.5, 8.0))
def test_compiled_label_matching_equals_labelset(points, radius):
    # Points on a coarse lattice land exactly on the radius often: the boundary case.
    pts = np.round(np.asarray(points, float).reshape(-1, 2) * 4) / 4
    labels = LabelSet(radius)
    expected = [labels.add(pts[i:i + 3]) for i in range(0, len(pts), 3)]
    buf = np.zeros((max(1, len(pts)), 2))
    n = 0
    got = []
    for i in range(0, len(pts), 3):
        before = n
        n = match_labels(buf, n, pts, i, min(i + 3, len(pts)), radius * radius)
        got.append(n - before)
    assert got == expected
    np.testing.assert_array_equal(buf[:n], labels.as_array())


def test_q_table_starts_at_minus_100_for_leaving_actions():
    cfg = load_scenario("planar-5x5")
    grid = Grid.from_config(cfg.world)
    agent = TabularAgent.create(grid.next_cell, "double-q", **{**AGENT, "battery_bins": 3})
    assert agent.tables.shape == (2, 25, 5, 3, 8)
    leaving = grid.next_cell < 0
    q = agent.q.transpose(0, 3, 1, 2)  # (cell, action, wind, bins)
    assert (q[leaving] == -100.0).all() and (q[~leaving] == 0.0).all()
    corner = grid.index((0, 0, 0))  # W, SW, S, NW and SE leave the grid from (0, 0)
    assert sorted(np.flatnonzero(agent.q[corner, 0, 0] == -100.0)) == [3, 4, 5, 6, 7]
    xyz = as_grid(agent.q, grid.shape)
    assert xyz.shape == (5, 5, 1, 5, 3, 8)
    i, j = 3, 1
    np.testing.assert_array_equal(xyz[i, j, 0], agent.q[grid.index((i, j, 0))])


def test_battery_bins():
    assert battery_bin(100.0, 1) == 0
    assert [battery_bin(b, 4) for b in (0.0, 24.9, 25.0, 99.9, 100.0)] == [0, 0, 1, 3, 3]


def test_agent_rejects_bad_settings():
    next_cell = SurveyModel(load_scenario("planar-5x5")).grid.next_cell
    with pytest.raises(ConfigError, match="allowed: q, sarsa, expected-sarsa, double-q"):
        TabularAgent.create(next_cell, "dqn", **AGENT)
    with pytest.raises(ConfigError, match="alpha"):
        TabularAgent.create(next_cell, "q", **{**AGENT, "alpha": 0.0})


def test_greedy_and_epsilon_greedy_choose_valid_actions_only():
    next_cell = Grid.from_config(load_scenario("planar-5x5").world).next_cell
    agent = TabularAgent.create(next_cell, "q", **AGENT)
    s = (12, 2, 0)
    agent.tables[0, 12, 2, 0] = [5, 9, 1, 9, 0, 0, 0, 0]
    mask = np.array([1, 0, 1, 1, 1, 1, 1, 1], np.int8)  # action 1 pruned
    assert agent.greedy_action(s, mask) == 3
    rng = SplitMix64(1)
    picks = {agent.select(s, mask, 1.0, rng) for _ in range(300)}
    assert picks == {0, 2, 3, 4, 5, 6, 7}
    assert {agent.select(s, mask, 0.0, rng) for _ in range(50)} == {3}
