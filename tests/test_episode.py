"""world/episode.py: a reset's wind level and goal layout are drawn by one function, whose
compiled twin gives the same draws, and both environments follow it; the vector env's ends
are `Termination`'s."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

import windscout.env.vector as vector_module
from windscout.config import load_scenario
from windscout.env.survey import SurveyEnv
from windscout.env.vector import SurveyVectorEnv
from windscout.world import compiled, episode
from windscout.world.dynamics import Termination
from windscout.world.episode import WIND_DRAWS, draw_episode, layout_of, layout_period
from windscout.world.model import SurveyModel

RELOCATING = {"goals.layout": "random", "goals.cells": None, "goals.count": 3,
              "goals.relocate_every": 2}


@njit(cache=False)
def _compiled_draws(draws, next_draw, lanes, episodes, every, draw):
    out = np.zeros((len(lanes), 3), np.int64)
    for j in range(len(lanes)):
        k, lay, drawn_out = draw_episode(draws, next_draw, lanes[j], episodes[j], every, draw)
        out[j, 0] = k
        out[j, 1] = lay
        out[j, 2] = drawn_out
    return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_lanes=st.integers(1, 4), block=st.integers(1, 6),
       every=st.integers(0, 5), draw=st.booleans(), resets=st.integers(1, 30))
def test_the_compiled_twin_draws_what_the_reference_draws(seed, n_lanes, block, every, draw,
                                                           resets):
    rng = np.random.default_rng(seed)
    draws = rng.integers(5, size=(n_lanes, block))
    lanes = rng.integers(n_lanes, size=resets)
    episodes = rng.integers(0, 1000, size=resets)
    # each lane draws at most its block (the caller refills in between)
    lanes = np.array([i for j, i in enumerate(lanes) if (lanes[:j + 1] == i).sum() <= block],
                     np.int64)
    episodes = episodes[:len(lanes)]
    twin_next = np.zeros(n_lanes, np.int64)
    got = _compiled_draws(draws, twin_next, lanes, episodes, every, draw)
    ref_next = np.zeros(n_lanes, np.int64)
    want = [draw_episode(draws, ref_next, int(i), int(e), every, draw)
            for i, e in zip(lanes, episodes)]
    assert got.tolist() == [[int(k), int(lay), int(out)] for k, lay, out in want]
    assert twin_next.tolist() == ref_next.tolist()
    assert all(lay == (e // every if every else 0) for (_, lay, _), e in zip(want, episodes))


@pytest.mark.parametrize("overrides", [None, RELOCATING, {**RELOCATING,
                                                          "goals.relocate_every": None}])
def test_the_layout_rule_is_the_models(overrides):
    cfg = load_scenario("planar-5x5", overrides)
    model = SurveyModel(cfg)
    every = layout_period(cfg)
    for e in range(12):
        assert model.layout_index(e) == layout_of(e, every)
    np.testing.assert_array_equal(model.layout_index(np.arange(12)),
                                  layout_of(np.arange(12), every))


def _fake_draws(monkeypatch, calls):
    """world.episode.draw_episode, patched: the last wind level and layout 1, always."""
    real = episode.draw_episode

    def fake(draws, next_draw, lane, ep, every, draw):
        k, _, drawn_out = real(draws, next_draw, lane, ep, every, draw)
        calls.append((int(lane), int(ep), bool(draw)))
        return (4 if draw else k), 1, drawn_out

    monkeypatch.setattr(episode, "draw_episode", fake)


def test_both_envs_follow_worlds_draw_function(monkeypatch):
    # The Python resets read world.episode.draw_episode when they run; the compiled loop
    # binds the same function when it compiles (not a patched one).
    assert vector_module.draw_episode is episode.draw_episode
    assert vector_module.layout_of is episode.layout_of
    cfg = load_scenario("planar-5x5", RELOCATING)
    assert cfg.wind.level is None and len(cfg.wind.levels) == 5  # the scenario draws winds
    calls: list = []
    _fake_draws(monkeypatch, calls)
    vec = SurveyVectorEnv(3, config=cfg)
    _, infos = vec.reset(seed=0)
    assert infos["wind_level"].tolist() == [cfg.wind.levels[4]] * 3
    assert infos["layout"].tolist() == [1, 1, 1]
    assert calls == [(0, 0, True), (1, 0, True), (2, 0, True)]
    _, infos = vec.reset(seed=0, options={"wind": 0.5})  # given: nothing drawn
    assert infos["wind_level"].tolist() == [0.5] * 3 and calls[-1] == (2, 0, False)
    env = SurveyEnv(config=cfg)
    _, info = env.reset(seed=0)
    assert (info["wind_level"], info["layout"]) == (cfg.wind.levels[4], 1)
    assert calls[-1] == (0, 0, True)


def test_the_vector_env_ends_episodes_by_termination():
    assert compiled.TERMINAL.tolist() == [t.terminal for t in Termination]
    assert vector_module.TERMINAL is compiled.TERMINAL
    assert vector_module.TRUNCATED == compiled.TRUNCATED == Termination.truncated
    assert vector_module.WIND_DRAWS == WIND_DRAWS


def test_the_vector_env_reads_its_ends_from_the_table(monkeypatch):
    # With every code marked not terminal, a move off the grid (left_domain) ends nothing.
    vec = SurveyVectorEnv(1, overrides={"wind.level": 0.0})
    vec.reset(seed=0)
    west = 4  # from the start cell (0, 0, 0), west leaves the grid
    _, _, terminated, _, infos = vec.step(np.array([west]))
    assert terminated.tolist() == [True]
    assert infos["termination_code"].tolist() == [Termination.left_domain]
    monkeypatch.setattr(vector_module, "TERMINAL", np.zeros_like(compiled.TERMINAL))
    vec = SurveyVectorEnv(1, overrides={"wind.level": 0.0})
    vec.reset(seed=0)
    _, _, terminated, _, infos = vec.step(np.array([west]))
    assert terminated.tolist() == [False]
    assert infos["termination_code"].tolist() == [Termination.left_domain]
