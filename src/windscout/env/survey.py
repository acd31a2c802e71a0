"""The survey environment: the paper's world behind the Gymnasium API (docs/model.md §4)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from windscout.config import (
    PAPER_WIND_LEVELS,
    ScenarioConfig,
    check_layout,
    check_wind_level,
    load_scenario,
)
from windscout.errors import ResetNeededError, WindscoutError
from windscout.physics import ConstantWind, make_wind
from windscout.world import episode as episodes
from windscout.world.dynamics import (
    IS_TERMINAL,
    NAMES,
    EpisodeState,
    Termination,
    WorldTables,
    initial_state,
    step,
)
from windscout.world.episode import WIND_DRAWS, layout_period, wind_draws
from windscout.world.model import SurveyModel
from windscout.world.rollout import geolocation_errors_m

TERMINATIONS = tuple(t.name for t in Termination if t.terminal)  # what info["termination"] ends
_INFO_NAMES = (None,) + NAMES[1:]  # info["termination"] by code: None while running
_TRUNCATED = int(Termination.truncated)
_UNSET = object()  # an option not given
_EPISODES_KEPT = 16  # (wind level, layout) pairs whose tables a reset keeps at hand


def _view(owner: str, name: str, doc: str) -> property:
    """A read-only attribute of the env that reads `self.<owner>.<name>`."""
    return property(lambda self: getattr(getattr(self, owner), name), doc=doc)


class SurveyEnv(gym.Env):
    """
    ## Description
    A drone with a downward camera surveys a field on one battery, in a wind that makes some
    headings cheap and others ruinous, looking for orange balls. It moves between the cells of
    a grid; every move costs battery according to the drag the wind causes; along every move
    the camera takes frames that a colour-segmentation detector reads; each newly detected ball
    is rewarded. This is the world of Niaraki, Roghair & Jannesari, "Visual Exploration and
    Energy-aware Path Planning via Reinforcement Learning" (sections 3 and 4), with windscout's
    own renderer standing in for Unreal Engine + AirSim.

    Axes: x east, y north, z up. Cell (i, j, k) has its centre at ((i + 0.5)·cell_x,
    (j + 0.5)·cell_y, altitudes[k]).

    ## Action Space
    `Discrete(8)` on planar scenarios, `Discrete(10)` on 3-D ones:

    | action | move | action | move |
    |--------|------|--------|------|
    | 0 | east (+x) | 5 | south-west |
    | 1 | north-east | 6 | south (−y) |
    | 2 | north (+y) | 7 | south-east |
    | 3 | north-west | 8 | up one layer (3-D) |
    | 4 | west (−x) | 9 | down one layer (3-D) |

    Pruning (paper §3.1): once a (cell, action) pair has been taken it leaves the valid
    actions for the rest of the episode. `info["action_mask"]` (int8, one per action) shows
    what is valid; `step` raises `InvalidActionError` for a masked action, `TypeError` for an
    action that is not an integer (a bool, float or string is never rounded), and
    `ResetNeededError` before the first reset or after the episode ended.

    The mask's rule on leaving: with `world.mask_leaving: false` (the default, the paper's
    setting) a move that leaves the grid is valid and allowed by the mask — it ends the
    episode ("left_domain", −100, the drone stays) — so at a corner of a planar grid all 8
    actions are valid, 5 of them leaving. With `world.mask_leaving: true` the mask removes
    the moves that leave: 3 valid at a planar corner (east, north-east, north at (0, 0)).

    ## Observation Space
    `MultiDiscrete([nx, ny, nz, 101, 5])`: cell i, j, k; battery percent rounded up to an
    integer 0…100 (0 only when empty); wind level index 0…4, the nearest of the paper's
    levels w/Wmax ∈ {−1, −0.5, 0, 0.5, 1}.

    ## Rewards
    r_t = −cost + C_r · new_detections (C_r = 50), where cost is the move's battery percent
    from the scenario's power model, plus on the step that ends the episode: all goals found
    +100; battery at or below 0 −100 (never, with `battery.unlimited`); leaving the domain
    −100 (the drone does not move and no cost is charged); no valid action left in the new
    cell −200. Entering the charging spot refills the battery to 100 and adds −30. All values
    are in the scenario's `reward` section.

    Detections are what the camera pipeline reports, never ground truth: frames are taken
    along each move (default 3: start, middle, end), rendered, segmented by colour,
    connected components of at least `detector.min_area_px` pixels are located on the ground
    with the paper's formula, and a location farther than `detector.match_radius_m` from every
    label found so far is a new detection. Small balls vanish at high altitude because they
    cover too few pixels.

    ## Starting State
    The scenario's start cell (default (0, 0, 0)) with a full battery. The wind is
    `options["wind"]` (a normalised level) if given, else the scenario's `wind.level`, else a
    level drawn from `wind.levels` with the environment's generator. The goal layout is
    `options["layout"]` if given, else layout ⌊episode / goals.relocate_every⌋, where the
    episode count restarts at 0 on every seeded reset (so the same seed gives the same
    episode, relocation included). These draws are `windscout.world.episode.draw_episode`'s.

    ## Episode End
    Termination: `info["termination"]` is one of "all_found", "battery_empty", "left_domain",
    "no_valid_actions" (the names of `windscout.world.dynamics.Termination`). Truncation:
    after `world.max_steps` steps, if set; `info["termination"]` is then "truncated".
    A move that empties the battery costs what was left (`info["energy"]` is the battery
    before it), so the energy of an episode always agrees with its battery.

    ## Info
    action_mask, battery (percent), energy (this step's cost, battery percent), new_detections,
    detected (labels so far), goals (balls in the layout), position_m (x, y, z), wind (m/s,
    at the drone), wind_level (normalised), recharged, termination, flight_time_s, layout.

    ## Arguments
    `gymnasium.make("windscout/Survey-v0", scenario="planar-5x5", overrides={...})`, or one
    registered id per preset (`windscout/planar-5x5-v0`, …). `scenario` is a preset name or a
    YAML path; `overrides` are dotted keys (`{"world.start": [2, 2, 0]}`); `config` takes a
    ready `ScenarioConfig`; `perception_cache` overrides `perception.cache` (True reuses what
    each move detects per layout, False renders and detects live; episodes are identical).
    `render_mode="rgb_array"` draws a top-down map with the camera frame inset.

    ## Model
    The rules are `windscout.world.dynamics.step`; this class only turns its state into
    observations, infos and masks. `env.unwrapped.tables` is the episode's `WorldTables`
    (costs per cell and action, next cell, base mask, charger, rewards and what each move
    detects, so a planner can solve the MDP exactly), `env.unwrapped.state` its
    `EpisodeState` (cell, battery, labels, pruning mask, path, flight time), and
    `env.unwrapped.model` the `SurveyModel` that builds the tables.

    ## Version History
    * v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: str = "planar-5x5",
        overrides: dict[str, Any] | None = None,
        render_mode: str | None = None,
        config: ScenarioConfig | None = None,
        perception_cache: bool | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise WindscoutError(f"render_mode {render_mode!r}: allowed are 'rgb_array' or None")
        self.cfg = config if config is not None else load_scenario(scenario, overrides)
        self.model = SurveyModel(self.cfg)
        self.render_mode = render_mode
        self.perception_cache = (self.cfg.perception.cache if perception_cache is None
                                 else perception_cache)
        g = self.model.grid
        nx, ny, nz = g.shape
        self.n_actions = g.n_actions
        self.action_space = spaces.Discrete(self.n_actions)
        self.observation_space = spaces.MultiDiscrete([nx, ny, nz, 101, len(PAPER_WIND_LEVELS)])

        self._cells = [tuple(c) for c in g.cells.tolist()]
        self._centres = [tuple(c) for c in g.centres_m.tolist()]
        self.episode = -1
        self.tables: WorldTables | None = None
        self.state: EpisodeState | None = None
        # The hot path (step, reset) reads these instead of the config, tables and state.
        self._obs_rows: dict[int, list[np.ndarray]] = {}  # wind index -> per cell [i, j, k, 0, w]
        self._mask_rows: dict[int, np.ndarray] = {}  # cell -> view of a row of _mask_of's mask
        self._mask_of: EpisodeState | None = None
        self._episode_obs: list[np.ndarray] = []
        self._episode_info: tuple = ()
        self._gusts = self.cfg.wind.kind == "gusts"
        # (level, layout, live) -> tables, _episode_obs, _episode_info: what a reset looks up
        self._episodes: dict[tuple, tuple] = {}
        # The wind levels drawn ahead (_ready_draws), from generator _draws_of; one lane of
        # world.episode.draw_episode's blocks.
        self._every = layout_period(self.cfg)
        self._draws: list[list[int]] = [[]]  # lists: read faster than arrays, one at a time
        self._draws_of: np.random.Generator | None = None
        self._next_draw = [0]

    # -- episode ---------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:  # a seeded reset starts a new run: same seed, same episode
            self.episode = -1
        self.episode += 1
        level, layout = self.cfg.wind.level, _UNSET
        if options:
            options = dict(options)
            unknown = set(options) - {"wind", "layout"}
            if unknown:
                raise WindscoutError(
                    f"reset options {sorted(unknown)}: allowed are 'wind', 'layout'")
            level = options.get("wind", level)
            layout = options.get("layout", _UNSET)
            if level is not None:
                level = check_wind_level(level, "options['wind']")
        draw = level is None  # the config's levels are checked when it loads
        if draw:
            self._ready_draws()
        k, drawn_layout, _ = episodes.draw_episode(self._draws, self._next_draw, 0,
                                                   self.episode, self._every, draw)
        if draw:
            level = self.cfg.wind.levels[k]
        if layout is _UNSET:
            layout = drawn_layout
        else:
            layout = check_layout(self.cfg, layout, "options['layout']")
        live = not self.perception_cache
        if self._gusts:  # the episode's gusts come from its seed
            wind = make_wind(self.cfg.wind, level, np.random.default_rng(
                int(self.np_random.integers(2**63))))
            self.tables = self.model.tables(level, int(layout), live=live, wind=wind)
            self._start_episode()
        else:  # steady: the tables of each level and layout are built once
            key = (level, layout, live)
            episode = self._episodes.get(key)
            if episode is None:
                self.tables = self.model.tables(level, int(layout), live=live)
                self._start_episode()
                if len(self._episodes) >= _EPISODES_KEPT:  # drop the oldest
                    self._episodes.pop(next(iter(self._episodes)))
                self._episodes[key] = (self.tables, self._episode_obs, self._episode_info)
            else:
                self.tables, self._episode_obs, self._episode_info = episode
        self.tables.perception.prepare()  # every move's detections, at a layout's first reset
        self.state = initial_state(self.tables)
        return self._obs(), self._info(0.0, 0, False, None)

    def step(self, action):
        if self.state is None:
            raise ResetNeededError("step() before the first reset(): call reset() first")
        t = step(self.tables, self.state, action)
        ended = t.termination
        return (self._obs(), t.reward, IS_TERMINAL[ended], ended == _TRUNCATED,
                self._info(t.cost, t.new_detections, t.recharged, _INFO_NAMES[ended]))

    def _ready_draws(self) -> None:
        """A block of wind draws with one left for this reset (`world.episode`): the next
        `WIND_DRAWS` from the env's generator when the block is used up or the generator
        changed (a seeded reset makes a new one). Gusts draw blocks of one: their seeds come
        from the same generator, in between."""
        rng = self.np_random
        if rng is not self._draws_of or self._next_draw[0] == len(self._draws[0]):
            size = 1 if self._gusts else WIND_DRAWS
            self._draws = [wind_draws(rng, len(self.cfg.wind.levels), size).tolist()]
            self._draws_of = rng
            self._next_draw[0] = 0

    # -- public views of the episode --------------------------------------------------------

    # Read-only views of the episode's tables and state, for viewers and users.
    wind_level = _view("tables", "wind_level", "the episode's normalised wind level")
    wind = _view("tables", "wind", "the episode's wind field")
    layout = _view("tables", "layout", "the goal layout index")
    perception = _view("tables", "perception", "what every move detects in this layout")
    n_goals = _view("tables", "n_goals", "balls in the layout")
    cell = _view("state", "cell", "the drone's cell index")
    battery = _view("state", "battery", "battery percent")
    labels = _view("state", "labels", "the labels found so far")
    path = _view("state", "path", "the cells flown, start first")
    flight_time_s = _view("state", "flight_time_s", "flight time so far (s)")

    def wind_here(self) -> tuple[float, float]:
        """The wind at the drone now (m/s, x and y)."""
        if isinstance(self.wind, ConstantWind):
            return self.wind.vector_mps
        w = self.wind.velocity(np.array([self._centres[self.state.cell]]),
                               self.state.flight_time_s)[0]
        return (float(w[0]), float(w[1]))

    # -- helpers ---------------------------------------------------------------------------

    def _start_episode(self) -> None:
        """What `_obs` and `_info` read in this episode, looked up once."""
        tables = self.tables
        rows = self._obs_rows.get(tables.wind_index)
        if rows is None:  # once per wind index: one [i, j, k, 0, w] row per cell
            table = np.zeros((len(self._cells), 5), np.int64)
            table[:, :3] = self._cells
            table[:, 4] = tables.wind_index
            rows = self._obs_rows[tables.wind_index] = list(table)
        self._episode_obs = rows
        wind = tables.wind.vector_mps if isinstance(tables.wind, ConstantWind) else None
        self._episode_info = (tables.n_goals, wind, tables.wind_level, tables.layout)

    def _obs(self) -> np.ndarray:
        state = self.state
        obs = self._episode_obs[state.cell].copy()
        battery = math.ceil(state.battery)  # percent rounded up, within 0…100
        obs[3] = 0 if battery < 0 else (100 if battery > 100 else battery)
        return obs

    def _info(self, cost: float, new: int, recharged: bool, termination: str | None) -> dict:
        state = self.state
        cell = state.cell
        if self._mask_of is not state:  # a new episode, or a state set from outside
            self._mask_of = state
            self._mask_rows = {}
        row = self._mask_rows.get(cell)
        if row is None:
            row = self._mask_rows[cell] = state.mask[cell]
        n_goals, wind, wind_level, layout = self._episode_info
        return {
            "action_mask": row.copy(),
            "battery": state.battery,
            "energy": cost,
            "new_detections": new,
            "detected": len(state.labels.positions),
            "goals": n_goals,
            "position_m": self._centres[cell],
            "wind": wind if wind is not None else self.wind_here(),
            "wind_level": wind_level,
            "recharged": recharged,
            "termination": termination,
            "flight_time_s": state.flight_time_s,
            "layout": layout,
        }

    def action_masks(self) -> np.ndarray:
        """Valid actions now, as bools (the convention of sb3-contrib's MaskablePPO)."""
        return self.state.mask[self.state.cell].astype(bool)

    def geolocation_errors_m(self) -> np.ndarray:
        """Distance from each label to the nearest true ball (m): the geolocation error."""
        return geolocation_errors_m(self.state.labels.as_array(),
                                    self.tables.perception.balls.positions_m)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from windscout.env.render_map import draw_map

        return draw_map(self)


def make_survey_env(**kwargs: Any) -> SurveyEnv:
    """`SurveyEnv(**kwargs)`: the entry point `gymnasium.make` calls. A function, not the
    class, so that `render_mode="human"` reaches `SurveyEnv`'s refusal: for a class whose
    metadata lists only "rgb_array", gymnasium would wrap it in its pygame HumanRendering
    instead, a window windscout does not draw."""
    return SurveyEnv(**kwargs)
