"""Environment speed: steps per second on exploration-630 (live perception, cached perception)
and the time per call inside `step` and inside `reset` on planar-5x5 and exploration-630,
each beside gymnasium's FrozenLake-v1 stepped the same way in the same run.

    .venv/bin/python benchmarks/bench_env.py [--steps N] [--calls N] [--rounds R] [--json]

Steps per second: each environment is made with `gymnasium.make` (so with the same wrappers)
and stepped with random actions drawn uniformly from the valid actions that stay inside the
grid (FrozenLake-v1 4x4: uniformly from its 4 actions), resetting when an episode ends; resets
count in the time (the cost tables of every wind are built before it). The cached figure is
measured after precomputing the layout's perception table (its build time is printed too).

Live vision (issue #9): perception_cache=False casts and reads every frame of every move on
the segmentation stream, through `vision.batch`; the reference beside it renders and reads
every frame whole (`MovePerception.batch = False`, the same detections). Best of `--rounds`,
alternating.

Time per call (issue #9): only the calls `env.step(a)` and `env.reset()` are timed, one by
one, through `gymnasium.make` (the same wrappers as FrozenLake); the random valid actions are
drawn outside the timed calls. exploration-630 runs with a fixed layout
(`goals.relocate_every: null`, layout 0) and its perception table precomputed, so a step
reads what the move detects; the wind is drawn per episode as the scenario says. The
reference is FrozenLake-v1 8x8 (slippery, its default). Rounds alternate between the
environments, so a burst of load on the machine hits all of them; each figure is the best
round's mean.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import time
from time import perf_counter_ns

import gymnasium as gym
import numpy as np

import windscout  # noqa: F401  (registers the environments)
from windscout.world.perception import MovePerception


def _survey_rate(cache: bool, steps: int, seed: int = 0) -> float:
    env = gym.make("windscout/exploration-630-v0", perception_cache=cache)
    env.reset(seed=seed)
    if cache:  # precompute what every move detects in this layout (the real pipeline, once)
        start = time.perf_counter()
        env.unwrapped.perception.table()
        _survey_rate.build_s = time.perf_counter() - start
    model = env.unwrapped.model
    for level in model.cfg.wind.levels:  # the cost tables of every wind, built before timing
        model.tables(level, 0, live=not cache)
    stay = model.grid.next_cell >= 0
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


def live_rates(steps: int, rounds: int) -> tuple[float, float]:
    """Best-of-`rounds` live-perception steps/s: frames through the batch, and whole frames."""
    batched = whole = 0.0
    for _ in range(rounds):
        batched = max(batched, _survey_rate(False, steps))
        with _whole_frames():
            whole = max(whole, _survey_rate(False, steps))
    return batched, whole


@contextlib.contextmanager
def _whole_frames():
    """Live frames rendered and read whole (the reference path), for the reference figure."""
    MovePerception.batch = False
    try:
        yield
    finally:
        MovePerception.batch = True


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


FIXED_LAYOUT = {"goals.relocate_every": None}  # one goal layout for every episode
PER_CALL = (  # (row name, gymnasium id, make kwargs); FrozenLake first: the reference
    ("FrozenLake-v1 8x8", "FrozenLake-v1", {"map_name": "8x8"}),
    ("planar-5x5", "windscout/planar-5x5-v0", {}),
    ("exploration-630 (fixed layout)", "windscout/exploration-630-v0",
     {"overrides": FIXED_LAYOUT}),
)


class _Timed:
    """One environment made through `gymnasium.make`, with an action drawer that runs outside
    the timed calls: random valid actions that stay inside the grid where there are some
    (FrozenLake: uniform over its 4 actions)."""

    def __init__(self, env_id: str, kwargs: dict, seed: int = 0) -> None:
        self.env = gym.make(env_id, **kwargs)
        self.rng = np.random.default_rng(seed)
        _, self.info = self.env.reset(seed=seed)
        u = self.env.unwrapped
        if env_id.startswith("windscout/"):
            u.perception.table()  # precompute what every move detects (fixed layout)
            self.stay = u.model.grid.next_cell >= 0
            self.draw = self._masked
        else:
            self.draw = lambda: int(self.rng.integers(4))

    def _masked(self) -> int:
        mask = self.info["action_mask"]
        valid = np.flatnonzero(mask & self.stay[self.env.unwrapped.cell])
        if not len(valid):  # only domain-leaving actions remain
            valid = np.flatnonzero(mask)
        return int(valid[int(self.rng.random() * len(valid))])

    def steps_ns(self, n: int) -> float:
        """Mean ns inside `env.step` over n steps (a reset after an episode ends, untimed)."""
        env, draw, total = self.env, self.draw, 0
        for _ in range(n):
            action = draw()
            start = perf_counter_ns()
            _, _, terminated, truncated, self.info = env.step(action)
            total += perf_counter_ns() - start
            if terminated or truncated:
                _, self.info = env.reset()
        return total / n

    def resets_ns(self, n: int) -> float:
        """Mean ns inside `env.reset()` (no seed, no options) over n resets."""
        env, total = self.env, 0
        for _ in range(n):
            start = perf_counter_ns()
            _, self.info = env.reset()
            total += perf_counter_ns() - start
        return total / n


def per_call_us(calls: int, rounds: int) -> dict[str, dict[str, float]]:
    """Best-of-`rounds` mean µs per call inside step and inside reset, per row of PER_CALL."""
    envs = {name: _Timed(env_id, kwargs) for name, env_id, kwargs in PER_CALL}
    best = {name: {"step_us": float("inf"), "reset_us": float("inf")} for name in envs}
    for timed in envs.values():  # warm-up: the checker's first calls, caches, branches
        timed.steps_ns(200)
        timed.resets_ns(50)
    for _ in range(rounds):
        for name, timed in envs.items():
            b = best[name]
            b["step_us"] = min(b["step_us"], timed.steps_ns(calls) / 1e3)
            b["reset_us"] = min(b["reset_us"], timed.resets_ns(max(1, calls // 10)) / 1e3)
    return best


def _print_per_call(rows: dict[str, dict[str, float]], calls: int, rounds: int) -> None:
    ref = rows[PER_CALL[0][0]]
    print(f"time per call through gymnasium.make (us; best of {rounds} rounds of {calls:,} "
          f"steps and {max(1, calls // 10):,} resets)")
    print(f"  {'environment':32s} {'step':>7s} {'reset':>7s} {'step/FL':>8s} {'reset/FL':>9s}")
    for name, r in rows.items():
        print(f"  {name:32s} {r['step_us']:7.2f} {r['reset_us']:7.2f} "
              f"{r['step_us'] / ref['step_us']:8.2f} {r['reset_us'] / ref['reset_us']:9.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per measurement")
    parser.add_argument("--calls", type=int, default=20000,
                        help="steps per round of the per-call timing (resets: a tenth)")
    parser.add_argument("--rounds", type=int, default=5, help="rounds of the per-call timing")
    parser.add_argument("--per-call-only", action="store_true",
                        help="only the time per call of step and reset")
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    args = parser.parse_args()
    rows = per_call_us(args.calls, args.rounds)
    if args.per_call_only:
        _print_per_call(rows, args.calls, args.rounds)
        if args.json:
            print(json.dumps({"per_call_us": rows}))
        return
    live, live_whole = live_rates(max(1000, args.steps // 10), args.rounds)
    cached = _survey_rate(True, args.steps)
    build_s = _survey_rate.build_s
    lake = _frozenlake_rate(args.steps)
    print(f"exploration-630, live perception  : {live:12,.0f} steps/s  (aim >= 10,000)")
    print(f"  live, whole frames (reference)  : {live_whole:12,.0f} steps/s  "
          f"(batch / whole = {live / live_whole:.1f}x)")
    print(f"exploration-630, cached perception: {cached:12,.0f} steps/s  (aim >= 40,000)")
    print(f"  (building the perception cache of one layout took {build_s:.2f} s)")
    print(f"FrozenLake-v1                     : {lake:12,.0f} steps/s")
    print(f"cached / live = {cached / live:.1f}x; cached / FrozenLake = {cached / lake:.2f}x")
    _print_per_call(rows, args.calls, args.rounds)
    if args.json:
        print(json.dumps({"live_steps_per_s": live, "live_whole_frame_steps_per_s": live_whole,
                          "cached_steps_per_s": cached,
                          "frozenlake_steps_per_s": lake,
                          "cache_build_s": build_s, "cached_over_live": cached / live,
                          "cached_over_frozenlake": cached / lake, "per_call_us": rows}))


if __name__ == "__main__":
    main()
