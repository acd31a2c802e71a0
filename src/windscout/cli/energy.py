"""The energy commands: `windscout energy fit` and `windscout energy check` (a vehicle's
energy model from its own flight logs, and how far a profile's predictions are from measured
flights) and `windscout calibrate` (registered by `windscout.cli.root`).

    windscout energy fit flights.parquet --out my-m100.yaml            fit every term
    windscout energy check flights.parquet --vehicle dji-m100 --json check.json
    windscout calibrate --backend rotorpy planar-5x5 --out my-quad.yaml
    windscout calibrate --backend rotorpy planar-5x5 --out q.yaml --speeds 10,22 --levels 0,1

`energy fit` and `energy check` read the M100 data set (its combined flights.csv, one CSV per
flight beside parameters.csv, or a Parquet table), PX4 ULogs (.ulg), ArduPilot DataFlash logs
(.bin) and MAVLink telemetry logs (.tlog) (`energy.readers`; --format when the suffix does
not tell) and split each flight into phases from its position and velocity
(`energy.phases`); a log that cannot be used (a ground test, cut off before landing, not a
multirotor; for `fit`, no current) is listed as skipped with its reason, and what a reader
noticed (a battery rate too low for a phase, an energy counter against ∫V·I) is printed per
flight. Exit codes: 0 when it ran; 2 on a file that is not a readable log, or when `fit` has
no flight left.

`calibrate` is here, not with `fly`, because its product is a vehicle profile fitted exactly
as `energy fit` fits one (and printed with the same tables): it flies a calibration flight on
a 6-DoF quadrotor (`flight.calibrate`: a climb, rest-to-rest legs out and back at each of
`--speeds` along `--headings` directions, a descent, once per wind level of `--levels` in
the scenario's wind) and fits those flights' logs, so a rotorpy profile and a real drone's
are the same model fitted the same way. The profile is a `physics.vehicle.VehicleProfile`
file (`load_vehicle("my-quad.yaml")`), the format `plan --vehicle` reads.
"""

import json
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from windscout.cli.common import (
    JsonOption,
    ScenarioArg,
    SetOption,
    choices,
    console,
    progress_bar,
    scenario_from_cli,
)
from windscout.errors import ConfigError, WindscoutError

energy_app = typer.Typer(
    help="Fit a vehicle's energy model to its flight logs, and check a profile's predictions "
         "against measured flights.\n\n`energy fit` writes a vehicle profile (the file "
         "`plan --vehicle` reads); `energy check` prints how far a profile's predictions are "
         "from the measured energy, phase by phase.\n\n\b\nExample:\n    windscout energy "
         "check tests/data/m100/flights.csv --vehicle dji-m100", no_args_is_help=True)

LOG_FILES = ("Flight logs: PX4 ULog (.ulg), ArduPilot DataFlash (.bin), MAVLink telemetry (.tlog); "
             "the M100 data set's flights.csv, per-flight CSVs (beside parameters.csv) or a "
             "Parquet table; a folder of per-flight CSVs.")
LogsArg = Annotated[list[Path], typer.Argument(help=LOG_FILES)]
FormatOpt = Annotated[str | None, typer.Option(
    "--format", metavar=choices(("m100", "ulog", "dataflash", "tlog")),  # readers.FORMATS
    help="The logs' format when the suffix does not tell.")]  # (a test checks the list)
PayloadOpt = Annotated[float | None, typer.Option(
    "--payload-g", help="Payload carried (g), for every flight; default: the log's, else 0.")]
WindOpt = Annotated[str | None, typer.Option(
    "--wind", help="SPEED@FROM (m/s, degrees the wind blows from) for flights whose log has "
                   "no wind estimate of its own; without it the wind is estimated from a "
                   "measured airspeed (the M100's anemometer), else calm air.")]


