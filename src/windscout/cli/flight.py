"""The flight commands: `windscout fly agent`, `fly mission` and `fly recover`, and the
AirSim helpers `airsim-fake` and `airsim-settings` (registered by `windscout.cli.root`; the
run itself, with its journal, stops and run folder, is `windscout.flight.run`'s).

    windscout fly agent planar-5x5 --agent runs/q --backend grid --out runs/fly    every wind
    windscout fly agent planar-5x5 --agent runs/q --backend rotorpy --wind 1 --out runs/fly-r
    windscout fly agent planar-5x5 --agent runs/q --backend grid --json fly.json --out runs/fly
    windscout fly agent planar-5x5 --agent runs/q --backend rotorpy --option camera=body \
        --out DIR
    windscout fly mission runs/mission --field F.geojson --wind 6@250 --max-legs 3 \
        --out runs/mission-fly        an exported mission on rotorpy, flown vs predicted
    windscout fly recover --out runs/fly     a killed run's journal into its folder
    windscout airsim-fake planar-5x5                  serve the fake AirSim on 127.0.0.1:41451
    windscout airsim-fake exploration-630 --layout 3 --port 41452
    windscout airsim-fake planar-5x5 --response-s 0.5       a vehicle that lags and drifts
    windscout airsim-settings planar-5x5 --out ~/Documents/AirSim/settings.json

`--wind` has one meaning per subcommand: `fly agent --wind LEVEL` is a normalised level, as
in `evaluate`; `fly mission --wind S@D` a forecast, as in `plan`.

Exit codes: 0 the flights finished; 2 bad input; 3 the flight process died; 4 the vision
process died; 5 a timeout (the backend or a process did not answer); 6 the backend raised;
130 Ctrl-C; 143 SIGTERM. On a fault the flight log up to the last step flown is still written.
Every step of `fly agent` is also appended, as it is flown, to OUT.journal.jsonl beside the
folder; if the planner is killed outright (kill -9, a crash), `fly recover --out OUT` writes
the steps it finished.

The old spellings, `fly SCENARIO --agent RUN`, `fly --mission DIR` and `fly --recover --out
DIR`, still run for one release (`legacy_fly_cmd`, with every option it had) and print a
one-line deprecation warning on stderr: `FlyGroup` hands a first argument that is not a
subcommand to it.

The airsim commands are here because they serve `fly agent --backend airsim`: the fake
(`flight.airsim_fake`) speaks AirSim's msgpack-rpc, flies first-order kinematics in sim time
and renders the scenario's balls with windscout's renderer, so the flight runs from another
terminal exactly as against AirSim/Colosseum.
"""

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand, TyperGroup

from windscout.cli.common import (
    JsonOption,
    ScenarioArg,
    SetOption,
    WindOption,
    console,
    scenario_from_cli,
)
from windscout.errors import ConfigError
from windscout.flight.outputs import LOG_FILE, MISSION_LOG_FILE, SUMMARY_FILE
from windscout.mission.limits import MAX_WIND_MPS

DEPRECATED = ("warning: `windscout fly {old}` is deprecated and goes in the next release; "
              "use `windscout fly {new}`")
LEGACY_KEY = "windscout.fly.legacy"  # ctx.meta: the arguments of an old spelling

PIPELINE_HELP = """\
Fly a trained agent's greedy plan through the paper's three processes.

The planner (this process) chooses each move from the world model's state, the flight
process flies it through --backend and films its frames into shared memory, the vision
process segments, geolocates and labels them and sends the detections back to the
planner."""
AGENT_HELP = PIPELINE_HELP + """

At --wind (a normalised level, as in `evaluate`), or at every wind level the agent was
trained on. Prints evaluate's table with the energy the backend measured (flown %) beside
the predicted (energy %) and a note on why they differ; --json writes the flights as
`evaluate --json` does, with "backend" and "measured" (per flight: energy_pct, energy_wh
and energy_pct_per_step) added. Exit codes: 2 bad input or no server at the backend's
address (nothing written), 3 flight process died, 4 vision process died, 5 timeout, 6
backend error, 130 Ctrl-C, 143 SIGTERM; the log up to the last step is kept.

Every step is appended to OUT.journal.jsonl as it is flown (deleted when OUT is
written): if the planner is killed outright, `windscout fly recover --out OUT` writes
the steps it finished.

\b
Example:
    windscout fly agent planar-5x5 --agent runs/q --out runs/fly"""
