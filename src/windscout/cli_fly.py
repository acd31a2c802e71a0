"""`windscout fly`: a trained plan flown through the three-process pipeline (registered by
`windscout.cli`).

    windscout fly planar-5x5 --agent runs/q --backend grid --out runs/fly       every wind
    windscout fly planar-5x5 --agent runs/q --backend rotorpy --wind 1 --out runs/fly-r
    windscout fly planar-5x5 --agent runs/q --backend grid --json fly.json --out runs/fly

Exit codes: 0 the flights finished; 2 bad input; 3 the flight process died; 4 the vision
process died; 5 a timeout (the backend or a process did not answer); 6 the backend raised;
130 Ctrl-C; 143 SIGTERM. On a fault the flight log up to the last step flown is still written.
"""

from __future__ import annotations

import json
import signal
from pathlib import Path
from typing import Annotated, Any

import typer

from windscout.cli_options import JsonOption, ScenarioArg, SetOption, WindOption, console
from windscout.errors import ConfigError

LOG_FILE = "flight.parquet"
SUMMARY_FILE = "fly.json"


def _backend_options(items: list[str] | None) -> dict[str, Any]:
    """`--option key=value` items as keyword options of the backend (values read as YAML)."""
    import yaml

    options: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip().isidentifier():
            raise ConfigError(f"--option {item!r}: expected name=value, e.g. "
                              "--option camera=body")
        try:
            options[key.strip()] = yaml.safe_load(raw)
        except yaml.YAMLError:
            raise ConfigError(f"--option {item!r}: the value is not valid YAML") from None
    return options


class _Terminated(BaseException):
    """SIGTERM during a flight: stop as on Ctrl-C (not an Exception, so nothing swallows it)."""


def _terminate(signum: int, frame: Any) -> None:
    raise _Terminated


