"""`windscout fly`: a trained plan flown through the three-process pipeline (registered by
`windscout.cli`).

    windscout fly planar-5x5 --agent runs/q --backend grid --out runs/fly       every wind
    windscout fly planar-5x5 --agent runs/q --backend rotorpy --wind 1 --out runs/fly-r
    windscout fly planar-5x5 --agent runs/q --backend grid --json fly.json --out runs/fly
    windscout fly planar-5x5 --agent runs/q --backend rotorpy --option camera=body --out DIR
    windscout fly --mission runs/mission --field F.geojson --wind 6@250 --backend rotorpy \
        --max-legs 3 --out runs/mission-fly        an exported mission, flown vs predicted

Exit codes: 0 the flights finished; 2 bad input; 3 the flight process died; 4 the vision
process died; 5 a timeout (the backend or a process did not answer); 6 the backend raised;
130 Ctrl-C; 143 SIGTERM. On a fault the flight log up to the last step flown is still written.

Every step is also appended, as it is flown, to OUT.journal.jsonl beside the folder (see
`flight.log`); the run deletes it when OUT is written. If the planner is killed outright
(kill -9, a crash), the journal keeps every finished step:

    windscout fly --recover --out runs/fly      the journal's steps into runs/fly
"""

from __future__ import annotations

import json
import signal
from pathlib import Path
from typing import Annotated, Any

import typer

from windscout.cli_options import JsonOption, SetOption, console
from windscout.config import check_layout
from windscout.errors import ConfigError
from windscout.mission.wind import MAX_WIND_MPS

LOG_FILE = "flight.parquet"
SUMMARY_FILE = "fly.json"
MISSION_LOG_FILE = "mission-legs.parquet"
JOURNAL_SUFFIX = ".journal.jsonl"


