"""Validated configuration: one model per part of the paper's world, loaded from YAML.

Every default lives in `config.schema`, once, with its unit and its source (the paper or
docs/model.md). A scenario is a `ScenarioConfig`; the four paper scenarios ship as YAML presets
in `windscout/scenarios/`, and `load_scenario` resolves a preset name or a path, applies dotted
overrides (``{"world.start": [2, 2, 0]}``) and validates the result.

Three modules, one job each; import every name from here (`from windscout.config import X`):

- `schema`: the models (`ScenarioConfig` and its sections, each a `ConfigModel`), their field
  rules and limits, and how a validation error reads (`format_validation_error`).
- `yaml_io`: the hardened YAML reader (`parse_yaml`, `read_text_file`, `read_yaml`), where a
  scenario comes from (`preset_names`, `scenario_source`) and `scenario_to_yaml`.
- `overrides`: what a user changes: `load_scenario`, dotted overrides, `--set` options and the
  checks of values from the command line (`check_seed`, `check_wind_level`, `check_layout`).
"""

from windscout.config.overrides import (
    LAYOUT_LIMIT,
    apply_overrides,
    check_effective,
    check_layout,
    check_seed,
    check_wind_level,
    load_scenario,
    parse_set_options,
)
from windscout.config.schema import (
    FULL_BATTERY_PCT,
    MAX_CELLS,
    MAX_FRAME_PX,
    MAX_SIDE_PX,
    MAX_WIND_LEVEL,
    PAPER_WIND_LEVELS,
    SEED_LIMIT,
    BatteryConfig,
    CameraConfig,
    CellSize,
    ConfigModel,
    DetectorConfig,
    EpisodesOrNull,
    FramesPerMove,
    GoalsConfig,
    GridSize,
    NonNegative,
    PerceptionConfig,
    Pixels,
    Positive,
    PowerConfig,
    RadiusRange,
    RewardConfig,
    ScenarioConfig,
    Seed,
    StepLimit,
    UAVConfig,
    WindConfig,
    WorldConfig,
    check_level,
    format_validation_error,
    refuse_bools,
    rule,
    validate_scenario,
)
from windscout.config.yaml_io import (
    MAX_YAML_BYTES,
    MAX_YAML_DEPTH,
    MAX_YAML_VALUES,
    parse_yaml,
    preset_names,
    read_text_file,
    read_yaml,
    scenario_source,
    scenario_to_yaml,
)

__all__ = [
    "FULL_BATTERY_PCT", "LAYOUT_LIMIT", "MAX_CELLS", "MAX_FRAME_PX", "MAX_SIDE_PX",
    "MAX_WIND_LEVEL", "MAX_YAML_BYTES", "MAX_YAML_DEPTH", "MAX_YAML_VALUES",
    "PAPER_WIND_LEVELS", "SEED_LIMIT", "BatteryConfig", "CameraConfig", "CellSize",
    "ConfigModel", "DetectorConfig", "EpisodesOrNull", "FramesPerMove", "GoalsConfig",
    "GridSize", "NonNegative", "PerceptionConfig", "Pixels", "Positive", "PowerConfig",
    "RadiusRange", "RewardConfig", "ScenarioConfig", "Seed", "StepLimit", "UAVConfig",
    "WindConfig", "WorldConfig", "apply_overrides", "check_effective", "check_layout",
    "check_level", "check_seed", "check_wind_level", "format_validation_error",
    "load_scenario", "parse_set_options", "parse_yaml", "preset_names", "read_text_file",
    "read_yaml", "refuse_bools", "rule", "scenario_source", "scenario_to_yaml",
    "validate_scenario",
]
