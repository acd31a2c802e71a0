"""Flying a plan through the real environment and recording what happened (paper §4).

`rollout` drives a `SurveyEnv` with any policy (a function of the observation and info) and
records the figures the paper compares: return, energy used (battery percent), steps,
flight time (distance / ground speed), objects detected (in all, and within the first
battery), geolocation error of the labels, termination reason and the path. `evaluate` rolls
out a learned agent greedily with live perception (every frame rendered and detected, no
cache), so the figures come from the camera pipeline, not from the training tables.
`evaluate_policy` gives any outside agent (an SB3 model, a hand-written rule) the same
rollouts, over winds and goal layouts.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from windscout.agents.fields import TIES
from windscout.agents.rng import SplitMix64, seed_state
from windscout.agents.tabular import TabularAgent
from windscout.config import ScenarioConfig, check_wind_level, load_scenario
from windscout.env.survey import SurveyEnv
from windscout.errors import ConfigError
from windscout.world import (
    EpisodeState,
    FlightLog,
    Rollout,
    SurveyModel,
    Termination,
    WorldTables,
    fly,
)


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


TIE_STREAM = 7  # the SplitMix64 stream of the random tie-breaks (`seed_state(seed, stream)`)


def check_ties(ties: str) -> str:
    if ties not in TIES:
        raise ConfigError(f"ties {ties!r}: allowed are {', '.join(TIES)} (first: the lowest "
                          "action index among equal values; random: one of them at random, "
                          "from a fixed seed)")
    return ties


def greedy_policy(agent: TabularAgent, env: SurveyEnv, ties: str = "first", tie_seed: int = 0
                  ) -> Callable[[np.ndarray, dict], int]:
    """The agent's greedy choice among the valid actions (ties as `greedy_choice` breaks
    them), as a policy of the env's observation: `greedy_choice` read from the env's episode
    state, a new one each episode (a reset makes a new state), so the found-set state keeps
    the goals found by the moves this policy chose since the env's last reset."""
    current: list = [None, None]  # the episode's state, its greedy choice

    def choose(obs: np.ndarray, info: dict) -> int | None:
        if current[0] is not env.state:
            current[:] = [env.state, greedy_choice(agent, env.tables, ties, tie_seed)]
        return current[1](env.state)

    return choose


def greedy_choice(agent: TabularAgent, tables: WorldTables, ties: str = "first",
                  tie_seed: int = 0) -> Callable[[EpisodeState], int | None]:
    """The agent's greedy choice among the valid actions of the episode state (None where no
    action is valid), for `world.rollout.fly` on `tables`, one flight from its start.
    `ties`: "first" (default) takes the lowest index among equal values, so `plan` and `fly`
    repeat one flight; "random" one of them uniformly, drawn from a SplitMix64 generator
    seeded by `tie_seed` (a draw only where there is a tie: the same seed, the same flight).
    The found-set state keeps the goals found by the moves this policy chose since the
    flight began (`WorldTables.found_bits`)."""
    check_ties(ties)
    found_bits = tables.found_bits if agent.n_found > 1 else None
    wind = tables.wind_index
    n_actions = tables.next_cell.shape[1]
    flown = [0, -1, -1]  # found set, last cell, last action
    rng = SplitMix64(seed_state(tie_seed, TIE_STREAM)) if ties == "random" else None

    def choose(state: EpisodeState) -> int | None:
        cell = state.cell
        # the valid actions as a list, from the mask's bytes (`EpisodeState.flat_mask`)
        mask = state.flat_mask[cell * n_actions:(cell + 1) * n_actions].tolist()
        if not any(mask):
            return None
        if found_bits is not None and flown[1] >= 0:
            flown[0] |= int(found_bits[flown[1], flown[2]])
        s = agent.state(cell, wind, state.battery, flown[0])
        if rng is None:
            a = agent.greedy_action(s, mask)
        else:
            v = agent.values(s)
            valid = [x for x in range(n_actions) if mask[x]]
            best = max(v[x] for x in valid)
            tied = [x for x in valid if v[x] == best]
            a = tied[0] if len(tied) == 1 else tied[rng.index(len(tied))]
        flown[1:] = [cell, a]
        return a

    return choose


