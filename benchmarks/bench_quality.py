"""How good is a plan: every baseline and the RL planner, per scenario and wind.

    python benchmarks/bench_quality.py [--episodes 3000] [--json]

Scenarios planar-5x5 and altitude-3d × the paper's five wind levels × planners: the sweep
along x, along y and along the axis the energy model says is cheaper (`best`), the lawnmower
(best axis, side overlap 0.6, layer 0 = 30 m), the greedy planner, RL (Q-learning trained
at that wind with the default settings, seed 0, then flown greedily by `evaluate`) and RL on
the found-set state (`--state found`, its own defaults, seeds 0–4: `--seeds`). Every
flight goes through `world.dynamics.step` on goal layout 0 with live perception. Columns:
energy (battery %), goals found, steps, and the seconds RL trained (0 for a baseline). With
--json the last line is a JSON object {"rows": [...]}.

The first planner is the exact optimum (planners.optimum, proven where it says so); "gap %"
is every plan's energy above it at the same scenario and wind ("—": the plan did not find
every goal). A planner is one entry of `planners()` (name -> function of the tables, cfg and
episodes giving a rollout, its seconds, the label and the JSON-ready choices), a column one
entry of `COLUMNS`.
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
from windscout.planners.optimum import gap_pct, solve_optimum  # noqa: E402
from windscout.world import SurveyModel  # noqa: E402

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


def _rl_found(seed: int):
    """Q-learning on the found-set state with that state's own defaults (--state found)."""
    def run(tables, cfg, episodes):
        settings = TrainSettings(state="found", wind=tables.wind_level, seed=seed)
        t0 = time.perf_counter()
        agent = train(cfg, settings).agent
        train_s = time.perf_counter() - t0
        return (evaluate(agent, cfg, tables.wind_level, tables.layout), train_s,
                f"q, --state found, {settings.episodes} episodes x {settings.restarts} "
                f"restarts, seed {seed}",
                {"algo": "q", "state": "found", "episodes": settings.episodes,
                 "restarts": settings.restarts, "seed": seed})
    return run


def planners(seeds: int) -> dict:
    """The planners of the table; the found-set planner once per seed 0 … seeds − 1."""
    return {
        "sweep x": _baseline("sweep", axis="x"),
        "sweep y": _baseline("sweep", axis="y"),
        "sweep best": _baseline("sweep", axis="best"),
        "lawnmower": _baseline("lawnmower", axis="best"),
        "greedy": _baseline("greedy"),
        "rl": _rl,
        **{f"rl found s{seed}": _rl_found(seed) for seed in range(seeds)},
    }


# column -> (header, format, value of a row)
COLUMNS = {
    "energy": ("energy %", "{:8.1f}", lambda r: r["energy"]),
    "gap": ("gap %", "{:>7}", lambda r: "—" if r["gap_pct"] is None else f"{r['gap_pct']:+.1f}"),
    "found": ("found", "{:>5}", lambda r: f"{r['detected']}/{r['goals']}"),
    "steps": ("steps", "{:5d}", lambda r: r["steps"]),
    "train_s": ("seconds", "{:7.2f}", lambda r: r["train_s"]),
}


def rows(episodes: int, seeds: int) -> list[dict]:
    out = []
    runs = planners(seeds)
    for scenario in SCENARIOS:
        cfg = load_scenario(scenario)
        model = SurveyModel(cfg)
        for w in PAPER_WIND_LEVELS:
            tables = model.tables(w, 0, live=True)
            opt = solve_optimum(model, w, 0)
            proof = "proven" if opt.proven else f"bound {opt.lower_bound:.1f} %"
            flights = [("optimum", (opt.rollout, opt.seconds, f"{opt.solver}, {proof}",
                                    {"proven": opt.proven, "solver": opt.solver,
                                     "lower_bound": opt.lower_bound}))]
            flights += [(name, run(tables, cfg, episodes)) for name, run in runs.items()]
            for name, (ro, train_s, label, choices) in flights:
                out.append({"scenario": scenario, "wind": float(w), "planner": name,
                            "energy": ro.energy, "gap_pct": gap_pct(ro, opt),
                            "detected": ro.detected, "goals": ro.goals,
                            "steps": ro.steps, "termination": ro.termination,
                            "train_s": train_s, "label": label, "choices": choices})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3000, help="RL training episodes")
    parser.add_argument("--seeds", type=int, default=5,
                        help="seeds 0 … N−1 of the found-set planner (the 5 %% target's)")
    parser.add_argument("--json", action="store_true", help="print a JSON last line")
    args = parser.parse_args()
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1, got {args.seeds}")
    table = rows(args.episodes, args.seeds)
    head = f"{'scenario':<12} {'wind':>5} {'planner':<11} " + " ".join(
        f"{h:>{len(fmt.format(0) if 'd' in fmt or 'f' in fmt else h)}}"
        for h, fmt, _ in COLUMNS.values()) + "  end / choices"
    print(head)
    for r in table:
        cells = " ".join(fmt.format(get(r)) for _, fmt, get in COLUMNS.values())
        print(f"{r['scenario']:<12} {r['wind']:>+5g} {r['planner']:<11} {cells}  "
              f"{r['termination']}; {r['label']}")
    found = [r for r in table if r["planner"].startswith("rl found")]
    within = sum(r["gap_pct"] is not None and r["gap_pct"] <= 5.0 for r in found)
    worst = max((r["gap_pct"] for r in found if r["gap_pct"] is not None), default=None)
    print(f"--state found: {within}/{len(found)} plans find every goal within 5 % of the "
          f"optimum (target: all); worst gap {worst if worst is None else f'{worst:+.1f} %'}; "
          f"slowest training {max(r['train_s'] for r in found):.1f} s (target < 30 s)")
    if args.json:
        print(json.dumps({"episodes": args.episodes, "rows": table,
                          "found_within_5pct": within, "found_plans": len(found)}))


if __name__ == "__main__":
    main()
