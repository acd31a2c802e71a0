"""Agent-steps per second inside `step` of the vector env (env/vector.py) at batch 1024, on
planar-5x5 and exploration-630, with the reference beside it in the same run: gymnasium's
SyncVectorEnv over `gymnasium.make` envs (single envs stepped in a Python loop).

    .venv/bin/python benchmarks/bench_vector.py [--batch 1024] [--ref-batch 64]
                                                [--steps 100] [--rounds 15] [--json]

Both are reset with seed 0 and stepped with the same kind of random actions, drawn outside
the timed call from the masks the env returned: "inside" picks uniformly among the valid
actions that stay on the grid (any valid one when none does), as bench_env.py does; "any"
among all valid actions (short episodes: most steps leave the grid, so about every other
step of a lane is a reset). Only the `step` calls are timed, next-step autoresets included;
the figure is the best of `--rounds` rounds (the machine is shared). The reference runs a
smaller batch (`--ref-batch`, default 64): each single env builds its own tables (seconds
on exploration-630), and a Python loop's rate per agent-step does not depend on the batch.
A lane that reaches a new goal layout (exploration-630 relocates every 100 episodes) loads
it inside `step` (seconds: the camera pipeline renders every move once); the number of such
loads while timing and their seconds are printed (a round with one is never the best).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import gymnasium as gym
import numpy as np
from gymnasium.vector import SyncVectorEnv

import windscout  # noqa: F401  (registers the environments)

TARGETS = {"planar-5x5": 5e6, "exploration-630": 1e6}  # agent-steps/s at batch 1024 (issue #9)


def _actions(rng, mask: np.ndarray, stay_here: np.ndarray | None) -> np.ndarray:
    """One random valid action per lane (`stay_here`: the masks of the moves that stay)."""
    valid = mask.astype(bool)
    if stay_here is not None:
        keep = valid & stay_here
        valid = np.where(keep.any(axis=1, keepdims=True), keep, valid)
    return np.argmax(valid * (1.0 + rng.random(valid.shape)), axis=1)


def _rate(env, stay, policy: str, steps: int, rounds: int, seed: int = 0) -> tuple[float, dict]:
    """Best agent-steps/s inside `env.step` over `rounds` rounds of `steps` steps."""
    rng = np.random.default_rng(seed)
    _, infos = env.reset(seed=seed)
    cells = _cells(env)
    n = infos["action_mask"].shape[0]
    best = 0.0
    seen = {"episodes": 0, "layout_loads": 0, "layout_build_s": 0.0}
    vec = env.unwrapped if hasattr(env.unwrapped, "_layouts") else None
    for r in range(rounds + 1):  # round 0 warms up (compilation, first tables)
        layouts = None if vec is None else vec._layouts.tolist()
        built = 0.0 if vec is None else vec.layout_build_s
        spent = 0.0
        for _ in range(steps):
            here = None if policy == "any" else stay[cells()]
            a = _actions(rng, infos["action_mask"], here)
            start = time.perf_counter()
            _, _, terminated, truncated, infos = env.step(a)
            spent += time.perf_counter() - start
            if r:
                seen["episodes"] += int(np.count_nonzero(terminated | truncated))
        if r:
            best = max(best, n * steps / spent)
            if vec is not None and vec._layouts.tolist() != layouts:
                seen["layout_loads"] += 1
                seen["layout_build_s"] += vec.layout_build_s - built
    return best, seen


def _cells(env):
    """A function giving every lane's cell now."""
    if hasattr(env.unwrapped, "_cell"):
        return lambda: env.unwrapped._cell
    return lambda: np.array([e.unwrapped.state.cell for e in env.envs])


def measure(scenario: str, batch: int, ref_batch: int, steps: int, rounds: int) -> list[dict]:
    env_id = f"windscout/{scenario}-v0"
    vec = gym.make_vec(env_id, num_envs=batch, vectorization_mode="vector_entry_point")
    ref = SyncVectorEnv([lambda: gym.make(env_id) for _ in range(ref_batch)])
    stay = vec.unwrapped.model.grid.next_cell >= 0
    rows = []
    for policy in ("inside", "any"):
        rate, seen = _rate(vec, stay, policy, steps, rounds)
        ref_rate, _ = _rate(ref, stay, policy, max(5, steps * batch // ref_batch // 200),
                            rounds)
        rows.append({"scenario": scenario, "policy": policy, "batch": batch,
                     "agent_steps_per_s": rate, "ref_batch": ref_batch,
                     "ref_agent_steps_per_s": ref_rate, "ratio": rate / ref_rate,
                     "target": TARGETS.get(scenario), "episodes_timed": seen["episodes"],
                     "layout_loads_timed": seen["layout_loads"],
                     "layout_build_s_timed": seen["layout_build_s"]})
    vec.close()
    ref.close()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1024, help="lanes of the vector env")
    parser.add_argument("--ref-batch", type=int, default=64, help="single envs of the reference")
    parser.add_argument("--steps", type=int, default=100, help="vector steps per round")
    parser.add_argument("--rounds", type=int, default=15, help="timed rounds (best is kept)")
    parser.add_argument("--scenarios", nargs="+", default=list(TARGETS))
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    args = parser.parse_args()
    rows = []
    load_before = os.getloadavg()[0]
    for scenario in args.scenarios:
        rows += measure(scenario, args.batch, args.ref_batch, args.steps, args.rounds)
    load = (load_before, os.getloadavg()[0])
    print(f"{'scenario':<16} {'policy':<7} {'vector env':>16} {'SyncVectorEnv':>16} "
          f"{'ratio':>7} {'target':>8}  met  episodes  layout loads (s)")
    for r in rows:
        target = r["target"]
        met = "-" if target is None or r["policy"] != "inside" else (
            "yes" if r["agent_steps_per_s"] >= target else "NO")
        print(f"{r['scenario']:<16} {r['policy']:<7} {r['agent_steps_per_s']:>16,.0f} "
              f"{r['ref_agent_steps_per_s']:>16,.0f} {r['ratio']:>6.0f}x "
              f"{(target or 0) / 1e6:>7.0f}M  {met:<4} {r['episodes_timed']:>8} "
              f"{r['layout_loads_timed']:>6} ({r['layout_build_s_timed']:.1f})")
    print(f"(agent-steps/s inside step, best of {args.rounds} rounds; vector env batch "
          f"{args.batch}, SyncVectorEnv batch {args.ref_batch}; load average "
          f"{load[0]:.1f} before, {load[1]:.1f} after, on {os.cpu_count()} CPUs)")
    if args.json:
        print(json.dumps({"rows": rows, "rounds": args.rounds, "steps": args.steps,
                          "load_average": load}))


if __name__ == "__main__":
    main()
