"""The planning commands of the `windscout` CLI (registered by `windscout.cli`).

    windscout optimum planar-5x5                         the exact optimum at the five winds
    windscout optimum planar-5x5 --wind 1 --json f.json  one wind, the flight as JSON
    windscout optimum exploration-630 --ceiling          most goals on one battery (CP-SAT)

Above the exact search's state cap the optimum is CP-SAT's (solver "cp-sat", not proven,
with a lower bound of the grid problem; `planners.cpsat`). `--ceiling` reports the most
goals one battery can find (a clairvoyant flight) with its bound; its `--json` records carry
`planners.cpsat.CEILING_KEYS` instead.

`--json` writes `rollouts_document` like `evaluate --json`; each record also carries the
optimum's `proven`, `lower_bound`, `solver` and `seconds` (`planners.optimum.EXTRA_KEYS`:
pop them before `Rollout.from_dict`). Bad input raises `WindscoutError`, which the CLI's
main prints as one line (exit code 2).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from windscout import cli_options as opts
from windscout.config import PAPER_WIND_LEVELS, check_layout, check_wind_level


def optimum_cmd(
    scenario: opts.ScenarioArg,
    wind: opts.WindOption = None,
    layout: Annotated[int, typer.Option(help="Goal layout index.")] = 0,
    time_limit: Annotated[float, typer.Option(
        "--time-limit", min=0.0, help="Seconds each wind level's search may take.")] = 60.0,
    json_: opts.JsonOption = None,
    png: Annotated[Path | None, typer.Option(help="Also draw the plans as PNG.")] = None,
    ceiling: Annotated[bool, typer.Option(
        "--ceiling", help="The most goals one battery can find instead (CP-SAT).")] = False,
    set_: opts.SetOption = None,
) -> None:
    """The least battery energy that finds every goal with the goals known (the
    clairvoyant reference), under the environment's rules, at --wind or at each of the five
    paper levels. Every plan is replayed through the environment."""
    from windscout.agents.evaluate import json_safe
    from windscout.files import write_text
    from windscout.planners.optimum import solve_optimum
    from windscout.world.model import SurveyModel
    from windscout.world.rollout import rollouts_document

    if wind is not None:
        check_wind_level(wind)
    cfg = opts.scenario_from_cli(scenario, set_)
    check_layout(cfg, layout)
    model = SurveyModel(cfg)
    winds = PAPER_WIND_LEVELS if wind is None else (wind,)
    if ceiling:
        _ceiling(model, cfg.name, winds, layout, time_limit, json_)
        return
    found = [solve_optimum(model, w, layout, time_limit_s=time_limit) for w in winds]
    table = Table(title=f"optimum with known goals on {cfg.name}, layout {layout}")
    for col in ("wind", "energy %", "goals", "steps", "recharges", "proven", "bound %",
                "solver", "seconds"):
        table.add_column(col, justify="right")
    for o in found:
        ro = o.rollout
        table.add_row(f"{ro.wind_level:+g}", f"{ro.energy:.3f}", f"{ro.detected}/{ro.goals}",
                      str(ro.steps), str(ro.recharges), "yes" if o.proven else "no",
                      f"{o.lower_bound:.3f}", o.solver, f"{o.seconds:.2f}")
    opts.console.print(table)
    for o in found:
        if o.relaxed_energy is not None:
            opts.console.print(f"w {o.rollout.wind_level:+g}: without the pruning rule the optimum "
                          f"is {o.relaxed_energy:.3f} % (it flies a (cell, action) twice)")
        if o.note:
            opts.console.print(f"w {o.rollout.wind_level:+g}: not proven: {o.note}")
    rollouts = [o.rollout for o in found]
    if json_ is not None:
        doc = rollouts_document(rollouts, scenario=cfg.name, layout=layout)
        doc["rollouts"] = [o.record() for o in found]
        write_text(json_, json.dumps(json_safe(doc), indent=2) + "\n")
        opts.console.print(f"wrote {json_}")
    if png is not None:
        from windscout.viz import write_paths_figure

        opts.console.print(f"wrote {write_paths_figure(png, cfg, rollouts, cfg.name)}")


def _ceiling(model, name: str, winds, layout: int, time_limit: float,
             json_: Path | None) -> None:
    from windscout.agents.evaluate import json_safe
    from windscout.files import write_text
    from windscout.planners.cpsat import solve_ceiling
    from windscout.world.rollout import rollouts_document

    found = [solve_ceiling(model, w, layout, time_limit_s=time_limit) for w in winds]
    table = Table(title=f"most goals on one battery on {name}, layout {layout} (goals known)")
    for col in ("wind", "goals found", "energy %", "proven", "bound", "solver", "seconds"):
        table.add_column(col, justify="right")
    for c in found:
        table.add_row(f"{c.rollout.wind_level:+g}", f"{c.found}/{c.goals}", f"{c.energy:.3f}",
                      "yes" if c.proven else "no", str(c.upper_bound), c.solver,
                      f"{c.seconds:.2f}")
    opts.console.print(table)
    if json_ is not None:
        doc = rollouts_document([c.rollout for c in found], scenario=name, layout=layout)
        doc["rollouts"] = [c.record() for c in found]
        write_text(json_, json.dumps(json_safe(doc), indent=2) + "\n")
        opts.console.print(f"wrote {json_}")


def register(app: typer.Typer) -> None:
    """Add optimum to the `windscout` app."""
    app.command("optimum")(optimum_cmd)
