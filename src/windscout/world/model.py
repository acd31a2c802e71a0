"""The survey world as tables: step costs per cell, action and wind; battery; what each move
detects. The environment steps through these; planners and the compiled trainer read them
directly (like FrozenLake's `P`), so an oracle can solve the MDP exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from windscout.config import PAPER_WIND_LEVELS, ScenarioConfig
from windscout.errors import ConfigError
from windscout.physics import (
    DragTable,
    PaperPowerModel,
    PowerModel,
    RotaryWingPowerModel,
    WindField,
    make_wind,
)
from windscout.vision import ColourDetector, NumpyRenderer, Palette, PinholeCamera
from windscout.world.dynamics import WorldTables, battery_pct, straight_costs
from windscout.world.episode import layout_of, layout_period
from windscout.world.goals import goal_layout
from windscout.world.grid import DOWN, UP, Grid
from windscout.world.perception import MovePerception, MovePoses


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def wind_index(level: float | np.ndarray) -> int | np.ndarray:
    """The Q-table's wind index: the nearest paper level (docs/model.md §2); elementwise (int64) for
    an array of levels."""
    levels = np.asarray(level, dtype=np.float64)
    distinct, inverse = np.unique(levels, return_inverse=True)  # a run has a few levels
    index = np.argmin(np.abs(distinct[:, None] - np.asarray(PAPER_WIND_LEVELS)), axis=1)
    return int(index[0]) if levels.ndim == 0 else index[inverse].astype(np.int64).reshape(
        levels.shape)


def build_power_model(cfg: ScenarioConfig) -> PowerModel:
    if cfg.power.model == "rotary":
        return RotaryWingPowerModel(cfg.uav.ground_speed_mps, cfg.world.cell_m[0],
                                    cfg.power.battery_wh)
    drag = DragTable.from_csv(cfg.power.drag_file) if cfg.power.drag_file else DragTable.paper()
    return PaperPowerModel(drag, cfg.uav.ground_speed_mps, cfg.wind.max_mps, cfg.world.cell_m[0],
                           cfg.power.headwind_cost)


@dataclass
class SurveyModel:
    """Everything about a scenario that does not depend on the agent."""

    cfg: ScenarioConfig
    grid: Grid = field(init=False)
    power: PowerModel = field(init=False)
    camera: PinholeCamera = field(init=False)
    renderer: NumpyRenderer = field(init=False)
    detector: ColourDetector = field(init=False)

    def __post_init__(self) -> None:
        cfg = self.cfg
        self.grid = Grid.from_config(cfg.world)
        self.power = build_power_model(cfg)
        self.camera = PinholeCamera(cfg.camera.width_px, cfg.camera.height_px, cfg.camera.hfov_deg)
        self.renderer = NumpyRenderer(self.camera, Palette(), cfg.camera.texture_seed)
        d = cfg.detector
        self.detector = ColourDetector(self.camera, d.lower_rgb, d.upper_rgb, d.min_area_px,
                                       d.connectivity)
        self._perception: dict[int, MovePerception] = {}
        self._winds: dict[float, WindField] = {}
        self._costs: dict[float, np.ndarray] = {}
        self._tables: dict[tuple[float, int, bool], WorldTables] = {}

    # -- energy ------------------------------------------------------------------------------

    @cached_property
    def climb_cost(self) -> float:
        """Cost of one layer up, in reference-battery units (default: calm straight cell)."""
        c = self.cfg.power.climb_cost
        return self.power.straight_calm_cost() if c is None else c

    @cached_property
    def capacity(self) -> float:
        """Cost units a full battery holds; with scale_to_sweep, the calm sweep's cost."""
        b = self.cfg.battery
        if not b.scale_to_sweep:
            return b.capacity
        return self.calm_sweep_cost() * (1.0 + b.sweep_margin)

    def calm_sweep_cost(self) -> float:
        """Cost of the boustrophedon sweep along x at the lowest layer, in calm air."""
        nx, ny, _ = self.grid.shape
        cx, cy = self.grid.cell_m
        east = np.array([[1.0, 0.0], [0.0, 1.0]])
        costs = self.power.lateral_cost(east, np.array([cx, cy]), np.zeros((2, 2)))
        return float((nx - 1) * ny * costs[0] + (ny - 1) * costs[1])

    def move_costs(self, wind: WindField, t_s: float = 0.0,
                   cells: np.ndarray | None = None, actions: np.ndarray | None = None
                   ) -> np.ndarray:
        """Battery percent each move costs, wind taken at the move's midpoint at time t.

        With no `cells`/`actions`, the whole (n_cells, n_actions) table; moves that leave the
        grid cost 0 (they end the episode before any flying).
        """
        g = self.grid
        if cells is None:
            cells_idx, acts = np.divmod(np.arange(g.n_cells * g.n_actions), g.n_actions)
        else:
            cells_idx, acts = np.asarray(cells), np.asarray(actions)
        vec = g.move_vectors_m[cells_idx, acts]
        mid = g.centres_m[cells_idx] + 0.5 * vec
        inside = g.next_cell[cells_idx, acts] >= 0
        layers = np.zeros(len(cells_idx))
        layers[(acts == UP) & inside] = 1.0
        layers[(acts == DOWN) & inside] = -1.0
        cost = straight_costs(self.power, vec, lambda moving: wind.velocity(mid[moving], t_s),
                              layers, self.climb_cost, self.cfg.power.descend_factor)
        cost = battery_pct(cost, self.capacity)
        return cost.reshape(g.n_cells, g.n_actions) if cells is None else cost

    def wind_field(self, level: float) -> WindField:
        """The scenario's wind field at a normalised level (steady fields memoised)."""
        found = self._winds.get(float(level))
        if found is None:
            found = make_wind(self.cfg.wind, level)
            if found.steady:
                self._winds[float(level)] = found
        return found

    def cost_table(self, level: float) -> np.ndarray:
        """(n_cells, n_actions) battery percent per move at a steady normalised wind level,
        memoised (read-only)."""
        found = self._costs.get(float(level))
        if found is None:
            wind = self.wind_field(level)
            if not wind.steady:
                raise ConfigError(
                    f"wind.kind {self.cfg.wind.kind!r} changes with time, so its costs have "
                    "no table; they are computed at each step (the reference engine)")
            found = np.ascontiguousarray(self.move_costs(wind))
            found.flags.writeable = False
            self._costs[float(level)] = found
        return found

    # -- the fixed tables of the grid (read-only arrays shared by every episode) -------------

    @cached_property
    def next_cell(self) -> np.ndarray:
        """(n_cells, n_actions) int64: the cell each move reaches, −1 where it leaves."""
        return _frozen(np.ascontiguousarray(self.grid.next_cell, dtype=np.int64))

    @cached_property
    def distance_m(self) -> np.ndarray:
        """(n_cells, n_actions) metres flown by each move (0 where it leaves)."""
        return _frozen(np.ascontiguousarray(np.linalg.norm(self.grid.move_vectors_m, axis=2)))

    @cached_property
    def base_mask(self) -> np.ndarray:
        """(n_cells, n_actions) int8: the valid actions at the start of an episode (all, but
        with `world.mask_leaving` not those that leave the grid)."""
        base = np.ones((self.grid.n_cells, self.grid.n_actions), np.int8)
        if self.cfg.world.mask_leaving:
            base[self.grid.next_cell < 0] = 0
        return _frozen(base)

    def tables(self, wind_level: float, layout: int = 0, *, live: bool = False,
               wind: WindField | None = None) -> WorldTables:
        """The frozen tables of one wind level and goal layout (`world.dynamics`), memoised
        for steady winds; `wind` gives this episode's own field (gusts), `live` renders and
        detects when a move is flown."""
        if wind is not None:
            return build_tables(self, wind_level, layout, wind=wind, live=live)
        key = (float(wind_level), int(layout), bool(live))
        found = self._tables.get(key)
        if found is None:
            found = build_tables(self, wind_level, layout, live=live)
            if found.costs is None:  # a field that changes with time: nothing to memoise
                return found
            if len(self._tables) >= 16:  # the paper's 5 levels x a few layouts; drop the oldest
                self._tables.pop(next(iter(self._tables)))
            self._tables[key] = found
        return found

    # -- perception --------------------------------------------------------------------------

    @cached_property
    def move_poses(self) -> MovePoses:
        """The camera poses of every move, shared by the layouts' perception tables."""
        return MovePoses(self.grid, self.cfg.camera.frames_per_move)

    def perception(self, layout_index: int = 0, cache: bool | None = None) -> MovePerception:
        """What each move detects in layout `layout_index` (memoised per layout when cached)."""
        use_cache = self.cfg.perception.cache if cache is None else cache
        if not use_cache:
            return MovePerception(self.grid, self.renderer, self.detector,
                                  goal_layout(self.cfg, layout_index),
                                  self.cfg.camera.frames_per_move, cache=False)
        found = self._perception.get(layout_index)
        if found is None:
            found = MovePerception(self.grid, self.renderer, self.detector,
                                   goal_layout(self.cfg, layout_index),
                                   self.cfg.camera.frames_per_move, cache=True,
                                   move_poses=self.move_poses)
            if len(self._perception) >= 8:  # keep a few layouts, drop the oldest
                self._perception.pop(next(iter(self._perception)))
            self._perception[layout_index] = found
        return found

    def layout_index(self, episode: int | np.ndarray) -> int | np.ndarray:
        """The goal layout of episode `episode` (elementwise for an array of episodes):
        `world.episode.layout_of`."""
        return layout_of(episode, layout_period(self.cfg))


