"""The `windscout` command line.

    windscout scenarios                      list the presets with their sizes
    windscout show planar-5x5                the resolved config as YAML
    windscout render planar-5x5 --out DIR    the map and the three camera streams as PNG
    windscout demo --out DIR                 render a scenario and fly a short random episode

Every command takes `--set key=value` overrides (values are YAML: `--set world.start=[2,2,0]`).
Bad input gets a one-line error and exit code 2.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.table import Table

from windscout.cli_options import ScenarioArg, SetOption, console, scenario_from_cli
from windscout.config import check_wind_level, load_scenario, preset_names, scenario_to_yaml
from windscout.errors import WindscoutError

app = typer.Typer(
    help="windscout: energy-aware visual exploration with drones (wind, drag-based energy, "
    "a camera and detector, RL flight planning). Start with `windscout scenarios`, then "
    "`windscout render planar-5x5 --out runs/render`.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
_scenario = scenario_from_cli
# render --gif's own training default (not `train`'s): a short run at one wind, episodic ε
GIF_EPISODES = 300


@app.command()
def scenarios() -> None:
    """List the scenario presets with their sizes."""
    table = Table(title="windscout scenario presets")
    for col in ("name", "grid", "cells", "actions", "field (m)", "goals", "charger"):
        table.add_column(col, no_wrap=True)
    notes = []
    for name in preset_names():
        cfg = load_scenario(name)
        nx, ny, nz = cfg.world.shape
        actions = 8 if nz == 1 else 10
        table.add_row(
            name, f"{nx}x{ny}x{nz}", str(cfg.world.n_cells), str(actions),
            f"{nx * cfg.world.cell_m[0]:g} x {ny * cfg.world.cell_m[1]:g}",
            str(cfg.goals.n_goals), "yes" if cfg.world.charger else "no",
        )
        notes.append(f"  {name}: {cfg.description}")
    console.print(table)
    console.print("\n".join(notes), highlight=False, soft_wrap=True)
    console.print("Use one: `windscout show NAME`, `windscout render NAME --out DIR`, or "
                  "gymnasium.make('windscout/NAME-v0').", highlight=False, soft_wrap=True)


@app.command()
def show(scenario: ScenarioArg, set_: SetOption = None) -> None:
    """Print the resolved config (preset + overrides + defaults) as YAML."""
    cfg = _scenario(scenario, set_)
    sys.stdout.write(scenario_to_yaml(cfg))


@app.command()
def render(
    scenario: ScenarioArg,
    out: Annotated[Path, typer.Option(help="Folder for the PNG files.")] = Path("runs/render"),
    wind: Annotated[float, typer.Option(help="Normalised wind level w/Wmax.")] = 0.0,
    gif: Annotated[bool, typer.Option(help="Also fly the greedy plan of an agent and save "
                                      "flight.gif (map + camera inset).")] = False,
    agent: Annotated[Path | None, typer.Option(help="Agent folder or .npz for --gif; "
                                               "without it one is trained first.")] = None,
    episodes: Annotated[int, typer.Option(min=1, help="Episodes to train for --gif "
                                          "without --agent.")] = GIF_EPISODES,
    set_: SetOption = None,
) -> None:
    """Render the map and the segmentation, depth and scene streams (with detection boxes)
    at the start cell and above the first goals; with --gif, an animated greedy flight."""
    from windscout.viz import flight_gif, render_scenario

    check_wind_level(wind)
    cfg = _scenario(scenario, set_)
    written = render_scenario(cfg, out, wind)
    if gif:
        if agent is not None:
            from windscout.agents.evaluate import check_agent_fits
            from windscout.agents.io import load_agent

            learner = load_agent(agent).agent
            check_agent_fits(learner, cfg)
        else:
            from windscout.agents.training import TrainSettings, train

            console.print(f"training a Q-learning agent for {episodes} episodes at "
                          f"w/Wmax {wind:+g} (pass --agent DIR to use yours)")
            learner = train(cfg, TrainSettings(episodes=episodes, wind=wind,
                                               schedule="episodic")).agent
        from windscout.agents.evaluate import evaluate

        flight = evaluate(learner, cfg, wind, live=False)
        written.append(flight_gif(cfg, flight, out / "flight.gif"))
    for path in written:
        console.print(f"wrote {path}")


@app.command()
def demo(
    scenario: ScenarioArg = "planar-5x5",
    out: Annotated[Path, typer.Option(help="Folder for the pictures.")] = Path("runs/demo"),
    wind: Annotated[float, typer.Option(help="Normalised wind level w/Wmax.")] = 1.0,
    seed: Annotated[int, typer.Option(help="Seed of the random flight.")] = 0,
    steps: Annotated[int, typer.Option(min=1, help="At most this many steps.")] = 30,
    set_: SetOption = None,
) -> None:
    """A first look: render a scenario, then fly a short random episode through the
    Gymnasium environment, printing each step and saving the map as PNG and GIF."""
    from windscout.env import SurveyEnv
    from windscout.files import write_gif, write_png
    from windscout.viz import render_scenario
    from windscout.world.grid import ACTION_NAMES

    check_wind_level(wind)
    cfg = _scenario(scenario, set_)
    for path in render_scenario(cfg, out, wind):
        console.print(f"wrote {path}")
    env = SurveyEnv(config=cfg, render_mode="rgb_array")
    obs, info = env.reset(seed=seed, options={"wind": wind})
    rng = np.random.default_rng(seed)
    table = Table(title=f"random flight on {cfg.name}, wind {wind:+g}·Wmax, seed {seed}")
    for col in ("step", "action", "cell", "cost %", "battery %", "new", "found", "reward", "end"):
        table.add_column(col, justify="right")
    frames = [env.render()]
    stay = env.model.grid.next_cell >= 0
    total = 0.0
    for step in range(1, steps + 1):
        valid = np.flatnonzero(info["action_mask"] & stay[env.cell])
        if not len(valid):
            valid = np.flatnonzero(info["action_mask"])
        action = int(rng.choice(valid))
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        frames.append(env.render())
        cell = str(tuple(int(v) for v in obs[:3]))
        table.add_row(str(step), ACTION_NAMES[action], cell, f"{info['energy']:.2f}",
                      f"{info['battery']:.1f}", str(info["new_detections"]),
                      f"{info['detected']}/{info['goals']}", f"{reward:+.1f}",
                      info["termination"] or "")
        if terminated or truncated:
            break
    console.print(table)
    console.print(f"return {total:+.1f}; a random flight wastes battery — `windscout train` "
                  "learns a plan.")
    console.print(f"wrote {write_png(out / 'flight.png', frames[-1])}")
    console.print(f"wrote {write_gif(out / 'flight.gif', frames)}")


def _register_learning_commands() -> None:
    from windscout import cli_learn  # train, evaluate, coverage, compare

    cli_learn.register(app)
    from windscout import cli_plan  # optimum

    cli_plan.register(app)
    from windscout import cli_calibrate  # calibrate

    cli_calibrate.register(app)
    from windscout import cli_airsim  # airsim-fake

    cli_airsim.register(app)
    from windscout import cli_mission  # plan, score

    cli_mission.register(app)
    from windscout import cli_fly  # fly

    cli_fly.register(app)


_register_learning_commands()


@app.command()
def experiment(
    file: Annotated[str, typer.Argument(help="A shipped experiment name or a YAML file.")],
    out: Annotated[Path, typer.Option(help="Results folder.")] = Path("runs/experiments"),
    quick: Annotated[bool, typer.Option(help="Fewer seeds and episodes.")] = False,
    backend: Annotated[str, typer.Option(help="local (process pool) or ray.")] = "local",
    address: Annotated[str | None, typer.Option(help="Ray cluster address.")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Parallel cells.")] = None,
) -> None:
    """Run one experiment's cells (resuming: finished cells are skipped) into OUT/NAME."""
    from windscout.experiments.paper import analyse
    from windscout.experiments.runner import run_experiment
    from windscout.experiments.spec import load_experiment
    from windscout.experiments.store import ResultStore

    exp = load_experiment(file)
    with _cell_progress() as progress:
        table, report = run_experiment(exp, out, quick=quick, backend=backend, address=address,
                                       workers=workers, progress=progress)
    store = ResultStore.of(exp, out)
    section = analyse(exp, table, store, store.folder / "figures")
    _print_run(exp.name, report)
    for claim in section.claims:
        console.print(f"  {claim.statement}: paper {claim.paper}; ours {claim.ours}")
    results = out / exp.name / "results.parquet"
    if results.exists():
        console.print(f"results: {results}")
    if report.failed:
        raise typer.Exit(1)


