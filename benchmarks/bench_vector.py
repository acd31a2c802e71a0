"""Agent-steps per second inside `step` of the vector env (env/vector.py) at batch 1024, on
planar-5x5 and exploration-630, with the reference beside it in the same run: gymnasium's
SyncVectorEnv over `gymnasium.make` envs (single envs stepped in a Python loop).

    .venv/bin/python benchmarks/bench_vector.py [--batch 1024] [--ref-batch 64]
                                                [--steps 200] [--repeats 10] [--json]

Actions are random and valid, drawn from the masks the env returned: "inside" picks
uniformly among the valid actions that stay on the grid (any valid one when none does), as
bench_env.py does; "any" among all valid actions (short episodes: most steps leave the grid,
so about every other step of a lane is a next-step autoreset). A first pass draws `--steps`
batches of actions and warms up; then `--repeats` replays reset with seed 0 and fly the same
actions, so they fly the same episodes, and only the `step` calls are timed, autoresets
included. The machine is shared, so the figure is best-of-N per step: the sum over steps of
each step's fastest replay (the fastest whole replay is printed beside it). The reference
runs a smaller batch (`--ref-batch`, 64): each single env builds its own tables (seconds on
exploration-630), and a Python loop's rate per agent-step does not depend on the batch.
Goal layouts a lane reaches (exploration-630 relocates every 100 episodes) are built inside
`step` (seconds: the camera pipeline renders every move once); a replay that rebuilds one
says so.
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


def _rate(env, stay, policy: str, steps: int, repeats: int, seed: int = 0) -> dict:
    """Agent-steps/s inside `env.step`: a first pass draws `steps` batches of actions from
    the masks (and warms up); then `repeats` replays reset with `seed` and fly the same
    actions (the same episodes: same seed, same actions), timing each call."""
    rng = np.random.default_rng(seed)
    cells = _cells(env)
    _, infos = env.reset(seed=seed)
    n = infos["action_mask"].shape[0]
    actions = []
    for _ in range(steps):
        a = _actions(rng, infos["action_mask"], None if policy == "any" else stay[cells()])
        actions.append(a)
        infos = env.step(a)[4]
    vec = env.unwrapped if hasattr(env.unwrapped, "layout_build_s") else None
    built = 0.0 if vec is None else vec.layout_build_s
    fastest = np.full(steps, np.inf)
    best_round = 0.0
    for _ in range(repeats):
        env.reset(seed=seed)
        spent = np.empty(steps)
        for t, a in enumerate(actions):
            start = time.perf_counter()
            env.step(a)
            spent[t] = time.perf_counter() - start
        fastest = np.minimum(fastest, spent)
        best_round = max(best_round, n * steps / spent.sum())
    return {"per_step_best": n * steps / fastest.sum(), "best_round": best_round,
            "layout_build_s": 0.0 if vec is None else vec.layout_build_s - built}


def _cells(env):
    """A function giving every lane's cell now."""
    if hasattr(env.unwrapped, "_cell"):
        return lambda: env.unwrapped._cell
    return lambda: np.array([e.unwrapped.state.cell for e in env.envs])


def measure(scenario: str, batch: int, ref_batch: int, steps: int, repeats: int) -> list[dict]:
    env_id = f"windscout/{scenario}-v0"
    vec = gym.make_vec(env_id, num_envs=batch, vectorization_mode="vector_entry_point")
    ref = SyncVectorEnv([lambda: gym.make(env_id) for _ in range(ref_batch)])
    stay = vec.unwrapped.model.grid.next_cell >= 0
    rows = []
    for policy in ("inside", "any"):
        mine = _rate(vec, stay, policy, steps, repeats)
        theirs = _rate(ref, stay, policy, max(10, steps // 4), max(3, repeats // 2))
        rows.append({"scenario": scenario, "policy": policy, "batch": batch,
                     "agent_steps_per_s": mine["per_step_best"],
                     "best_round_agent_steps_per_s": mine["best_round"], "ref_batch": ref_batch,
                     "ref_agent_steps_per_s": theirs["per_step_best"],
                     "ratio": mine["per_step_best"] / theirs["per_step_best"],
                     "target": TARGETS.get(scenario),
                     "layout_build_s_replays": mine["layout_build_s"]})
    vec.close()
    ref.close()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1024, help="lanes of the vector env")
    parser.add_argument("--ref-batch", type=int, default=64, help="single envs of the reference")
    parser.add_argument("--steps", type=int, default=200, help="vector steps per replay")
    parser.add_argument("--repeats", type=int, default=10, help="timed replays")
    parser.add_argument("--scenarios", nargs="+", default=list(TARGETS))
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    args = parser.parse_args()
    rows = []
    load_before = os.getloadavg()[0]
    for scenario in args.scenarios:
        rows += measure(scenario, args.batch, args.ref_batch, args.steps, args.repeats)
    load = (load_before, os.getloadavg()[0])
    print(f"{'scenario':<16} {'policy':<7} {'vector env':>12} {'(best replay)':>14} "
          f"{'SyncVectorEnv':>14} {'ratio':>7} {'target':>7}  met")
    for r in rows:
        target = r["target"]
        met = "-" if target is None else ("yes" if r["agent_steps_per_s"] >= target else "NO")
        print(f"{r['scenario']:<16} {r['policy']:<7} {r['agent_steps_per_s']:>12,.0f} "
              f"{r['best_round_agent_steps_per_s']:>14,.0f} {r['ref_agent_steps_per_s']:>14,.0f} "
              f"{r['ratio']:>6.0f}x {(target or 0) / 1e6:>6.0f}M  {met}")
        if r["layout_build_s_replays"]:
            print(f"  (replays rebuilt goal layouts for {r['layout_build_s_replays']:.1f} s "
                  "inside step; the per-step best leaves them out)")
    print(f"(agent-steps/s inside step; each step's fastest of {args.repeats} replays, and the "
          f"fastest whole replay; vector env batch {args.batch}, SyncVectorEnv batch "
          f"{args.ref_batch}; load average {load[0]:.1f} before, {load[1]:.1f} after, on "
          f"{os.cpu_count()} CPUs)")
    if args.json:
        print(json.dumps({"rows": rows, "repeats": args.repeats, "steps": args.steps,
                          "load_average": load}))


if __name__ == "__main__":
    main()
