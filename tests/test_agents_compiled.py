"""The compiled path (numba over tables) and the reference path (the agent driving the
Gymnasium environment) are the same learner: same seed, same Q-table, bit for bit."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from windscout.agents.tabular import ALGORITHMS
from windscout.agents.training import TrainSettings, train
from windscout.config import load_scenario
from windscout.errors import ConfigError
from windscout.world.model import SurveyModel

# Three worlds: the paper's planar scenario; a 3-D one with a charger, battery bins,
# truncation and hidden domain-leaving actions; and exploration-630 (random balls anywhere,
# false detections possible) relocating its goals every 3 episodes; an unlimited battery; and
# the found-set state (--state found) on the planar scenario and on the 3-D one with a charger.
_3D_CHARGER = {"world.altitudes_m": [30.0, 60.0], "world.charger": [2, 2, 0],
               "world.max_steps": 60, "world.mask_leaving": True}
WORLDS = {
    "planar-5x5": ("planar-5x5", {}, 240, {}),
    "3d-charger": ("planar-5x5", _3D_CHARGER, 120, {"battery_bins": 3}),
    "exploration-630": ("exploration-630", {"goals.relocate_every": 3}, 7, {}),
    "unlimited-battery": ("planar-5x5", {"battery.unlimited": True}, 60, {"battery_bins": 2}),
    "planar-found": ("planar-5x5", {}, 240, {"state": "found", "episodes": 240, "alpha": 0.5,
                                             "q_init": 0.0, "schedule": "two-phase",
                                             "restarts": 1}),  # one run: the engines' twin
    "3d-charger-found": ("planar-5x5", _3D_CHARGER, 120, {"battery_bins": 3, "state": "found",
                                                          "restarts": 1}),
}


@pytest.fixture(scope="module", params=list(WORLDS))
def world(request):
    name, overrides, episodes, extra = WORLDS[request.param]
    cfg = load_scenario(name, overrides)
    return cfg, SurveyModel(cfg), episodes, extra


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_compiled_equals_reference(world, algo):
    cfg, model, episodes, extra = world
    results = {}
    for engine in ("compiled", "reference"):
        settings = TrainSettings(**{"algo": algo, "episodes": episodes, "seed": 11,
                                    "engine": engine, **extra})
        results[engine] = train(cfg, settings, model=model)
    fast, ref = results["compiled"], results["reference"]
    assert fast.steps == ref.steps > episodes
    np.testing.assert_array_equal(fast.agent.tables, ref.agent.tables)  # bit for bit
    assert fast.rng_state == ref.rng_state
    pd.testing.assert_frame_equal(fast.records, ref.records, check_exact=True,
                                  check_dtype=False)
    assert (fast.agent.tables != 0).any()
    assert fast.agent.state_kind == extra.get("state", "paper")


def test_the_worlds_reach_every_branch():
    """The equality above covers every termination, the charger and truncation."""
    seen = set()
    for name, overrides, _, extra in WORLDS.values():
        if name == "exploration-630":
            continue
        cfg = load_scenario(name, overrides)
        settings = {"algo": "sarsa", "episodes": 240, "seed": 11, **extra}
        rec = train(cfg, TrainSettings(**settings)).records
        seen |= set(rec["termination"])
        if cfg.world.charger is not None:
            assert rec["recharges"].sum() > 0
        if cfg.battery.unlimited:
            assert (rec["battery_end"] < 0).any() and "battery_empty" not in set(
                rec["termination"])
    assert {"all_found", "battery_empty", "left_domain", "no_valid_actions",
            "truncated"} <= seen


def test_compiled_engine_refuses_unsteady_wind():
    cfg = load_scenario("planar-5x5", {"wind.kind": "gusts"})
    with pytest.raises(ConfigError, match="--engine reference"):
        train(cfg, TrainSettings(episodes=2))
    rec = train(cfg, TrainSettings(episodes=2, engine="reference")).records
    assert len(rec) == 2


@settings(max_examples=12, deadline=None)
@given(st.integers(2, 5), st.integers(1, 4), st.integers(1, 2), st.sampled_from(ALGORITHMS),
       st.integers(0, 2**31), st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0, None]), st.data())
def test_compiled_equals_reference_on_random_small_worlds(nx, ny, nz, algo, seed, wind, data):
    cells = [(i, j) for i in range(nx) for j in range(ny)]
    goals = data.draw(st.lists(st.sampled_from(cells), min_size=1, max_size=3, unique=True))
    start = data.draw(st.sampled_from(cells))
    overrides = {"world.size_cells": [nx, ny], "world.altitudes_m": [30.0, 70.0][:nz],
                 "world.start": [*start, 0], "goals.cells": [list(g) for g in goals]}
    charger = data.draw(st.sampled_from([None, *cells]))
    if charger is not None:
        overrides["world.charger"] = [*charger, 0]
    cfg = load_scenario("planar-5x5", overrides)
    model = SurveyModel(cfg)
    bins = data.draw(st.sampled_from([1, 2]))
    schedule = data.draw(st.sampled_from(["two-phase", "episodic", "constant"]))
    state = data.draw(st.sampled_from(["paper", "found"]))
    tables = []
    for engine in ("compiled", "reference"):
        s = TrainSettings(algo=algo, episodes=30, seed=seed, wind=wind, engine=engine,
                          battery_bins=bins, schedule=schedule, state=state, restarts=1)
        tables.append(train(cfg, s, model=model).agent.tables)
    np.testing.assert_array_equal(tables[0], tables[1])
