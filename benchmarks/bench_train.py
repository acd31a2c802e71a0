"""Training throughput: the compiled path against the reference path on exploration-630.

    python benchmarks/bench_train.py [--episodes 10000] [--reference-seconds 3] [--json]

Both engines train the same agent on the same plan (the paper's two-phase training, all five
winds, seed 0); environment steps per second are counted while the learner runs, without the
world's table build (the perception table of a goal layout, timed separately: a run that
relocates the goals every 100 episodes builds one per 100 episodes). The goals stay on
layout 0 here so the figure is the learner's. For scale, a plain-Python tabular Q-learning
loop on gymnasium's FrozenLake-v1. With --json the last line is a JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np
from numba import njit

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from windscout.agents.compiled import run_compiled  # noqa: E402
from windscout.agents.rng import SplitMix64, seed_state  # noqa: E402
from windscout.agents.tabular import ALGORITHMS, TabularAgent, reference_episode  # noqa: E402
from windscout.agents.training import TrainSettings, training_plan  # noqa: E402
from windscout.config import load_scenario  # noqa: E402
from windscout.env.survey import SurveyEnv  # noqa: E402
from windscout.world import SurveyModel  # noqa: E402

SCENARIO = "exploration-630"


def settings(episodes: int, algo: str = "q") -> TrainSettings:
    """The default training settings, on goal layout 0 throughout."""
    return TrainSettings(algo=algo, episodes=episodes, layout=0)


def new_agent(cfg, next_cell, algo: str) -> TabularAgent:
    """A fresh agent as `train` builds it from the default settings."""
    s = settings(1, algo)  # only its defaults are read
    return TabularAgent.create(next_cell, s.algo, alpha=s.alpha, gamma=s.gamma,
                               battery_bins=s.battery_bins,
                               leaving_q_init=cfg.reward.leaving_q_init)


def compiled_rate(model: SurveyModel, plan, algo: str, repeats: int) -> dict:
    best = 0.0
    steps = 0
    elapsed = 0.0
    for _ in range(repeats):
        agent = new_agent(model.cfg, model.next_cell, algo)
        t0 = time.perf_counter()
        _, out = run_compiled(agent, model, 0, plan.epsilon, plan.wind_level, seed_state(0))
        dt = time.perf_counter() - t0
        steps = int(out.steps.sum())
        if steps / dt > best:
            best, elapsed = steps / dt, dt
    return {"steps_per_s": best, "steps": steps, "seconds": elapsed}


def reference_rate(cfg, plan, budget_s: float) -> dict:
    env = SurveyEnv(config=cfg)
    agent = new_agent(cfg, env.model.grid.next_cell, "q")
    rng = SplitMix64(seed_state(0))
    steps = episodes = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < budget_s and episodes < len(plan):
        rec = reference_episode(env, agent, float(plan.epsilon[episodes]),
                                float(plan.wind_level[episodes]), 0, episodes, rng)
        steps += rec["steps"]
        episodes += 1
    dt = time.perf_counter() - t0
    return {"steps_per_s": steps / dt, "steps": steps, "episodes": episodes, "seconds": dt}


@njit(cache=True, error_model="numpy")
def _bare_td(q, next_cell, n_steps):
    """The least a tabular TD step can do: the greedy action of the row (first maximum), a
    Q-learning update toward -1 + its value, the move along `next_cell` (stay where it
    leaves). No ε, no ties, no battery, no detections, no episode ends."""
    n_actions = next_cell.shape[1]
    cell = 0
    for _ in range(n_steps):
        row = q[cell * n_actions:(cell + 1) * n_actions]
        best = row[0]
        a = 0
        for k in range(1, n_actions):
            if row[k] > best:
                best = row[k]
                a = k
        row[a] += 0.5 * (-1.0 + best - row[a])
        dst = next_cell[cell, a]
        cell = cell if dst < 0 else dst
    return cell


def floor_rate(next_cell: np.ndarray, n_steps: int = 5_000_000, repeats: int = 3) -> dict:
    """Steps/s of `_bare_td` on this scenario's grid (a (cells x actions) table): a floor
    for what any compiled tabular learner can reach on this machine."""
    next_cell = np.ascontiguousarray(next_cell, np.int64)
    _bare_td(np.zeros(next_cell.size), next_cell, 10)
    best = 0.0
    for _ in range(repeats):
        q = np.zeros(next_cell.size)
        t0 = time.perf_counter()
        _bare_td(q, next_cell, n_steps)
        best = max(best, n_steps / (time.perf_counter() - t0))
    return {"steps_per_s": best}


def frozenlake_rate(budget_s: float) -> dict:
    import gymnasium as gym

    env = gym.make("FrozenLake-v1")
    q = np.zeros((env.observation_space.n, env.action_space.n))
    rng = np.random.default_rng(0)
    alpha, gamma, eps = 0.5, 0.99, 0.1
    steps = episodes = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < budget_s:
        s, _ = env.reset(seed=episodes)
        done = False
        while not done:
            a = int(env.action_space.sample()) if rng.random() < eps else int(np.argmax(q[s]))
            s2, r, terminated, truncated, _ = env.step(a)
            q[s, a] += alpha * (r + gamma * (0.0 if terminated else q[s2].max()) - q[s, a])
            s, done = s2, terminated or truncated
            steps += 1
        episodes += 1
    dt = time.perf_counter() - t0
    return {"steps_per_s": steps / dt, "steps": steps, "episodes": episodes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=5, help="best of this many runs")
    parser.add_argument("--reference-seconds", type=float, default=3.0)
    parser.add_argument("--frozenlake-seconds", type=float, default=2.0)
    parser.add_argument("--json", action="store_true", help="print a JSON last line")
    args = parser.parse_args()

    cfg = load_scenario(SCENARIO)
    t0 = time.perf_counter()
    model = SurveyModel(cfg)
    for level in cfg.wind.levels:
        _ = model.tables(level, 0).detection_table
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    _ = model.tables(cfg.wind.levels[0], 1).detection_table
    layout_s = time.perf_counter() - t0
    plan = training_plan(cfg, settings(args.episodes), model)
    print(f"{SCENARIO}: {model.grid.n_cells} cells x {model.grid.n_actions} "
          f"actions x 5 winds; plan: {args.episodes} episodes, two-phase, all winds")
    print(f"world tables: first build {build_s:.2f} s (cost tables + layout 0); one more "
          f"layout's perception table {layout_s:.2f} s")

    warm = training_plan(cfg, settings(20), model)
    t0 = time.perf_counter()
    run_compiled(new_agent(cfg, model.next_cell, "q"), model, 0, warm.epsilon,
                 warm.wind_level, 1)
    print(f"compiled kernel ready in {time.perf_counter() - t0:.2f} s (numba, cached on disk)")
    rates = {}
    for algo in ALGORITHMS:
        rates[algo] = compiled_rate(model, plan, algo, args.repeats)
        r = rates[algo]
        print(f"compiled {algo:>14}: {r['steps_per_s'] / 1e6:6.2f} M steps/s "
              f"({r['steps']} steps, {args.episodes} episodes in {r['seconds']:.3f} s)")
    floor = floor_rate(model.next_cell)
    print(f"floor: bare greedy TD step (no ε, no env): {floor['steps_per_s'] / 1e6:6.2f} M "
          f"steps/s; compiled Q-learning is {rates['q']['steps_per_s'] / floor['steps_per_s']:.2f}x"
          " of it")
    ref = reference_rate(cfg, plan, args.reference_seconds)
    print(f"reference            q: {ref['steps_per_s'] / 1e3:6.1f} k steps/s "
          f"({ref['steps']} steps, {ref['episodes']} episodes in {ref['seconds']:.1f} s)")
    ratio = rates["q"]["steps_per_s"] / ref["steps_per_s"]
    print(f"compiled / reference (Q-learning): {ratio:,.0f}x")
    fl = frozenlake_rate(args.frozenlake_seconds)
    print(f"FrozenLake-v1, plain-Python Q-learning: {fl['steps_per_s'] / 1e3:6.1f} k steps/s "
          f"({fl['episodes']} episodes)")
    if args.json:
        print(json.dumps({
            "compiled_steps_per_s": rates["q"]["steps_per_s"],
            "reference_steps_per_s": ref["steps_per_s"],
            "ratio": ratio,
            "compiled_steps_per_s_by_algo": {a: r["steps_per_s"] for a, r in rates.items()},
            "frozenlake_steps_per_s": fl["steps_per_s"],
            "floor_steps_per_s": floor["steps_per_s"],
            "table_build_s": build_s,
            "layout_build_s": layout_s,
            "episodes": args.episodes,
            "scenario": SCENARIO,
        }))


if __name__ == "__main__":
    main()
