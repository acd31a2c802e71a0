"""What the planners learn (paper §4.1, SPEC §5): all goals at every wind, more objects than
the sweep in a headwind, the energy-optimal path where it can be checked by hand, and
Q-learning's off-policy greed against SARSA's on-policy caution."""

from __future__ import annotations

import numpy as np
import pytest

from windscout.agents.evaluate import evaluate
from windscout.agents.training import TrainSettings, train
from windscout.config import load_scenario
from windscout.errors import ConfigError
from windscout.planners.coverage import fly_coverage
from windscout.world.labels import LabelSet
from windscout.world.model import SurveyModel

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def planar():
    cfg = load_scenario("planar-5x5")
    model = SurveyModel(cfg)
    # The paper's two-phase training over all five winds: one agent for every wind.
    agents = {seed: train(cfg, TrainSettings(algo="q", episodes=10_000, seed=seed),
                          model=model).agent for seed in SEEDS}
    return cfg, agents


@pytest.mark.parametrize("seed", SEEDS)
def test_planar_planner_finds_all_four_goals_at_every_wind(planar, seed):
    cfg, agents = planar
    for level in cfg.wind.levels:
        ro = evaluate(agents[seed], cfg, level)  # live camera and detector
        assert ro.detected == ro.goals == 4, (level, ro.termination, ro.path)
        assert ro.termination == "all_found"
        assert ro.geolocation_error_max_m < 1.0


def test_planar_planner_beats_the_sweep_in_the_maximum_headwind(planar):
    cfg, agents = planar
    for level in (-1.0, 1.0):  # the sweep's first (west-east) legs fly into Wmax
        sweep = fly_coverage(cfg, level)
        assert sweep.termination == "battery_empty"
        for agent in agents.values():
            rl = evaluate(agent, cfg, level)
            assert rl.detected_one_battery > sweep.detected_one_battery
            assert rl.energy < sweep.energy


def exhaustive_optimum(model: SurveyModel, level: float, max_depth: int = 8):
    """The least energy that finds every goal within one battery, by depth-first search over
    all action sequences (pruning as the environment does), and the paths that reach it."""
    g = model.grid
    costs = model.cost_table(level).tolist()
    nxt = g.next_cell.tolist()
    perception = model.perception(0)
    offsets, positions = perception.table()
    n_goals = len(perception.balls)
    radius = model.cfg.detector.match_radius_m
    best = [np.inf]
    paths: list[list[int]] = []

    def search(cell, used, labels, energy, path):
        if len(path) > max_depth:
            return
        for a in range(g.n_actions):
            if (cell, a) in used or nxt[cell][a] < 0:
                continue
            e = energy + costs[cell][a]
            if e > best[0] + 1e-9 or e >= 100.0:
                continue
            found = LabelSet(radius)
            found.positions = list(labels)
            k = cell * g.n_actions + a
            found.add(positions[offsets[k]:offsets[k + 1]])
            dst = nxt[cell][a]
            if len(found) >= n_goals:
                if e < best[0] - 1e-9:
                    best[0] = e
                    paths.clear()
                paths.append(path + [dst])
            else:
                search(dst, used | {(cell, a)}, found.positions, e, path + [dst])

    start = g.index(model.cfg.world.start)
    search(start, frozenset(), [], 0.0, [start])
    return best[0], paths


def test_greedy_path_is_the_energy_optimal_path_on_a_hand_checkable_layout():
    # 3x3 cells, one goal at (2, 0), 10 m/s wind toward −x. Flying east into the wind costs
    # 18.5 per cell, the diagonals NE and SE 12.156 each: the optimum dog-legs around the
    # headwind, NE then SE = 24.31, cheaper than the straight E, E = 37.
    cfg = load_scenario("planar-5x5", {"world.size_cells": [3, 3], "goals.cells": [[2, 0]]})
    model = SurveyModel(cfg)
    energy, paths = exhaustive_optimum(model, -1.0)
    g = model.grid
    detour = [g.index(c) for c in ((0, 0, 0), (1, 1, 0), (2, 0, 0))]
    assert paths == [detour]
    assert energy == pytest.approx(2 * 12.156, abs=1e-3)
    for seed in range(3):
        agent = train(cfg, TrainSettings(algo="q", episodes=2000, wind=-1.0, seed=seed),
                      model=model).agent
        ro = evaluate(agent, cfg, -1.0)
        assert ro.path == detour
        assert ro.energy == energy


