"""`windscout calibrate`: fly legs on a 6-DoF quadrotor, fit the power model, write a vehicle
profile (registered by `windscout.cli`).

    windscout calibrate --backend rotorpy planar-5x5 --out my-quad.yaml
    windscout calibrate --backend rotorpy planar-5x5 --out q.yaml --headings 4 --levels 0,1

The profile is a `physics.vehicle.VehicleProfile` file (`load_vehicle("my-quad.yaml")`), the
format a mission planner's `--vehicle` reads.

Each leg flies straight at the scenario's ground speed along one of `--headings` directions in
the scenario's wind at each of `--levels`; the flown figure is the mean electrical power of
its cruise (`flight.calibrate`). The table shows flown beside fitted, per leg, and the RMS
residual per heading; `--json` writes the same as data.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from windscout import cli_options as opts
from windscout.config import check_seed
from windscout.errors import ConfigError

CALIBRATION_BACKENDS = ("rotorpy",)


def _levels(text: str) -> tuple[float, ...]:
    from windscout.config import check_wind_level

    try:
        levels = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise ConfigError(f"--levels {text!r}: give comma-separated wind levels, e.g. 0,0.5,1"
                          ) from None
    if not levels:
        raise ConfigError("--levels is empty; give comma-separated wind levels, e.g. 0,0.5,1")
    return tuple(check_wind_level(lv, "--levels") for lv in levels)


def calibrate_cmd(
    scenario: opts.ScenarioArg,
    out: Annotated[Path, typer.Option(help="The vehicle profile YAML to write.")],
    backend: Annotated[str, typer.Option(metavar=opts.choices(CALIBRATION_BACKENDS),
                                         help="The flight backend that flies the legs.")] = (
        "rotorpy"),
    headings: Annotated[int, typer.Option(min=1, help="Headings, evenly spaced from +x.")] = 8,
    levels: Annotated[str, typer.Option(help="Wind levels w/Wmax, comma-separated.")] = (
        "0,0.5,1"),
    cruise_s: Annotated[float, typer.Option(
        "--cruise-s", help="Seconds of steady cruise measured per leg.")] = 5.0,
    seed: Annotated[int, typer.Option(help="Seed of gusts (gusty scenarios).")] = 0,
    name: Annotated[str | None, typer.Option(help="Profile name (default rotorpy-paper-quad).")
                    ] = None,
    json_: opts.JsonOption = None,
    set_: opts.SetOption = None,
) -> None:
    """Fly HEADINGS x LEVELS straight legs at the scenario's ground speed, fit the rotary
    power model (Zeng et al. 2019: blade-profile, induced and parasite terms) to the flown
    power by least squares, and write the vehicle profile (physics/vehicle.py format)."""
    if backend not in CALIBRATION_BACKENDS:  # before the imports: rotorpy takes seconds
        raise ConfigError(f"calibrate flies on {', '.join(CALIBRATION_BACKENDS)} only, not "
                          f"'{backend}'")
    from windscout.files import write_text
    from windscout.flight.calibrate import (
        PROFILE_NAME,
        calibrated_profile,
        fit_record,
        fit_rotary,
        fly_calibration_legs,
        vehicle_constants,
    )
    from windscout.physics.vehicle import vehicle_to_yaml

    wind_levels = _levels(levels)
    check_seed(seed)
    cfg = opts.scenario_from_cli(scenario, set_)
    n = headings * len(wind_levels)
    opts.console.print(f"flying {n} legs at {cfg.uav.ground_speed_mps:g} m/s on {backend} ...")
    start = time.perf_counter()
    legs, params = fly_calibration_legs(cfg, headings, wind_levels, cruise_s, seed)
    seconds = time.perf_counter() - start
    fit = fit_rotary(legs, vehicle_constants(params))
    profile = calibrated_profile(cfg, fit, name or PROFILE_NAME, scenario)

    table = Table(title=f"flown vs fitted power, {cfg.name} at {cfg.uav.ground_speed_mps:g} m/s "
                        f"(wind toward {cfg.wind.direction_deg:g} deg)")
    for col in ("heading deg", "wind", "airspeed m/s", "flown W", "fitted W", "residual %",
                "flown Wh/km"):
        table.add_column(col, justify="right")
    for leg, pred, res in zip(fit.legs, fit.predicted_w, fit.residual_pct, strict=True):
        table.add_row(f"{leg.heading_deg:g}", f"{leg.wind_level:g}", f"{leg.airspeed_mps:.1f}",
                      f"{leg.power_w:.1f}", f"{pred:.1f}", f"{res:+.2f}", f"{leg.wh_per_km:.3f}")
    opts.console.print(table)
    by_heading = Table(title="fit residual per heading (RMS over the wind levels)")
    by_heading.add_column("heading deg", justify="right")
    by_heading.add_column("RMS residual %", justify="right")
    for h, rms in fit.residuals_by_heading().items():
        by_heading.add_row(f"{h:g}", f"{rms:.2f}")
    opts.console.print(by_heading)
    sim_s = sum(leg.window_s for leg in legs)
    opts.console.print(
        f"R² = {fit.r_squared:.4f}; P0 = {fit.blade_profile_w:.2f} W, P_i = {fit.induced_w:.2f} "
        f"W, d0 = {fit.fuselage_drag_ratio:.4f}; {n} legs in {seconds:.0f} s "
        f"(cruise windows {sim_s:.0f} s of flight)")
    write_text(out, vehicle_to_yaml(profile))
    opts.console.print(f"wrote {out}")
    if json_ is not None:
        record = {"scenario": cfg.name, "backend": backend, "seconds": seconds,
                  "profile": profile.model_dump(), "fit": fit_record(fit)}
        write_text(json_, json.dumps(record, indent=2) + "\n")
        opts.console.print(f"wrote {json_}")


def register(app: typer.Typer) -> None:
    """Add calibrate to the `windscout` app."""
    app.command("calibrate")(calibrate_cmd)