def journal_path(out: Path) -> Path:
    """Where a run into `out` journals its steps as they are flown: `OUT.journal.jsonl`
    beside the folder (the folder itself is written whole when the run ends)."""
    return out.parent / f"{out.name}{JOURNAL_SUFFIX}"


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
        "--option", help="A backend option, name=value (YAML value; repeatable).")] = None,
    recover: Annotated[bool, typer.Option(
        "--recover", help="Write the steps of a run that was killed (kill -9, a crash) "
        "from its journal, OUT.journal.jsonl, into --out (the flight log, figures of its "
        "finished flights, fly.json); takes only --out.")] = False,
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
    kept.

    With --mission (and --field, --wind S@D): flies an exported mission's sorties on
    rotorpy — take off at home, each leg to its end at the vehicle's cruise speed, from
    rest to rest (the ramps and settling are in the flown energy, not in the cruise-power
    prediction), in the forecast wind — and prints flown against predicted energy per
    sortie; --json writes the same figures, per sortie and per leg.

    Every step is appended to OUT.journal.jsonl as it is flown (deleted when OUT is
    written): if the planner is killed outright, `windscout fly --recover --out OUT`
    writes the steps it finished."""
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
    """--wind as a normalised level (agent flights)."""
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
    """`windscout fly SCENARIO --agent RUN` (see fly_cmd)."""
    from windscout.agents.evaluate import check_agent_fits, json_safe
    from windscout.agents.io import load_agent
    from windscout.agents.schedules import training_levels
    from windscout.cli_learn import _agent_file, _check_wind, _rollout_table, _scenario
    from windscout.files import write_text
    from windscout.flight.backend import check_backend
    from windscout.flight.log import FlightRecorder
    from windscout.flight.pipeline import (
        EXIT_INTERRUPTED,
        EXIT_TERMINATED,
        FlightFault,
        FlightPipeline,
    )
    from windscout.flight.planner import fly_agent
    from windscout.world.rollout import rollouts_document

    _check_wind(wind)
    options = _backend_options(option)
    check_backend(backend, options)
    cfg = _scenario(scenario, set_)
    check_layout(cfg, layout)
    path = _agent_file(agent)
    saved = load_agent(path)
    check_agent_fits(saved.agent, cfg)
    levels = [wind] if wind is not None else list(
        training_levels(saved.cfg, saved.settings.get("wind")))
    streams = ("segmentation", "scene") if scene else ("segmentation",)
    journal = journal_path(out)
    if journal.exists():
        raise ConfigError(f"{journal} holds the steps of a fly run into {out} that did not "
                          f"finish; write them into {out} with `windscout fly --recover --out "
                          f"{out}` (or delete the file), then fly again")
    pipe = FlightPipeline(cfg, backend, options, streams, leg_timeout_s=leg_timeout)
    out.parent.mkdir(parents=True, exist_ok=True)
    recorder = FlightRecorder(journal, meta={
        "scenario": scenario, "set": list(set_ or []), "agent": str(path), "backend": backend,
        "layout": layout, "winds": levels})
    fault: FlightFault | None = None
    console.print(f"flying {saved.agent.algo} on {cfg.name} through the {backend} backend "
                  f"(winds {', '.join(f'{w:+g}' for w in levels)}, layout {layout}; steps "
                  f"journalled to {journal})")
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
    except BaseException:
        if not recorder.rows:  # nothing flown: no journal to recover
            recorder.discard()
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
        recorder.close()
    summary = {"scenario": cfg.name, "agent": str(path), "backend": backend,
               "layout": layout, "winds": levels, "flights": len(recorder.flights),
               "steps": len(recorder.rows), "stale_replies": pipe.stale,
               "exit_code": 0 if fault is None else fault.exit_code,
               "fault": None if fault is None else str(fault)}
    steps = _write_run(out, cfg, recorder, backend, summary)
    recorder.discard()  # its steps are in OUT now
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


def _write_run(out: Path, cfg: Any, recorder: Any, backend: str, summary: dict) -> Any:
    """The run's folder, written whole: the flight log, a figure per finished flight (when
    `cfg`, the scenario, is given) and the summary. Returns the log's table."""
    from windscout.agents.evaluate import json_safe
    from windscout.files import folder_writer, write_text
    from windscout.flight.log import flight_figure

    steps = recorder.frame()
    with folder_writer(out) as tmp:
        recorder.write(tmp / LOG_FILE)
        if cfg is not None:
            for n, flight in enumerate(recorder.flights):
                flight_figure(tmp / f"flight_{n}_w{flight.wind_level:+g}.png", cfg, flight,
                              steps[steps["flight"] == n], backend)
        write_text(tmp / SUMMARY_FILE, json.dumps(json_safe(summary), indent=2) + "\n")
    return steps


def _recover(out: Path) -> None:
    """`windscout fly --recover --out OUT`: the journal of a killed run into OUT."""
    from windscout.cli_learn import _scenario
    from windscout.errors import WindscoutError
    from windscout.flight.log import FlightRecorder

    journal = journal_path(out)
    recorder = FlightRecorder.from_journal(journal)
    meta = recorder.meta
    try:
        cfg = _scenario(meta["scenario"], meta.get("set") or None)
    except (WindscoutError, KeyError, TypeError) as exc:
        cfg = None  # the figures need the scenario; the log does not
        console.print(f"no figures: the run's scenario does not load ({exc})")
    finished = len(recorder.flights)
    summary = {"scenario": cfg.name if cfg is not None else meta.get("scenario"),
               "agent": meta.get("agent"), "backend": meta.get("backend"),
               "layout": meta.get("layout"), "winds": meta.get("winds"),
               "flights": finished, "steps": len(recorder.rows), "stale_replies": None,
               "exit_code": None, "recovered": True,
               "fault": "the run stopped without finishing (the planner was killed, or the "
                        f"machine stopped); its steps were recovered from {journal.name}"}
    _write_run(out, cfg, recorder, str(meta.get("backend")), summary)
    journal.unlink()
    console.print(f"recovered {len(recorder.rows)} steps ({finished} finished flight(s)) from "
                  f"{journal} into {out / LOG_FILE} and {out / SUMMARY_FILE}")
    if recorder.cut_short:
        console.print(f"its last line was cut short ({recorder.cut_short} bytes without their "
                      "newline: the run was killed while writing it) and is left out; every "
                      "whole line is in the log")