def build_tables(model: SurveyModel, wind_level: float, layout: int, *,
                 wind: WindField | None = None, live: bool = False) -> WorldTables:
    """The tables of `model`'s scenario at normalised `wind_level` on goal layout `layout`.

    `wind` overrides the scenario's field for this level (a gust field drawn for one
    episode); `live` renders and detects every frame when a move is flown instead of
    reusing what each camera pose saw (the detections are the same)."""
    cfg, grid = model.cfg, model.grid
    field_ = wind if wind is not None else model.wind_field(wind_level)
    charger = cfg.world.charger
    return WorldTables(
        grid=grid, wind_level=float(wind_level), wind_index=wind_index(wind_level),
        wind=field_, layout=int(layout),
        costs=model.cost_table(wind_level) if field_.steady and wind is None else (
            model.move_costs(field_) if field_.steady else None),
        next_cell=model.next_cell, distance_m=model.distance_m, base_mask=model.base_mask,
        start=grid.index(cfg.world.start),
        charger=grid.index(charger) if charger is not None else -1,
        rewards=cfg.reward, match_radius_m=cfg.detector.match_radius_m,
        unlimited=bool(cfg.battery.unlimited), max_steps=cfg.world.max_steps,
        ground_speed_mps=cfg.uav.ground_speed_mps,
        perception=model.perception(layout, cache=not live),
        cost_at=None if field_.steady else (
            lambda cell, action, t: model.move_costs(field_, t, np.array([cell]),
                                                     np.array([action]))[0]),
    )
