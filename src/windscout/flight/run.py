"""One `windscout fly` run from its checked inputs to its folder: an agent's flights through
the three-process pipeline with the journal, the stop on a fault, Ctrl-C or SIGTERM and the run
folder written whole; the recovery of a killed run from its journal; an exported mission's
sorties flown and set beside their prediction. `cli/flight.py` parses and prints; this module
does the rest.

    flight = agent_flight(cfg, "planar-5x5", [], Path("runs/q/agent.npz"), Path("runs/fly"),
                          "grid", {}, wind=None, layout=0)
    run = fly_agent_run(flight)       # every wind the agent was trained on, then OUT written
    run.fault                         # None, or the FlightFault that stopped it (exit code)
    recover_run(Path("runs/fly"))     # a killed run's journal written into its folder

    plan = mission_flight(Path("runs/mission"), Path("field.geojson"), winds, "rotorpy", {})
    flown = fly_mission_run(plan, max_legs=3, out=Path("runs/mission-fly"))

The run folder OUT (replaced as a whole when the run ends, `files.folder_writer`): an agent
run writes LOG_FILE (one row per step, `flight.log`), a figure per finished flight and
SUMMARY_FILE; a mission run writes MISSION_LOG_FILE (one row per leg) and SUMMARY_FILE.

The journal: every step of an agent run is appended, as it is flown, to OUT.journal.jsonl
beside the folder (`journal_path`); the run deletes it once OUT is written. A planner killed
outright (kill -9, a crash) leaves it with every finished step, and `recover_run` writes them
into OUT. A run into OUT refuses to start while its journal is there.

Stops: a `FlightFault` of the pipeline (a process died, a timeout, the backend raised),
Ctrl-C (KeyboardInterrupt) and SIGTERM (`errors.Terminated`, raised by the one handler the
CLI installs for every command, `cli.root.sigterm_raises`) end the flights; the processes are
stopped, the log up to the last step flown is written and `FlownRun.fault` carries the exit
code (`pipeline.EXIT_CODES`).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from windscout.errors import ConfigError, Terminated
from windscout.flight.outputs import LOG_FILE, MISSION_LOG_FILE, SUMMARY_FILE

JOURNAL_SUFFIX = ".journal.jsonl"
MISSION_VEHICLE = {"rotorpy": "rotorpy-paper-quad"}  # a backend's own airframe's profile
KEPT = "the processes were stopped and the log kept up to the last step"


def journal_path(out: Path) -> Path:
    """Where a run into `out` journals its steps as they are flown: `OUT.journal.jsonl`
    beside the folder (the folder itself is written whole when the run ends)."""
    return out.parent / f"{out.name}{JOURNAL_SUFFIX}"


@dataclass(frozen=True)
class AgentFlight:
    """An agent run, checked and ready to fly: the scenario, the saved agent, the wind
    levels to fly, the pipeline (not started) and where the run goes."""

    cfg: Any  # ScenarioConfig
    scenario: str  # as given: the journal's meta names it for a recovery
    sets: list[str]
    agent_path: Path
    saved: Any  # agents.io.SavedAgent
    backend: str
    layout: int
    levels: list[float]
    pipe: Any  # flight.pipeline.FlightPipeline
    out: Path

    @property
    def journal(self) -> Path:
        return journal_path(self.out)


@dataclass(frozen=True)
class FlownRun:
    """A run written into `out`: its recorder (flights, measured energy, rows), the log's
    table, the summary written as SUMMARY_FILE, and the fault that stopped it (None: every
    flight finished). `no_figures` says why a recovered run has no figures (None: it has)."""

    out: Path
    recorder: Any  # flight.log.FlightRecorder
    steps: Any  # pandas.DataFrame
    summary: dict
    fault: Any = None  # flight.pipeline.FlightFault | None
    no_figures: str | None = None


def agent_flight(cfg: Any, scenario: str, sets: list[str] | None, agent_path: Path, out: Path,
                 backend: str, options: dict[str, Any], wind: float | None, layout: int,
                 scene: bool = False, leg_timeout_s: float = 60.0) -> AgentFlight:
    """Check an agent run before anything flies: the agent (`agent_path`, an agent file)
    fits the scenario `cfg`, no journal of an unfinished run into `out` is there, the
    backend's server answers (`flight.backend.check_reachable`: a WindscoutError, exit code
    2, and nothing written). It flies at `wind`, or at every wind level the agent was
    trained on; `scene` also films the scene stream."""
    from windscout.agents.evaluate import check_agent_fits
    from windscout.agents.io import load_agent
    from windscout.agents.schedules import training_levels
    from windscout.flight.backend import check_reachable
    from windscout.flight.pipeline import FlightPipeline

    saved = load_agent(agent_path)
    check_agent_fits(saved.agent, cfg)
    levels = [wind] if wind is not None else list(
        training_levels(saved.cfg, saved.settings.get("wind")))
    streams = ("segmentation", "scene") if scene else ("segmentation",)
    journal = journal_path(out)
    if journal.exists():
        raise ConfigError(f"{journal} holds the steps of a fly run into {out} that did not "
                          f"finish; write them into {out} with `windscout fly recover --out "
                          f"{out}` (or delete the file), then fly again")
    pipe = FlightPipeline(cfg, backend, options, streams, leg_timeout_s=leg_timeout_s)
    check_reachable(backend, options)  # after the options are checked (the pipeline's)
    return AgentFlight(cfg, scenario, list(sets or []), agent_path, saved, backend, layout,
                       levels, pipe, out)


def fly_agent_run(flight: AgentFlight) -> FlownRun:
    """Fly `flight` at each of its wind levels, journalling every step, and write its folder
    whole (also after a fault, Ctrl-C or SIGTERM: up to the last step flown)."""
    from windscout.flight.log import FlightRecorder
    from windscout.flight.pipeline import EXIT_INTERRUPTED, EXIT_TERMINATED, FlightFault
    from windscout.flight.planner import fly_agent

    cfg, pipe = flight.cfg, flight.pipe
    flight.out.parent.mkdir(parents=True, exist_ok=True)
    recorder = FlightRecorder(flight.journal, meta={
        "scenario": flight.scenario, "set": flight.sets, "agent": str(flight.agent_path),
        "backend": flight.backend, "layout": flight.layout, "winds": flight.levels})
    fault: FlightFault | None = None
    try:
        with pipe:
            for w in flight.levels:
                fly_agent(flight.saved.agent, cfg, w, flight.layout, pipe, recorder)
    except FlightFault as exc:
        fault = exc
    except KeyboardInterrupt:
        fault = FlightFault(EXIT_INTERRUPTED, f"interrupted (Ctrl-C); {KEPT}")
    except Terminated:
        fault = FlightFault(EXIT_TERMINATED, f"terminated (SIGTERM); {KEPT}")
    except BaseException:
        if not recorder.rows:  # nothing flown: no journal to recover
            recorder.discard()
        raise
    finally:
        recorder.close()
    summary = {"scenario": cfg.name, "agent": str(flight.agent_path), "backend": flight.backend,
               "layout": flight.layout, "winds": flight.levels,
               "flights": len(recorder.flights), "steps": len(recorder.rows),
               "stale_replies": pipe.stale,
               "exit_code": 0 if fault is None else fault.exit_code,
               "fault": None if fault is None else str(fault)}
    steps = write_run(flight.out, cfg, recorder, flight.backend, summary)
    recorder.discard()  # its steps are in OUT now
    return FlownRun(flight.out, recorder, steps, summary, fault)


def energy_note(cfg: Any, backend: str) -> str:
    """The line under `fly agent`'s table: what its "flown %" is beside its "energy %" (the
    world model's prediction, `world.dynamics.step`'s draw), both in percent of the
    scenario's battery, and why they differ on `backend` where they do."""
    from windscout.flight.backend import backend_class
    from windscout.flight.grid import GridBackend

    cls = backend_class(backend)
    if issubclass(cls, GridBackend):
        return f"flown % = energy %, in percent of the battery: {cls.energy_source}"
    power = cfg.power
    model = (f"the paper's drag-table cost, relative, not a vehicle's watts: a straight cell "
             f"into the maximum headwind costs {power.headwind_cost:g} % of the battery"
             if power.model == "paper"
             else f"Zeng et al.'s rotary-wing power over a {power.battery_wh:g} Wh battery")
    if cfg.battery.scale_to_sweep:
        model += ", the battery sized so the calm sweep uses it"
    return (f"energy % is the world model's prediction ({model}); flown % is what {backend} "
            f"measured, {cls.energy_source}, in percent of power.battery_wh "
            f"({power.battery_wh:g} Wh): they differ by as much as the backend's vehicle and "
            "the track it flew differ from that model")


