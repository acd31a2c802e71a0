"""Exploration schedules and the paper's two-phase training plan (docs/model.md §5, paper §3.1).

A training run is a `TrainingPlan`: for every episode e its phase, wind level, ε and goal
layout, all fixed before the first episode. Both training engines read the same plan, and a
resumed run reads it again, so the plan never depends on where a run was stopped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from windscout.agents.fields import SCHEDULES
from windscout.agents.rng import hashed_uniforms
from windscout.config import ScenarioConfig
from windscout.errors import ConfigError

WIND_STREAM = 1  # the counter-based stream that draws each phase-2 episode's wind


def training_levels(cfg: ScenarioConfig, wind: float | None) -> tuple[float, ...]:
    """The wind levels a run trains on: `wind` if given, else the scenario's one level, else
    all its levels (the paper's two-phase run over every wind)."""
    if wind is not None:
        return (float(wind),)
    if cfg.wind.level is not None:
        return (float(cfg.wind.level),)
    return tuple(float(v) for v in cfg.wind.levels)


def episodic_epsilon(e: int | np.ndarray, total: int, epsilon_init: float) -> np.ndarray:
    """The paper's episodic ε: ε_e = ε_init^((e/E) / (1 − e/E)), eq:episodic.

    ε is 1 at e = 0 (ε_init⁰) and falls to 0 as e → E; at e ≥ E (the exponent's pole and
    beyond) it is 0, the limit. `total` is E, the episodes of the schedule.
    """
    e = np.asarray(e, dtype=np.float64)
    frac = e / float(total)
    with np.errstate(divide="ignore", invalid="ignore"):
        exponent = frac / (1.0 - frac)
        eps = np.where(frac < 1.0, float(epsilon_init) ** exponent, 0.0)  # eq:episodic
    return eps


@dataclass(frozen=True)
class TrainingPlan:
    """Per-episode arrays of one run: phase (1 or 2), wind level (normalised), ε, layout."""

    phase: np.ndarray
    wind_level: np.ndarray
    epsilon: np.ndarray
    layout: np.ndarray

    def __len__(self) -> int:
        return len(self.phase)


def make_plan(
    episodes: int,
    levels: tuple[float, ...],
    seed: int,
    layout_of,
    *,
    schedule: str,
    epsilon: float,
    epsilon_init: float,
    phase1_share: float,
) -> TrainingPlan:
    """The plan of a run of `episodes` episodes over the wind `levels` (the values come from
    `TrainSettings`, whose defaults are the ones).

    - ``constant``: ε = `epsilon` throughout; each episode's wind drawn from `levels`.
    - ``episodic``: ε from eq:episodic over all episodes; wind drawn per episode.
    - ``two-phase`` (the paper): phase 1, `phase1_share` of the episodes split into one block
      per wind level in the order given, at constant ε = `epsilon`; phase 2, the rest, wind
      drawn per episode, ε from eq:episodic over the phase-2 episodes.

    `layout_of(e)` gives the goal layout of every episode of the array e (relocation every
    N episodes); a single number means one layout for all.
    """
    if schedule not in SCHEDULES:
        raise ConfigError(f"schedule {schedule!r}: allowed are {', '.join(SCHEDULES)}")
    if episodes < 0:
        raise ConfigError(f"episodes must be >= 0, got {episodes}")
    if not 0.0 <= epsilon <= 1.0:
        raise ConfigError(f"epsilon must be in [0, 1], got {epsilon}")
    if not 0.0 < epsilon_init < 1.0:
        raise ConfigError(f"epsilon_init must be in (0, 1), got {epsilon_init}")
    if not 0.0 <= phase1_share <= 1.0:
        raise ConfigError(f"phase1_share must be in [0, 1], got {phase1_share}")
    if not levels:
        raise ConfigError("needs at least one wind level")
    n = int(episodes)
    levels_arr = np.asarray(levels, dtype=np.float64)
    picks = (hashed_uniforms(seed, WIND_STREAM, np.arange(n)) * len(levels)).astype(np.int64)
    drawn = levels_arr[np.minimum(picks, len(levels) - 1)]
    phase = np.full(n, 2, np.int64)
    wind = drawn.copy()
    if schedule == "constant":
        eps = np.full(n, float(epsilon))
    elif schedule == "episodic":
        eps = episodic_epsilon(np.arange(n), max(n, 1), epsilon_init)
    else:
        n1 = int(round(n * phase1_share))
        blocks = np.array_split(np.arange(n1), len(levels))
        for level, block in zip(levels_arr, blocks):
            wind[block] = level
        phase[:n1] = 1
        eps = np.empty(n)
        eps[:n1] = float(epsilon)
        eps[n1:] = episodic_epsilon(np.arange(n - n1), max(n - n1, 1), epsilon_init)
    layout = np.broadcast_to(np.asarray(layout_of(np.arange(n)), np.int64), (n,)).copy()
    return TrainingPlan(phase=phase, wind_level=wind, epsilon=eps.astype(np.float64),
                        layout=layout)
