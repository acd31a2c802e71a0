"""What every `windscout` command shares: the console, the common options, how a scenario
argument plus `--set` overrides becomes a validated config, and the helpers more than one
command module reads (all public: no command module imports another's private names).

    from windscout.cli.common import ScenarioArg, SetOption, console, scenario_from_cli

    def show_cmd(scenario: ScenarioArg, set_: SetOption = None) -> None:
        cfg = scenario_from_cli(scenario, set_)      # WindscoutError (exit 2) on bad input
        console.print(cfg.name)

Options: `SetOption` (--set, repeatable), `ScenarioArg`, `WindOption` (a normalised level),
`JsonOption` (--json FILE), `BackendOption` / `AddressOption` (local or Ray). Helpers:
`choices` (a metavar [a|b|c]), `run_identity` (what an output folder's lock records),
`check_ray_address`, `scenario_from_cli`, `agent_file` (a run folder or agent file to its
agent.npz), `check_wind` (an optional level), `rollout_table` (the flight table of evaluate,
coverage, compare and fly, `TABLE_COLUMNS`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from windscout.errors import ConfigError

if TYPE_CHECKING:
    from windscout.config import ScenarioConfig

# Piped output (logs, CI) gets 120 columns rather than rich's 80, so tables stay readable.
console = Console(width=None if sys.stdout.isatty() or os.environ.get("COLUMNS") else 120)

SetOption = Annotated[
    list[str] | None,
    typer.Option("--set", metavar="KEY=VALUE",
                 help="Override a config value: --set world.start=[2,2,0] (repeatable)."),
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

# The columns of every flight table. "energy %" is the share of the battery the flight drew
# by the world model (`world.dynamics.step`: a move that empties the battery draws what was
# left, so one battery gives at most 100; with recharges the sum over every battery); fly's
# tables add "flown %" after it (FLOWN_COLUMN): what the backend measured, in the same unit.
# "gap %" is the energy above the optimum's at that wind ("—" where the flight did not end
# all_found, or no optimum is computable there: `optima_at` prints why). "plan" says what a
# baseline chose (left out of a table where no row has a label).
TABLE_COLUMNS = ("planner", "wind", "found", "1 battery", "energy %", "gap %", "steps",
                 "time s", "return", "error m", "end", "plan")
FLOWN_COLUMN = "flown %"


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
    from windscout.config import load_scenario, parse_set_options
    from windscout.physics import check_data_files

    cfg = load_scenario(name, parse_set_options(sets))
    check_data_files(cfg, name)
    return cfg


def check_wind(wind: float | None) -> None:
    """Refuse a --wind level outside the normalised range (None: not given, every level)."""
    from windscout.config import check_wind_level

    if wind is not None:
        check_wind_level(wind)


def progress_bar():
    """The bar of a command's work of seconds to minutes on the console: a spinner, what is
    being done, the bar, done of total and the time so far. Cleared when the work ends (what
    follows is the result); shown only on a terminal. Call its `refresh()` after setting
    what starts next, so that it is on screen before that work, not at the next tick."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        SpinnerColumn,
        TextColumn,
        TimeElapsedColumn,
    )

    return Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(),
                    MofNCompleteColumn(), TimeElapsedColumn(), console=console, transient=True)


def agent_file(path: Path) -> Path:
    """The agent file `path` names: that file, or the agent.npz of a run folder."""
    from windscout.agents.training import AGENT_FILE

    if path.is_file():
        return path
    if not path.is_dir():
        raise ConfigError(f"{path} does not exist; give the --out folder of `windscout train`")
    if not (path / AGENT_FILE).exists():
        raise ConfigError(f"{path} holds no {AGENT_FILE}; give the --out folder of "
                          "`windscout train`")
    return path / AGENT_FILE


def rollout_table(title: str, rows: list[tuple[Any, str]],
                  optima: dict[float, Any] | None = None,
                  flown: list[float] | None = None) -> Table:
    """One row per (rollout, plan label): the label says what a baseline chose. `optima`
    (`optima_at`'s, by wind) give the gap % column; `flown` (fly's tables), per row the
    energy % the backend measured, a FLOWN_COLUMN after "energy %"."""
    from windscout.planners.optimum import gap_pct

    optima = optima or {}
    columns = list(TABLE_COLUMNS)
    if not any(plan for _, plan in rows):
        columns.remove("plan")
    if flown is not None:
        columns.insert(columns.index("energy %") + 1, FLOWN_COLUMN)
    table = Table(title=title)
    for col in columns:
        table.add_column(col, justify="left" if col == "plan" else "right")
    for n, (r, plan) in enumerate(rows):
        err = "" if r.geolocation_error_m is None else f"{r.geolocation_error_m:.2f}"
        gap = gap_pct(r, optima.get(float(r.wind_level)))
        energy = [f"{r.energy:.1f}"] + ([] if flown is None else [f"{flown[n]:.1f}"])
        cells = [r.policy, f"{r.wind_level:+g}", f"{r.detected}/{r.goals}",
                 f"{r.detected_one_battery}/{r.goals}", *energy,
                 "—" if gap is None else f"{gap:+.1f}", str(r.steps), f"{r.flight_time_s:.0f}",
                 f"{r.return_:+.1f}", err, r.termination, plan]
        table.add_row(*cells[:len(columns)])
    return table


def optima_at(cfg: ScenarioConfig, winds: list[float], layout: int) -> dict[float, Any]:
    """The optimum at each wind (`planners.optimum.optimum_or_reason`), for a table's gap %
    column, with a spinner while it solves (CP-SAT may take seconds a wind); None where none
    is computable, and why printed once per reason: "no optimum at wind +1: ..."."""
    from windscout.planners.optimum import optimum_or_reason
    from windscout.world.model import SurveyModel

    model = SurveyModel(cfg)
    found: dict[float, Any] = {}
    reasons: dict[str, list[float]] = {}
    with console.status("") as status:
        for n, w in enumerate(winds):
            status.update(f"solving the optimum at wind {w:+g} ({n + 1} of {len(winds)}) "
                          "for the gap % column")
            opt, why = optimum_or_reason(model, w, layout)
            if opt is None:
                reasons.setdefault(why, []).append(w)
            found[float(w)] = opt
    for why, at in reasons.items():
        console.print(f"no optimum at wind{'s' if len(at) > 1 else ''} "
                      f"{', '.join(f'{w:+g}' for w in at)}: {why}", highlight=False)
    return found
