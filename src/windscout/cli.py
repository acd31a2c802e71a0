"""The `windscout` command line.

    windscout scenarios                      list the presets with their sizes
    windscout show planar-5x5                the resolved config as YAML
    windscout render planar-5x5 --out DIR    the map and the three camera streams as PNG
    windscout demo --out DIR                 render a scenario and fly a short random episode

Every command takes `--set key=value` overrides (values are YAML: `--set world.start=[2,2,0]`).
Bad input gets a one-line error and exit code 2; Ctrl-C (SIGINT) exits 130 and SIGTERM 143,
with one line, keeping the work already finished (checkpoints, finished cells).
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.table import Table
from typer.exceptions import TyperException

from windscout.cli_options import (
    AddressOption,
    BackendOption,
    ScenarioArg,
    SetOption,
    check_ray_address,
    console,
    run_identity,
    scenario_from_cli,
)
from windscout.config import (
    check_seed,
    check_wind_level,
    load_scenario,
    preset_names,
    scenario_to_yaml,
)
from windscout.errors import WindscoutError
from windscout.files import out_lock

app = typer.Typer(
    help="windscout: energy-aware visual exploration with drones (wind, drag-based energy, "
    "a camera and detector, RL flight planning). Start with `windscout scenarios`, then "
    "`windscout render planar-5x5 --out runs/render`.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
_scenario = scenario_from_cli


def _version(given: bool) -> None:
    if given:
        from windscout import __version__

        console.print(f"windscout {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _options(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True,
        help="Print the version and exit.")] = False) -> None:
    """windscout: energy-aware visual exploration with drones (wind, drag-based energy, a
    camera and detector, RL flight planning). Start with `windscout scenarios`, then
    `windscout render planar-5x5 --out runs/render`."""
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
    wind: Annotated[float, typer.Option(help="Normalised wind level w/Wmax.")] = 1.0,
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
    check_seed(seed)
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
    from windscout import cli_energy  # energy fit, energy check

    cli_energy.register(app)


_register_learning_commands()


@app.command()
def experiment(
    file: Annotated[str, typer.Argument(help="A shipped experiment name or a YAML file.")],
    out: Annotated[Path, typer.Option(help="Results folder.")] = Path("runs/experiments"),
    quick: Annotated[bool, typer.Option(help="Fewer seeds and episodes.")] = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Parallel cells.")] = None,
) -> None:
    """Run one experiment's cells (resuming: finished cells are skipped) into OUT/NAME.

    FILE is a shipped experiment (planar, sparse, altitude-paths, altitude, exploration) or
    your own YAML; see "Experiment files" in the README for the keys and an example."""
    from windscout.experiments.analyses.sections import analyse
    from windscout.experiments.runner import run_experiment
    from windscout.experiments.spec import load_experiment
    from windscout.experiments.store import ResultStore

    exp = load_experiment(file)
    _check_backend(backend, address, workers)
    store = ResultStore.of(exp, out)
    with out_lock(store.folder, f"experiment {file}", run_identity(exp.name, quick)):
        with _cell_progress() as progress:
            table, report = run_experiment(exp, out, quick=quick, backend=backend,
                                           address=address, workers=workers,
                                           progress=progress)
        section = analyse(exp, table, store, store.folder / "figures")
    _print_run(exp.name, report)
    for claim in section.claims:
        console.print(f"  {claim.statement}: paper {claim.paper}; ours {claim.ours}")
    results = out / exp.name / "results.parquet"
    if len(table) and not section.claims:
        _print_summary(table)
    if results.exists():
        console.print(f"results: {results}")
    if report.failed:
        raise typer.Exit(1)


@app.command()
def reproduce(
    out: Annotated[Path, typer.Option(help="Report folder.")] = Path("runs/reproduce"),
    quick: Annotated[bool, typer.Option(help="Same pipeline, fewer seeds and episodes "
                                        "(under a minute).")] = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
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

    _check_backend(backend, address, workers)
    with out_lock(out, "reproduce", run_identity("reproduce", quick)), \
            _cell_progress() as progress:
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


def _check_backend(backend: str, address: str | None, workers: int | None) -> None:
    """Refuse a backend or Ray address that cannot run, before any work; announce a local
    Ray instance."""
    from windscout.experiments.runner import default_workers

    if backend not in ("local", "ray"):
        raise WindscoutError(f"--backend {backend!r}: allowed are local and ray")
    if address is not None and backend != "ray":
        raise WindscoutError("--address has no effect with --backend local; add --backend ray "
                             "or leave --address out")
    if backend == "ray":
        if address is not None:
            check_ray_address(address)
        else:
            console.print(f"starting a local Ray instance ({workers or default_workers()} "
                          "workers); pass --address HOST:PORT to use a cluster")


def _print_summary(table) -> None:
    """The finished cells' flights, per variant, algorithm and record kind: for experiments
    whose analysis prints no claims (`analysis: none`)."""
    flights = table[table["record"] != "episode"]
    if not len(flights):
        return
    summary = flights.groupby(["variant", "algo", "record"], sort=False).agg(
        flights=("return", "size"), mean_return=("return", "mean"),
        mean_found=("detected", "mean"), mean_energy=("energy", "mean"))
    out = Table(title="mean over seeds and winds of each variant's flights")
    for col in ("variant", "algo", "flight", "flights", "return", "found", "energy %"):
        out.add_column(col, justify="left" if col in ("variant", "algo", "flight") else "right")
    for (variant, algo, record), row in summary.iterrows():
        out.add_row(str(variant), str(algo), str(record), str(int(row["flights"])),
                    f"{row['mean_return']:+.1f}", f"{row['mean_found']:.2f}",
                    f"{row['mean_energy']:.1f}")
    console.print(out)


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




class Terminated(BaseException):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt (not an Exception,
    so no `except Exception` swallows it)."""


