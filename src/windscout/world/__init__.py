"""The survey world: one statement of what a move costs, what it detects and how an episode
ends, which every reader (the Gymnasium env, the vector env, the compiled trainer, the
planners, the flight pipeline) calls and none re-writes. Import it from here:

    from windscout.world import SurveyModel, initial_state, step

    tables = SurveyModel(cfg).tables(wind_level=0.5, layout=0)   # WorldTables, frozen arrays
    state = initial_state(tables)                                # EpisodeState
    transition = step(tables, state, action)                     # the rules, docs/model.md §4

What lives where (one job each):

- `grid`: cells, their flattening (`Grid.index`) and the ten actions (`ACTION_NAMES`,
  `ACTION_DELTAS`, `UP`, `DOWN`).
- `goals`: the goal layout (balls) of a scenario and a layout index (`goal_layout`).
- `labels`: label matching of detections (`LabelSet`).
- `perception`: what the camera detects along every move, rendered and detected for real
  (`MovePerception`, `MovePoses`).
- `model`: `SurveyModel`, which holds the power model, camera and detector and builds (and
  memoises) the `WorldTables` of a wind and layout; `wind_index`.
- `dynamics`: `WorldTables` (everything fixed for an episode), `EpisodeState` (everything
  that changes), `step` and `Termination` (the numbered rule table; `NAMES[code]`).
- `compiled`: `compiled_step`, the numba twin of `step` (tested bit for bit), and the arrays
  it takes (`step_arrays`, `mask_bits`).
- `rollout`: `Rollout`, the one flight record whoever flew it, `fly` (a plan or policy
  through `step`) and `rollouts_document` for JSON.
- `episode`: a reset's draws, the wind level and goal layout (`draw_episode`, `layout_of`,
  `wind_draws`), read by the env, the vector env and (compiled) its autoresets.

The modules of this package import each other by module (`windscout.world.dynamics`), never
through this file; everything outside imports from here.
"""

from windscout.world.compiled import compiled_step, mask_bits, match_labels, step_arrays, step_once
from windscout.world.dynamics import (
    IS_TERMINAL,
    NAMES,
    EpisodeState,
    Termination,
    Transition,
    WorldTables,
    action_index,
    initial_state,
    invalid_action_message,
    step,
)
from windscout.world.episode import WIND_DRAWS, draw_episode, layout_of, wind_draws
from windscout.world.goals import goal_layout
from windscout.world.grid import ACTION_DELTAS, ACTION_NAMES, DOWN, UP, Grid
from windscout.world.labels import LabelSet
from windscout.world.model import SurveyModel, build_power_model, build_tables, wind_index
from windscout.world.perception import MovePerception, MovePoses
from windscout.world.rollout import FlightLog, Rollout, fly, geolocation_errors_m, rollouts_document

__all__ = [
    "WIND_DRAWS", "draw_episode", "layout_of", "wind_draws",
    "ACTION_DELTAS", "ACTION_NAMES", "DOWN", "IS_TERMINAL", "NAMES", "UP", "EpisodeState",
    "FlightLog", "Grid", "LabelSet", "MovePerception", "MovePoses", "Rollout", "SurveyModel",
    "Termination", "Transition", "WorldTables", "action_index", "build_power_model",
    "build_tables", "compiled_step", "fly", "geolocation_errors_m", "goal_layout",
    "initial_state", "invalid_action_message", "mask_bits", "match_labels", "rollouts_document",
    "step", "step_arrays", "step_once", "wind_index",
]
