"""The scenario commands of the `windscout` CLI: a first look at the presets (registered by
`windscout.cli.root`).

    windscout scenarios                      list the presets with their sizes
    windscout show planar-5x5                the resolved config as YAML
    windscout render planar-5x5 --out DIR    the map and the three camera streams as PNG
    windscout render planar-5x5 --gif        and an animated greedy flight (trains one first)
    windscout demo --out DIR                 render a scenario and fly a short random episode
"""

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from windscout.cli.common import ScenarioArg, SetOption, console, scenario_from_cli

# render --gif's own training default (not `train`'s): a short run at one wind, episodic ε
GIF_EPISODES = 300


def scenarios_cmd() -> None:
    """List the scenario presets with their sizes.

    One row per preset (grid, cells, actions, field size, goals, charger), with what each
    is for; a preset's name is the SCENARIO argument of every other command. Writes nothing.

    \b
    Example:
        windscout scenarios
    """
    from windscout.config import load_scenario, preset_names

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


def show_cmd(scenario: ScenarioArg, set_: SetOption = None) -> None:
    """Print the resolved config (preset + overrides + defaults) as YAML.

    Every value the commands will use, with the --set overrides applied: save it, edit it
    and pass the file as SCENARIO. Writes nothing.

    \b
    Example:
        windscout show planar-5x5 --set wind.max_mps=10
    """
    from windscout.config import scenario_to_yaml

    cfg = scenario_from_cli(scenario, set_)
    sys.stdout.write(scenario_to_yaml(cfg))


def render_cmd(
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
    """Render the map and what the camera sees, as PNG.

    Writes into --out the map and the segmentation, depth and scene streams (with the
    detector's boxes) at the start cell and above the first goals; with --gif also
    flight.gif, an animated greedy flight (of --agent, or of an agent trained first).

    \b
    Example:
        windscout render planar-5x5 --out runs/render
    """
    from windscout.config import check_wind_level
    from windscout.viz import flight_gif, render_scenario

    check_wind_level(wind)
    cfg = scenario_from_cli(scenario, set_)
    written = render_scenario(cfg, out, wind)
    if gif:
        if agent is not None:
            from windscout.agents.evaluate import check_agent_fits
            from windscout.agents.io import load_agent

            learner = load_agent(agent).agent
            check_agent_fits(learner, cfg)
        else:
            from windscout.agents.training import TrainSettings, train
            from windscout.text import counted

            console.print(f"training a Q-learning agent for {counted(episodes, 'episode')} at "
                          f"w/Wmax {wind:+g} (pass --agent DIR to use yours)")
            learner = train(cfg, TrainSettings(episodes=episodes, wind=wind,
                                               schedule="episodic")).agent
        from windscout.agents.evaluate import evaluate

        flight = evaluate(learner, cfg, wind, live=False)
        written.append(flight_gif(cfg, flight, out / "flight.gif"))
    for path in written:
        console.print(f"wrote {path}")


def demo_cmd(
    scenario: ScenarioArg = "planar-5x5",
    out: Annotated[Path, typer.Option(help="Folder for the pictures.")] = Path("runs/demo"),
    wind: Annotated[float, typer.Option(help="Normalised wind level w/Wmax.")] = 1.0,
    seed: Annotated[int, typer.Option(help="Seed of the random flight.")] = 0,
    steps: Annotated[int, typer.Option(min=1, help="At most this many steps.")] = 30,
    set_: SetOption = None,
) -> None:
    """A first look: render a scenario, then fly a short random episode.

    The episode runs through the Gymnasium environment; each step is printed (action, cell,
    energy, battery, goals found, reward), and --out gets the rendered streams,
    flight.png and flight.gif.

    \b
    Example:
        windscout demo planar-5x5 --out runs/demo
    """
    import numpy as np

    from windscout.config import check_seed, check_wind_level
    from windscout.env import SurveyEnv
    from windscout.files import write_gif, write_png
    from windscout.viz import render_scenario
    from windscout.world.grid import ACTION_NAMES

    check_wind_level(wind)
    check_seed(seed)
    cfg = scenario_from_cli(scenario, set_)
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


COMMANDS = {"scenarios": scenarios_cmd, "show": show_cmd, "render": render_cmd,
            "demo": demo_cmd}


def register(app: typer.Typer) -> None:
    """Add this module's COMMANDS to the `windscout` app."""
    for name, command in COMMANDS.items():
        app.command(name)(command)