def _terminate(signum: int, frame) -> None:
    raise Terminated


STOPPED = ("the work already finished is kept (checkpoints, finished cells); run the same "
           "command again (train: with --resume) to continue")


def run(argv: list[str] | None = None) -> int:
    """Run the CLI on `argv` (default: the process's arguments) and return the exit code:
    0 done, 1 failed cells, 2 bad input (one line on stderr: "error: ..."), 130 Ctrl-C,
    143 SIGTERM; a command's own codes (`fly`: 3-6) pass through."""
    args = list(sys.argv[1:] if argv is None else argv)
    command = typer.main.get_command(app)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        _check_empty_values(args)
        with command.make_context("windscout", args) as ctx:
            command.invoke(ctx)
        return 0
    except typer.Exit as exc:
        return exc.exit_code
    except TyperException as exc:  # click's usage errors, one line instead of a usage box
        if type(exc).__name__ == "NoArgsIsHelpError":
            exc.show()
            return 0
        ctx = getattr(exc, "ctx", None)
        where = ctx.command_path if ctx is not None else "windscout"
        return _error(f"{exc.format_message()} (see `{where} --help`)")
    except (WindscoutError, OSError, UnicodeDecodeError) as exc:
        message = str(exc)
        if not isinstance(exc, WindscoutError):
            message = f"{type(exc).__name__}: {message}"
        return _error(message)
    except (KeyboardInterrupt, typer.Abort):
        return _error(f"interrupted (Ctrl-C); {STOPPED}", 130)
    except Terminated:
        return _error(f"terminated (SIGTERM); {STOPPED}", 143)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _error(message: str, code: int = 2) -> int:
    console.file.flush()
    sys.stderr.write(f"error: {' '.join(message.split())}\n")  # one line, never wrapped
    return code


def _check_empty_values(args: list[str]) -> None:
    """An option given an empty value (`--out ''`, `--json=`) is refused before parsing:
    an empty path would silently mean the current folder."""
    for n, arg in enumerate(args):
        if arg == "--":
            return
        name, eq, value = arg.partition("=")
        if not name.startswith("--"):
            continue
        if (eq and not value.strip()) or (not eq and n + 1 < len(args)
                                           and args[n + 1].strip() == ""
                                           and not args[n + 1]):
            raise WindscoutError(f"{name} '': an empty value; give one (see `windscout "
                                 "--help`)")


def main() -> None:
    sys.exit(run())


if __name__ == "__main__":
    main()
