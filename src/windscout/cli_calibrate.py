"""`windscout calibrate`: fly a calibration flight on a 6-DoF quadrotor, fit the vehicle's
energy model to it, write a vehicle profile (registered by `windscout.cli`).

    windscout calibrate --backend rotorpy planar-5x5 --out my-quad.yaml
    windscout calibrate --backend rotorpy planar-5x5 --out q.yaml --speeds 10,22 --levels 0,1

The profile is a `physics.vehicle.VehicleProfile` file (`load_vehicle("my-quad.yaml")`), the
format `plan --vehicle` reads. The flight (`flight.calibrate`): a climb, rest-to-rest legs
out and back at each of `--speeds` along `--headings` directions, a descent — once per wind
level of `--levels` in the scenario's wind; the fit is `windscout energy fit`'s on those
flights' logs, so a rotorpy profile and a real drone's are the same model fitted the same way.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated

import typer

from windscout import cli_options as opts
from windscout.config import check_seed
from windscout.errors import ConfigError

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
    scenario: opts.ScenarioArg,
    out: Annotated[Path, typer.Option(help="The vehicle profile YAML to write.")],
    backend: Annotated[str, typer.Option(metavar=opts.choices(CALIBRATION_BACKENDS),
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
    json_: opts.JsonOption = None,
    set_: opts.SetOption = None,
) -> None:
    """Fly the calibration flight (a climb, rest-to-rest legs at SPEEDS x HEADINGS, a
    descent) at each wind level, fit every term of the energy model to the flights (energy
    fit's model: power against airspeed, acceleration, stops, climb, descent, take-off and
    landing), print the fit per phase and write the vehicle profile."""
    if backend not in CALIBRATION_BACKENDS:  # before the imports: rotorpy takes seconds
        raise ConfigError(f"calibrate flies on {', '.join(CALIBRATION_BACKENDS)} only, not "
                          f"'{backend}'")
    wind_levels = _levels(levels)
    leg_speeds = _numbers(speeds, "--speeds")
    check_seed(seed)
    cfg = opts.scenario_from_cli(scenario, set_)
    from windscout.cli_energy import fit_document, phase_view, print_terms, summary_line
    from windscout.energy.check import check_flight, phase_table, prepare, summary
    from windscout.files import write_text
    from windscout.flight.calibrate import (
        PROFILE_NAME,
        calibrated_profile,
        calibration_flight,
        check_recipe,
    )
    from windscout.physics.vehicle import vehicle_to_yaml

    check_recipe(leg_speeds, headings, wind_levels, altitude, climb_speed, descent_speed,
                 cruise_s, max_speed_mps=60.0)
    n = 2 * len(leg_speeds) * headings
    start = time.perf_counter()
    logs = []
    with opts.console.status("") as status:
        for level in wind_levels:
            done = [0]

            def progress(what: str, level=level, done=done) -> None:
                done[0] += 1
                status.update(f"wind level {level:g}: {what} ({done[0]} of {n + 4} legs)")

            logs.append(calibration_flight(
                cfg, level, leg_speeds, headings, altitude, climb_speed, descent_speed,
                cruise_s, seed, progress))
    seconds = time.perf_counter() - start
    result = calibrated_profile(cfg, logs, name or PROFILE_NAME, scenario)
    profile = result.profile
    planned, _ = prepare(logs)
    checked = [check_flight(profile, f) for f in planned]
    phases = phase_table(checked)
    opts.console.print(phase_view(phases, f"{profile.name}: predicted against flown per phase "
                                          "(the calibration flights)"))
    print_terms(profile, result, "flights")
    sim_s = sum(float(log.time_s[-1]) for log in logs)
    opts.console.print(summary_line(summary(checked), "calibration flights"), highlight=False)
    opts.console.print(f"{len(logs)} flights, {len(logs) * (n + 4)} legs, {sim_s:.0f} s of "
                       f"flight in {seconds:.0f} s on {backend}", highlight=False)
    write_text(out, vehicle_to_yaml(profile))
    opts.console.print(f"wrote {out}", highlight=False)
    if json_ is not None:
        record = {"scenario": cfg.name, "backend": backend, "seconds": seconds,
                  "profile": str(out), **fit_document(profile, result, phases, checked)}
        write_text(json_, json.dumps(record, indent=2, allow_nan=False) + "\n")
        opts.console.print(f"wrote {json_}", highlight=False)


def register(app: typer.Typer) -> None:
    """Add calibrate to the `windscout` app."""
    app.command("calibrate")(calibrate_cmd)