def _wind(text: str | None):
    if text is None:
        return None
    from windscout.mission.wind import MAX_WIND_MPS
    from windscout.physics.frames import parse_speed_at, vector_from_met

    speed, frm, _ = parse_speed_at(text, "--wind", third=False)
    if not 0 <= speed <= MAX_WIND_MPS:
        raise WindscoutError(f"--wind '{text}': speed {speed:g} m/s outside 0..{MAX_WIND_MPS:g}")
    return vector_from_met(speed, frm)


def _payload(grams: float | None) -> float | None:
    import math

    if grams is not None and not (math.isfinite(grams) and 0 <= grams <= 100_000):
        raise WindscoutError(f"--payload-g {grams:g}: must be 0..100000 g")
    return grams


def _read(logs: list[Path], fmt: str | None, payload_g, wind, need_power: bool = False):
    from windscout.energy.check import prepare
    from windscout.energy.readers import read_logs
    from windscout.text import counted

    with console.status(f"reading {counted(len(logs), 'log')} ..."):
        flights, infos = read_logs(logs, fmt)
        planned, skipped = prepare(flights, payload_g, wind, need_power)
    console.print(f"read {counted(len(flights), 'flight')} from "
                  f"{', '.join(str(p) for p in logs)}: "
                  f"{len(planned)} used, {len(skipped)} skipped", highlight=False)
    for s in skipped:
        console.print(f"  skipped flight {s.flight}: {s.reason}", highlight=False)
    for log in flights:
        for note in log.meta.notes:
            console.print(f"  flight {log.flight}: {note}", highlight=False)
    return planned, skipped, infos


def _check_outputs(out: Path, json_: Path | None) -> None:
    """Refuse, before any log is read or flight flown, a profile (--out) or --json path that
    could not be written at the end (`files.check_output`)."""
    from windscout.files import check_output

    check_output(out, "--out")
    if json_ is not None:
        check_output(json_, "--json")


def phase_view(table_rows: list[dict], title: str) -> Table:
    """The per-phase table of `energy.check.phase_table` for the console."""
    table = Table(title=title)
    for col in ("phase", "n", "measured Wh", "predicted Wh", "bias %", "RMS Wh", "R²"):
        table.add_column(col, justify="right")
    for r in table_rows:
        table.add_row(r["phase"], str(r["n"]), f"{r['measured_wh']:.1f}",
                      f"{r['predicted_wh']:.1f}",
                      "—" if r["bias"] is None else f"{100 * r['bias']:+.1f}",
                      f"{r['rms_wh']:.3f}", "—" if r["r2"] is None else f"{r['r2']:.3f}")
    return table


def summary_line(s: dict, what: str) -> str:
    """One line of `energy.check.summary`."""
    from windscout.text import counted

    if not s["n"]:
        return f"{what}: no flight"
    return (f"{what}: {counted(s['n'], 'flight')}, bias {100 * s['bias']:+.2f} %, RMS "
            f"{100 * s['rms']:.2f} %, {100 * s['within_5pct']:.0f} % within ±5 %")


def _by_route(checked) -> dict:
    from windscout.energy.check import summary

    routes = sorted({c.planned.fp.log.meta.route for c in checked
                     if c.planned.fp.log.meta.route})
    return {r: summary([c for c in checked if c.planned.fp.log.meta.route == r])
            for r in routes}


FIT_HELP = {
    "mass": "Take-off mass without payload (kg); default: the data set's documented mass "
            "(M100: 3.71 kg).",
    "battery": "Battery energy when full (Wh); default: the data set's (M100: 99.9 Wh).",
    "base": "A profile (shipped name or file) whose terms are kept where the logs cannot pin "
            "them down.",
    "cruise": "Survey ground speed of the profile (m/s); default: the base's, else the logs' "
              "median commanded speed.",
    "max_air": "Fastest airspeed (m/s); default: the base's, else the fastest cruise airspeed "
               "in the logs.",
    "tip": "The rotors' tip speed in hover (m/s): rpm × π × diameter / 60. Electrical power "
           "cannot tell it from the blade-profile share, so it is given, not fitted; "
           "default: the base's, else Zeng et al.'s 120 m/s (named as not pinned).",
}