def _fly_mission(mission: Path, field: Path | None, wind: str | None, backend: str,
                 vehicle: str | None, max_legs: int | None, out: Path,
                 option: list[str] | None, json_: Path | None) -> None:
    """`windscout fly --mission` (see fly_cmd and `windscout.flight.mission_fly`)."""
    from rich.table import Table

    from windscout.cli_mission import _home_of
    from windscout.files import atomic_write, folder_writer, write_text
    from windscout.flight.mission_fly import (
        check_mission_backend,
        flight_document,
        fly_mission,
        legs_frame,
        mission_files,
    )
    from windscout.mission.field import load_field
    from windscout.mission.wind import WindCase, parse_wind
    from windscout.physics.vehicle import load_vehicle

    if field is None or wind is None:
        raise ConfigError("--mission needs --field FIELD.geojson and --wind SPEED@FROM "
                          "(e.g. 6@250)")
    winds = WindCase(parse_wind(wind))
    options = _backend_options(option)
    check_mission_backend(backend, options)
    profile = load_vehicle(vehicle if vehicle is not None else
                           ("rotorpy-paper-quad" if backend == "rotorpy" else None))
    files = mission_files(mission)
    area = load_field(field, home=_home_of(files[0]))
    scope = "every leg" if max_legs is None else f"the first {max_legs} legs of each sortie"
    console.print(f"flying {len(files)} mission file(s) from {mission} on {backend} "
                  f"({profile.name}, wind "
                  f"{winds.wind.label()}): {scope}", highlight=False)

    def progress(leg) -> None:
        console.print(f"  sortie {leg.sortie} leg {leg.leg} ({leg.kind}, "
                      f"{leg.distance_m:.0f} m): flown {leg.flown_wh:.3f} Wh, predicted "
                      f"{leg.predicted_wh:.3f} Wh", highlight=False)

    flight = fly_mission(files, area, profile, winds, backend, max_legs, options, progress)
    doc = flight_document(flight, str(mission), str(field))
    with folder_writer(out) as tmp:
        frame = legs_frame(flight)
        atomic_write(tmp / MISSION_LOG_FILE, lambda p: frame.to_parquet(p, index=False))
        write_text(tmp / SUMMARY_FILE, json.dumps(doc, indent=2, allow_nan=False) + "\n")
    table = Table(title=f"{mission.name} flown by {backend} ({profile.name}, wind "
                        f"{winds.wind.label()}; {scope})")
    for col in ("sortie", "file", "legs flown", "predicted Wh", "flown Wh", "flown/predicted",
                "whole sortie predicted Wh"):
        table.add_column(col, justify="right")
    for s in doc["sorties"]:
        ratio = s["flown_over_predicted"]
        table.add_row(str(s["sortie"]), s["file"], f"{s['legs_flown']}/{s['legs_total']}",
                      f"{s['predicted_wh']:.3f}", f"{s['flown_wh']:.3f}",
                      "-" if ratio is None else f"{ratio:.2f}",
                      f"{s['sortie_predicted_wh']:.3f}")
    console.print(table)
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
    console.print(kinds)
    for s in doc["sorties"]:
        if s["reserve_left_wh"] is not None:
            console.print(f"sortie {s['sortie']} landed with {s['reserve_left_wh']:.2f} Wh of "
                          f"{doc['battery_wh']:.1f} left (its reserve {doc['reserve_wh']:.2f} Wh)",
                          highlight=False)
    console.print(f"wrote {out / MISSION_LOG_FILE} ({len(frame)} legs) and "
                  f"{out / SUMMARY_FILE} in {flight.wall_s:.0f} s", highlight=False)
    if json_ is not None:
        write_text(json_, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        console.print(f"wrote {json_}")


def register(app: typer.Typer) -> None:
    """Add fly to the `windscout` app."""
    app.command("fly")(fly_cmd)
