"""`windscout plan` and `windscout score` from their arguments to their results: the work the
commands do between parsing and printing (`cli/mission.py` only parses and prints).

    from windscout.mission.service import plan_survey, score_survey

    survey = plan_survey(Path("field.geojson"), "8@250", Path("runs/mission"))
    survey.planned.report["energy_wh"], survey.written      # the figures, the files written
    scored = score_survey(Path("runs/mission/mission.plan"), Path("field.geojson"), "8@250")
    scored.doc                                              # what `score --json` writes

`plan_survey`: the forecast (and margin) read, the vehicle profile loaded, --out checked
before any planning (never plan and then refuse to write), the field loaded, the survey
planned (`plan.plan_mission`) and every file written at once (`plan.write_mission_folder`,
the map titled by `mission_title`).

`score_survey`: the margin is --wind-margin, else the `wind_margin` of the summary.json that
`windscout plan` wrote beside the file (`margin_of`), else none; the field gets the mission's
own home (`home_of`); the camera whose footprint coverage counts is --camera, else the
mission folder's camera.yaml (the paper's camera when the folder has none), else the
vehicle's, else the paper's (`camera_of`).

Bad input raises `WindscoutError` (the CLI prints it as one line, exit code 2).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from windscout.errors import WindscoutError
from windscout.mission.field import Field, load_field
from windscout.mission.plan import (
    CAMERA_FILE,
    SUMMARY,
    WHOLE_PLAN,
    PlannedMission,
    plan_mission,
    score_mission,
    write_mission_folder,
)
from windscout.mission.wind import WindCase, parse_margin, parse_wind
from windscout.physics.vehicle import VehicleProfile, load_vehicle
from windscout.text import counted

MARGIN_OPTION = "--wind-margin"


@dataclass(frozen=True)
class Survey:
    """A planned survey and where it went: the plan, its field, vehicle and winds, and the
    files written into the mission folder."""

    planned: PlannedMission
    area: Field
    profile: VehicleProfile
    winds: WindCase
    written: list[Path]


@dataclass(frozen=True)
class Scored:
    """A scored mission: `doc` is what `score --json` writes (`plan.score_mission`'s
    figures with the field, margin and camera sources added)."""

    doc: dict[str, Any]
    area: Field
    profile: VehicleProfile
    winds: WindCase
    margin_source: str


def plan_survey(field: Path, wind: str, out: Path, vehicle: str | None = None,
                planner: str = "best-sweep", agent: Path | None = None,
                camera: str | None = None, altitude_m: float | None = None,
                gsd_cm: float | None = None, overlap: float = 0.5,
                front_overlap: float = 0.7, wind_margin: str | None = None,
                speed_mps: float | None = None, payload_g: float = 0.0,
                home: str | None = None, lanes: str = "auto") -> Survey:
    """`windscout plan FIELD --wind WIND --out OUT`: plan and write the mission folder (the
    arguments are plan's options; see `plan.plan_mission`)."""
    from windscout.files import check_replaceable

    winds = WindCase(parse_wind(wind), parse_margin(wind_margin))
    profile = load_vehicle(vehicle)
    check_replaceable(out)  # before planning: never plan and then refuse to write
    area = load_field(field, home)
    planned = plan_mission(area, profile, winds, altitude_m, overlap, front_overlap, planner,
                           agent, speed_mps, payload_g / 1000.0, camera=camera, gsd_cm=gsd_cm,
                           lanes=lanes)
    written = write_mission_folder(out, planned, str(field),
                                   mission_title(planned, area, profile, winds))
    return Survey(planned, area, profile, winds, written)


def mission_title(planned: PlannedMission, area: Field, profile: VehicleProfile,
                  winds: WindCase) -> str:
    """The title of the mission's map (mission.png): field, sorties, wind, vehicle, how the
    lanes run and the altitude."""
    cells = planned.decomposition
    how = (f"lanes {planned.lane_heading_deg:.0f}°" if planned.pattern is not None
           else f"{counted(len(cells.cells), 'cell')}" if cells is not None
           else f"agent on {planned.notes['scenario']}")
    return (f"{area.name}: {counted(planned.report['sorties'], 'sortie')}, wind "
            f"{winds.wind.label()}, {profile.name}, {how}, {planned.altitude_m:g} m")


def score_survey(mission: Path, field: Path, wind: str, vehicle: str | None = None,
                 wind_margin: str | None = None, split: bool = False,
                 speed_mps: float | None = None, payload_g: float = 0.0,
                 camera: str | None = None) -> Scored:
    """`windscout score MISSION --field FIELD --wind WIND`: the mission's predicted energy,
    time, coverage and points of no return (see `plan.score_mission`). MISSION is a file, or
    the --out folder of `windscout plan`, whose WHOLE_PLAN is scored: its sorties numbered as
    `windscout fly mission` numbers the folder's."""
    if mission.is_dir() and (mission / WHOLE_PLAN).is_file():
        mission = mission / WHOLE_PLAN
    margin_text, margin_source = margin_of(mission, wind_margin)
    winds = WindCase(parse_wind(wind), parse_margin(margin_text, (
        MARGIN_OPTION if margin_source == MARGIN_OPTION else f"{margin_source} wind_margin")))
    profile = load_vehicle(vehicle)
    area = load_field(field, home=home_of(mission))
    cam, camera_source = camera_of(mission, camera, profile)
    doc = score_mission(mission, area, profile, winds, split, speed_mps, payload_g / 1000.0,
                        cam)
    doc["field"] = str(field)
    doc["wind_margin_source"] = margin_source
    doc["camera_source"] = camera_source
    return Scored(doc, area, profile, winds, margin_source)


def margin_of(mission: Path, given: str | None) -> tuple[str | None, str]:
    """The margin to score with and where it came from: --wind-margin, else the summary.json
    `windscout plan` wrote beside the mission file, else none."""
    if given is not None:
        return given, MARGIN_OPTION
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


def camera_of(mission: Path, given: str | None, vehicle: VehicleProfile):
    """The camera to count coverage with and where it came from: --camera, else the mission
    folder's (windscout plan writes camera.yaml beside summary.json, none for the paper's
    camera), else the vehicle's, else the paper's (`camera.survey_camera`)."""
    from windscout.mission.camera import load_camera, paper_camera_profile, survey_camera

    if given is not None:
        return load_camera(given), "--camera"
    if (mission.parent / SUMMARY).is_file():
        own = mission.parent / CAMERA_FILE
        if own.is_file():
            return load_camera(own), str(own)
        return paper_camera_profile(), f"{mission.parent / SUMMARY} (no {CAMERA_FILE})"
    return survey_camera(vehicle)


def home_of(mission: Path) -> str:
    """The mission's home as 'LAT,LON' (the field file need not have one for scoring or
    flying it)."""
    from windscout.mission.read import read_mission

    lon, lat, _ = read_mission(mission).home
    return f"{lat!r},{lon!r}"
