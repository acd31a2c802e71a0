"""The scenario's schema: one validated model per part of the paper's world.

Every default lives here, once, with its unit and its source (the paper or docs/model.md),
and every field's rule sits beside it (`rule`). A scenario is a `ScenarioConfig` of ten
sections (`WorldConfig`, `WindConfig`, ...); each section is a `ConfigModel`, which refuses
unknown keys, NaN/inf and true/false where a field takes numbers. `validate_scenario` turns a
mapping into a `ScenarioConfig` or a one-line `ConfigError` naming the field
(`format_validation_error`, read by every model windscout validates: agents' settings, the
vehicle profile, experiment specs).

Reading YAML is `config.yaml_io`'s; what a user changes (dotted overrides, `--set`, values
from the command line) is `config.overrides`'.
"""

from __future__ import annotations

import json
import math
import typing
from collections.abc import Callable
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from windscout.config.limits import MAX_WIND_LEVEL, PAPER_WIND_LEVELS, SEED_LIMIT
from windscout.errors import ConfigError

FULL_BATTERY_PCT = 100.0  # a full battery, in battery percent: the unit of every energy figure


def rule(ok: Callable[[Any], bool], text: str) -> AfterValidator:
    """A field's rule, stated once beside the field: the value (None passes: null is the
    field's own "not set") must satisfy `ok`, else the one-line error "<text>, got <value>"."""

    def check(v: Any) -> Any:
        if v is not None and not ok(v):
            raise ValueError(f"{text}, got {list(v) if isinstance(v, tuple) else v}")
        return v

    return AfterValidator(check)


# Sizes refused before anything is allocated (each is far above what the model is tested on;
# a larger value is a typo that would otherwise end in a MemoryError after minutes).
MAX_CELLS = 100_000  # cells of the grid (x · y · layers); the largest preset has 2205
MAX_SIDE_PX = 4096  # camera pixels along each side
MAX_FRAME_PX = 3840 * 2160  # camera pixels in one frame (4K UHD)


Positive = Annotated[float, rule(lambda v: v > 0, "must be positive")]
Seed = Annotated[int, rule(lambda v: 0 <= v < SEED_LIMIT, "must be in 0 ... 2^64 - 1")]
NonNegative = Annotated[float, rule(lambda v: v >= 0, "must be >= 0")]
Pixels = Annotated[int, rule(lambda v: 8 <= v <= MAX_SIDE_PX,
                             f"must be in 8 ... {MAX_SIDE_PX} px")]
GridSize = Annotated[tuple[int, int], rule(
    lambda v: min(v) >= 1, "must be at least 1 cell along each axis")]
CellSize = Annotated[tuple[float, float], rule(lambda v: min(v) > 0, "must be positive metres")]
StepLimit = Annotated[int | None, rule(
    lambda v: v >= 1, "must be a positive number of steps or null")]
RadiusRange = Annotated[tuple[float, float], rule(
    lambda v: 0 < v[0] <= v[1], "must be [min, max] with 0 < min <= max")]
EpisodesOrNull = Annotated[int | None, rule(
    lambda v: v >= 1, "must be a positive number of episodes or null")]
FramesPerMove = Annotated[int, rule(lambda v: v >= 1, "must be at least 1 frame per move")]


def _inside(cell: tuple[int, ...], shape: tuple[int, int, int]) -> bool:
    return all(0 <= c < n for c, n in zip(cell, shape))


def _allowed(shape: tuple[int, int, int]) -> str:
    nx, ny, nz = shape
    return f"allowed i in 0..{nx - 1}, j in 0..{ny - 1}, k in 0..{nz - 1}"


def check_level(level: float) -> None:
    """A normalised wind level w/Wmax, finite and within ±MAX_WIND_LEVEL, or ValueError."""
    if not (math.isfinite(level) and abs(level) <= MAX_WIND_LEVEL):
        raise ValueError(f"wind levels are normalised w/Wmax, finite and within "
                         f"±{MAX_WIND_LEVEL:g}; got {level}")


