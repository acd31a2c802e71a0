"""Environment speed: steps per second on exploration-630 (live perception, cached perception)
and the time per call inside `step` and inside `reset` on planar-5x5 and exploration-630,
each beside gymnasium's FrozenLake-v1 stepped the same way in the same run.

    .venv/bin/python benchmarks/bench_env.py [--steps N] [--calls N] [--rounds R] [--json]

Steps per second: each environment is made with `gymnasium.make` (so with the same wrappers)
and stepped with random actions drawn uniformly from the valid actions that stay inside the
grid (FrozenLake-v1 4x4: uniformly from its 4 actions), resetting when an episode ends; resets
count in the time (the cost tables of every wind are built before it). The cached figure is
measured after the first reset, which builds the layout's perception table (its time is
printed too).

Live vision (issue #9): perception_cache=False casts and reads every frame of every move on
the segmentation stream, through `vision.batch`; the reference beside it renders and reads
every frame whole (`MovePerception.batch = False`, the same detections). Best of `--rounds`,
alternating.

Time per call (issue #26): each round makes a fresh env with `gymnasium.make` (the same
wrappers as FrozenLake) and times `--calls` calls one by one, as an agent makes them: the first
reset, steps with actions drawn from the action mask — every valid action, those that leave
the grid and end the episode too — and a reset after every episode end. Nothing is built
before timing: the first reset's tables (cost tables, the layout's perception table) are
counted. exploration-630 runs with a fixed layout (`goals.relocate_every: null`, layout 0),
the wind drawn per episode as the scenario says. The reference is FrozenLake-v1 8x8
(slippery, its default), its actions uniform over 4. Rounds alternate between the
environments, so a burst of load on the machine hits all of them; each figure is the best
round's mean per call, with that round's step and reset means.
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
from windscout.world import MovePerception


def _survey_rate(cache: bool, steps: int, seed: int = 0) -> float:
    env = gym.make("windscout/exploration-630-v0", perception_cache=cache)
    start = time.perf_counter()
    env.reset(seed=seed)  # with the cache: builds what every move detects in this layout
    if cache:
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


def _calls_ns(env_id: str, kwargs: dict, calls: int, seed: int) -> tuple[int, int, int, int]:
    """One round: a fresh `gymnasium.make(env_id)`, then `calls` calls of `reset` and `step`
    as an agent makes them — the first reset (seeded), a step with an action drawn from the
    mask (every valid action, those that leave the grid too; FrozenLake: one of its 4), a
    reset after each episode end — each call timed alone, the drawing outside. Nothing is
    built before: the first reset pays for the layout's tables. Returns (step ns, steps,
    reset ns, resets)."""
    env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(seed)
    uniform = rng.random(calls)
    masked = env_id.startswith("windscout/")
    step_ns = reset_ns = steps = resets = 0
    ended = True
    info: dict = {}
    for i in range(calls):
        if ended:
            start = perf_counter_ns()
            _, info = env.reset(seed=seed) if i == 0 else env.reset()
            reset_ns += perf_counter_ns() - start
            resets += 1
            ended = False
            continue
        if masked:
            valid = np.flatnonzero(info["action_mask"])
            action = int(valid[int(uniform[i] * len(valid))])
        else:
            action = int(uniform[i] * 4)
        start = perf_counter_ns()
        _, _, terminated, truncated, info = env.step(action)
        step_ns += perf_counter_ns() - start
        steps += 1
        ended = terminated or truncated
    env.close()
    return step_ns, steps, reset_ns, resets


def per_call_us(calls: int, rounds: int) -> dict[str, dict[str, float]]:
    """Per row of PER_CALL, the best of `rounds` rounds (each from a fresh env, rounds
    alternating between the environments so a burst of load hits all of them): µs per call,
    steps and resets together, with that round's step and reset means beside it."""
    best: dict[str, dict[str, float]] = {}
    for r in range(rounds):
        for name, env_id, kwargs in PER_CALL:
            step_ns, steps, reset_ns, resets = _calls_ns(env_id, kwargs, calls, seed=r)
            row = {"call_us": (step_ns + reset_ns) / (steps + resets) / 1e3,
                   "step_us": step_ns / max(steps, 1) / 1e3,
                   "reset_us": reset_ns / max(resets, 1) / 1e3,
                   "resets_per_1000_calls": 1000.0 * resets / (steps + resets)}
            if name not in best or row["call_us"] < best[name]["call_us"]:
                best[name] = row
    return best


def _print_per_call(rows: dict[str, dict[str, float]], calls: int, rounds: int) -> None:
    ref = rows[PER_CALL[0][0]]
    print(f"time per call through gymnasium.make, from a fresh env (us; best of {rounds} "
          f"rounds of {calls:,} calls: resets and steps, actions drawn from the mask)")
    print(f"  {'environment':32s} {'call':>7s} {'call/FL':>8s} {'step':>7s} {'reset':>7s} "
          f"{'resets/1k':>9s}")
    for name, r in rows.items():
        print(f"  {name:32s} {r['call_us']:7.2f} {r['call_us'] / ref['call_us']:8.2f} "
              f"{r['step_us']:7.2f} {r['reset_us']:7.2f} {r['resets_per_1000_calls']:9.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per measurement")
    parser.add_argument("--calls", type=int, default=60000,
                        help="calls (resets and steps) per round of the per-call timing")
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
    print(f"  (the first reset, building one layout's tables, took {build_s * 1e3:.1f} ms)")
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
