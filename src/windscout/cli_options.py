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
BackendOption = Annotated[str, typer.Option(
    metavar="[local|ray]", help="local (a process pool on this machine) or ray (a local Ray "
    "instance, or the cluster at --address).")]
AddressOption = Annotated[str | None, typer.Option(
    metavar="HOST:PORT", help="With --backend ray: the Ray cluster to use (its GCS port, "
    "default 6379); without it a local Ray instance is started, never one found by chance.")]
RAY_CONNECT_S = 5.0  # how long --address may take to answer before it is an error


def choices(values) -> str:
    """An option's metavar listing its values, as help shows them: [a|b|c]."""
    return "[" + "|".join(str(v) for v in values) + "]"


def run_identity(*parts) -> str:
    """A short hash of what decides a run's result: the identity an output folder's lock
    records, which --resume checks."""
    import hashlib
    import json

    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def check_ray_address(address: str, timeout_s: float = RAY_CONNECT_S) -> None:
    """Refuse a Ray --address that does not answer within `timeout_s` (Ray itself would
    keep trying to connect for minutes), with one line saying what to do."""
    import socket

    from windscout.errors import WindscoutError

    text = address.removeprefix("ray://")
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise WindscoutError(f"--address {address!r}: expected HOST:PORT, e.g. 10.0.0.5:6379")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise WindscoutError(
            f"--address {address}: no Ray cluster answers there within {timeout_s:g} s "
            f"({exc.strerror or type(exc).__name__}); start one with `ray start --head`, "
            "check the address, or leave --address out to run Ray locally") from None


def scenario_from_cli(name: str, sets: list[str] | None) -> ScenarioConfig:
    """The scenario `name` (preset or YAML path) with the `--set key=value` overrides, its
    data files (drag table, wind grid) loaded once to check them."""
    from windscout.physics import check_data_files

    cfg = load_scenario(name, parse_set_options(sets))
    check_data_files(cfg, name)
    return cfg
