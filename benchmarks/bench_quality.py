"""How good is a plan: every baseline and the RL planner, per scenario and wind.

    python benchmarks/bench_quality.py [--episodes 3000] [--json]

Scenarios planar-5x5 and altitude-3d × the paper's five wind levels × planners: the sweep
along x, along y and along the axis the energy model says is cheaper (`best`), the lawnmower
(best axis, side overlap 0.6, layer 0 = 30 m), the greedy planner, and RL (Q-learning trained
at that wind with the default settings, seed 0, then flown greedily by `evaluate`). Every
flight goes through `world.dynamics.step` on goal layout 0 with live perception. Columns:
energy (battery %), goals found, steps, and the seconds RL trained (0 for a baseline). With
--json the last line is a JSON object {"rows": [...]}.

A planner is one entry of `PLANNERS` (name -> function of the tables, cfg and episodes giving
a rollout, its train seconds, the label and the JSON-ready choices), a column one entry of
`COLUMNS`: the optimum and a "gap %" column (energy above the optimum's at the same scenario
and wind) go in there.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from windscout.agents.evaluate import evaluate  # noqa: E402
from windscout.agents.training import TrainSettings, train  # noqa: E402
from windscout.config import PAPER_WIND_LEVELS, load_scenario  # noqa: E402
from windscout.planners.baselines import fly_baseline  # noqa: E402
from windscout.world.model import SurveyModel  # noqa: E402

SCENARIOS = ("planar-5x5", "altitude-3d")


def _baseline(planner: str, **choices):
    def run(tables, cfg, episodes):
        b = fly_baseline(tables, planner, **choices)
        return b.rollout, 0.0, b.label, b.choices
    return run


def _rl(tables, cfg, episodes):
    t0 = time.perf_counter()
    agent = train(cfg, TrainSettings(algo="q", episodes=episodes, wind=tables.wind_level,
                                     seed=0)).agent
    train_s = time.perf_counter() - t0
    settings = {"algo": "q", "episodes": episodes, "seed": 0}
    return (evaluate(agent, cfg, tables.wind_level, tables.layout), train_s, "q, seed 0",
            settings)


PLANNERS = {
    "sweep x": _baseline("sweep", axis="x"),
    "sweep y": _baseline("sweep", axis="y"),
    "sweep best": _baseline("sweep", axis="best"),
    "lawnmower": _baseline("lawnmower", axis="best"),
    "greedy": _baseline("greedy"),
    "rl": _rl,
}
# column -> (header, format, value of a row)
COLUMNS = {
    "energy": ("energy %", "{:8.1f}", lambda r: r["energy"]),
    "found": ("found", "{:>5}", lambda r: f"{r['detected']}/{r['goals']}"),
    "steps": ("steps", "{:5d}", lambda r: r["steps"]),
    "train_s": ("train s", "{:7.2f}", lambda r: r["train_s"]),
}


def rows(episodes: int) -> list[dict]:
    out = []
    for scenario in SCENARIOS:
        cfg = load_scenario(scenario)
        model = SurveyModel(cfg)
        for w in PAPER_WIND_LEVELS:
            tables = model.tables(w, 0, live=True)
            for name, run in PLANNERS.items():
                ro, train_s, label, choices = run(tables, cfg, episodes)
                out.append({"scenario": scenario, "wind": float(w), "planner": name,
                            "energy": ro.energy, "detected": ro.detected, "goals": ro.goals,
                            "steps": ro.steps, "termination": ro.termination,
                            "train_s": train_s, "label": label, "choices": choices})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3000, help="RL training episodes")
    parser.add_argument("--json", action="store_true", help="print a JSON last line")
    args = parser.parse_args()
    table = rows(args.episodes)
    head = f"{'scenario':<12} {'wind':>5} {'planner':<11} " + " ".join(
        f"{h:>{len(fmt.format(0) if 'd' in fmt or 'f' in fmt else h)}}"
        for h, fmt, _ in COLUMNS.values()) + "  end / choices"
    print(head)
    for r in table:
        cells = " ".join(fmt.format(get(r)) for _, fmt, get in COLUMNS.values())
        print(f"{r['scenario']:<12} {r['wind']:>+5g} {r['planner']:<11} {cells}  "
              f"{r['termination']}; {r['label']}")
    if args.json:
        print(json.dumps({"episodes": args.episodes, "rows": table}))


if __name__ == "__main__":
    main()
