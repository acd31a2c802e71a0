"""Validated configuration: one model per part of the paper's world, loaded from YAML.

Every default lives here, once, with its unit and its source (the paper or SPEC.md).
A scenario is a `ScenarioConfig`; the four paper scenarios ship as YAML presets in
`windscout/scenarios/`, and `load_scenario` resolves a preset name or a path, applies dotted
overrides (``{"world.start": [2, 2, 0]}``) and validates the result.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from windscout.errors import ConfigError

PAPER_WIND_LEVELS = (-1.0, -0.5, 0.0, 0.5, 1.0)
FULL_BATTERY_PCT = 100.0  # a full battery, in battery percent: the unit of every energy figure


def rule(ok: Callable[[Any], bool], text: str) -> AfterValidator:
    """A field's rule, stated once beside the field: the value (None passes: null is the
    field's own "not set") must satisfy `ok`, else the one-line error "<text>, got <value>"."""

    def check(v: Any) -> Any:
        if v is not None and not ok(v):
            raise ValueError(f"{text}, got {list(v) if isinstance(v, tuple) else v}")
        return v

    return AfterValidator(check)


Positive = Annotated[float, rule(lambda v: v > 0, "must be positive")]
NonNegative = Annotated[float, rule(lambda v: v >= 0, "must be >= 0")]
Pixels = Annotated[int, rule(lambda v: v >= 8, "must be at least 8 px")]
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


MAX_WIND_LEVEL = 2.0  # |w/Wmax| allowed: the range the physics is tested on (SPEC §2)


def _check_level(level: float) -> None:
    if not (math.isfinite(level) and abs(level) <= MAX_WIND_LEVEL):
        raise ValueError(f"wind levels are normalised w/Wmax, finite and within "
                         f"±{MAX_WIND_LEVEL:g}; got {level}")


def check_wind_level(level: float, name: str = "--wind") -> float:
    """A normalised wind level from the user, or a one-line `ConfigError` naming `name`."""
    try:
        value = float(level)
        _check_level(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} {level!r}: give a normalised level w/Wmax, finite and "
                          f"within ±{MAX_WIND_LEVEL:g} (e.g. -1, -0.5, 0, 0.5, 1)") from None
    return value


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class WorldConfig(_Model):
    """The grid world (SPEC §1): cell (i, j, k) has its centre at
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
        for name in ("start", "charger"):
            cell = getattr(self, name)
            if cell is not None and not _inside(cell, self.shape):
                raise ValueError(f"{name} {list(cell)} is outside the grid; {_allowed(self.shape)}")
        return self


class WindConfig(_Model):
    """The wind (SPEC §1–2). Levels are normalised, w/Wmax; positive blows toward +x when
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
            _check_level(level)
        return v

    @field_validator("level")
    @classmethod
    def _level(cls, v: float | None) -> float | None:
        if v is not None:
            _check_level(v)
        return v

    @model_validator(mode="after")
    def _grid_file_given(self) -> WindConfig:
        if self.kind == "gridded" and not self.grid_file:
            raise ValueError("kind 'gridded' needs grid_file (an .npz with x_m, y_m, u_mps, v_mps)")
        return self


class UAVConfig(_Model):
    """The drone's motion (paper §2: constant ground speed)."""

    ground_speed_mps: Positive = Field(22.0, description="constant ground speed V_g (m/s)")


class PowerConfig(_Model):
    """Step costs (SPEC §2). `paper`: drag-table model in battery percent, calibrated so that
    one straight cell into the maximum headwind costs `headwind_cost`. `rotary`: Zeng, Xu &
    Zhang (2019) rotary-wing propulsion power, energy in joules, battery in Wh."""

    model: Literal["paper", "rotary"] = "paper"
    drag_file: str | None = Field(None, description="drag CSV; null = the paper's, shipped")
    headwind_cost: Positive = Field(18.5, description="paper: cost of a straight cell into Wmax")
    climb_cost: Annotated[float | None, rule(lambda v: v >= 0, "must be >= 0 or null")] = Field(
        None, description="one layer up; null = no-wind straight")
    descend_factor: NonNegative = Field(0.5, description="descending costs this share of climbing")
    battery_wh: Positive = Field(89.2, description="rotary: battery energy (Wh)")


class BatteryConfig(_Model):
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


class GoalsConfig(_Model):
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
    seed: int = Field(0, description="seed of the layout generator")

    @model_validator(mode="after")
    def _fixed_has_places(self) -> GoalsConfig:
        if self.layout == "fixed" and not (self.cells or self.positions_m):
            raise ValueError("layout 'fixed' needs cells or positions_m")
        if self.radii_m is not None:
            if self.layout != "fixed" or len(self.radii_m) != self.n_goals:
                raise ValueError(
                    f"radii_m needs layout 'fixed' and one radius per ball ({self.n_goals}), "
                    f"got {len(self.radii_m)}")
            if min(self.radii_m) <= 0:
                raise ValueError(f"radii_m must be positive metres, got {list(self.radii_m)}")
        return self

    @property
    def n_goals(self) -> int:
        if self.layout == "fixed":
            return len(self.cells or ()) + len(self.positions_m or ())
        return self.count


class CameraConfig(_Model):
    """The nadir pinhole camera (SPEC §3): f = width / 2 / tan(hfov / 2) = 128 px."""

    width_px: Pixels = 256
    height_px: Pixels = 144
    hfov_deg: Annotated[float, rule(lambda v: 0 < v < 180, "must be in (0, 180) degrees")] = 90.0
    frames_per_move: FramesPerMove = Field(
        3, description="frames along each move: start, middle, end")
    texture_seed: int = Field(0, description="seed of the ground texture in the scene stream")