def test_greedy_path_is_one_of_the_energy_optimal_paths_when_several_tie():
    # 4x4 cells, the goal at (3, 0), the same headwind: eight paths tie at 3·12.156 + 4.55
    # (three diagonals and one crosswind move north or south), the exhaustive search lists
    # them all, and the learned greedy path is one of them.
    cfg = load_scenario("planar-5x5", {"world.size_cells": [4, 4], "goals.cells": [[3, 0]]})
    model = SurveyModel(cfg)
    energy, paths = exhaustive_optimum(model, -1.0)
    assert len(paths) == 8
    assert energy == pytest.approx(3 * 12.156 + 4.550, abs=1e-3)
    for seed in range(3):
        agent = train(cfg, TrainSettings(algo="q", episodes=2000, wind=-1.0, seed=seed),
                      model=model).agent
        ro = evaluate(agent, cfg, -1.0)
        assert ro.path in paths
        assert ro.energy == pytest.approx(energy, abs=1e-9)


def test_sarsa_keeps_away_from_the_edge_that_q_learning_follows():
    # Sutton & Barto's cliff walk: 8x3 cells, the goal in the far bottom corner, a tailwind
    # along the bottom edge (the cheapest path). Under ε-greedy (ε = 0.1) a random step off
    # the edge leaves the domain (−100, the cliff). Q-learning learns the greedy optimum
    # along the edge; SARSA, on-policy, learns the price of its own exploration and keeps off.
    cfg = load_scenario("planar-5x5", {"world.size_cells": [8, 3], "goals.cells": [[7, 0]]})
    model = SurveyModel(cfg)
    g = model.grid
    for seed in range(3):
        mean_row = {}
        for algo in ("q", "sarsa"):
            settings = TrainSettings(algo=algo, episodes=3000, wind=1.0, seed=seed,
                                     schedule="constant", epsilon=0.1)
            agent = train(cfg, settings, model=model).agent
            ro = evaluate(agent, cfg, 1.0, live=False)
            assert ro.termination == "all_found"
            mean_row[algo] = np.mean([g.cell(c)[1] for c in ro.path[1:-1]])
        assert mean_row["q"] == 0.0  # straight along the edge, 7 cheap moves east
        assert mean_row["sarsa"] >= 0.5, mean_row


def test_the_found_set_state_plans_a_survey_that_finds_every_goal(tmp_path):
    """--state found with its own defaults (one restart: seed 0 alone finds it), trained at
    one wind: the greedy flight (live camera) finds all four goals without flying any move
    twice, and the agent file says so."""
    from windscout.agents.io import load_agent

    cfg = load_scenario("planar-5x5")
    result = train(cfg, TrainSettings(state="found", wind=1.0, seed=0, restarts=1), tmp_path)
    saved = load_agent(tmp_path)
    assert saved.agent.state_kind == "found" and saved.agent.q.shape == (25, 5, 1, 16, 8)
    np.testing.assert_array_equal(saved.agent.tables, result.agent.tables)
    ro = evaluate(saved.agent, cfg, 1.0)
    assert ro.termination == "all_found" and ro.detected == ro.goals == 4, ro.path
    assert len(set(ro.path)) == len(ro.path)  # no cell twice


def test_restarts_keep_the_run_whose_greedy_flight_scores_best(tmp_path):
    """restarts = k trains k independent runs (restart 0 is the plain run) and keeps the one
    with the best greedy return; restarts.json says which, and a run stopped between two
    restarts resumes to the same agent."""
    import json
    import shutil

    from windscout.agents.io import load_agent
    from windscout.agents.training import greedy_score, restart_seed

    cfg = load_scenario("planar-5x5")
    settings = TrainSettings(state="found", wind=1.0, seed=2, restarts=3)
    result = train(cfg, settings, tmp_path / "run")
    runs = [load_agent(tmp_path / "run" / f"restart-{k}") for k in range(3)]
    assert [r.settings["seed"] for r in runs] == [2, restart_seed(2, 1), restart_seed(2, 2)]
    scores = [greedy_score(r.agent, cfg, settings) for r in runs]
    assert len(set(scores)) > 1  # the restarts differ, so the choice means something
    best = int(np.argmax(scores))
    np.testing.assert_array_equal(result.agent.tables, runs[best].agent.tables)
    summary = json.loads((tmp_path / "run" / "restarts.json").read_text())
    assert summary["chosen"] == best
    assert [r["greedy_return"] for r in summary["restarts"]] == scores

    stopped = tmp_path / "stopped"  # as if killed after the first restart
    shutil.copytree(tmp_path / "run", stopped)
    for name in ("agent.npz", "restarts.json", "episodes.parquet"):
        (stopped / name).unlink()
    shutil.rmtree(stopped / "restart-1")
    shutil.rmtree(stopped / "restart-2")
    resumed = train(cfg, settings, stopped, resume=True)
    np.testing.assert_array_equal(resumed.agent.tables, result.agent.tables)
    with pytest.raises(ConfigError, match="restarts"):
        TrainSettings(restarts=0)
