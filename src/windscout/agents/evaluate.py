"""Flying a plan through the real environment and recording what happened (paper §4).

`rollout` drives a `SurveyEnv` with any policy (a function of the observation and info) and
records the figures the paper compares: return, energy used (battery percent), steps,
flight time (distance / ground speed), objects detected (in all, and within the first
battery), geolocation error of the labels, termination reason and the path. `evaluate` rolls
out a learned agent greedily with live perception (every frame rendered and detected, no
cache), so the figures come from the camera pipeline, not from the training tables.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from windscout.agents.tabular import TabularAgent
from windscout.config import ScenarioConfig
from windscout.env.survey import SurveyEnv
from windscout.world.dynamics import Termination
from windscout.world.rollout import FlightLog, Rollout


def rollout(env: SurveyEnv, choose: Callable[[np.ndarray, dict], int | None], wind_level: float,
            layout: int = 0, policy: str = "policy", seed: int = 0) -> Rollout:
    """Fly `choose(obs, info) -> action` (None stops the flight) through the Gymnasium env
    until the episode ends; the record of `world.rollout.FlightLog`."""
    obs, info = env.reset(seed=seed, options={"wind": float(wind_level), "layout": int(layout)})
    log = FlightLog(policy, wind_level, layout, info["goals"])
    termination = Termination.plan_done.name
    while True:
        action = choose(obs, info)
        if action is None:
            break
        obs, reward, terminated, truncated, info = env.step(action)
        log.add(reward, info["energy"], info["recharged"], info["detected"])
        if terminated or truncated:
            termination = info["termination"]
            break
    return log.finish(env.tables, env.state, termination)


def greedy_policy(agent: TabularAgent, env: SurveyEnv) -> Callable[[np.ndarray, dict], int]:
    """The agent's greedy choice among the valid actions (ties to the lowest index). The
    found-set state keeps the goals found by the moves this policy chose since the env's
    last reset (`WorldTables.found_bits`)."""
    grid = env.model.grid
    found_state = agent.n_found > 1
    flown = [0, 0, -1, -1]  # steps seen, found set, last cell, last action

    def choose(obs: np.ndarray, info: dict) -> int | None:
        mask = info["action_mask"]
        if not mask.any():
            return None
        cell = grid.index((int(obs[0]), int(obs[1]), int(obs[2])))
        if env.state.steps == 0:  # a new episode
            flown[1] = 0
        elif found_state and env.state.steps == flown[0] + 1 and flown[2] >= 0:
            flown[1] |= int(env.tables.found_bits[flown[2], flown[3]])
        a = agent.greedy_action(agent.state(cell, int(obs[4]), info["battery"], flown[1]),
                                mask)
        flown[:] = [env.state.steps, flown[1], cell, a]
        return a

    return choose


def evaluate(agent: TabularAgent, cfg: ScenarioConfig, wind_level: float, layout: int = 0,
             live: bool = True) -> Rollout:
    """Greedy rollout of `agent` at `wind_level` on goal layout `layout`; `live` renders and
    detects every frame (no perception cache)."""
    check_agent_fits(agent, cfg)
    env = SurveyEnv(config=cfg, perception_cache=not live)
    return rollout(env, greedy_policy(agent, env), wind_level, layout, policy="rl")


def check_agent_fits(agent: TabularAgent, cfg: ScenarioConfig) -> None:
    from windscout.errors import ConfigError
    from windscout.world.grid import Grid

    grid = Grid.from_config(cfg.world)
    if agent.tables.shape[1] != grid.n_cells or agent.n_actions != grid.n_actions:
        raise ConfigError(
            f"the agent's Q-table has {agent.tables.shape[1]} cells x {agent.n_actions} actions "
            f"but scenario {cfg.name!r} has {grid.n_cells} x {grid.n_actions}; evaluate it on "
            "the scenario it was trained on")


def json_safe(value: Any) -> Any:
    """Floats that JSON can hold (NaN/inf become None), recursively."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.generic):
        return json_safe(value.item())
    return value