def write_run(out: Path, cfg: Any, recorder: Any, backend: str, summary: dict) -> Any:
    """The run's folder, written whole: the flight log, a figure per finished flight (when
    `cfg`, the scenario, is given) and the summary. Returns the log's table."""
    from windscout.files import folder_writer, json_safe, write_text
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


def recover_run(out: Path) -> FlownRun:
    """`windscout fly recover --out OUT`: the journal of a killed run into OUT (its figures
    only if the run's scenario still loads), the journal deleted once OUT is written."""
    from windscout.config import load_scenario, parse_set_options
    from windscout.errors import WindscoutError
    from windscout.flight.log import FlightRecorder
    from windscout.physics import check_data_files

    journal = journal_path(out)
    recorder = FlightRecorder.from_journal(journal)
    meta = recorder.meta
    cfg, no_figures = None, None
    try:
        cfg = load_scenario(meta["scenario"], parse_set_options(meta.get("set") or None))
        check_data_files(cfg, meta["scenario"])
    except (WindscoutError, KeyError, TypeError) as exc:
        cfg = None  # the figures need the scenario; the log does not
        no_figures = f"the run's scenario does not load ({exc})"
    summary = {"scenario": cfg.name if cfg is not None else meta.get("scenario"),
               "agent": meta.get("agent"), "backend": meta.get("backend"),
               "layout": meta.get("layout"), "winds": meta.get("winds"),
               "flights": len(recorder.flights), "steps": len(recorder.rows),
               "stale_replies": None, "exit_code": None, "recovered": True,
               "fault": "the run stopped without finishing (the planner was killed, or the "
                        f"machine stopped); its steps were recovered from {journal.name}"}
    steps = write_run(out, cfg, recorder, str(meta.get("backend")), summary)
    journal.unlink()
    return FlownRun(out, recorder, steps, summary, None, no_figures)