@app.command()
def reproduce(
    out: Annotated[Path, typer.Option(help="Report folder.")] = Path("runs/reproduce"),
    quick: Annotated[bool, typer.Option(help="Same pipeline, fewer seeds and episodes "
                                        "(under a minute).")] = False,
    backend: Annotated[str, typer.Option(help="local (process pool) or ray.")] = "local",
    address: Annotated[str | None, typer.Option(help="Ray cluster address.")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Parallel cells.")] = None,
    json_file: Annotated[Path | None, typer.Option(
        "--json", help="Also write the claim table as JSON to this file (id, section, claim, "
        "paper, ours, ci_low, ci_high, unit, verdict, note per row).")] = None,
    readme: Annotated[Path | None, typer.Option(
        help="Also write the README's results section (Markdown: the verdict count and the "
        "claim table) to this file.")] = None,
) -> None:
    """Reproduce every result of the paper's section 4 and write report.md and report.html:
    for each claim the paper's number, ours with a 95 % bootstrap CI over seeds, the test
    the paper's words make, and the verdict computed from them.
    Rerunning resumes: finished cells are not recomputed, and the report is drawn from
    what they saved (agents, flights)."""
    from windscout.experiments.reproduce import reproduce as run

    with _cell_progress() as progress:
        md, html, reports, wall = run(out, quick=quick, backend=backend, workers=workers,
                                      address=address, progress=progress,
                                      json_path=json_file, readme_block=readme)
    for name, report in reports.items():
        _print_run(name, report)
    console.print(f"report: {md} (and {html}), {wall:.0f} s")
    if json_file is not None:
        console.print(f"claims: {json_file}")
    if any(r.failed for r in reports.values()):
        raise typer.Exit(1)


def _print_run(name: str, report) -> None:
    console.print(f"{name}: {len(report.ran)} cells run, {len(report.skipped)} already done"
                  + (f", [red]{len(report.failed)} failed[/]" if report.failed else ""))
    for label, why in report.rerun.items():
        console.print(f"  run again {label}: {why}")
    for label, error in report.failed.items():
        console.print(f"  [red]failed[/] {label}: {error}")


def _cell_progress():
    from contextlib import contextmanager

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    @contextmanager
    def manager():
        bars: dict[str, int] = {}
        with Progress("[progress.description]{task.description}", BarColumn(),
                      MofNCompleteColumn(), TimeElapsedColumn(), console=console) as bar:
            def update(name: str, done: int, total: int) -> None:
                if name not in bars:
                    bars[name] = bar.add_task(f"cells of {name}", total=total)
                bar.update(bars[name], completed=done, total=total)

            yield update

    return manager()




def main() -> None:
    try:
        app()
    except (WindscoutError, OSError, UnicodeDecodeError) as exc:
        message = " ".join(str(exc).split())  # one line, never wrapped
        if not isinstance(exc, WindscoutError):
            message = f"{type(exc).__name__}: {message}"
        sys.stderr.write(f"error: {message}\n")
        sys.exit(2)


if __name__ == "__main__":
    main()
