"""The survey world as tables: step costs per cell, action and wind; battery; what each move
detects. The environment steps through these; planners and the compiled trainer read them
directly (like FrozenLake's `P`), so an oracle can solve the MDP exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from windscout.config import PAPER_WIND_LEVELS, ScenarioConfig
from windscout.physics import (
    DragTable,
    PaperPowerModel,
    PowerModel,
    RotaryWingPowerModel,
    WindField,
    make_wind,
)
from windscout.vision import ColourDetector, NumpyRenderer, Palette, PinholeCamera
from windscout.world.goals import goal_layout
from windscout.world.grid import DOWN, UP, Grid
from windscout.world.perception import MovePerception


def wind_index(level: float) -> int:
    """The Q-table's wind index: the nearest paper level (SPEC §2)."""
    return int(np.argmin(np.abs(np.asarray(PAPER_WIND_LEVELS) - level)))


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
        dist = np.hypot(vec[:, 0], vec[:, 1])
        lateral = dist > 0
        cost = np.zeros(len(cells_idx))
        if lateral.any():
            heading = vec[lateral, :2] / dist[lateral, None]
            cost[lateral] = self.power.lateral_cost(heading, dist[lateral],
                                                    wind.velocity(mid[lateral], t_s))
        inside = g.next_cell[cells_idx, acts] >= 0
        cost[(acts == UP) & inside] = self.climb_cost
        cost[(acts == DOWN) & inside] = self.climb_cost * self.cfg.power.descend_factor
        cost *= 100.0 / self.capacity
        return cost.reshape(g.n_cells, g.n_actions) if cells is None else cost

    def cost_table(self, level: float) -> np.ndarray:
        """(n_cells, n_actions) battery percent per move at a steady normalised wind level."""
        wind = make_wind(self.cfg.wind, level)
        if not wind.steady:
            raise ValueError("cost_table needs a steady wind; gusts change every step")
        return self.move_costs(wind)

    def cost_tables(self) -> np.ndarray:
        """(5, n_cells, n_actions): the cost table at each paper wind level."""
        return np.stack([self.cost_table(w) for w in PAPER_WIND_LEVELS])

    # -- perception --------------------------------------------------------------------------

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
                                   self.cfg.camera.frames_per_move, cache=True)
            if len(self._perception) >= 8:  # keep a few layouts, drop the oldest
                self._perception.pop(next(iter(self._perception)))
            self._perception[layout_index] = found
        return found

    def layout_index(self, episode: int) -> int:
        every = self.cfg.goals.relocate_every
        return 0 if every is None or self.cfg.goals.layout == "fixed" else episode // every