@dataclass(frozen=True)
class MissionPlan:
    """An exported mission, checked and loaded, ready to fly: its files in flight order,
    the field in the mission's own home frame, the vehicle profile and the forecast."""

    mission: Path
    field_path: Path
    files: list[Path]
    area: Any  # mission.field.Field
    profile: Any  # physics.vehicle.VehicleProfile
    winds: Any  # mission.wind.WindCase
    backend: str
    options: dict[str, Any]


@dataclass(frozen=True)
class FlownMission:
    """A mission flown and written: the flight (`mission_fly.MissionFlight`), its document
    (SUMMARY_FILE and --json) and the per-leg table (MISSION_LOG_FILE)."""

    flight: Any
    doc: dict
    legs: Any  # pandas.DataFrame


def mission_flight(mission: Path, field: Path, winds: Any, backend: str,
                   options: dict[str, Any], vehicle: str | None = None) -> MissionPlan:
    """Check and load an exported mission before anything flies: the backend flies
    missions, the vehicle profile (default: the backend's own airframe's, MISSION_VEHICLE),
    the mission's files (`mission_fly.mission_files`) and the field in the frame of the
    first file's home."""
    from windscout.flight.mission_fly import check_mission_backend, mission_files
    from windscout.mission.field import load_field
    from windscout.mission.service import home_of
    from windscout.physics.vehicle import load_vehicle

    check_mission_backend(backend, options)
    profile = load_vehicle(vehicle if vehicle is not None else MISSION_VEHICLE.get(backend))
    files = mission_files(mission)
    area = load_field(field, home=home_of(files[0]))
    return MissionPlan(mission, field, files, area, profile, winds, backend, options)


def mission_energy_note(plan: MissionPlan, field: Path, wind: str,
                        vehicle: str | None) -> list[str]:
    """The lines under `fly mission`'s sortie table: the `windscout score` command that
    prints its score Wh for the same file, and why flown and predicted differ."""
    from windscout.flight.backend import backend_class
    from windscout.mission.plan import WHOLE_PLAN

    name = plan.profile.name
    whole = plan.mission.is_dir() and (plan.mission / WHOLE_PLAN).is_file()
    target = plan.mission if whole or plan.mission.is_file() else "FILE"
    score = (f"windscout score {target} --field {field} --wind {wind} --vehicle "
             f"{vehicle if vehicle is not None else name}")
    return [f"score Wh: `{score}`'s energy Wh for the same sortie"
            f"{' (FILE: its file)' if target == 'FILE' else ''}; predicted Wh: the same model "
            "over the legs flown (the energy_wh of score --json's legs, summed)",
            f"flown/predicted: predicted is the {name} profile's energy model, flown what "
            f"{plan.backend} measured, {backend_class(plan.backend).energy_source}; the "
            "ratio's distance from 1 is what the model misses on this flight"]


def fly_mission_run(plan: MissionPlan, max_legs: int | None, out: Path,
                    progress: Callable[[Any], None] | None = None) -> FlownMission:
    """Fly `plan`'s sorties (the first `max_legs` legs of each, None: every leg), calling
    `progress(leg)` after each leg, and write OUT whole: the legs' table and the document."""
    from windscout.files import atomic_write, folder_writer, write_text
    from windscout.flight.mission_fly import flight_document, fly_mission, legs_frame

    flight = fly_mission(plan.files, plan.area, plan.profile, plan.winds, plan.backend,
                         max_legs, plan.options, progress)
    doc = flight_document(flight, str(plan.mission), str(plan.field_path))
    with folder_writer(out) as tmp:
        frame = legs_frame(flight)
        atomic_write(tmp / MISSION_LOG_FILE, lambda p: frame.to_parquet(p, index=False))
        write_text(tmp / SUMMARY_FILE, json.dumps(doc, indent=2, allow_nan=False) + "\n")
    return FlownMission(flight, doc, frame)