LEGACY_HELP = PIPELINE_HELP + """

At --wind, or at every wind level the agent was trained on. Prints evaluate's table with
the energy the backend measured beside the predicted; --json writes the flights as
`evaluate --json` does, with "backend" and "measured" (per flight: energy_pct, energy_wh
and energy_pct_per_step) added. Exit codes: 3 flight process died, 4 vision process died,
5 timeout, 6 backend error, 130 Ctrl-C, 143 SIGTERM; the log up to the last step is
kept.

With --mission (and --field, --wind S@D): flies an exported mission's sorties on
rotorpy — take off at home, each leg to its end at the vehicle's cruise speed, from
rest to rest (the ramps and settling are in the flown energy, not in the cruise-power
prediction), in the forecast wind — and prints flown against predicted energy per
sortie; --json writes the same figures, per sortie and per leg.

Every step is appended to OUT.journal.jsonl as it is flown (deleted when OUT is
written): if the planner is killed outright, `windscout fly recover --out OUT`
writes the steps it finished.

This spelling goes in the next release: use `windscout fly agent`, `fly mission` and
`fly recover`.

\b
Example:
    windscout fly agent planar-5x5 --agent runs/q --out runs/fly"""

AgentOutOpt = Annotated[Path, typer.Option(
    "--out", help=f"Folder for {LOG_FILE} (one row per step: pose, wind, predicted and "
    f"measured energy, detections, timings), a figure per flight and {SUMMARY_FILE}; "
    "replaced as a whole when the run ends.")]
MissionOutOpt = Annotated[Path, typer.Option(
    "--out", help=f"Folder for {MISSION_LOG_FILE} (one row per leg: flown and predicted "
    f"energy) and {SUMMARY_FILE}; replaced as a whole when the run ends.")]
RecoverOutOpt = Annotated[Path, typer.Option(
    "--out", help="The --out folder of the `fly agent` run that was killed: the steps of its "
    f"journal, OUT.journal.jsonl beside it, are written into it ({LOG_FILE}, figures of its "
    f"finished flights, {SUMMARY_FILE}).")]
AgentOpt = Annotated[Path, typer.Option(
    "--agent", help="The --out folder of `windscout train` (or its agent.npz): the plan to "
    "fly.")]
AgentBackendOpt = Annotated[str, typer.Option(
    "--backend", help="What flies the vehicle: grid (the simulator itself: exactly "
    "evaluate's flight), rotorpy (a 6-DoF quadrotor in the scenario's wind) or airsim "
    "(AirSim/Colosseum), or module:Factory of your own FlightBackend.")]
MissionBackendOpt = Annotated[str, typer.Option(
    "--backend", help="What flies the mission: rotorpy (a 6-DoF quadrotor in the forecast "
    "wind; the backend that flies a mission's metric legs with a measured energy), or "
    "module:Factory of your own FlightBackend.")]
MissionArg = Annotated[Path, typer.Argument(
    help="An exported mission: a mission-sortie-N.plan, mission.plan (split into sorties as "
    "`windscout score` splits it) or the --out folder of `windscout plan` (its sortie files "
    "in order).")]
FieldOpt = Annotated[Path, typer.Option(
    "--field", help="The field GeoJSON the mission surveys (its local frame).")]
ForecastOpt = Annotated[str, typer.Option(
    "--wind", help="The forecast wind, as for `plan`: SPEED@FROM (m/s, at most "
    f"{MAX_WIND_MPS:g}; degrees it blows from; e.g. 6@250; /HEIGHT if measured at another "
    "height).")]
VehicleOpt = Annotated[str | None, typer.Option(
    "--vehicle", help="The vehicle profile the prediction uses and the vehicle's cruise "
    "speed; default rotorpy-paper-quad with --backend rotorpy (the profile `windscout "
    "calibrate` fitted to that very quadrotor, so flown vs predicted checks the model, not a "
    "different airframe).")]
MaxLegsOpt = Annotated[int | None, typer.Option(
    "--max-legs", min=1, help="Fly only the first N legs of each sortie (a real sortie is "
    "minutes of simulated flight); the output says so.")]
LayoutOpt = Annotated[int, typer.Option(help="Goal layout index.")]
SceneOpt = Annotated[bool, typer.Option(help="Also film the scene stream (slower; the "
                                        "detector reads segmentation).")]
