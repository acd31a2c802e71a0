"""The mission commands of the `windscout` CLI: plan and score (registered by
`windscout.cli.root`; the work is `windscout.mission.service`'s, this module parses and prints).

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

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from windscout.cli.common import JsonOption, choices, console
from windscout.mission.limits import LANE_MODES, MAX_WIND_MPS, PLANNERS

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
        metavar=choices(PLANNERS),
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
        metavar=choices(LANE_MODES),
        help="best-sweep's lane headings: auto (a field with a notch or no-fly areas is "
             "also planned in cells, each at its own heading, and flown so where that "
             "costs less) or single (one heading for the whole field).")] = "auto",
) -> None:
    """Plan a survey of a field in the wind, as files a drone flies.

    Lanes at the heading the energy model finds cheapest, split into sorties that each come
    home with the battery's reserve, each leg's point of no return. Prints the sorties'
    distance, time and energy; writes into --out mission.plan (the whole survey),
    mission-sortie-N.plan and .waypoints (one battery each, for QGroundControl and MAVLink
    tools), mission.geojson, mission.kml, mission.png and summary.json.

    \b
    Example:
        windscout plan src/windscout/data/fields/example.geojson --wind 8@250 \\
            --out runs/mission
    """
    from windscout.mission.decompose import cells_document
    from windscout.mission.service import plan_survey
    from windscout.text import counted

    survey = plan_survey(field, wind, out, vehicle, planner, agent, camera, altitude, gsd,
                         overlap, front_overlap, wind_margin, speed, payload_g, home, lanes)
    planned, area, profile, winds = survey.planned, survey.area, survey.profile, survey.winds
    cells = planned.decomposition
    _print_report(planned.report, f"mission over {area.name} ({profile.name} at "
                  f"{planned.model.speed_mps:g} m/s, wind {winds.wind.label()}, margin "
                  f"{winds.margin.label()})")
    _print_camera(planned)
    if planned.pattern is not None:
        console.print(
            f"lanes along {planned.lane_heading_deg:.1f}° (compass), {planned.spacing_m:.1f} m "
            f"apart at {planned.altitude_m:.1f} m, photo every {planned.trigger_m:.1f} m; best "
            f"of {counted(planned.candidates, 'pattern')}", highlight=False)
    elif cells is not None:
        doc = cells_document(cells, planned.single_heading_wh)
        headings = ", ".join(f"{c['lane_heading_deg']:.0f}°" for c in doc["cells"])
        console.print(
            f"{counted(len(cells.cells), 'cell')}, lanes along {headings} (compass, in flight "
            f"order), {planned.spacing_m:.1f} m apart at {planned.altitude_m:.1f} m, photo "
            f"every {planned.trigger_m:.1f} m: {planned.report['energy_wh']:.2f} Wh against "
            f"{planned.single_heading_wh:.2f} Wh at one heading; best of "
            f"{counted(planned.candidates, 'pattern')}", highlight=False)
    else:
        n = planned.notes
        console.print(
            f"agent {n['agent']} on {n['scenario']} at level {n['wind_level']:+g}, grid turned "
            f"{n['grid_turn_deg']:.0f}° and scaled to cells of {n['cell_m'][0]:.1f} x "
            f"{n['cell_m'][1]:.1f} m, {counted(n['cells_flown'], 'cell')} flown, "
            f"{counted(n['moves_masked'], 'move')} off the field masked; coverage "
            f"{100 * n['coverage']:.1f} % of the field "
            f"(best-sweep: {100 * n['best_sweep_coverage']:.1f} %, "
            f"{n['best_sweep_energy_wh']:.1f} Wh)", highlight=False)
    console.print(f"wrote {counted(len(survey.written), 'file')} to {out} (open mission.plan or "
                  "mission-sortie-N.plan in QGroundControl: Plan > Open)", highlight=False)


def _print_camera(planned) -> None:
    from windscout.text import counted

    g, v = planned.geometry, planned.speed
    across, along = g.footprint_m
    console.print(
        f"camera {g.camera.name} ({g.camera_source}): GSD {100 * g.gsd_m:.2f} cm/px at "
        f"{g.altitude_m:.1f} m, footprint {across:.1f} x {along:.1f} m, "
        f"{counted(planned.photos, 'photo')}; survey speed {v.speed_mps:g} m/s "
        f"({v.capped_by})", highlight=False)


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
    json_: JsonOption = None,
) -> None:
    """Predict a mission's energy and time with windscout's model.

    Any planner's mission: each sortie as written (or split by the battery with --split),
    its overrun where the battery cannot fly it, each leg's point of no return, and the
    share of the field the camera covers. Prints a table; --json writes the figures.

    \b
    Example:
        windscout score runs/mission/mission.plan --wind 8@250 \\
            --field src/windscout/data/fields/example.geojson
    """
    from windscout.files import write_text
    from windscout.mission.service import score_survey

    scored = score_survey(mission, field, wind, vehicle, wind_margin, split, speed, payload_g,
                          camera)
    doc, area, profile, winds = scored.doc, scored.area, scored.profile, scored.winds
    margin_source = scored.margin_source
    _print_report(doc, f"{mission.name} over {area.name} ({profile.name} at "
                  f"{doc['speed_mps']:g} m/s, wind {winds.wind.label()}, margin "
                  f"{winds.margin.label()} from {margin_source})")
    if json_ is not None:
        write_text(json_, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        console.print(f"wrote {json_}")


def _print_report(report: dict, title: str) -> None:
    from windscout.text import counted

    battery = report["battery_wh"]
    table = Table(title=title)
    for col in ("sortie", "waypoints", "distance km", "time min", "energy Wh", "energy %",
                "usable Wh", "worst case Wh", "overrun Wh"):
        table.add_column(col, justify="right")
    for s in report["sortie_figures"]:
        # energy %: the share of the whole battery, as evaluate's and fly's energy %
        table.add_row(str(s["sortie"]), str(s["waypoints"]), f"{s['distance_m'] / 1000:.2f}",
                      f"{s['flight_time_s'] / 60:.1f}", f"{s['energy_wh']:.2f}",
                      f"{100 * s['energy_wh'] / battery:.1f}", f"{s['usable_wh']:.2f}",
                      f"{s['worst_case_wh']:.2f}", f"{s['overrun_wh']:.2f}")
    table.add_row("all", "", f"{report['distance_m'] / 1000:.2f}",
                  f"{report['flight_time_s'] / 60:.1f}", f"{report['energy_wh']:.2f}", "", "",
                  "", f"{report['overrun_wh']:.2f}", style="bold")
    console.print(table)
    console.print(f"energy %: the share of the {battery:g} Wh battery; usable Wh: what a sortie "
                  f"may use, {100 * report['usable_wh'] / battery:.0f} % of it (the rest is the "
                  "reserve)", highlight=False)
    pnr = [leg for leg in report["legs"] if leg["point_of_no_return"]["on_leg"]]
    console.print(f"{counted(report['sorties'], 'sortie')}, coverage "
                  f"{100 * report['coverage']:.1f} % of the field, "
                  f"{counted(len(report['legs']), 'leg')}, {len(pnr)} with a point of no "
                  "return on them", highlight=False)
    if report["legs_speed_capped"]:
        console.print(f"{counted(report['legs_speed_capped'], 'leg')} flown slower than "
                      f"{report['speed_mps']:g} m/s: the wind would need more than the "
                      "vehicle's maximum airspeed", highlight=False)
    if report["overrun_wh"] > 0:
        over = [s for s in report["sortie_figures"] if s["overrun_wh"] > 0]
        for s in over:
            where = s["runs_out"]["reserve_from"]
            console.print(
                f"sortie {s['sortie']} needs {s['overrun_wh']:.2f} Wh more than the usable "
                f"battery: the reserve is reached on leg {where['leg']} at {where['lat']:.6f}, "
                f"{where['lon']:.6f}", highlight=False)


COMMANDS = {"plan": plan_cmd, "score": score_cmd}


def register(app: typer.Typer) -> None:
    """Add this module's COMMANDS to the `windscout` app."""
    for name, command in COMMANDS.items():
        app.command(name)(command)
