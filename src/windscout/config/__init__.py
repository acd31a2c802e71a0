"""Validated configuration: one model per part of the paper's world, loaded from YAML.

Every default lives in `config.schema`, once, with its unit and its source (the paper or
docs/model.md). A scenario is a `ScenarioConfig`; the four paper scenarios ship as YAML presets
in `windscout/scenarios/`, and `load_scenario` resolves a preset name or a path, applies dotted
overrides (``{"world.start": [2, 2, 0]}``) and validates the result.

Five modules, one job each; import every name from here (`from windscout.config import X`):

- `schema`: the models (`ScenarioConfig` and its sections, each a `ConfigModel`), their field
  rules and limits, and how a validation error reads (`format_validation_error`).
- `yaml_io`: the hardened YAML reader (`parse_yaml`, `read_text_file`, `read_yaml`), where a
  scenario comes from (`scenario_source`) and `scenario_to_yaml`.
- `presets` and `limits`: the names of the shipped presets (`preset_names`) and the values
  every part reads (`PAPER_WIND_LEVELS`, `MAX_WIND_LEVEL`, `SEED_LIMIT`), with the standard
  library only.
- `overrides`: what a user changes: `load_scenario`, dotted overrides, `--set` options and the
  checks of values from the command line (`check_seed`, `check_wind_level`, `check_layout`).

Each name is imported from its module on first use (PEP 562 `__getattr__`), so
`import windscout.config` costs nothing and pydantic, numpy and PyYAML load only when a name
that needs them is asked for (`windscout --help` asks for none).
"""

from __future__ import annotations

import importlib
from typing import Any

# Where each exported name lives.
_EXPORTS = {
    "overrides": (
        "LAYOUT_LIMIT", "apply_overrides", "check_effective", "check_layout", "check_seed",
        "check_wind_level", "load_scenario", "parse_set_options",
    ),
    "schema": (
        "FULL_BATTERY_PCT", "MAX_CELLS", "MAX_FRAME_PX", "MAX_SIDE_PX", "BatteryConfig",
        "CameraConfig", "CellSize",
        "ConfigModel", "DetectorConfig", "EpisodesOrNull", "FramesPerMove", "GoalsConfig",
        "GridSize", "NonNegative", "PerceptionConfig", "Pixels", "Positive", "PowerConfig",
        "RadiusRange", "RewardConfig", "ScenarioConfig", "Seed", "StepLimit", "UAVConfig",
        "WindConfig", "WorldConfig", "check_level", "format_validation_error", "refuse_bools",
        "rule", "validate_scenario",
    ),
    "yaml_io": (
        "MAX_YAML_BYTES", "MAX_YAML_DEPTH", "MAX_YAML_VALUES", "parse_yaml", "read_text_file",
        "read_yaml", "scenario_source", "scenario_to_yaml",
    ),
    "presets": ("preset_names",),
    "limits": ("MAX_WIND_LEVEL", "PAPER_WIND_LEVELS", "SEED_LIMIT"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULE_OF)


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'windscout.config' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"windscout.config.{module}"), name)
    globals()[name] = value  # the next look-up is an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