LegTimeoutOpt = Annotated[float, typer.Option(min=0.001, help="Seconds a backend may take "
                                              "for one leg before the flight stops.")]
BackendOptionOpt = Annotated[list[str] | None, typer.Option(
    "--option", metavar="NAME=VALUE",
    help="A backend option, name=value (YAML value; repeatable).")]


class FlyGroup(TyperGroup):
    """`fly`'s subcommands, and for one release the old spellings: a first argument that is
    neither a subcommand nor --help (a scenario, --mission, --recover, --out ...) runs
    `legacy_fly_cmd` on all of them, after a one-line warning on stderr."""

    def parse_args(self, ctx: typer.Context, args: list[str]) -> list[str]:
        if args and args[0] not in self.commands and args[0] not in ctx.help_option_names:
            ctx.meta[LEGACY_KEY] = list(args)
            return []
        return super().parse_args(ctx, args)

    def invoke(self, ctx: typer.Context) -> Any:
        args = ctx.meta.pop(LEGACY_KEY, None)
        if args is None:
            return super().invoke(ctx)
        sys.stderr.write(DEPRECATED.format(**_legacy_spelling(args)) + "\n")
        command = _legacy_command()
        with command.make_context(ctx.info_name, args, parent=ctx.parent) as sub:
            return command.invoke(sub)


def _legacy_spelling(args: list[str]) -> dict[str, str]:
    """The old spelling `args` use and the subcommand that replaces it."""
    flags = {a.partition("=")[0] for a in args}
    if "--recover" in flags:
        return {"old": "--recover --out DIR", "new": "recover --out DIR"}
    if "--mission" in flags:
        return {"old": "--mission DIR", "new": "mission DIR"}
    return {"old": "SCENARIO --agent RUN", "new": "agent SCENARIO --agent RUN"}


def _legacy_command() -> TyperCommand:
    """`legacy_fly_cmd` as a click command (a one-command Typer app is that command), its
    help rendered as every other's (`cli.help.teach`)."""
    from windscout.cli.help import teach

    legacy = typer.Typer(pretty_exceptions_enable=False, add_completion=False)
    legacy.command("fly", help=LEGACY_HELP)(legacy_fly_cmd)
    return teach(typer.main.get_command(legacy))


fly_app = typer.Typer(
    cls=FlyGroup, no_args_is_help=True,
    help="Fly a plan through a flight backend: a trained agent's, an exported mission, or "
         "the steps of a killed run.\n\n"
         "`fly agent` flies a trained agent's greedy plan, `fly mission` an exported "
         "mission's sorties, `fly recover` writes the steps of a killed run from its journal. "
         "Exit codes: 0 done, 2 bad input, 3 flight process died, 4 vision process died, 5 "
         "timeout, 6 backend error, 130 Ctrl-C, 143 SIGTERM. The old spellings (fly SCENARIO "
         "--agent RUN, fly --mission DIR, fly --recover --out DIR) still run in this release, "
         "with a warning.\n\n\b\nExample:\n"
         "    windscout fly agent planar-5x5 --agent runs/q --out runs/fly")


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


@fly_app.command("agent", help=AGENT_HELP)
def agent_cmd(
    scenario: ScenarioArg,
    agent: AgentOpt,
    out: AgentOutOpt,
    backend: AgentBackendOpt = "grid",
    wind: WindOption = None,
    layout: LayoutOpt = 0,
    scene: SceneOpt = False,
    leg_timeout: LegTimeoutOpt = 60.0,
    option: BackendOptionOpt = None,
    json_: JsonOption = None,
    set_: SetOption = None,
) -> None:
    """`windscout fly agent` (its help: AGENT_HELP)."""
    from windscout.files import check_replaceable

    check_replaceable(out)  # before flying: never fly and then refuse to write, or delete
    _fly_agent(scenario, agent, out, backend, wind, layout, scene, leg_timeout, option, json_,
               set_)


