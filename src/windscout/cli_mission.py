"""The mission commands of the `windscout` CLI (registered by `windscout.cli`).

    windscout plan FIELD.geojson --wind 6@250 --out runs/mission       plan, split, write files
    windscout plan FIELD.geojson --wind 8@250 --wind-margin 2@20 --out DIR   robust sorties
    windscout score runs/mission/mission.plan --field FIELD.geojson --wind 6@250 --json s.json

`plan` writes mission.plan (the whole survey), mission-sortie-N.plan and .waypoints (one
battery each), mission.geojson, mission.kml, mission.png and summary.json into --out, all
at once (a temporary folder renamed at the end). `score` reads any .plan or QGC WPL
110/120 .waypoints file, splits it into the sorties the battery needs and reports energy,
time, coverage and each leg's point of no return. Bad input raises `WindscoutError`, which
the CLI's main prints as one line (exit code 2).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from windscout import cli_options as opts
from windscout.mission.wind import MAX_WIND_MPS

FieldArg = Annotated[Path, typer.Argument(
    help="The field as GeoJSON: Polygon/MultiPolygon features (\"no_fly\": true for areas "
         "not to fly over; holes are no-fly too) and a Point with \"home\": true.")]
WindOpt = Annotated[str, typer.Option(
    "--wind", help="Forecast wind SPEED@FROM: m/s and the direction it blows from (degrees "
                   "clockwise from north), e.g. 6@250; add /HEIGHT if measured at another "
                   "height than the survey's (6@250/10 scales it with a 1/7 power law). "
                   f"At most {MAX_WIND_MPS:g} m/s, with --wind-margin's EXTRA added.")]
MISSION_HELP = {
    "vehicle": "A vehicle profile: shipped (dji-m100, the default: fitted on real flights; "
               "rotorpy-paper-quad; zeng-rotary; paper-drone, the paper's drag table, not "
               "physical) or a YAML file (`windscout energy fit` writes one from your drone's "
               "logs).",
    "margin": "EXTRA@DEGREES: keep every sortie feasible if the wind is up to EXTRA m/s "
              "stronger and DEGREES either side of the forecast (any direction when the "
              f"forecast is calm); SPEED + EXTRA at most {MAX_WIND_MPS:g} m/s.",
    "payload": "Payload carried (g): every rotor power scales with the mass^1.5 (the "
               "vehicle's mass and the profile's payload rule).",
    "speed": "Survey ground speed (m/s); default the vehicle's cruise speed, capped by the "
             "camera (trigger distance / its minimum trigger interval; motion blur if it gives "
             "a shutter time; a --speed above those is refused). A leg whose wind would need "
             "more than the vehicle's maximum airspeed is flown slower, and the report says "
             "how many.",
    "gsd": "Ground sampling distance at the ground (cm per pixel), instead of --altitude: the "
           "altitude follows from the camera.",
    "camera": "The survey camera: shipped (zenmuse-x3, phantom-4-pro, sony-rx1r-ii, "
              "micasense-rededge-m; paper: the paper's 256 x 144 px, 90° camera) or a camera "
              "YAML file; default the one the vehicle profile names (dji-m100: zenmuse-x3), "
              "else the paper's.",
    "score_camera": "The camera whose footprint the coverage counts (as for plan); default "
                    "the camera.yaml windscout plan wrote beside the file (its mission folder: "
                    "the paper's if it wrote none), else the vehicle's, else the paper's.",
}
VehicleOpt = Annotated[str | None, typer.Option("--vehicle", help=MISSION_HELP["vehicle"])]
MarginOpt = Annotated[str | None, typer.Option("--wind-margin", help=MISSION_HELP["margin"])]
SpeedOpt = Annotated[float | None, typer.Option("--speed", help=MISSION_HELP["speed"])]
PayloadOpt = Annotated[float, typer.Option("--payload-g", help=MISSION_HELP["payload"])]
GsdOpt = Annotated[float | None, typer.Option("--gsd", help=MISSION_HELP["gsd"])]
CameraOpt = Annotated[str | None, typer.Option("--camera", help=MISSION_HELP["camera"])]
ScoreCameraOpt = Annotated[str | None, typer.Option("--camera",
                                                    help=MISSION_HELP["score_camera"])]

def plan_cmd(
    field: FieldArg,
    wind: WindOpt,
    out: Annotated[Path, typer.Option(help="Folder for the mission files: new, empty, or an "
                                      "earlier mission folder holding only what windscout "
                                      "wrote, which is replaced (anything else is refused).")],
    vehicle: VehicleOpt = None,
    planner: Annotated[str, typer.Option(
        help="best-sweep: the lawnmower at the cheapest heading and start corner; agent: "
             "a trained agent's greedy flight (--agent RUN) on its grid laid over the field.")
    ] = "best-sweep",
    agent: Annotated[Path | None, typer.Option(
        help="With --planner agent: the run folder or agent .npz of `windscout train`.")
    ] = None,
    camera: CameraOpt = None,
    altitude: Annotated[float | None, typer.Option(
        help="Survey altitude above home (m); default 30 m, or the altitude of --gsd.")
    ] = None,
    gsd: GsdOpt = None,
    overlap: Annotated[float, typer.Option(
        help="Side overlap of neighbouring lanes' footprints (0-1).")] = 0.5,
    front_overlap: Annotated[float, typer.Option(
        "--front-overlap", help="Forward overlap of successive photos (0-1): sets the "
                                "camera trigger distance.")] = 0.7,
    wind_margin: MarginOpt = None,
    speed: SpeedOpt = None,
    payload_g: PayloadOpt = 0.0,
    home: Annotated[str | None, typer.Option(
        help="LAT,LON of the launch point, instead of the field file's home Point.")] = None,
    lanes: Annotated[str, typer.Option(
        help="best-sweep's lane headings: auto (a field with a notch or no-fly areas is "
             "also planned in cells, each at its own heading, and flown so where that "
             "costs less) or single (one heading for the whole field).")] = "auto",
) -> None:
    """Plan a survey of a field in the wind: lanes at the heading the energy model finds
    cheapest, split into sorties that each come home with the reserve, each leg's point of
    no return, and files for QGroundControl, MAVLink tools and GIS."""
    from windscout.files import check_replaceable
    from windscout.mission.decompose import cells_document
    from windscout.mission.field import load_field
    from windscout.mission.plan import plan_mission, write_mission_folder
    from windscout.mission.wind import WindCase, parse_margin, parse_wind
    from windscout.physics.vehicle import load_vehicle

    winds = WindCase(parse_wind(wind), parse_margin(wind_margin))
    profile = load_vehicle(vehicle)
    check_replaceable(out)  # before planning: never plan and then refuse to write
    area = load_field(field, home)
    planned = plan_mission(area, profile, winds, altitude, overlap, front_overlap, planner,
                           agent, speed, payload_g / 1000.0, camera=camera, gsd_cm=gsd,
                           lanes=lanes)
    cells = planned.decomposition
    how = (f"lanes {planned.lane_heading_deg:.0f}°" if planned.pattern is not None
           else f"{_count(len(cells.cells), 'cell')}" if cells is not None
           else f"agent on {planned.notes['scenario']}")
    title = (f"{area.name}: {_count(planned.report['sorties'], 'sortie')}, wind "
             f"{winds.wind.label()}, {profile.name}, {how}, {planned.altitude_m:g} m")
    written = write_mission_folder(out, planned, str(field), title)
    _print_report(planned.report, f"mission over {area.name} ({profile.name} at "
                  f"{planned.model.speed_mps:g} m/s, wind {winds.wind.label()}, margin "
                  f"{winds.margin.label()})")
    _print_camera(planned)
    if planned.pattern is not None:
        opts.console.print(
            f"lanes along {planned.lane_heading_deg:.1f}° (compass), {planned.spacing_m:.1f} m "
            f"apart at {planned.altitude_m:.1f} m, photo every {planned.trigger_m:.1f} m; best "
            f"of {planned.candidates} patterns", highlight=False)
    elif cells is not None:
        doc = cells_document(cells, planned.single_heading_wh)
        headings = ", ".join(f"{c['lane_heading_deg']:.0f}°" for c in doc["cells"])
        opts.console.print(
            f"{_count(len(cells.cells), 'cell')}, lanes along {headings} (compass, in flight "
            f"order), {planned.spacing_m:.1f} m apart at {planned.altitude_m:.1f} m, photo "
            f"every {planned.trigger_m:.1f} m: {planned.report['energy_wh']:.2f} Wh against "
            f"{planned.single_heading_wh:.2f} Wh at one heading; best of "
            f"{planned.candidates} patterns", highlight=False)
    else:
        n = planned.notes
        opts.console.print(
            f"agent {n['agent']} on {n['scenario']} at level {n['wind_level']:+g}, grid turned "
            f"{n['grid_turn_deg']:.0f}° and scaled to cells of {n['cell_m'][0]:.1f} x "
            f"{n['cell_m'][1]:.1f} m, {n['cells_flown']} cells flown, {n['moves_masked']} "
            f"moves off the field masked; coverage {100 * n['coverage']:.1f} % of the field "
            f"(best-sweep: {100 * n['best_sweep_coverage']:.1f} %, "
            f"{n['best_sweep_energy_wh']:.1f} Wh)", highlight=False)
    opts.console.print(f"wrote {len(written)} files to {out} (open mission.plan or "
                       "mission-sortie-N.plan in QGroundControl: Plan > Open)", highlight=False)


def _print_camera(planned) -> None:
    g, v = planned.geometry, planned.speed
    across, along = g.footprint_m
    opts.console.print(
        f"camera {g.camera.name} ({g.camera_source}): GSD {100 * g.gsd_m:.2f} cm/px at "
        f"{g.altitude_m:.1f} m, footprint {across:.1f} x {along:.1f} m, {planned.photos} "
        f"photos; survey speed {v.speed_mps:g} m/s ({v.capped_by})", highlight=False)


def score_cmd(
    mission: Annotated[Path, typer.Argument(
        help="A QGroundControl .plan or a QGC WPL 110/120 .waypoints file, from windscout "
             "or any other planner.")],
    field: Annotated[Path, typer.Option(help="The field GeoJSON the mission surveys.")],
    wind: WindOpt,
    vehicle: VehicleOpt = None,
    wind_margin: Annotated[str | None, typer.Option(
        "--wind-margin", help="EXTRA@DEGREES, as for plan; default: the margin the mission "
                              "was planned with (its summary.json, beside the file), else "
                              "none.")] = None,
    split: Annotated[bool, typer.Option(
        "--split/--as-written", help="--split: split the whole mission into the sorties the "
                                     "battery needs (for another tool's whole-survey file); "
                                     "default: score each sortie as the file has it.")
    ] = False,
    speed: Annotated[float | None, typer.Option(
        "--speed", help="Ground speed (m/s); default the file's cruise speed, else the "
                        "vehicle's.")] = None,
    payload_g: PayloadOpt = 0.0,
    camera: ScoreCameraOpt = None,
    json_: opts.JsonOption = None,
) -> None:
    """Predict a mission's energy and time with windscout's model: each sortie as written
    (or split by the battery with --split), its overrun where the battery cannot fly it,
    each leg's point of no return, and the share of the field the camera covers."""
    from windscout.files import write_text
    from windscout.mission.field import load_field
    from windscout.mission.plan import score_mission
    from windscout.mission.wind import WindCase, parse_margin, parse_wind
    from windscout.physics.vehicle import load_vehicle

    margin_text, margin_source = _margin_of(mission, wind_margin)
    winds = WindCase(parse_wind(wind), parse_margin(margin_text, (
        "--wind-margin" if margin_source == "--wind-margin" else f"{margin_source} wind_margin")))
    profile = load_vehicle(vehicle)
    area = load_field(field, home=_home_of(mission))
    cam, camera_source = _camera_of(mission, camera, profile)
    doc = score_mission(mission, area, profile, winds, split, speed, payload_g / 1000.0, cam)
    doc["field"] = str(field)
    doc["wind_margin_source"] = margin_source
    doc["camera_source"] = camera_source
    _print_report(doc, f"{mission.name} over {area.name} ({profile.name} at "
                  f"{doc['speed_mps']:g} m/s, wind {winds.wind.label()}, margin "
                  f"{winds.margin.label()} from {margin_source})")
    if json_ is not None:
        write_text(json_, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        opts.console.print(f"wrote {json_}")


def _margin_of(mission: Path, given: str | None) -> tuple[str | None, str]:
    """The margin to score with and where it came from: --wind-margin, else the summary.json
    `windscout plan` wrote beside the mission file, else none."""
    from windscout.errors import WindscoutError
    from windscout.mission.plan import SUMMARY

    if given is not None:
        return given, "--wind-margin"
    summary = mission.parent / SUMMARY
    if summary.is_file():
        try:
            margin = json.loads(summary.read_text()).get("wind_margin")
        except (OSError, ValueError, AttributeError):
            raise WindscoutError(f"{summary}: not the summary.json of a windscout mission; "
                                 "give --wind-margin") from None
        if margin is not None:
            if not isinstance(margin, str):
                raise WindscoutError(f"{summary}: wind_margin {margin!r} is not EXTRA@DEGREES; "
                                     "give --wind-margin")
            return margin, str(summary)
    return None, "none"


def _camera_of(mission: Path, given: str | None, vehicle):
    """The camera to count coverage with and where it came from: --camera, else the mission
    folder's (windscout plan writes camera.yaml beside summary.json, none for the paper's
    camera), else the vehicle's, else the paper's (`camera.survey_camera`)."""
    from windscout.mission.camera import load_camera, paper_camera_profile, survey_camera
    from windscout.mission.plan import CAMERA_FILE, SUMMARY

    if given is not None:
        return load_camera(given), "--camera"
    if (mission.parent / SUMMARY).is_file():
        own = mission.parent / CAMERA_FILE
        if own.is_file():
            return load_camera(own), str(own)
        return paper_camera_profile(), f"{mission.parent / SUMMARY} (no {CAMERA_FILE})"
    return survey_camera(vehicle)


def _home_of(mission: Path) -> str:
    """The mission's home as 'LAT,LON' (the field file need not have one for scoring)."""
    from windscout.mission.read import read_mission

    lon, lat, _ = read_mission(mission).home
    return f"{lat!r},{lon!r}"


def _print_report(report: dict, title: str) -> None:
    table = Table(title=title)
    for col in ("sortie", "waypoints", "distance km", "time min", "energy Wh", "usable Wh",
                "used %", "worst case Wh", "overrun Wh"):
        table.add_column(col, justify="right")
    for s in report["sortie_figures"]:
        table.add_row(str(s["sortie"]), str(s["waypoints"]), f"{s['distance_m'] / 1000:.2f}",
                      f"{s['flight_time_s'] / 60:.1f}", f"{s['energy_wh']:.2f}",
                      f"{s['usable_wh']:.2f}", f"{100 * s['energy_wh'] / s['usable_wh']:.0f}",
                      f"{s['worst_case_wh']:.2f}", f"{s['overrun_wh']:.2f}")
    table.add_row("all", "", f"{report['distance_m'] / 1000:.2f}",
                  f"{report['flight_time_s'] / 60:.1f}", f"{report['energy_wh']:.2f}", "", "",
                  "", f"{report['overrun_wh']:.2f}", style="bold")
    opts.console.print(table)
    pnr = [leg for leg in report["legs"] if leg["point_of_no_return"]["on_leg"]]
    opts.console.print(f"{_count(report['sorties'], 'sortie')}, coverage "
                       f"{100 * report['coverage']:.1f} % of the field, "
                       f"{_count(len(report['legs']), 'leg')}, {len(pnr)} with a point of no "
                       "return on them", highlight=False)
    if report["legs_speed_capped"]:
        opts.console.print(f"{_count(report['legs_speed_capped'], 'leg')} flown slower than "
                           f"{report['speed_mps']:g} m/s: the wind would need more than the "
                           "vehicle's maximum airspeed", highlight=False)
    if report["overrun_wh"] > 0:
        over = [s for s in report["sortie_figures"] if s["overrun_wh"] > 0]
        for s in over:
            where = s["runs_out"]["reserve_from"]
            opts.console.print(
                f"sortie {s['sortie']} needs {s['overrun_wh']:.2f} Wh more than the usable "
                f"battery: the reserve is reached on leg {where['leg']} at {where['lat']:.6f}, "
                f"{where['lon']:.6f}", highlight=False)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def register(app: typer.Typer) -> None:
    """Add plan and score to the `windscout` app."""
    app.command("plan")(plan_cmd)
    app.command("score")(score_cmd)
