"""What a reset draws: the episode's wind level and goal layout (docs/model.md §4).

A reset of the survey (`SurveyEnv.reset`, and every lane of `SurveyVectorEnv`) starts episode
`e` of a run (e counts from 0, and restarts at every seeded reset) with:

- **the wind level**: `options["wind"]` if given, else the scenario's `wind.level`, else
  `wind.levels[k]`, k = `integers(len(levels))` from the env's own `numpy.random.Generator`.
  The k are drawn `WIND_DRAWS` at a time (`wind_draws`): numpy gives the same stream as one
  draw per reset (tests/test_vector_env.py checks it), one scalar draw costs more than the
  rest of a reset, and a compiled reset needs no Python. A gusty wind draws one at a time
  (blocks of 1): its gust seeds come from the same generator, in between.
- **the goal layout**: `options["layout"]` if given, else `layout_of(e, every)` = ⌊e / every⌋
  with `every` = `goals.relocate_every` (`layout_period`); 0, layout 0 for every episode,
  where the layout never moves (`goals.layout: fixed`, or no `relocate_every`).

`draw_episode` states both, over each lane's block of drawn k (rows of an array, or lists)
and its place in it: the single env is one lane; the vector env's Python resets (seeds,
options) and its compiled autoresets (inside `env.vector`'s numba loop) are many. The
functions are plain Python and, through numba's `register_jitable`, the same source compiled
where a numba function calls them: the reference and the fast path cannot part
(tests/test_episode.py still compares them). numba's cache does not see a change here: clear
the `__pycache__` of env/vector.py after editing this file, as after editing
`world.compiled.compiled_step`.

The draws are the world's randomness, not its rules: `world.dynamics.step` never draws.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from windscout.config import ScenarioConfig

WIND_DRAWS = 64  # wind levels drawn at a time, per env or lane


def layout_period(cfg: ScenarioConfig) -> int:
    """Episodes per goal layout: `goals.relocate_every`, or 0 where the layout never moves."""
    every = cfg.goals.relocate_every
    return 0 if every is None or cfg.goals.layout == "fixed" else int(every)


def wind_draws(rng: np.random.Generator, n_levels: int, size: int = WIND_DRAWS) -> np.ndarray:
    """(size,) int64: the next `size` indices into `wind.levels` from `rng`."""
    return rng.integers(n_levels, size=size)


@register_jitable
def layout_of(episode, every):
    """The goal layout of episode `episode` (elementwise for an array): ⌊episode / every⌋,
    0 when `every` is 0 (`layout_period`)."""
    return episode // every if every > 0 else 0


@register_jitable
def draw_episode(draws, next_draw, lane, episode, every, draw):
    """(k, layout, drawn_out) of `lane`'s episode `episode`.

    k: with `draw`, the lane's next wind draw `draws[lane, next_draw[lane]]` (an index into
    `wind.levels`; `next_draw[lane]` moves on), else 0 (the scenario's one level, or a level
    the caller was given: then nothing is drawn). layout: `layout_of(episode, every)`.
    drawn_out: the draw was the block's last, so the lane needs a new block (`wind_draws`)
    before its next drawn reset."""
    k = 0
    drawn_out = False
    if draw:
        row = draws[lane]  # one lane's block (a list of them works the same in Python)
        at = next_draw[lane]
        k = row[at]
        next_draw[lane] = at + 1
        drawn_out = at + 1 == len(row)
    return k, layout_of(episode, every), drawn_out


__all__ = ["WIND_DRAWS", "draw_episode", "layout_of", "layout_period", "wind_draws"]