@fly_app.command("mission")
def mission_cmd(
    mission: MissionArg,
    field: FieldOpt,
    wind: ForecastOpt,
    out: MissionOutOpt,
    backend: MissionBackendOpt = "rotorpy",
    vehicle: VehicleOpt = None,
    max_legs: MaxLegsOpt = None,
    option: BackendOptionOpt = None,
    json_: JsonOption = None,
) -> None:
    """Fly an exported mission's sorties on rotorpy, against `windscout score`'s prediction.

    Takes off at home and flies each leg to its end at the vehicle's cruise speed, from rest
    to rest (the ramps and settling are in the flown energy, not in the cruise-power
    prediction), in the forecast wind (S@D, as in `plan`). Prints flown against predicted
    energy per sortie and per phase; writes the per-leg log and fly.json into --out, and
    with --json the same figures, per sortie and per leg.

    \b
    Example:
        windscout fly mission runs/mission/mission-sortie-1.plan --wind 8@250 \\
            --field src/windscout/data/fields/example.geojson \\
            --max-legs 2 --out runs/mission-fly
    """
    from windscout.files import check_replaceable

    check_replaceable(out)  # before flying: never fly and then refuse to write
    _fly_mission(mission, field, wind, backend, vehicle, max_legs, out, option, json_)


@fly_app.command("recover")
def recover_cmd(out: RecoverOutOpt) -> None:
    """Write the steps of a killed `fly agent` run from its journal.

    A run killed outright (kill -9, a crash) leaves its journal, OUT.journal.jsonl, beside
    its --out folder; this writes its steps into --out: the flight log, figures of its
    finished flights and fly.json. The journal is deleted once they are written.

    \b
    Example:
        windscout fly recover --out runs/fly
    """
    from windscout.files import check_replaceable

    check_replaceable(out)
    _recover(out)


def legacy_fly_cmd(
    out: Annotated[Path, typer.Option(help=f"Folder for {LOG_FILE} (one row per step: pose, "
                                      "wind, predicted and measured energy, detections, "
                                      f"timings), a figure per flight and {SUMMARY_FILE}; "
                                      f"with --mission {MISSION_LOG_FILE} (one row per leg: "
                                      f"flown and predicted energy) and {SUMMARY_FILE}; "
                                      "replaced as a whole when the run ends.")],
    scenario: Annotated[str | None, typer.Argument(
        help="A preset name (see `windscout scenarios`) or a YAML file; not with "
             "--mission.")] = None,
    agent: Annotated[Path | None, typer.Option(
        help="The --out folder of `windscout train` (or its agent.npz): the plan to fly "
             "(not with --mission).")] = None,
    backend: Annotated[str, typer.Option(
        help="What flies the vehicle: grid (the simulator itself: exactly evaluate's "
        "flight), rotorpy (a 6-DoF quadrotor in the scenario's wind) or airsim "
        "(AirSim/Colosseum), or module:Factory of your own FlightBackend. --mission "
        "flies on rotorpy.")] = "grid",
    wind: Annotated[str | None, typer.Option(
        help="Normalised wind level w/Wmax (e.g. -1, -0.5, 0, 0.5, 1); with --mission the "
             f"forecast SPEED@FROM (m/s, at most {MAX_WIND_MPS:g}; degrees it blows from; "
             "e.g. 6@250).")
    ] = None,
    mission: Annotated[Path | None, typer.Option(
        help="Fly an exported mission instead of an agent: a mission-sortie-N.plan, "
             "mission.plan (split into sorties as `windscout score` splits it) or the --out "
             "folder of `windscout plan` (its sortie files in order), and report the energy "
             "flown against `windscout score`'s prediction per sortie and leg.")] = None,
    field: Annotated[Path | None, typer.Option(
        help="With --mission: the field GeoJSON the mission surveys (its local frame).")
    ] = None,
    vehicle: Annotated[str | None, typer.Option(
        help="With --mission: the vehicle profile the prediction uses and the vehicle's "
             "cruise speed; default rotorpy-paper-quad with --backend rotorpy (the profile "
             "`windscout calibrate` fitted to that very quadrotor, so flown vs predicted "
             "checks the model, not a different airframe).")] = None,
    max_legs: Annotated[int | None, typer.Option(
        min=1, help="With --mission: fly only the first N legs of each sortie (a real "
                    "sortie is minutes of simulated flight); the output says so.")] = None,
    layout: Annotated[int, typer.Option(help="Goal layout index.")] = 0,
    scene: Annotated[bool, typer.Option(help="Also film the scene stream (slower; the "
                                        "detector reads segmentation).")] = False,
    leg_timeout: Annotated[float, typer.Option(min=0.001, help="Seconds a backend may take "
                                               "for one leg before the flight stops.")] = 60.0,
    option: Annotated[list[str] | None, typer.Option(
        "--option", metavar="NAME=VALUE",
        help="A backend option, name=value (YAML value; repeatable).")] = None,
    recover: Annotated[bool, typer.Option(
        "--recover", help="Write the steps of a run that was killed (kill -9, a crash) "
        "from its journal, OUT.journal.jsonl, into --out (the flight log, figures of its "
        "finished flights, fly.json); takes only --out.")] = False,
    json_: JsonOption = None,
    set_: SetOption = None,
) -> None:
    """The old spellings of `windscout fly` (its help: LEGACY_HELP)."""
    from windscout.files import check_replaceable

    check_replaceable(out)  # before flying: never fly and then refuse to write, or delete
    if recover:
        if scenario is not None or agent is not None or mission is not None or set_:
            raise ConfigError("--recover takes only --out (the folder of the run that was "
                              "killed); drop SCENARIO, --agent, --mission and --set")
        _recover(out)
        return
    if mission is not None:
        if scenario is not None or agent is not None or set_:
            raise ConfigError("--mission flies a mission file, not an agent; drop SCENARIO, "
                              "--agent and --set (or drop --mission)")
        if field is None or wind is None:
            raise ConfigError("--mission needs --field FIELD.geojson and --wind SPEED@FROM "
                              "(e.g. 6@250)")
        _fly_mission(mission, field, wind, backend, vehicle, max_legs, out, option, json_)
        return
    for given, name in ((field, "--field"), (vehicle, "--vehicle"), (max_legs, "--max-legs")):
        if given is not None:
            raise ConfigError(f"{name} goes with --mission; give --mission FILE or drop {name}")
    if scenario is None or agent is None:
        raise ConfigError("give SCENARIO and --agent RUN (a trained plan to fly), or "
                          "--mission FILE --field FIELD --wind S@D (an exported mission)")
    _fly_agent(scenario, agent, out, backend, _wind_level(wind), layout, scene, leg_timeout,
               option, json_, set_)