def _admits_bool(annotation: Any) -> bool:
    """Whether a field's type takes true/false somewhere (bool, Any, or a union or container
    holding one; a nested model checks its own fields)."""
    if annotation is bool or annotation is Any:
        return True
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return True
    if typing.get_origin(annotation) is Literal:
        return any(isinstance(a, bool) for a in typing.get_args(annotation))
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is Annotated:
        args = args[:1]
    return any(_admits_bool(a) for a in args if a is not Ellipsis)


def _holds_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return True
    return isinstance(value, list | tuple) and any(_holds_bool(v) for v in value)


def refuse_bools(model: type[BaseModel], value: Any, info: ValidationInfo) -> Any:
    """A field validator (mode "before"): true/false where the field takes numbers is an
    error, not 1/0 (pydantic's lax mode would take `max_steps: true` as 1)."""
    field = model.model_fields.get(info.field_name or "")
    if field is not None and not _admits_bool(field.annotation) and _holds_bool(value):
        raise ValueError(f"takes numbers, not true/false; got {json.dumps(value)}")
    return value


class ConfigModel(BaseModel):
    """Every config section: unknown keys, NaN/inf and true/false for numbers are refused."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bools_for_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        return refuse_bools(cls, value, info)


class WorldConfig(ConfigModel):
    """The grid world (docs/model.md §1): cell (i, j, k) has its centre at
    ((i + 0.5)·cell_x_m, (j + 0.5)·cell_y_m, altitudes_m[k])."""

    size_cells: GridSize = Field((5, 5), description="cells along x and y")
    cell_m: CellSize = Field((62.0, 62.0), description="cell size along x, y (m)")
    altitudes_m: tuple[float, ...] = Field((30.0,), description="altitude layers, rising (m)")
    start: tuple[int, int, int] = Field((0, 0, 0), description="start cell (i, j, k)")
    charger: tuple[int, int, int] | None = Field(None, description="charging-spot cell or none")
    max_steps: StepLimit = Field(None, description="truncate episodes after this many steps")
    mask_leaving: bool = Field(
        False,
        description="hide domain-leaving actions from the action mask (the paper allows "
        "them and punishes them with the left-domain reward)",
    )

    @field_validator("altitudes_m")
    @classmethod
    def _rising_altitudes(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if not v:
            raise ValueError("needs at least one altitude layer")
        if min(v) <= 0:
            raise ValueError(f"altitudes must be above the ground (> 0 m), got {list(v)}")
        if any(b <= a for a, b in zip(v, v[1:])):
            raise ValueError(f"altitudes must rise strictly, got {list(v)}")
        return v

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.size_cells[0], self.size_cells[1], len(self.altitudes_m))

    @property
    def n_cells(self) -> int:
        nx, ny, nz = self.shape
        return nx * ny * nz

    @model_validator(mode="after")
    def _cells_inside(self) -> WorldConfig:
        if self.n_cells > MAX_CELLS:
            nx, ny, nz = self.shape
            raise ValueError(f"a grid of {nx} x {ny} x {nz} = {self.n_cells:,} cells is more "
                             f"than the {MAX_CELLS:,} allowed; give a smaller size_cells or "
                             "fewer altitudes_m")
        for name in ("start", "charger"):
            cell = getattr(self, name)
            if cell is not None and not _inside(cell, self.shape):
                raise ValueError(f"{name} {list(cell)} is outside the grid; {_allowed(self.shape)}")
        return self


class WindConfig(ConfigModel):
    """The wind (docs/model.md §1–2). Levels are normalised, w/Wmax; positive blows toward +x when
    direction_deg is 0. `level: null` draws a level from `levels` each episode."""

    kind: Literal["constant", "shear", "gridded", "gusts"] = "constant"
    max_mps: Positive = Field(10.0, description="Wmax (m/s), the paper's")
    levels: tuple[float, ...] = Field(PAPER_WIND_LEVELS, description="levels drawn per episode")
    level: float | None = Field(None, description="fixed normalised level for every episode")
    direction_deg: float = Field(0.0, description="direction the wind blows toward, from +x")
    reference_height_m: Positive = Field(30.0, description="shear: height where speed = level·Wmax")
    shear_exponent: float = Field(1.0 / 7.0, description="shear: power-law exponent")
    grid_file: str | None = Field(None, description="gridded: .npz with x_m, y_m, u_mps, v_mps")
    gust_mps: NonNegative = Field(2.0, description="gusts: amplitude of the gust component (m/s)")
    gust_period_s: Positive = Field(20.0, description="gusts: typical gust period (s)")
    gust_length_m: Positive = Field(200.0, description="gusts: typical gust length scale (m)")

    @field_validator("levels")
    @classmethod
    def _levels(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if not v:
            raise ValueError("needs at least one wind level")
        for level in v:
            check_level(level)
        return v

    @field_validator("level")
    @classmethod
    def _level(cls, v: float | None) -> float | None:
        if v is not None:
            check_level(v)
        return v

    @model_validator(mode="after")
    def _grid_file_given(self) -> WindConfig:
        if self.kind == "gridded" and not self.grid_file:
            raise ValueError("kind 'gridded' needs grid_file (an .npz with x_m, y_m, u_mps, v_mps)")
        return self


class UAVConfig(ConfigModel):
    """The drone's motion (paper §2: constant ground speed)."""

    ground_speed_mps: Positive = Field(22.0, description="constant ground speed V_g (m/s)")