class DetectorConfig(_Model):
    """The colour-segmentation detector (SPEC §3, paper §3.2)."""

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


class RewardConfig(_Model):
    """Rewards (paper §3.1, SPEC §4): r_t = −cost + detection·new_detections + terminal."""

    detection: float = Field(50.0, description="C_r, per newly detected object")
    all_found: float = Field(100.0, description="all goals found (ends)")
    battery_empty: float = Field(-100.0, description="battery at or below 0 (ends)")
    left_domain: float = Field(-100.0, description="action leaves the grid (ends)")
    no_valid_actions: float = Field(-200.0, description="no valid action left (ends)")
    recharge: float = Field(-30.0, description="entering the charging spot")
    leaving_q_init: float = Field(-100.0, description="Q init of domain-leaving actions")


class PerceptionConfig(_Model):
    """How the camera work is done: `cache` memoises what each move detects per goal layout
    (the world is static within a layout); false renders and detects live on every step."""

    cache: bool = True


class ScenarioConfig(_Model):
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
        if g.cells and len(set(g.cells)) != len(g.cells):
            raise ValueError("goals.cells lists a cell twice; one ball per cell")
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


# ---------------------------------------------------------------------------------------------
# Loading


def preset_names() -> list[str]:
    """Names of the scenario presets shipped with windscout."""
    folder = resources.files("windscout") / "scenarios"
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def _read_yaml(text: str, source: str) -> dict[str, Any]:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "not valid YAML"
        raise ConfigError(f"{source}: malformed YAML{where}: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: the top level must be a mapping of sections, got "
                          f"{type(data).__name__}")
    return data


def scenario_source(name_or_path: str | Path) -> tuple[dict[str, Any], str]:
    """The raw mapping of a preset name or a YAML path, and a label of where it came from."""
    text_name = str(name_or_path)
    if text_name in preset_names():
        path = resources.files("windscout") / "scenarios" / f"{text_name}.yaml"
        return _read_yaml(path.read_text(), f"preset {text_name}"), text_name
    path = Path(text_name)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise ConfigError(f"scenario file {text_name} does not exist")
        return _read_yaml(path.read_text(), text_name), text_name
    raise ConfigError(
        f"unknown scenario '{text_name}'; presets: {', '.join(preset_names())} "
        f"(or give a path to a .yaml file)"
    )


def apply_overrides(
    data: dict[str, Any], overrides: dict[str, Any] | None, model: type[BaseModel] = ScenarioConfig
) -> dict[str, Any]:
    """Return a copy of `data` with dotted keys set (``{"world.start": [2, 2, 0]}``).

    Unknown keys are an error naming the known keys at that level.
    """
    out = copy.deepcopy(data)
    for key, value in (overrides or {}).items():
        parts = key.split(".")
        node_model: type[BaseModel] | None = model
        node = out
        for depth, part in enumerate(parts):
            fields = node_model.model_fields if node_model is not None else {}
            if part not in fields:
                where = ".".join(parts[:depth]) or "the top level"
                raise ConfigError(
                    f"unknown override key '{key}': '{part}' is not a field of {where}; "
                    f"known: {', '.join(fields)}"
                )
            if depth == len(parts) - 1:
                node[part] = value
                break
            annotation = fields[part].annotation
            if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
                raise ConfigError(f"unknown override key '{key}': '{part}' has no sub-fields")
            child = node.get(part)
            if not isinstance(child, dict):
                child = {}
                node[part] = child
            node, node_model = child, annotation
    return out


def format_validation_error(
    exc: ValidationError, source: str,
    unknown: str = "unknown field; check the spelling against `windscout show`",
) -> str:
    """One line per problem: the dotted field, what is wrong, and the value given
    (`unknown`: what to say of a field the model does not have)."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "scenario"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = unknown
        lines.append(f"{source}: {loc}: {msg}")
    return "; ".join(lines)


def validate_scenario(data: dict[str, Any], source: str = "scenario") -> ScenarioConfig:
    try:
        return ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source)) from None


def load_scenario(
    name_or_path: str | Path, overrides: dict[str, Any] | None = None
) -> ScenarioConfig:
    """Load a preset (``"planar-5x5"``) or a YAML file, apply dotted overrides, validate.

    >>> cfg = load_scenario("planar-5x5", {"world.start": [2, 2, 0]})
    >>> cfg.world.start
    (2, 2, 0)

    Raises `ConfigError` with a one-line message naming the field and what is allowed.
    """
    data, source = scenario_source(name_or_path)
    data = apply_overrides(data, overrides)
    data.setdefault("name", Path(str(name_or_path)).stem)
    return validate_scenario(data, source)


def parse_set_options(items: list[str] | None) -> dict[str, Any]:
    """Parse CLI ``--set key=value`` items; values are read as YAML (``[2, 2, 0]``, ``0.5``)."""
    overrides: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r}: expected key=value, e.g. --set world.start=[2,2,0]")
        try:
            overrides[key.strip()] = yaml.safe_load(raw)
        except yaml.YAMLError:
            raise ConfigError(f"--set {item!r}: the value is not valid YAML") from None
    return overrides


def scenario_to_yaml(cfg: ScenarioConfig) -> str:
    """The resolved config as YAML (lists, not tuples), loadable again by `load_scenario`."""
    return yaml.safe_dump(_plain(cfg.model_dump()), sort_keys=False)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and math.isfinite(value) and value == int(value):
        return float(value)
    return value