def evaluate(agent: TabularAgent, cfg: ScenarioConfig, wind_level: float, layout: int = 0,
             live: bool = True, model: SurveyModel | None = None, *, ties: str = "first",
             tie_seed: int = 0) -> Rollout:
    """Greedy rollout of `agent` at `wind_level` on goal layout `layout`; `live` renders and
    detects every frame (no perception cache). A steady wind is flown on the world model's
    tables (`world.rollout.fly`, the env's own step without the Gymnasium wrapping: the same
    flight, tested); gusts through the env, which draws the episode's gust field. `model`
    may share a `SurveyModel` of `cfg` (and its memoised tables) with other flights.
    `ties`, `tie_seed`: how equal action values are broken (`greedy_choice`; default the
    lowest index, as `plan` and `fly` fly it)."""
    check_agent_fits(agent, cfg)
    check_ties(ties)
    if cfg.wind.kind == "gusts":
        env = SurveyEnv(config=cfg, perception_cache=not live)
        return rollout(env, greedy_policy(agent, env, ties, tie_seed), wind_level, layout,
                       policy="rl")
    model = SurveyModel(cfg) if model is None else model
    tables = model.tables(float(wind_level), int(layout), live=live)
    return fly(tables, greedy_choice(agent, tables, ties, tie_seed), policy="rl")


Policy = Callable[[np.ndarray, dict], int | None]
TABLE_COLUMNS = ("policy", "wind_level", "layout", "detected", "goals", "detected_one_battery",
                 "energy", "steps", "flight_time_s", "return_", "geolocation_error_m",
                 "termination")


@dataclass
class PolicyEvaluation:
    """The flights of `evaluate_policy`, one per (wind, layout), winds outermost, and the
    exact optimum of each (wind, layout) where one is computable (`planners.optimum`)."""

    rollouts: list[Rollout]
    optima: dict[tuple[float, int], Any] = field(default_factory=dict)

    def table(self) -> pd.DataFrame:
        """One row per flight: the figures of `windscout evaluate` (energy in battery %), the
        optimum's energy and the gap (% above it; NaN where not every goal was found or no
        optimum is computable)."""
        from windscout.planners.optimum import gap_pct

        rows = []
        for r in self.rollouts:
            opt = self.optima.get((float(r.wind_level), int(r.layout)))
            gap = gap_pct(r, opt)
            rows.append({**{c: getattr(r, c) for c in TABLE_COLUMNS},
                         "optimum_energy": np.nan if opt is None else opt.energy,
                         "gap_pct": np.nan if gap is None else gap})
        columns = list(TABLE_COLUMNS) + ["optimum_energy", "gap_pct"]
        return pd.DataFrame(rows, columns=columns).rename(columns={"return_": "return"})


def evaluate_policy(policy: Policy, scenario: str | ScenarioConfig,
                    winds: Iterable[float] | None = None, layouts: Iterable[int] = (0,),
                    overrides: dict[str, Any] | None = None, *, name: str = "policy",
                    live: bool = True, optimum: bool = True) -> PolicyEvaluation:
    """Fly `policy(obs, info) -> action` (None stops the flight) through the Gymnasium env
    exactly as `evaluate` flies a trained agent: one rollout per wind level and goal layout.

    `scenario` is a preset name, a YAML path or a `ScenarioConfig`; `overrides` dotted keys
    (`{"world.start": [2, 2, 0]}`, not with a ready config); `winds` normalised levels
    (default: the scenario's training levels); `live` renders and detects every frame
    (the figures are the same either way); `optimum` also solves the exact optimum of each
    wind and layout, so `.table()` shows every flight's gap to it. `obs`/`info` are the env's
    (`info["action_mask"]` the valid actions)."""
    if isinstance(scenario, ScenarioConfig):
        if overrides:
            raise ConfigError("overrides apply to a scenario name or file; a ScenarioConfig "
                              "is already complete")
        cfg = scenario
    else:
        cfg = load_scenario(scenario, overrides)
    if winds is None:
        from windscout.agents.schedules import training_levels

        winds = training_levels(cfg, None)
    levels = [check_wind_level(w, "winds") for w in winds]
    layouts = [int(n) for n in layouts]
    if any(n < 0 for n in layouts):
        raise ConfigError(f"layouts {layouts}: every layout index must be >= 0")
    env = SurveyEnv(config=cfg, perception_cache=not live)
    flights = [rollout(env, policy, w, n, policy=name) for w in levels for n in layouts]
    optima = {}
    if optimum:
        from windscout.planners.optimum import optimum_or_reason

        for w in levels:
            for n in layouts:
                optima[(float(w), n)] = optimum_or_reason(env.model, w, n)[0]
    return PolicyEvaluation(flights, optima)


def check_agent_fits(agent: TabularAgent, cfg: ScenarioConfig) -> None:
    from windscout.world import Grid

    grid = Grid.from_config(cfg.world)
    if agent.tables.shape[1] != grid.n_cells or agent.n_actions != grid.n_actions:
        raise ConfigError(
            f"the agent's Q-table has {agent.tables.shape[1]} cells x {agent.n_actions} actions "
            f"but scenario {cfg.name!r} has {grid.n_cells} x {grid.n_actions}; evaluate it on "
            "the scenario it was trained on")