class PowerConfig(ConfigModel):
    """Step costs (docs/model.md §2). `paper`: drag-table model in battery percent, calibrated
    so that one straight cell into the maximum headwind costs `headwind_cost`. `rotary`: Zeng, Xu &
    Zhang (2019) rotary-wing propulsion power, energy in joules, battery in Wh."""

    model: Literal["paper", "rotary"] = "paper"
    drag_file: str | None = Field(None, description="drag CSV; null = the paper's, shipped")
    headwind_cost: Positive = Field(18.5, description="paper: cost of a straight cell into Wmax")
    climb_cost: Annotated[float | None, rule(lambda v: v >= 0, "must be >= 0 or null")] = Field(
        None, description="one layer up; null = no-wind straight")
    descend_factor: NonNegative = Field(0.5, description="descending costs this share of climbing")
    battery_wh: Positive = Field(89.2, description="rotary: battery energy (Wh)")


class BatteryConfig(ConfigModel):
    """The battery s_b in percent (paper §3.1). Step costs are in units of a reference
    battery; `capacity` says how many such units this battery holds (100 = the paper's)."""

    capacity: Positive = Field(100.0, description="cost units held by a full battery")
    scale_to_sweep: bool = Field(
        False, description="size the battery so the no-wind sweep at the lowest layer uses it"
    )
    sweep_margin: Annotated[float, rule(lambda v: 0 <= v < 1, "must be in [0, 1)")] = Field(
        1e-6, description="with scale_to_sweep: spare share so the sweep's last move lands"
    )
    unlimited: bool = Field(
        False, description="never end an episode on an empty battery (the paper's 'unlimited "
        "battery' flight-time experiment); costs are still charged and rewarded"
    )