@energy_app.command("fit")
def fit_cmd(
    logs: LogsArg,
    out: Annotated[Path, typer.Option(help="The vehicle profile YAML to write (the format "
                                      "`plan --vehicle` reads).")],
    name: Annotated[str | None, typer.Option(help="Profile name (default: the file's stem).")
                    ] = None,
    description: Annotated[str | None, typer.Option(
        help="What the profile is, for its readers (default: the flights it was fitted on).")
    ] = None,
    mass_kg: Annotated[float | None, typer.Option("--mass-kg", help=FIT_HELP["mass"])] = None,
    battery_wh: Annotated[float | None, typer.Option("--battery-wh",
                                                     help=FIT_HELP["battery"])] = None,
    base: Annotated[str | None, typer.Option(help=FIT_HELP["base"])] = None,
    cruise_speed: Annotated[float | None, typer.Option("--cruise-speed",
                                                       help=FIT_HELP["cruise"])] = None,
    max_airspeed: Annotated[float | None, typer.Option("--max-airspeed",
                                                       help=FIT_HELP["max_air"])] = None,
    tip_speed: Annotated[float | None, typer.Option("--tip-speed", help=FIT_HELP["tip"])
                         ] = None,
    payload_g: PayloadOpt = None,
    wind: WindOpt = None,
    fmt: FormatOpt = None,
    json_: JsonOption = None,
) -> None:
    """Fit every term of a vehicle's energy model to its flight logs and write the profile.

    Splits each flight into phases (take-off, climb, stops, legs, descent, landing), fits
    every term of the energy model (hover and cruise power against airspeed, acceleration,
    stops and yaw, climb and descent, take-off and landing), prints the fit per phase and the
    terms, and writes the profile (with the logs it came from) to --out; terms the logs
    cannot pin down come from --base.

    \b
    Example:
        windscout energy fit tests/data/m100/flights.csv --base dji-m100 \\
            --out runs/m100.yaml
    """
    import math

    from windscout.energy.check import check_flight, phase_table, summary
    from windscout.energy.fit import fit_profile
    from windscout.files import write_text
    from windscout.physics.vehicle import load_vehicle, vehicle_to_yaml

    _check_outputs(out, json_)
    for label, value in (("--mass-kg", mass_kg), ("--battery-wh", battery_wh),
                         ("--cruise-speed", cruise_speed), ("--max-airspeed", max_airspeed),
                         ("--tip-speed", tip_speed)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise WindscoutError(f"{label} {value:g}: must be a positive number")
    base_profile = load_vehicle(base) if base is not None else None
    planned, skipped, infos = _read(logs, fmt, _payload(payload_g), _wind(wind),
                                    need_power=True)
    if not planned:
        raise WindscoutError("energy fit: no flight left to fit (every log was skipped: "
                             "see above)")
    info = infos[0]
    mass = mass_kg or (base_profile.mass_kg if base_profile else None) or info.mass_kg
    battery = battery_wh or (base_profile.battery_wh if base_profile else None) \
        or info.battery_wh
    if mass is None:
        raise WindscoutError("energy fit: give --mass-kg (the take-off mass without payload); "
                             "these logs do not say it")
    if battery is None:
        raise WindscoutError("energy fit: give --battery-wh (the battery's energy when full); "
                             "these logs do not say it")
    label = name or out.stem
    used = [f"{Path(f.fp.log.source).name}#{f.fp.log.flight}" for f in planned]
    source = (f"windscout energy fit on {len(planned)} flights of "
              f"{', '.join(sorted({Path(f.fp.log.source).name for f in planned}))} "
              f"({info.name}{': ' + info.vehicle if info.vehicle else ''})"
              + (f". Data: {info.citation}" if info.citation else ""))
    given = {}
    if mass_kg is None and base_profile is None and info.mass_kg is not None:
        given["mass_kg"] = f"the {info.name} data set's documented take-off mass"
    if battery_wh is None and base_profile is None and info.battery_wh is not None:
        given["battery_wh"] = f"the {info.name} data set's documented battery"
    for term, value in (("mass_kg", mass_kg), ("battery_wh", battery_wh),
                        ("cruise_speed_mps", cruise_speed), ("max_airspeed_mps", max_airspeed),
                        ("tip_speed_mps", tip_speed)):
        if value is not None:
            given[term] = f"given to energy fit ({value:g})"
    with console.status("fitting ..."):
        result = fit_profile(planned, label, mass, battery, base_profile, cruise_speed,
                             max_airspeed, description=description or
                             f"Fitted on {len(planned)} flights.", source=source, given=given,
                             tip_speed_mps=tip_speed)
    profile = result.profile.model_copy(update={"logs": used})
    checked = [check_flight(profile, f) for f in planned]
    phases = phase_table(checked)
    console.print(phase_view(phases, f"{label}: predicted against measured per phase "
                                     "(the flights it was fitted on)"))
    print_terms(profile, result)
    overall = summary(checked)
    console.print(summary_line(overall, "flights fitted"), highlight=False)
    write_text(out, vehicle_to_yaml(profile))
    console.print(f"wrote {out}", highlight=False)
    if json_ is not None:
        doc = {"profile": str(out), **fit_document(profile, result, phases, checked),
               "skipped": [{"flight": s.flight, "source": s.source, "reason": s.reason}
                           for s in skipped]}
        write_text(json_, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        console.print(f"wrote {json_}", highlight=False)


def print_terms(profile, result, what: str = "logs") -> None:
    """The fitted terms (value, unit, source), the terms the flights could not pin down and
    the fit's notes, on the console."""
    terms = Table(title=f"{profile.name}: the fitted terms")
    for col in ("term", "value", "unit", "source"):
        terms.add_column(col, justify="left" if col in ("term", "source") else "right")
    for term, value in profile.terms.items():
        terms.add_row(term, f"{value:.6g}", _unit(term), profile.sources.get(term, ""))
    console.print(terms)
    for term, why in result.unpinned.items():
        console.print(f"not pinned by these {what}: {term}: {why}", highlight=False)
    for note in result.notes:
        console.print(f"note: {note}", highlight=False)


def fit_document(profile, result, phases: list[dict], checked) -> dict:
    """A fit as JSON: the terms with units and sources, what was not pinned, per phase."""
    from windscout.energy.check import summary

    return {"vehicle": profile.name,
            "terms": {k: {"value": v, "unit": _unit(k), "source": profile.sources.get(k)}
                      for k, v in profile.terms.items()},
            "unpinned": result.unpinned, "notes": result.notes, "phases": phases,
            "summary": summary(checked), "summary_by_route": _by_route(checked)}


def _unit(term: str) -> str:
    from windscout.physics.vehicle import TERMS

    return TERMS[term].unit


@energy_app.command("check")
def check_cmd(
    logs: LogsArg,
    vehicle: Annotated[str, typer.Option(
        help="The profile to check: a shipped name (dji-m100, rotorpy-paper-quad, ...) or a "
             "YAML file.")],
    payload_g: PayloadOpt = None,
    wind: WindOpt = None,
    fmt: FormatOpt = None,
    json_: JsonOption = None,
) -> None:
    """Check a profile's predictions against measured flights.

    Predicts each flight's energy from what a planner knows before take-off (the route of
    its stops, the commanded speed, payload and the flight's wind) and sets it beside the
    measured ∫V·I dt, per flight and per phase, with the bias and RMS over all flights;
    --json writes the same figures.

    \b
    Example:
        windscout energy check tests/data/m100/flights.csv --vehicle dji-m100
    """
    from windscout.energy.check import check_flight, flight_record, phase_table, summary
    from windscout.files import write_text
    from windscout.physics.vehicle import load_vehicle

    profile = load_vehicle(vehicle)
    planned, skipped, _ = _read(logs, fmt, _payload(payload_g), _wind(wind))
    checked = [check_flight(profile, f) for f in planned]
    table = Table(title=f"{profile.name}: predicted against measured flights")
    for col in ("flight", "route", "speed m/s", "payload g", "wind", "measured Wh",
                "predicted Wh", "error %"):
        table.add_column(col, justify="right")
    for c in checked:
        f = c.planned
        table.add_row(f.fp.log.flight, f.fp.log.meta.route or "—", f"{f.speed_mps:g}",
                      f"{1000 * f.payload_kg:g}", f"{f.wind.label()} ({f.wind.source})",
                      f"{c.measured_wh:.2f}" if c.measured else "— (no current)",
                      f"{c.predicted_wh:.2f}",
                      f"{100 * c.error:+.1f}" if c.measured else "—")
    if len(checked) <= 40:
        console.print(table)
    phases = phase_table(checked)
    if checked:
        console.print(phase_view(phases, f"{profile.name}: per phase, all flights"))
    overall = summary(checked)
    console.print(summary_line(overall, "all flights"), highlight=False)
    routes = _by_route(checked)
    if len(routes) > 1:
        for route, s in routes.items():
            console.print(summary_line(s, f"route {route}"), highlight=False)
    if json_ is not None:
        doc = {"vehicle": profile.name, "flights": [flight_record(c) for c in checked],
               "skipped": [{"flight": s.flight, "source": s.source, "reason": s.reason}
                           for s in skipped],
               "summary": overall, "summary_by_route": routes, "phases": phases}
        write_text(json_, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        console.print(f"wrote {json_}", highlight=False)


CALIBRATION_BACKENDS = ("rotorpy",)


def _numbers(text: str, option: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise ConfigError(f"{option} {text!r}: give comma-separated numbers, e.g. 0,0.5,1"
                          ) from None
    if not values:
        raise ConfigError(f"{option} is empty; give comma-separated numbers")
    twice = next((v for k, v in enumerate(values) if v in values[:k]), None)
    if twice is not None:
        raise ConfigError(f"{option} {text!r}: {twice:g} is given twice (a value given twice "
                          "flies the same legs twice); give distinct values")
    return values


def _levels(text: str) -> tuple[float, ...]:
    from windscout.config import check_wind_level

    return tuple(check_wind_level(lv, "--levels") for lv in _numbers(text, "--levels"))


def calibrate_cmd(
    scenario: ScenarioArg,
    out: Annotated[Path, typer.Option(help="The vehicle profile YAML to write.")],
    backend: Annotated[str, typer.Option(metavar=choices(CALIBRATION_BACKENDS),
                                         help="The flight backend that flies the legs.")] = (
        "rotorpy"),
    speeds: Annotated[str, typer.Option(
        help="Ground speeds of the legs (m/s), comma-separated and distinct; up to 8.")
    ] = "10,16,22",
    headings: Annotated[int, typer.Option(
        help="Directions of the legs, evenly over 180° (each flown out and back); 1-36.")] = 4,
    levels: Annotated[str, typer.Option(help="Wind levels w/Wmax, comma-separated and "
                                        "distinct: a flight each; up to 8.")] = "0,0.5,1",
    altitude: Annotated[float, typer.Option(help="Altitude of the legs (m).")] = 30.0,
    climb_speed: Annotated[float, typer.Option(
        "--climb-speed", help="Vertical speed of the climb (m/s).")] = 5.0,
    descent_speed: Annotated[float, typer.Option(
        "--descent-speed", help="Vertical speed of the descent (m/s).")] = 3.0,
    cruise_s: Annotated[float, typer.Option(
        "--cruise-s", help="Seconds at full speed in each leg (up to 120; over all legs, up "
                           "to 3600). A calibration flies at most 600 legs (LEVELS x (2 x "
                           "SPEEDS x HEADINGS + 4)).")] = 5.0,
    seed: Annotated[int, typer.Option(help="Seed of gusts (gusty scenarios).")] = 0,
    name: Annotated[str | None, typer.Option(help="Profile name (default rotorpy-paper-quad).")
                    ] = None,
    json_: JsonOption = None,
    set_: SetOption = None,
) -> None:
    """Fly calibration flights on a simulated quadrotor and fit its vehicle profile.

    At each wind level of --levels, a calibration flight: a climb, rest-to-rest legs out and
    back at each of --speeds along --headings directions, a descent. Fits every term of the
    energy model to those flights as `energy fit` does (power against airspeed,
    acceleration, stops, climb, descent, take-off and landing), shows its progress, prints
    the fit per phase and writes the vehicle profile to --out (the file `plan --vehicle`
    reads). The default recipe takes a few minutes.

    \b
    Example:
        windscout calibrate planar-5x5 --out runs/my-quad.yaml
    """
    from windscout.config import check_seed

    if backend not in CALIBRATION_BACKENDS:  # before the imports: rotorpy takes seconds
        raise ConfigError(f"calibrate flies on {', '.join(CALIBRATION_BACKENDS)} only, not "
                          f"'{backend}'")
    wind_levels = _levels(levels)
    leg_speeds = _numbers(speeds, "--speeds")
    check_seed(seed)
    _check_outputs(out, json_)
    cfg = scenario_from_cli(scenario, set_)
    from windscout.energy.check import check_flight, phase_table, prepare, summary
    from windscout.files import write_text
    from windscout.flight.calibrate import (
        PROFILE_NAME,
        calibrated_profile,
        calibration_flight,
        check_recipe,
    )
    from windscout.physics.vehicle import vehicle_to_yaml
    from windscout.text import counted

    check_recipe(leg_speeds, headings, wind_levels, altitude, climb_speed, descent_speed,
                 cruise_s, max_speed_mps=60.0)
    n = 2 * len(leg_speeds) * headings
    start = time.perf_counter()
    logs = []
    with progress_bar() as bar:  # the legs of every flight
        task = bar.add_task(f"starting {backend}", total=len(wind_levels) * (n + 4))
        for level in wind_levels:
            def progress(what: str, level=level) -> None:
                bar.update(task, advance=1, description=f"wind level {level:g}: {what} flown")

            # on screen before the first leg: the backend takes seconds to start
            bar.update(task, description=f"wind level {level:g}: taking off")
            bar.refresh()
            logs.append(calibration_flight(
                cfg, level, leg_speeds, headings, altitude, climb_speed, descent_speed,
                cruise_s, seed, progress))
        seconds = time.perf_counter() - start
        bar.update(task, description=f"fitting the profile to {len(logs)} flight"
                   f"{'s' * (len(logs) != 1)}")
        bar.refresh()
        result = calibrated_profile(cfg, logs, name or PROFILE_NAME, scenario)
    profile = result.profile
    planned, _ = prepare(logs)
    checked = [check_flight(profile, f) for f in planned]
    phases = phase_table(checked)
    console.print(phase_view(phases, f"{profile.name}: predicted against flown per phase "
                                     "(the calibration flights)"))
    print_terms(profile, result, "flights")
    sim_s = sum(float(log.time_s[-1]) for log in logs)
    console.print(summary_line(summary(checked), "calibration flights"), highlight=False)
    console.print(f"{counted(len(logs), 'flight')}, {counted(len(logs) * (n + 4), 'leg')}, "
                  f"{sim_s:.0f} s of "
                  f"flight in {seconds:.0f} s on {backend}", highlight=False)
    write_text(out, vehicle_to_yaml(profile))
    console.print(f"wrote {out}", highlight=False)
    if json_ is not None:
        record = {"scenario": cfg.name, "backend": backend, "seconds": seconds,
                  "profile": str(out), **fit_document(profile, result, phases, checked)}
        write_text(json_, json.dumps(record, indent=2, allow_nan=False) + "\n")
        console.print(f"wrote {json_}", highlight=False)


def register(app: typer.Typer) -> None:
    """Add calibrate and the `energy` group (fit, check) to the `windscout` app."""
    app.command("calibrate")(calibrate_cmd)
    app.add_typer(energy_app, name="energy")
