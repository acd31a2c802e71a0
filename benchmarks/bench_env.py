"""Environment steps per second on exploration-630: live perception, cached perception, and
gymnasium's FrozenLake-v1 stepped the same way in the same run.

    .venv/bin/python benchmarks/bench_env.py [--steps N] [--json]

Each environment is made with `gymnasium.make` (so with the same wrappers) and stepped with
random actions drawn uniformly from the valid actions that stay inside the grid (FrozenLake:
uniformly from its 4 actions), resetting when an episode ends; resets count in the time.
The cached figure is measured after precomputing the layout's perception table (its build
time is printed too).
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import windscout  # noqa: F401  (registers the environments)


def _survey_rate(cache: bool, steps: int, seed: int = 0) -> float:
    env = gym.make("windscout/exploration-630-v0", perception_cache=cache)
    env.reset(seed=seed)
    if cache:  # precompute what every move detects in this layout (the real pipeline, once)
        start = time.perf_counter()
        env.unwrapped.perception.table()
        _survey_rate.build_s = time.perf_counter() - start
    stay = env.unwrapped.model.grid.next_cell >= 0
    rng = np.random.default_rng(seed)
    choices = rng.random(steps)

    def run(n: int, offset: int) -> None:
        _, info = env.reset(seed=seed)
        for t in range(n):
            valid = np.flatnonzero(info["action_mask"] & stay[env.unwrapped.cell])
            if not len(valid):  # only domain-leaving actions remain
                valid = np.flatnonzero(info["action_mask"])
            action = valid[int(choices[offset + t] * len(valid))]
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                _, info = env.reset()

    start = time.perf_counter()
    run(steps, 0)
    return steps / (time.perf_counter() - start)


def _frozenlake_rate(steps: int, seed: int = 0) -> float:
    env = gym.make("FrozenLake-v1")
    rng = np.random.default_rng(seed)
    actions = rng.integers(4, size=steps)
    env.reset(seed=seed)
    start = time.perf_counter()
    for t in range(steps):
        _, _, terminated, truncated, _ = env.step(actions[t])
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per measurement")
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    args = parser.parse_args()
    live = _survey_rate(False, max(1000, args.steps // 10))
    cached = _survey_rate(True, args.steps)
    build_s = _survey_rate.build_s
    lake = _frozenlake_rate(args.steps)
    print(f"exploration-630, live perception  : {live:12,.0f} steps/s  (aim >= 1,500)")
    print(f"exploration-630, cached perception: {cached:12,.0f} steps/s  (aim >= 40,000)")
    print(f"  (building the perception cache of one layout took {build_s:.2f} s)")
    print(f"FrozenLake-v1                     : {lake:12,.0f} steps/s")
    print(f"cached / live = {cached / live:.1f}x; cached / FrozenLake = {cached / lake:.2f}x")
    if args.json:
        print(json.dumps({"live_steps_per_s": live, "cached_steps_per_s": cached,
                          "frozenlake_steps_per_s": lake,
                          "cache_build_s": build_s, "cached_over_live": cached / live,
                          "cached_over_frozenlake": cached / lake}))


if __name__ == "__main__":
    main()