class GoalsConfig(ConfigModel):
    """Goal objects: orange balls resting on the ground. `fixed` places them on `cells`
    (cell centres) or at `positions_m`; `random` draws `count` balls from a seeded generator,
    a new layout every `relocate_every` episodes."""

    layout: Literal["fixed", "random"] = "random"
    count: Annotated[int, rule(lambda v: v >= 1, "must be at least 1 goal")] = Field(
        4, description="number of balls (random layouts)")
    cells: tuple[tuple[int, int], ...] | None = Field(None, description="fixed: cells (i, j)")
    positions_m: tuple[tuple[float, float], ...] | None = Field(None, description="fixed: x, y")
    radius_m: RadiusRange = Field((0.4, 0.4), description="radius range (m)")
    radii_m: tuple[float, ...] | None = Field(
        None, description="fixed: one radius per ball (cells first, then positions_m)")
    on_cell_centres: bool = Field(True, description="random: snap balls to cell centres")
    relocate_every: EpisodesOrNull = Field(None, description="episodes per layout; null = never")
    seed: Seed = Field(0, description="seed of the layout generator")

    @model_validator(mode="after")
    def _fixed_has_places(self) -> GoalsConfig:
        if self.layout == "fixed" and not (self.cells or self.positions_m):
            raise ValueError("layout 'fixed' needs cells or positions_m")
        if self.cells and len(set(self.cells)) != len(self.cells):
            twice = sorted({c for c in self.cells if self.cells.count(c) > 1})
            raise ValueError(f"cells lists {[list(c) for c in twice]} more than once; one "
                             "ball per cell")
        if self.radii_m is not None:
            if self.layout != "fixed":
                raise ValueError("radii_m needs layout 'fixed' (a random layout draws its "
                                 "radii from radius_m)")
            if len(self.radii_m) != self.n_goals:
                raise ValueError(f"radii_m has {len(self.radii_m)} radii but the fixed layout "
                                 f"has {self.n_goals} balls (cells, then positions_m); give "
                                 "one radius per ball")
            if min(self.radii_m) <= 0:
                raise ValueError(f"radii_m must be positive metres, got {list(self.radii_m)}")
        return self

    @property
    def n_goals(self) -> int:
        if self.layout == "fixed":
            return len(self.cells or ()) + len(self.positions_m or ())
        return self.count


class CameraConfig(ConfigModel):
    """The nadir pinhole camera (docs/model.md §3): f = width / 2 / tan(hfov / 2) = 128 px."""

    width_px: Pixels = 256
    height_px: Pixels = 144
    hfov_deg: Annotated[float, rule(lambda v: 0 < v < 180, "must be in (0, 180) degrees")] = 90.0
    frames_per_move: FramesPerMove = Field(
        3, description="frames along each move: start, middle, end")
    texture_seed: Seed = Field(0, description="seed of the ground texture in the scene stream")

    @model_validator(mode="after")
    def _frame_size(self) -> CameraConfig:
        if self.width_px * self.height_px > MAX_FRAME_PX:
            raise ValueError(f"a frame of {self.width_px} x {self.height_px} px is more than "
                             f"the {MAX_FRAME_PX:,} px allowed (4K UHD); give a smaller "
                             "width_px or height_px")
        return self


class DetectorConfig(ConfigModel):
    """The colour-segmentation detector (docs/model.md §3, paper §3.2)."""

    lower_rgb: tuple[int, int, int] = Field((200, 80, 0), description="inRange lower bound")
    upper_rgb: tuple[int, int, int] = Field((255, 160, 60), description="inRange upper bound")
    min_area_px: Annotated[int, rule(lambda v: v >= 1, "must be at least 1 px")] = Field(
        4, description="components smaller than this are dropped")
    connectivity: Literal[4, 8] = 8
    match_radius_m: Annotated[float, rule(lambda v: v > 0, "must be positive metres")] = Field(
        5.0, description="a detection this close to a label is it")

    @model_validator(mode="after")
    def _range(self) -> DetectorConfig:
        for lo, hi in zip(self.lower_rgb, self.upper_rgb):
            if not 0 <= lo <= hi <= 255:
                raise ValueError(
                    f"colour range must satisfy 0 <= lower <= upper <= 255 per channel, got "
                    f"lower {list(self.lower_rgb)} upper {list(self.upper_rgb)}"
                )
        return self


