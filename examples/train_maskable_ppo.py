"""Train sb3-contrib's MaskablePPO on planar-5x5 through the vector env, then fly one greedy
episode and print its energy.

    pip install -e '.[deep]'
    python examples/train_maskable_ppo.py [--steps 4096] [--num-envs 8] [--seed 0] [--wind 0]

The training env is `windscout.env.sb3.SB3VecEnv` over `SurveyVectorEnv` (lane i seeded
seed + i; the wind drawn per episode as the scenario says). The policy sees the observation
one-hot encoded (SB3's default for MultiDiscrete) and only valid actions (the masks of
`info["action_mask"]`). The greedy episode is flown in a single `gymnasium.make` env, seeded
`seed`, at the normalised wind level `--wind`.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from sb3_contrib import MaskablePPO

import windscout  # noqa: F401  (registers the environments)
from windscout.env.sb3 import SB3VecEnv


def greedy_episode(model: MaskablePPO, scenario: str, seed: int, wind: float) -> dict:
    """Fly one episode with the policy's most likely valid action at every step."""
    env = gym.make(f"windscout/{scenario}-v0")
    obs, info = env.reset(seed=seed, options={"wind": wind})
    energy, steps, ret = 0.0, 0, 0.0
    while True:
        action, _ = model.predict(obs, action_masks=env.unwrapped.action_masks(),
                                  deterministic=True)
        obs, reward, terminated, truncated, info = env.step(int(action))
        energy += info["energy"]
        ret += reward
        steps += 1
        if terminated or truncated:
            break
    return {"energy_pct": energy, "return": ret, "steps": steps, "detected": info["detected"],
            "goals": info["goals"], "termination": info["termination"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="planar-5x5")
    parser.add_argument("--steps", type=int, default=4096, help="training agent-steps")
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--wind", type=float, default=0.0, help="greedy episode's wind level")
    args = parser.parse_args()
    env = SB3VecEnv.make(args.scenario, num_envs=args.num_envs, seed=args.seed)
    n_steps = max(16, min(256, args.steps // args.num_envs))
    model = MaskablePPO("MlpPolicy", env, n_steps=n_steps, batch_size=n_steps * args.num_envs // 4,
                        seed=args.seed, device="cpu", verbose=0)
    model.learn(total_timesteps=args.steps)
    run = greedy_episode(model, args.scenario, args.seed, args.wind)
    print(f"MaskablePPO, {args.steps} steps on {args.scenario} ({args.num_envs} lanes): greedy "
          f"episode at wind {args.wind:+g}: energy {run['energy_pct']:.1f} % battery, "
          f"{run['detected']}/{run['goals']} balls, {run['steps']} steps, return "
          f"{run['return']:.1f}, ended {run['termination']}")


if __name__ == "__main__":
    main()
