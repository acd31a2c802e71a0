"""Tabular TD control, the reference path (docs/model.md §5, paper §2.2 and §3.1).

The Q-table is indexed [cell, wind level, battery bin, action]: the cell flattens the paper's
(x, y, z) as (k·ny + j)·nx + i (`Grid`), the wind level is the nearest of the paper's five
w/Wmax ∈ {−1, −0.5, 0, 0.5, 1}, and the battery bin is 0 unless the agent was built with
`battery_bins > 1` (the paper's s_b, coarsened). `as_grid` reshapes it to
[x, y, z, wind, (battery,) action].

The paper's state [x, y, z, wind] is not Markov in a survey: what a cell is worth depends on
which goals are already found. `state="found"` adds the set of goals found so far as one more
axis, [cell, wind, battery bin, found set, action], a bitmask of size 2^n_goals (one goal
layout of at most 8 goals: fixed, or random and never relocated); goal g is found as
`WorldTables.found_bits` defines it. The environment's observation is unchanged: the learner
keeps the set from the moves it flew.

Four learners share one loop; they differ in the bootstrap of the TD target only:

- Q-learning (off-policy), paper eq:QQQ:  Q(s,a) ← Q(s,a) + α[r + γ max_a' Q(s',a') − Q(s,a)]
- SARSA (on-policy), paper eq:sars:       Q(s,a) ← Q(s,a) + α[r + γ Q(s',a') − Q(s,a)]
- Expected SARSA: the expectation of Q(s',·) under the ε-greedy policy.
- Double Q-learning (van Hasselt 2010): two tables, a coin picks the one to update; it
  bootstraps from the other at its own argmax. Actions are chosen on their sum.

Terminal transitions bootstrap nothing. ε-greedy chooses among the VALID actions only (the
environment's action mask, which removes every (cell, action) pair already taken this
episode, paper §3.1), for random and greedy choices alike; greedy ties are broken uniformly
at random. Domain-leaving actions start at `reward.leaving_q_init` (−100, paper §3.1).

Random numbers come from `SplitMix64` in a fixed order, which the compiled path
(`agents/compiled.py`) repeats draw for draw: per choice one uniform for "explore?"; then one
more to pick a random valid action, or one more to break a greedy tie if there is one; for
Double Q one coin per update, drawn after the next action is chosen.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit

from windscout.agents.fields import ALGORITHMS
from windscout.agents.rng import SplitMix64
from windscout.config import FULL_BATTERY_PCT, PAPER_WIND_LEVELS, ScenarioConfig
from windscout.errors import ConfigError
from windscout.world import Termination

ALGO_CODE = {name: code for code, name in enumerate(ALGORITHMS)}
N_WIND_LEVELS = len(PAPER_WIND_LEVELS)
MAX_FOUND_GOALS = 8  # 2^8 found sets: the table grows 256-fold


def check_algorithm(algo: str) -> str:
    if algo not in ALGO_CODE:
        raise ConfigError(f"unknown algorithm {algo!r}; allowed: {', '.join(ALGORITHMS)}")
    return algo


def found_sets(cfg: ScenarioConfig, state: str) -> int | None:
    """The size of the found-set axis of `state` on scenario `cfg` (None: the paper's state,
    no such axis); ConfigError where the goals cannot be a fixed bitmask."""
    if state == "paper":
        return None
    goals = cfg.goals
    one_layout = goals.layout == "fixed" or goals.relocate_every is None  # never relocated
    if not one_layout or goals.n_goals > MAX_FOUND_GOALS:
        moved = "" if one_layout else f" relocated every {goals.relocate_every} episodes"
        raise ConfigError(
            f"--state found needs one goal layout (fixed, or random and never relocated) of "
            f"at most {MAX_FOUND_GOALS} goals; {cfg.name} has a {goals.layout} layout of "
            f"{goals.n_goals}{moved}; use --state paper")
    return 2 ** goals.n_goals


def table_shape(n_cells: int, n_actions: int, algo: str, battery_bins: int,
                found_sets: int | None = None) -> tuple[int, ...]:
    """The shape of an agent's Q-tables: (tables, cells, winds, battery bins[, found sets],
    actions), two tables for Double Q."""
    found_axis = () if found_sets is None else (int(found_sets),)
    return (2 if algo == "double-q" else 1, n_cells, N_WIND_LEVELS, battery_bins, *found_axis,
            n_actions)


@njit(cache=True, inline="always", error_model="numpy")
def battery_bin(battery_pct: float, bins: int) -> int:
    """The Q-table's battery index: `bins` equal slices of 0…100 % (100 % in the top one;
    a battery below 0, possible with battery.unlimited, in the bottom one). Compiled once,
    called by the reference path and inlined in the compiled kernel."""
    b = int(battery_pct * bins / FULL_BATTERY_PCT)
    if b >= bins:
        return bins - 1
    return 0 if b < 0 else b


@dataclass
class TabularAgent:
    """A tabular TD learner. `tables` is (n_tables, n_cells, 5, battery_bins, n_actions),
    or (n_tables, n_cells, 5, battery_bins, 2^n_goals, n_actions) for the found-set state;
    n_tables = 2 for Double Q-learning, else 1."""

    algo: str
    tables: np.ndarray
    alpha: float
    gamma: float
    meta: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def create(cls, next_cell: np.ndarray, algo: str, *, alpha: float, gamma: float,
               battery_bins: int, leaving_q_init: float, q_init: float = 0.0,
               found_sets: int | None = None) -> TabularAgent:
        """`q_init`, with `leaving_q_init` on every action whose `next_cell` is −1; a
        found-set axis of `found_sets` entries if given (see `found_sets`). The values come
        from `TrainSettings` and `reward.leaving_q_init`, whose defaults are the ones."""
        check_algorithm(algo)
        if not 0.0 < alpha <= 1.0:
            raise ConfigError(f"alpha must be in (0, 1], got {alpha}")
        if not 0.0 <= gamma <= 1.0:
            raise ConfigError(f"gamma must be in [0, 1], got {gamma}")
        if battery_bins < 1:
            raise ConfigError(f"battery_bins must be at least 1, got {battery_bins}")
        n_cells, n_actions = next_cell.shape
        shape = table_shape(n_cells, n_actions, algo, battery_bins, found_sets)
        tables = np.full(shape, float(q_init))
        leaving = (next_cell < 0).reshape(1, n_cells, *(1 for _ in shape[2:-1]), n_actions)
        tables[np.broadcast_to(leaving, tables.shape)] = leaving_q_init
        return cls(algo=algo, tables=tables, alpha=float(alpha), gamma=float(gamma))

    @property
    def battery_bins(self) -> int:
        return self.tables.shape[3]

    @property
    def n_actions(self) -> int:
        return self.tables.shape[-1]

    @property
    def state_kind(self) -> str:
        """"found" if the table has the found-set axis, else "paper" (STATES)."""
        return "found" if self.tables.ndim == 6 else "paper"

    @property
    def n_found(self) -> int:
        """Entries of the found-set axis (1: the paper's state, which has none)."""
        return self.tables.shape[4] if self.tables.ndim == 6 else 1

    @property
    def q(self) -> np.ndarray:
        """The action values (n_cells, 5, battery_bins, [found sets,] n_actions); Double Q:
        the mean."""
        return self.tables[0] if len(self.tables) == 1 else 0.5 * (self.tables[0] + self.tables[1])

    def state(self, cell: int, wind_idx: int, battery_pct: float, found: int = 0
              ) -> tuple[int, ...]:
        """The table index of a state: (cell, wind, battery bin), and the found set (a
        bitmask of goals, `WorldTables.found_bits`) for the found-set state."""
        # the plain-Python body of the same function: a dispatcher call costs more than it
        b = battery_bin.py_func(battery_pct, self.battery_bins)
        if self.tables.ndim == 6:
            return (int(cell), int(wind_idx), b, int(found))
        return (int(cell), int(wind_idx), b)

    def values(self, s: tuple[int, ...]) -> list[float]:
        """Q(s, ·) as the policy sees it (Double Q: QA + QB, whose argmax is the mean's)."""
        if len(self.tables) == 1:
            return self.tables[0][s].tolist()
        return [x + y for x, y in zip(self.tables[0][s].tolist(), self.tables[1][s].tolist())]

    # -- acting ------------------------------------------------------------------------------

    def greedy_action(self, s: tuple[int, ...], mask: np.ndarray) -> int:
        """The best valid action, ties to the lowest index (deterministic: evaluation)."""
        v = self.values(s)
        valid = [a for a in range(self.n_actions) if mask[a]]
        if not valid:
            raise ValueError("no valid action in this state")
        return max(valid, key=lambda a: (v[a], -a))

    def select(self, s: tuple[int, ...], mask: np.ndarray, epsilon: float,
               rng: SplitMix64) -> int:
        """ε-greedy over the valid actions; greedy ties broken uniformly at random."""
        valid = [a for a in range(self.n_actions) if mask[a]]
        if rng.uniform() < epsilon:
            return valid[rng.index(len(valid))]
        v = self.values(s)
        best = max(v[a] for a in valid)
        ties = [a for a in valid if v[a] == best]
        return ties[0] if len(ties) == 1 else ties[rng.index(len(ties))]

    # -- learning ----------------------------------------------------------------------------

    def update(self, s: tuple[int, ...], a: int, r: float, s2: tuple[int, ...],
               a2: int, mask2: np.ndarray, terminal: bool, epsilon: float,
               rng: SplitMix64) -> None:
        """One TD update of Q(s, a) from the transition (s, a, r, s', a')."""
        alpha, gamma = self.alpha, self.gamma
        sa = (*s, a)
        valid2 = [x for x in range(self.n_actions) if mask2[x]]
        if self.algo == "double-q":
            # van Hasselt's Double Q: a coin picks the table to update; bootstrap from the
            # other table at this table's best next action.
            i = 0 if rng.uniform() < 0.5 else 1
            q, other = self.tables[i], self.tables[1 - i]
            if terminal:
                target = r
            else:
                row = q[s2].tolist()
                star = max(valid2, key=lambda x: (row[x], -x))
                target = r + gamma * float(other[(*s2, star)])
            q[sa] = q[sa] + alpha * (target - q[sa])
            return
        q = self.tables[0]
        qsa = float(q[sa])
        if terminal:
            target = r  # terminal transitions bootstrap nothing
        elif self.algo == "q":
            row = q[s2].tolist()
            target = r + gamma * max(row[x] for x in valid2)  # eq:QQQ: max_a Q(s', a)
        elif self.algo == "sarsa":
            target = r + gamma * float(q[(*s2, a2)])  # eq:sars: Q(s', a')
        else:  # expected-sarsa: E_π Q(s', ·) under ε-greedy (greedy mass on the max)
            row = q[s2].tolist()
            total = 0.0
            for x in valid2:
                total += row[x]
            best = max(row[x] for x in valid2)
            target = r + gamma * (epsilon * (total / len(valid2)) + (1.0 - epsilon) * best)
        q[sa] = qsa + alpha * (target - qsa)  # eq:QQQ / eq:sars: Q += α[target − Q]


def as_grid(q: np.ndarray, shape: tuple[int, int, int]) -> np.ndarray:
    """Reshape a (n_cells, 5, bins, A) table to [x, y, z, wind, bins, A] (bins kept if > 1)."""
    nx, ny, nz = shape
    out = q.reshape(nz, ny, nx, *q.shape[1:]).transpose(2, 1, 0, *range(3, q.ndim + 2))
    return out if q.shape[2] > 1 else out[..., 0, :]


# -- the reference episode: the agent drives the Gymnasium environment ----------------------

def reference_episode(env, agent: TabularAgent, epsilon: float, wind_level: float,
                      layout: int, env_seed: int, rng: SplitMix64) -> dict[str, Any]:
    """Train on one episode through `env` (a `SurveyEnv`), step by step; return its record."""
    obs, info = env.reset(seed=env_seed, options={"wind": float(wind_level),
                                                  "layout": int(layout)})
    grid = env.model.grid
    cell_of = lambda o: grid.index((int(o[0]), int(o[1]), int(o[2])))  # noqa: E731
    found_bits = env.tables.found_bits.tolist() if agent.n_found > 1 else None
    found = 0
    cell = cell_of(obs)
    s = agent.state(cell, int(obs[4]), info["battery"])
    mask = info["action_mask"]
    total, energy, steps, recharges = 0.0, 0.0, 0, 0
    termination = ""
    if mask.any():
        a = agent.select(s, mask, epsilon, rng)
        while True:
            obs, r, terminated, truncated, info = env.step(a)
            steps += 1
            total += r
            energy += info["energy"]
            recharges += int(info["recharged"])
            if found_bits is not None:
                found |= found_bits[cell][a]
            cell = cell_of(obs)
            s2 = agent.state(cell, int(obs[4]), info["battery"], found)
            mask2 = info["action_mask"]
            a2 = -1 if terminated else agent.select(s2, mask2, epsilon, rng)
            agent.update(s, a, r, s2, a2, mask2, terminated, epsilon, rng)
            if terminated or truncated:
                termination = info["termination"]
                break
            s, a = s2, a2
    else:
        termination = Termination.no_valid_actions.name
    return {
        "return": total, "steps": steps, "energy": energy, "detected": info["detected"],
        "goals": info["goals"], "termination": termination, "battery_end": info["battery"],
        "recharges": recharges, "flight_time_s": info["flight_time_s"],
    }