def fly_cmd(
    scenario: ScenarioArg,
    agent: Annotated[Path, typer.Option(help="The --out folder of `windscout train` (or its "
                                        "agent.npz): the plan to fly.")],
    out: Annotated[Path, typer.Option(help=f"Folder for {LOG_FILE} (one row per step: pose, "
                                      "wind, predicted and measured energy, detections, "
                                      f"timings), a figure per flight and {SUMMARY_FILE}; "
                                      "replaced as a whole when the run ends.")],
    backend: Annotated[str, typer.Option(
        help="What flies the vehicle: grid (the simulator itself: exactly evaluate's "
        "flight), rotorpy (a 6-DoF quadrotor in the scenario's wind) or airsim "
        "(AirSim/Colosseum), or module:Factory of your own FlightBackend.")] = "grid",
    wind: WindOption = None,
    layout: Annotated[int, typer.Option(help="Goal layout index.")] = 0,
    scene: Annotated[bool, typer.Option(help="Also film the scene stream (slower; the "
                                        "detector reads segmentation).")] = False,
    leg_timeout: Annotated[float, typer.Option(min=0.001, help="Seconds a backend may take "
                                               "for one leg before the flight stops.")] = 60.0,
    option: Annotated[list[str] | None, typer.Option(
        "--option", help="A backend option, name=value (YAML value; repeatable).")] = None,
    json_: JsonOption = None,
    set_: SetOption = None,
) -> None:
    """Fly a trained agent's greedy plan through the paper's three processes: the planner
    (this process) chooses each move from the world model's state, the flight process flies
    it through --backend and films its frames into shared memory, the vision process
    segments, geolocates and labels them and sends the detections back to the planner.

    At --wind, or at every wind level the agent was trained on. Prints evaluate's table with
    the energy the backend measured beside the predicted; --json writes the flights as
    `evaluate --json` does, with "backend" and "measured" (per flight: energy_pct, energy_wh
    and energy_pct_per_step) added. Exit codes: 3 flight process died, 4 vision process died,
    5 timeout, 6 backend error, 130 Ctrl-C, 143 SIGTERM; the log up to the last step is
    kept."""
    from windscout.agents.evaluate import check_agent_fits, json_safe
    from windscout.agents.io import load_agent
    from windscout.agents.training import training_levels
    from windscout.cli_learn import _agent_file, _check_wind, _rollout_table, _scenario
    from windscout.files import folder_writer, write_text
    from windscout.flight.log import FlightRecorder, flight_figure
    from windscout.flight.pipeline import (
        EXIT_INTERRUPTED,
        EXIT_TERMINATED,
        FlightFault,
        FlightPipeline,
        check_backend_name,
    )
    from windscout.flight.planner import fly_agent
    from windscout.world.rollout import rollouts_document

    _check_wind(wind)
    if layout < 0:
        raise ConfigError(f"--layout {layout}: must be >= 0")
    check_backend_name(backend)
    options = _backend_options(option)
    cfg = _scenario(scenario, set_)
    path = _agent_file(agent)
    saved = load_agent(path)
    check_agent_fits(saved.agent, cfg)
    levels = [wind] if wind is not None else list(
        training_levels(saved.cfg, saved.settings.get("wind")))
    streams = ("segmentation", "scene") if scene else ("segmentation",)
    recorder = FlightRecorder()
    fault: FlightFault | None = None
    pipe = FlightPipeline(cfg, backend, options, streams, leg_timeout_s=leg_timeout)
    console.print(f"flying {saved.agent.algo} on {cfg.name} through the {backend} backend "
                  f"(winds {', '.join(f'{w:+g}' for w in levels)}, layout {layout})")
    with folder_writer(out) as tmp:
        previous = signal.signal(signal.SIGTERM, _terminate)
        try:
            with pipe:
                for w in levels:
                    fly_agent(saved.agent, cfg, w, layout, pipe, recorder)
        except FlightFault as exc:
            fault = exc
        except KeyboardInterrupt:
            fault = FlightFault(EXIT_INTERRUPTED, "interrupted (Ctrl-C); the processes were "
                                "stopped and the log kept up to the last step")
        except _Terminated:
            fault = FlightFault(EXIT_TERMINATED, "terminated (SIGTERM); the processes were "
                                "stopped and the log kept up to the last step")
        finally:
            signal.signal(signal.SIGTERM, previous)
        recorder.write(tmp / LOG_FILE)
        steps = recorder.frame()
        for n, flight in enumerate(recorder.flights):
            flight_figure(tmp / f"flight_{n}_w{flight.wind_level:+g}.png", cfg, flight,
                          steps[steps["flight"] == n], backend)
        summary = {"scenario": cfg.name, "agent": str(path), "backend": backend,
                   "layout": layout, "winds": levels, "flights": len(recorder.flights),
                   "steps": len(steps), "stale_replies": pipe.stale,
                   "exit_code": 0 if fault is None else fault.exit_code,
                   "fault": None if fault is None else str(fault)}
        write_text(tmp / SUMMARY_FILE, json.dumps(json_safe(summary), indent=2) + "\n")
    flights = recorder.flights
    if flights:
        rows = [(r, f"flown {m['energy_pct']:.1f} %")
                for r, m in zip(flights, recorder.measured)]
        console.print(_rollout_table(f"{saved.agent.algo} on {cfg.name} flown by {backend}, "
                                     f"layout {layout}", rows))
    console.print(f"wrote {out / LOG_FILE} ({len(steps)} steps), {out / SUMMARY_FILE} and "
                  f"{len(flights)} figure(s) in {out}")
    if json_ is not None:
        doc = rollouts_document(flights, scenario=cfg.name, wind=wind, layout=layout,
                                agent=str(path), baselines=[], optimum=[],
                                gap_pct=[None] * len(flights), backend=backend,
                                measured=recorder.measured)
        write_text(json_, json.dumps(json_safe(doc), indent=2) + "\n")
        console.print(f"wrote {json_}")
    if fault is not None:
        console.print(f"[red]stopped[/]: {fault} (exit code {fault.exit_code})")
        raise typer.Exit(fault.exit_code)


def register(app: typer.Typer) -> None:
    """Add fly to the `windscout` app."""
    app.command("fly")(fly_cmd)