def _wind_level(text: str | None) -> float | None:
    """The old spelling's --wind as a normalised level (agent flights)."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise ConfigError(f"--wind {text!r}: an agent flight takes a normalised wind level "
                          "(e.g. -1, 0.5, 1); S@D is for --mission") from None


def _fly_agent(scenario: str, agent: Path, out: Path, backend: str, wind: float | None,
               layout: int, scene: bool, leg_timeout: float, option: list[str] | None,
               json_: Path | None, set_: list[str] | None) -> None:
    """`windscout fly agent` (see agent_cmd): the options checked, the run flown by
    `flight.run`, its table printed."""
    from windscout.cli.common import agent_file, check_wind, optima_at, rollout_table
    from windscout.config import check_layout
    from windscout.files import json_safe, write_text
    from windscout.flight.backend import check_backend
    from windscout.flight.run import agent_flight, energy_note, fly_agent_run
    from windscout.planners.optimum import gap_pct
    from windscout.text import counted
    from windscout.world.rollout import rollouts_document

    check_wind(wind)
    options = _backend_options(option)
    check_backend(backend, options)
    cfg = scenario_from_cli(scenario, set_)
    check_layout(cfg, layout)
    path = agent_file(agent)
    flight = agent_flight(cfg, scenario, set_, path, out, backend, options, wind, layout,
                          scene, leg_timeout)
    algo, levels = flight.saved.agent.algo, flight.levels
    console.print(f"flying {algo} on {cfg.name} through the {backend} backend "
                  f"(winds {', '.join(f'{w:+g}' for w in levels)}, layout {layout}; steps "
                  f"journalled to {flight.journal})")
    run = fly_agent_run(flight)
    flights, measured, fault = run.recorder.flights, run.recorder.measured, run.fault
    best = optima_at(cfg, sorted({r.wind_level for r in flights}), layout) if flights else {}
    if flights:
        console.print(rollout_table(
            f"{algo} on {cfg.name} flown by {backend}, layout {layout}",
            [(r, "") for r in flights], best,
            flown=[m["energy_pct"] for m in measured]))
        console.print(energy_note(cfg, backend), highlight=False)
    console.print(f"wrote {out / LOG_FILE} ({counted(len(run.steps), 'step')}), "
                  f"{out / SUMMARY_FILE} and {counted(len(flights), 'figure')} in {out}")
    if json_ is not None:
        doc = rollouts_document(flights, scenario=cfg.name, wind=wind, layout=layout,
                                agent=str(path), baselines=[], optimum=[],
                                gap_pct=[gap_pct(r, best.get(float(r.wind_level)))
                                         for r in flights], backend=backend,
                                measured=measured)
        write_text(json_, json.dumps(json_safe(doc), indent=2) + "\n")
        console.print(f"wrote {json_}")
    if fault is not None:
        console.print(f"[red]stopped[/]: {fault} (exit code {fault.exit_code})")
        raise typer.Exit(fault.exit_code)


def _recover(out: Path) -> None:
    """`windscout fly recover --out OUT` (see recover_cmd)."""
    from windscout.flight.run import journal_path, recover_run
    from windscout.text import counted

    run = recover_run(out)
    if run.no_figures is not None:
        console.print(f"no figures: {run.no_figures}")
    recorder = run.recorder
    console.print(f"recovered {counted(len(recorder.rows), 'step')} ("
                  f"{counted(len(recorder.flights), 'finished flight')}) from "
                  f"{journal_path(out)} into {out / LOG_FILE} and {out / SUMMARY_FILE}")
    if recorder.cut_short:
        console.print(f"its last line was cut short ({recorder.cut_short} bytes without their "
                      "newline: the run was killed while writing it) and is left out; every "
                      "whole line is in the log")


def _fly_mission(mission: Path, field: Path, wind: str, backend: str, vehicle: str | None,
                 max_legs: int | None, out: Path, option: list[str] | None,
                 json_: Path | None) -> None:
    """`windscout fly mission` (see mission_cmd and `windscout.flight.mission_fly`)."""
    from windscout.files import write_text
    from windscout.flight.run import fly_mission_run, mission_energy_note, mission_flight
    from windscout.mission.wind import WindCase, parse_wind
    from windscout.text import counted

    winds = WindCase(parse_wind(wind))
    plan = mission_flight(mission, field, winds, backend, _backend_options(option), vehicle)
    profile = plan.profile
    scope = ("every leg" if max_legs is None
             else f"the first {counted(max_legs, 'leg')} of each sortie")
    console.print(f"flying {counted(len(plan.files), 'mission file')} from {mission} on "
                  f"{backend} ({profile.name}, wind {winds.wind.label()}): {scope}",
                  highlight=False)

    def progress(leg) -> None:
        console.print(f"  sortie {leg.sortie} leg {leg.leg} ({leg.kind}, "
                      f"{leg.distance_m:.0f} m): flown {leg.flown_wh:.3f} Wh, predicted "
                      f"{leg.predicted_wh:.3f} Wh", highlight=False)

    flown = fly_mission_run(plan, max_legs, out, progress)
    doc = flown.doc
    console.print(_sortie_table(doc, f"{mission.name} flown by {backend} ({profile.name}, "
                                     f"wind {winds.wind.label()}; {scope})"))
    for line in mission_energy_note(plan, field, wind, vehicle):
        console.print(line, highlight=False)
    console.print(_phase_table(doc))
    for s in doc["sorties"]:
        if s["reserve_left_wh"] is not None:
            console.print(f"sortie {s['sortie']} landed with {s['reserve_left_wh']:.2f} Wh of "
                          f"{doc['battery_wh']:.1f} left (its reserve {doc['reserve_wh']:.2f} Wh)",
                          highlight=False)
    console.print(f"wrote {out / MISSION_LOG_FILE} ({counted(len(flown.legs), 'leg')}) and "
                  f"{out / SUMMARY_FILE} in {flown.flight.wall_s:.0f} s", highlight=False)
    if json_ is not None:
        write_text(json_, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        console.print(f"wrote {json_}")


def _sortie_table(doc: dict, title: str):
    """Flown against predicted energy per sortie (`mission_fly.flight_document`'s)."""
    from rich.table import Table

    table = Table(title=title)
    for col in ("sortie", "file", "legs flown", "predicted Wh", "flown Wh", "flown/predicted",
                "score Wh"):
        table.add_column(col, justify="right")
    for s in doc["sorties"]:
        ratio = s["flown_over_predicted"]
        table.add_row(str(s["sortie"]), s["file"], f"{s['legs_flown']}/{s['legs_total']}",
                      f"{s['predicted_wh']:.3f}", f"{s['flown_wh']:.3f}",
                      "-" if ratio is None else f"{ratio:.3f}",
                      f"{s['sortie_predicted_wh']:.2f}")  # as score prints its energy Wh
    return table


def _phase_table(doc: dict):
    """Flown against predicted energy and time per phase, summed over the sorties flown."""
    from rich.table import Table

    kinds = Table(title="per phase (legs of each kind, summed over the sorties flown)")
    for col in ("phase", "legs", "predicted Wh", "flown Wh", "flown/predicted",
                "predicted s", "flown s"):
        kinds.add_column(col, justify="right")
    totals: dict[str, list[float]] = {}
    for s in doc["sorties"]:
        for k in s["phases"]:
            t = totals.setdefault(k["kind"], [0, 0.0, 0.0, 0.0, 0.0])
            t[0] += k["legs"]
            t[1] += k["predicted_wh"] or 0.0
            t[2] += k["flown_wh"] or 0.0
            t[3] += k["predicted_s"] or 0.0
            t[4] += k["flown_s"] or 0.0
    for kind, (n, pred, got, ps, fs) in totals.items():
        kinds.add_row(kind, str(n), f"{pred:.3f}", f"{got:.3f}",
                      f"{got / pred:.3f}" if pred > 0 else "-", f"{ps:.0f}", f"{fs:.0f}")
    return kinds


def airsim_fake_cmd(
    scenario: ScenarioArg,
    layout: Annotated[int, typer.Option(min=0, help="Goal layout index the fake renders.")] = 0,
    port: Annotated[int, typer.Option(
        min=1, max=65535, help="Loopback port to serve on (AirSim's is 41451).")] = 41451,
    response_s: Annotated[float, typer.Option(
        "--response-s", min=0.0, help="The vehicle's velocity time constant in seconds: 0 "
        "flies the commanded lines exactly, 0.5 lags, cuts corners and overshoots a little "
        "(frames off the plan's poses, energy off the grid's).")] = 0.0,
    set_: SetOption = None,
) -> None:
    """Serve a fake AirSim/Colosseum on 127.0.0.1 for `fly agent --backend airsim`.

    The scenario's balls, rendered by windscout's renderer, under a vehicle that flies the
    commanded paths in sim time (AirSim's clock paused and stepped), so a flight runs from
    another terminal exactly as against AirSim. Writes nothing; Ctrl-C stops it.

    \b
    Example:
        windscout airsim-fake planar-5x5 --port 41451
    """
    from windscout.config import check_layout
    from windscout.flight.airsim_fake import FakeAirSim

    cfg = scenario_from_cli(scenario, set_)
    check_layout(cfg, layout)
    fake = FakeAirSim(cfg, layout, port=port, response_s=response_s).start()
    console.print(f"fake AirSim for {cfg.name} (layout {layout}) on 127.0.0.1:{fake.port};"
                  " Ctrl-C stops it")
    try:
        fake.serve_forever()
    except KeyboardInterrupt:
        console.print("stopped")


def airsim_settings_cmd(
    scenario: ScenarioArg,
    out: Annotated[Path | None, typer.Option(
        help="Write the settings here (e.g. ~/Documents/AirSim/settings.json); default: "
        "print them.")] = None,
    vehicle_name: Annotated[str, typer.Option(help="The vehicle's name in AirSim.")] = "drone",
    camera_name: Annotated[str, typer.Option(
        help="The downward camera's name (the backend's camera_name).")] = "bottom_center",
    set_: SetOption = None,
) -> None:
    """Write AirSim's settings.json for `fly agent --backend airsim` on SCENARIO.

    A SimpleFlight multirotor, the steppable clock the backend steps, and a downward,
    gimbal-stabilised camera whose Scene, DepthPerspective and Segmentation streams have the
    scenario's camera size and field of view (docs/model.md §3). Printed, or written to
    --out.

    \b
    Example:
        windscout airsim-settings planar-5x5 --out runs/airsim/settings.json
    """
    from windscout.files import write_text
    from windscout.flight.airsim_backend import airsim_settings

    cfg = scenario_from_cli(scenario, set_)
    text = json.dumps(airsim_settings(cfg, vehicle_name, camera_name), indent=2) + "\n"
    if out is None:
        typer.echo(text, nl=False)
        return
    write_text(out, text)
    console.print(f"wrote {out}")


def register(app: typer.Typer) -> None:
    """Add airsim-fake, airsim-settings and the `fly` group to the `windscout` app."""
    app.command("airsim-fake")(airsim_fake_cmd)
    app.command("airsim-settings")(airsim_settings_cmd)
    app.add_typer(fly_app, name="fly")
