"""What every `windscout` command shares: the console, the common options, and how a
scenario argument plus `--set` overrides becomes a validated config."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from windscout.config import ScenarioConfig, load_scenario, parse_set_options

# Piped output (logs, CI) gets 120 columns rather than rich's 80, so tables stay readable.
console = Console(width=None if sys.stdout.isatty() or os.environ.get("COLUMNS") else 120)

SetOption = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override a config value: --set world.start=[2,2,0] (repeatable)."),
]
ScenarioArg = Annotated[
    str, typer.Argument(help="A preset name (see `windscout scenarios`) or a YAML file.")
]
WindOption = Annotated[
    float | None, typer.Option(help="Normalised wind level w/Wmax (e.g. -1, -0.5, 0, 0.5, 1).")
]
JsonOption = Annotated[Path | None, typer.Option("--json", help="Also write the figures as JSON.")]


def scenario_from_cli(name: str, sets: list[str] | None) -> ScenarioConfig:
    """The scenario `name` (preset or YAML path) with the `--set key=value` overrides."""
    return load_scenario(name, parse_set_options(sets))