class RewardConfig(ConfigModel):
    """Rewards (paper §3.1, docs/model.md §4): r_t = −cost + detection·new_detections + terminal."""

    detection: float = Field(50.0, description="C_r, per newly detected object")
    all_found: float = Field(100.0, description="all goals found (ends)")
    battery_empty: float = Field(-100.0, description="battery at or below 0 (ends)")
    left_domain: float = Field(-100.0, description="action leaves the grid (ends)")
    no_valid_actions: float = Field(-200.0, description="no valid action left (ends)")
    recharge: float = Field(-30.0, description="entering the charging spot")
    leaving_q_init: float = Field(-100.0, description="Q init of domain-leaving actions")


class PerceptionConfig(ConfigModel):
    """How the camera work is done: `cache` memoises what each move detects per goal layout
    (the world is static within a layout); false renders and detects live on every step."""

    cache: bool = True


class ScenarioConfig(ConfigModel):
    """A whole scenario: the world, its wind, the drone, and what the agent is rewarded for."""

    name: str = "custom"
    description: str = ""
    world: WorldConfig = WorldConfig()
    wind: WindConfig = WindConfig()
    uav: UAVConfig = UAVConfig()
    power: PowerConfig = PowerConfig()
    battery: BatteryConfig = BatteryConfig()
    goals: GoalsConfig = GoalsConfig()
    camera: CameraConfig = CameraConfig()
    detector: DetectorConfig = DetectorConfig()
    reward: RewardConfig = RewardConfig()
    perception: PerceptionConfig = PerceptionConfig()

    @model_validator(mode="after")
    def _goals_fit(self) -> ScenarioConfig:
        nx, ny, _ = self.world.shape
        g = self.goals
        if g.layout == "random" and g.on_cell_centres and g.count > nx * ny:
            raise ValueError(
                f"goals.count {g.count} is more than the {nx * ny} cells of the {nx}x{ny} grid; "
                f"allowed: at most {nx * ny}"
            )
        for cell in g.cells or ():
            if not (0 <= cell[0] < nx and 0 <= cell[1] < ny):
                raise ValueError(
                    f"goals.cells {list(cell)} is outside the {nx}x{ny} grid; "
                    f"allowed i in 0..{nx - 1}, j in 0..{ny - 1}"
                )
        if g.cells and len(g.cells) > nx * ny:
            raise ValueError(f"goals.cells has more goals than the {nx * ny} cells")
        width, height = nx * self.world.cell_m[0], ny * self.world.cell_m[1]
        for x, y in g.positions_m or ():
            if not (0 <= x <= width and 0 <= y <= height):
                raise ValueError(
                    f"goals.positions_m {[x, y]} is outside the field; allowed x in "
                    f"[0, {width:g}], y in [0, {height:g}] m"
                )
        tallest = 2 * max(g.radii_m or (g.radius_m[1],))
        if self.world.altitudes_m[0] <= tallest:
            raise ValueError(
                f"world.altitudes_m: the lowest layer {self.world.altitudes_m[0]} m must be above "
                f"the tallest ball ({tallest} m)"
            )
        return self


def format_validation_error(
    exc: ValidationError, source: str,
    unknown: str = "unknown field; check the spelling against `windscout show`",
) -> str:
    """One line per problem: the dotted field, what is wrong, and the value given
    (`unknown`: what to say of a field the model does not have)."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = unknown
        elif err["type"] == "finite_number":
            msg = f"must be a finite number, got {err['input']}"
        lines.append(f"{source}: {loc}: {msg}" if loc else f"{source}: {msg}")
    return "; ".join(lines)


def validate_scenario(data: dict[str, Any], source: str = "scenario") -> ScenarioConfig:
    """`data` (a scenario mapping) as a `ScenarioConfig`, or a one-line `ConfigError` per
    `format_validation_error` naming `source`."""
    try:
        return ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source)) from None
