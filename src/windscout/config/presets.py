"""The scenario presets shipped with windscout: the YAML files in `windscout/scenarios/`.

The standard library only, on purpose: `windscout.register_envs` names one Gymnasium id per
preset the moment gymnasium is imported, before any model or YAML reader is loaded.
"""

from __future__ import annotations

from importlib import resources
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

SUFFIX = ".yaml"


def preset_names() -> list[str]:
    """Names of the scenario presets shipped with windscout."""
    folder = resources.files("windscout") / "scenarios"
    return sorted(p.name[: -len(SUFFIX)] for p in folder.iterdir() if p.name.endswith(SUFFIX))


def preset_file(name: str) -> Traversable:
    """The YAML file of the preset `name` (one of `preset_names()`)."""
    return resources.files("windscout") / "scenarios" / f"{name}{SUFFIX}"
