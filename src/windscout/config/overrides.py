"""What a user changes: dotted overrides, `--set` options and values from the command line.

`load_scenario` is the one way in: it finds a preset or a YAML file (`config.yaml_io`),
applies dotted overrides (``{"world.start": [2, 2, 0]}``, `apply_overrides`), refuses a
setting the scenario would never read (`check_effective`) and validates the result
(`config.schema.validate_scenario`). `parse_set_options` reads CLI ``--set key=value`` items
into such overrides. `check_seed`, `check_wind_level` and `check_layout` check a value a user
gives on the command line or through the API, each with a one-line `ConfigError` naming the
option and what is allowed.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel

from windscout.config.schema import (
    MAX_WIND_LEVEL,
    SEED_LIMIT,
    GoalsConfig,
    ScenarioConfig,
    check_level,
    validate_scenario,
)
from windscout.config.yaml_io import parse_yaml, scenario_source
from windscout.errors import ConfigError

# Goal keys that only one kind of layout reads (scenario_to_yaml leaves out the others).
_FIXED_ONLY = ("cells", "positions_m", "radii_m")
_RANDOM_ONLY = ("count", "relocate_every")
LAYOUT_LIMIT = 2**63  # layout indices are int64 in the vector env: 0 <= layout < 2^63


def check_seed(value: Any, name: str = "--seed") -> int:
    """A seed from the user: an integer in 0 ... 2^64 - 1, or a one-line `ConfigError`."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < SEED_LIMIT:
        raise ConfigError(f"{name} {value!r}: a seed must be an integer in 0 ... 2^64 - 1")
    return value


def check_wind_level(level: float, name: str = "--wind") -> float:
    """A normalised wind level from the user (a real number: not a string, not a bool), or a
    one-line `ConfigError` naming `name`."""
    try:
        if isinstance(level, bool | np.bool_) or not isinstance(level, int | float | np.number):
            raise TypeError("not a real number")
        value = float(level)
        check_level(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} {level!r}: give a normalised level w/Wmax, finite and "
                          f"within ±{MAX_WIND_LEVEL:g} (e.g. -1, -0.5, 0, 0.5, 1)") from None
    return value


def apply_overrides(
    data: dict[str, Any], overrides: dict[str, Any] | None, model: type[BaseModel] = ScenarioConfig
) -> dict[str, Any]:
    """Return a copy of `data` with dotted keys set (``{"world.start": [2, 2, 0]}``).

    Unknown keys are an error naming the known keys at that level; `overrides` that is not
    a mapping of strings is a TypeError.
    """
    if overrides is not None and not isinstance(overrides, dict):
        raise TypeError(f"overrides must be a dict of dotted keys to values, e.g. "
                        f"{{'world.start': [2, 2, 0]}}; got a {type(overrides).__name__}")
    out = copy.deepcopy(data)
    for key, value in (overrides or {}).items():
        if not isinstance(key, str):
            raise TypeError(f"an override key is a dotted string ('world.start'), got {key!r}")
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
    check_effective(data, source)
    return validate_scenario(data, source)


def check_effective(data: dict[str, Any], source: str) -> None:
    """Refuse a setting the scenario `data` (a user's file and overrides, before validation)
    gives but its configuration never reads, saying why (rather than ignoring it)."""
    goals = data.get("goals")
    if not isinstance(goals, dict):
        return
    layout = goals.get("layout", GoalsConfig.model_fields["layout"].default)
    unused = _RANDOM_ONLY if layout == "fixed" else _FIXED_ONLY
    for key in unused:
        if goals.get(key) is not None:
            why = ("a fixed layout has the balls of cells and positions_m" if layout == "fixed"
                   else f"layout {layout!r} draws goals.count balls")
            change = "random" if layout == "fixed" else "fixed"
            raise ConfigError(f"{source}: goals.{key} has no effect: {why}; remove it (from "
                              f"an override: --set goals.{key}=null), or set "
                              f"goals.layout={change}")


def check_layout(cfg: ScenarioConfig, layout: int, name: str = "--layout") -> int:
    """A goal layout index from the user: an integer (a numpy one too, never a bool) in
    0 … 2^63 − 1, and 0 on a fixed layout (it has one)."""
    if isinstance(layout, bool | np.bool_) or not isinstance(layout, int | np.integer) \
            or not 0 <= layout < LAYOUT_LIMIT:
        raise ConfigError(f"{name} {layout!r}: a layout index is an integer in 0 ... 2^63 - 1")
    if cfg.goals.layout == "fixed" and layout != 0:
        raise ConfigError(f"{name} {layout}: {cfg.name} has a fixed goal layout, which has "
                          "only layout 0; drop the option or use a random layout")
    return int(layout)


def parse_set_options(items: list[str] | None) -> dict[str, Any]:
    """Parse CLI ``--set key=value`` items; values are read as YAML (``[2, 2, 0]``, ``0.5``)."""
    overrides: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r}: expected key=value, e.g. --set world.start=[2,2,0]")
        overrides[key.strip()] = parse_yaml(raw, f"--set {item!r}")
    return overrides
