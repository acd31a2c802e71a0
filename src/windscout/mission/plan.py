"""`windscout plan` and `windscout score` without the command line: plan a field, write the
mission folder atomically, score a mission file."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from windscout.errors import WindscoutError
from windscout.files import folder_writer, write_text
from windscout.mission.camera import (
    CameraProfile,
    SurveyGeometry,
    SurveySpeed,
    camera_summary,
    check_side_overlap,
    photo_count,
    qgc_camera_calc,
    survey_camera,
    survey_geometry,
    survey_speed,
)
from windscout.mission.decompose import (
    LANE_MODES,
    DecomposedPlan,
    cells_document,
    decomposed_sweep,
)
from windscout.mission.export import (
    geojson_document,
    mission_items,
    plan_document,
    waypoints_text,
    write_json,
    write_kml,
    write_map,
)
from windscout.mission.field import Field
from windscout.mission.limits import PLANNERS
from windscout.mission.read import mission_sorties, read_mission
from windscout.mission.score import coverage, mission_report
from windscout.mission.sorties import CUT_TOLERANCE_WH, FlightModel, Sortie, split_sorties
from windscout.mission.sweep import SweepPattern, best_sweep, check_overlap
from windscout.mission.wind import WindCase
from windscout.physics.vehicle import VehicleProfile, vehicle_to_yaml

SUMMARY = "summary.json"
CAMERA_FILE = "camera.yaml"
WHOLE_PLAN = "mission.plan"  # the whole survey, its sorties in order (beside each sortie's file)


@dataclass(frozen=True)
class PlannedMission:
    """A planned survey: the whole path (n, 3) with camera flags, its sorties and figures;
    `pattern` is best-sweep's choice (None for the agent planner, see `notes`); `geometry`
    and `speed` what the camera gave it (`mission.camera`)."""

    field: Field
    model: FlightModel
    planner: str
    xyz: np.ndarray
    camera: np.ndarray
    sorties: list[Sortie]
    pattern: SweepPattern | None
    candidates: int
    altitude_m: float
    side_overlap: float
    forward_overlap: float
    spacing_m: float
    trigger_m: float
    report: dict
    notes: dict
    geometry: SurveyGeometry
    speed: SurveySpeed
    photos: int
    # best-sweep in cells (`windscout.mission.decompose`; None: one heading) and the
    # single-heading plan's energy it was compared with (Wh, forecast; None: not compared)
    decomposition: DecomposedPlan | None = None
    single_heading_wh: float | None = None

    @property
    def lane_heading_deg(self) -> float | None:
        """Compass direction (deg, [0, 180)) the lanes run along (best-sweep, one heading)."""
        return None if self.pattern is None else (90.0 - self.pattern.angle_deg) % 180.0


def plan_mission(field: Field, vehicle: VehicleProfile, winds: WindCase,
                 altitude_m: float | None, side_overlap: float, forward_overlap: float,
                 planner: str = "best-sweep", agent: str | Path | None = None,
                 speed_mps: float | None = None, payload_kg: float = 0.0,
                 camera: str | Path | None = None, gsd_cm: float | None = None,
                 lanes: str = "auto") -> PlannedMission:
    """Plan the survey of `field` with `planner` (best-sweep: `windscout.mission.sweep`;
    agent: `windscout.mission.agent_plan`, flying the agent file or run folder `agent`) with
    `camera` (a shipped name or a YAML file; default the vehicle's, else the paper's) at
    `altitude_m` or the altitude of `gsd_cm` (`camera.survey_geometry`), at the ground speed
    `camera.survey_speed` gives (`speed_mps`: --speed, default the vehicle's cruise speed),
    and split it into sorties that each come home with the reserve in every wind of `winds`
    (`verify_margin`). best-sweep with `lanes` "auto" also plans the field in cells, each at
    its own heading (`windscout.mission.decompose`), and flies that where it is cheaper and
    sees as much; "single": one heading."""
    if lanes not in LANE_MODES:
        raise WindscoutError(f"--lanes '{lanes}': allowed {', '.join(LANE_MODES)}")
    if planner not in PLANNERS:
        raise WindscoutError(f"--planner '{planner}': allowed {', '.join(PLANNERS)}")
    if (planner == "agent") != (agent is not None):
        raise WindscoutError("--planner agent needs --agent RUN (a trained agent's folder or "
                             ".npz), and --agent needs --planner agent")
    side_overlap = check_overlap(side_overlap, "--overlap")
    forward_overlap = check_overlap(forward_overlap, "--front-overlap")
    if speed_mps is not None:
        speed_mps = check_speed(speed_mps, vehicle)
    geometry = survey_geometry(*survey_camera(vehicle, camera), altitude_m, gsd_cm,
                               side_overlap, forward_overlap)
    check_side_overlap(geometry, field)
    speed = survey_speed(geometry, vehicle, speed_mps)
    model = FlightModel(vehicle, field, winds, speed.speed_mps,
                        check_payload(payload_kg, vehicle))
    altitude_m = geometry.altitude_m
    decomposition, single_wh = None, None
    if planner == "agent":
        from windscout.mission.agent_plan import agent_path

        xyz, cam, notes = agent_path(model, agent, geometry)
        sorties = split_sorties(model, xyz, cam)
        pattern, candidates = None, 1
    else:
        sweep = best_sweep(model, altitude_m, geometry.spacing_m, geometry.footprint_m[0])
        xyz, cam, sorties = sweep.xyz, sweep.camera, sweep.sorties
        pattern, candidates, notes = sweep.pattern, sweep.candidates, {}
        if lanes == "auto":
            cells = _in_cells(model, altitude_m, geometry.spacing_m, geometry.camera, sweep)
            if cells is not None:
                xyz, cam, sorties, pattern = cells.xyz, cells.camera, cells.sorties, None
                candidates += cells.candidates
            decomposition, single_wh = cells, sweep.energy_wh
    sorties = verify_margin(model, xyz, cam, sorties)
    report = mission_report(model, sorties, geometry.camera)
    if planner == "agent":  # what the lawnmower would cover, beside the agent's coverage
        lawnmower = best_sweep(model, altitude_m, geometry.spacing_m, geometry.footprint_m[0])
        notes["coverage"] = report["coverage"]
        notes["best_sweep_coverage"] = round(coverage(field, lawnmower.sorties,
                                                      geometry.camera), 6)
        notes["best_sweep_energy_wh"] = round(lawnmower.energy_wh, 6)
    photos = sum(photo_count(s.xyz, s.camera, geometry.trigger_m) for s in sorties)
    return PlannedMission(field, model, planner, xyz, cam, sorties, pattern, candidates,
                          altitude_m, side_overlap, forward_overlap, geometry.spacing_m,
                          geometry.trigger_m, report, notes, geometry, speed, photos,
                          decomposition, single_wh)


def _in_cells(model: FlightModel, altitude_m: float, spacing_m: float, camera, sweep
              ) -> DecomposedPlan | None:
    """The survey in cells when it costs less than the single-heading `sweep` (and sees as
    much of the field, less `decompose.COVERAGE_SLACK`), else None."""
    seen = coverage(model.field, sweep.sorties, camera)
    cells = decomposed_sweep(model, altitude_m, spacing_m, camera.footprint_m(altitude_m)[0],
                             sweep, seen)
    return cells if cells is not None and cells.energy_wh < sweep.energy_wh else None


# A split re-planned this many times at most, each time with the planning budget lowered by
# what the worst wind of the margin needed beyond the usable battery.
MARGIN_ROUNDS = 6


def verify_margin(model: FlightModel, xyz: np.ndarray, camera: np.ndarray,
                  sorties: list[Sortie]) -> list[Sortie]:
    """The sorties, each checked over every wind the margin promises (`WindCase.worst_case`,
    an optimiser over the whole set, not only the sampled cases the split planned with): a
    sortie whose worst wind needs more than the usable battery makes the path split again
    with the planning budget lowered by the excess (and `CUT_TOLERANCE_WH`), up to
    MARGIN_ROUNDS times. Raises WindscoutError if it still does not fit."""
    if model.winds.margin.none:
        return sorties
    usable = model.vehicle.usable_wh
    for _ in range(MARGIN_ROUNDS):
        worst = max(model.winds.worst_case(lambda w, s=s: model.path_wh_in(s.xyz, w)).energy_wh
                    for s in sorties)
        if worst <= usable:
            return sorties
        model.budget_wh -= worst - usable + CUT_TOLERANCE_WH
        sorties = split_sorties(model, xyz, camera)
    raise WindscoutError(f"no split keeps every sortie within {usable:.1f} Wh in every wind of "
                         f"the margin {model.winds.margin.label()}; lower the margin or use a "
                         "vehicle with a larger battery")


def check_speed(speed_mps: float | None, vehicle: VehicleProfile) -> float:
    """`--speed`: a ground speed in (0, the vehicle's maximum airspeed]; None: its cruise."""
    if speed_mps is None:
        return float(vehicle.cruise_speed_mps)
    if not (math.isfinite(speed_mps) and 0 < speed_mps <= vehicle.max_airspeed_mps):
        raise WindscoutError(f"--speed {speed_mps:g}: allowed 0 < speed <= "
                             f"{vehicle.max_airspeed_mps:g} m/s (the maximum airspeed of "
                             f"{vehicle.name})")
    return float(speed_mps)


def check_payload(payload_kg: float, vehicle: VehicleProfile) -> float:
    """`--payload-g` (as kg): 0 up to the vehicle's own mass (the fitted M100 flew 0-0.75 kg
    on 3.71 kg; twice the mass is far outside any profile's fit)."""
    if not (math.isfinite(payload_kg) and 0 <= payload_kg <= vehicle.mass_kg):
        raise WindscoutError(f"--payload-g {1000 * payload_kg:g}: allowed 0 to "
                             f"{1000 * vehicle.mass_kg:g} g (the mass of {vehicle.name})")
    return float(payload_kg)


def summary_document(p: PlannedMission, field_path: str) -> dict:
    doc = {
        "field": field_path, "planner": p.planner, "speed_mps": p.model.speed_mps,
        "payload_g": round(1000 * p.model.payload_kg, 6),
        "altitude_m": p.altitude_m, "side_overlap": p.side_overlap,
        "forward_overlap": p.forward_overlap, "lane_spacing_m": round(p.spacing_m, 6),
        "trigger_distance_m": round(p.trigger_m, 6),
        "gsd_cm_per_px": 100.0 * p.geometry.gsd_m, "photos": p.photos,
        "camera": camera_summary(p.geometry, p.photos),
        "survey_speed": {"speed_mps": p.speed.speed_mps, "capped_by": p.speed.capped_by,
                         "requested_by": p.speed.requested_by,
                         "limits_mps": p.speed.limits_mps},
    }
    if p.pattern is not None:
        doc["pattern"] = {"lane_heading_deg": round(p.lane_heading_deg, 3),
                          "from_far_side": p.pattern.from_far_side,
                          "first_lane_reversed": p.pattern.first_reversed,
                          "lanes": p.pattern.lanes,
                          "patterns_tried": p.candidates}
    if p.planner == "best-sweep":
        doc["lanes"] = "per-cell" if p.decomposition is not None else "single"
    if p.decomposition is not None:
        doc.update(cells_document(p.decomposition, p.single_heading_wh))
    if p.notes:
        doc["agent"] = p.notes
    doc.update(p.report)
    return doc


def write_mission_folder(out: Path, p: PlannedMission, field_path: str, title: str
                         ) -> list[Path]:
    """Write every file of the mission into `out`, all at once (`files.folder_writer`): an
    earlier mission folder there is replaced only if it holds nothing but what windscout
    wrote; a folder of the user's, or one the user added a file to, is refused."""
    with folder_writer(out) as tmp:
        names = _write_all(tmp, p, field_path, title)
    return [Path(out) / n for n in names]


def _write_all(folder: Path, p: PlannedMission, field_path: str, title: str) -> list[str]:
    field, speed = p.field, p.model.speed_mps
    survey = {"camera_calc": qgc_camera_calc(p.geometry), "trigger_m": p.trigger_m,
              "angle_deg": 0.0 if p.pattern is None else round(p.lane_heading_deg, 3)}
    names = []
    every = []
    for n, s in enumerate(p.sorties, start=1):
        items = mission_items(field, s.xyz, s.camera, speed, p.trigger_m,
                              p.model.commanded_speeds_mps(s.xyz))
        every.extend(items)
        name = f"mission-sortie-{n}.plan"
        write_json(folder / name, plan_document(field, items, speed, survey))
        names.append(name)
        write_text(folder / f"mission-sortie-{n}.waypoints", waypoints_text(field, items))
        names.append(f"mission-sortie-{n}.waypoints")
    # The whole survey, sortie after sortie: each ends with a return to launch and the next
    # begins with a take-off (`read.mission_sorties` splits it there again).
    write_json(folder / WHOLE_PLAN, plan_document(field, every, speed, survey))
    names.insert(0, WHOLE_PLAN)
    write_json(folder / "mission.geojson",
               geojson_document(field, p.xyz, p.sorties, p.report))
    names.append("mission.geojson")
    write_kml(folder / "mission.kml", field, p.sorties, p.report)
    names.append("mission.kml")
    write_map(folder / "mission.png", field, p.sorties, p.report,
              p.model.wind_at(p.altitude_m)[0], title)
    names.append("mission.png")
    write_text(folder / "vehicle.yaml", vehicle_to_yaml(p.model.vehicle))
    names.append("vehicle.yaml")
    if not p.geometry.camera.is_paper:
        write_text(folder / CAMERA_FILE, yaml.safe_dump(p.geometry.camera.document(),
                                                        sort_keys=False, width=100,
                                                        allow_unicode=True))
        names.append(CAMERA_FILE)
    names.append(SUMMARY)
    write_json(folder / SUMMARY, {**summary_document(p, field_path), "files": names})
    return names


def score_mission(mission_file: Path, field: Field, vehicle: VehicleProfile,
                  winds: WindCase, split: bool = False, speed_mps: float | None = None,
                  payload_kg: float = 0.0, camera: CameraProfile | None = None) -> dict:
    """`windscout score`: the mission's sorties as written (or, `split`, the whole survey
    split by the battery), with every figure of `score.mission_report`, for the mission's
    own home and ground speed; coverage with `camera`'s footprint (default the vehicle's
    camera, else the paper's)."""
    model, sorties = scored_sorties(mission_file, field, vehicle, winds, split, speed_mps,
                                    payload_kg)
    if camera is None:
        camera = survey_camera(vehicle)[0]
    doc = {"mission": str(mission_file), "split": split, "camera": camera.name}
    doc.update(mission_report(model, sorties, camera))
    return doc


def scored_sorties(mission_file: Path, field: Field, vehicle: VehicleProfile,
                   winds: WindCase, split: bool = False, speed_mps: float | None = None,
                   payload_kg: float = 0.0) -> tuple[FlightModel, list[Sortie]]:
    """The mission file read (`read.read_mission`), put in the field's local metric frame
    (x east, y north, m; z above home) with the mission's own home: its sorties as written
    (`read.mission_sorties`: each ends where the file returns to launch or lands, and one
    that ends elsewhere gets its way home), or with `split` the whole of it split into the
    sorties the battery needs (`split_sorties`, flying on where even a fresh battery cannot:
    the report shows the overrun). The ground speed is `speed_mps`, else the file's cruise
    speed (its first speed item, or the .plan's cruiseSpeed), else the vehicle's."""
    mission = read_mission(mission_file)
    paths, home = mission_sorties(mission, field.to_xy)
    scored = dataclasses.replace(field, home_xy=home)
    speed = speed_mps if speed_mps is not None else mission.cruise_speed_mps
    model = FlightModel(vehicle, scored, winds, check_speed(speed, vehicle)
                        if speed is not None else None, check_payload(payload_kg, vehicle))
    if split:
        xyz = np.vstack([paths[0][0][:1]] + [p[1:] for p, _ in paths])
        camera = np.concatenate([c for _, c in paths])
        return model, split_sorties(model, xyz, camera, strict=False)
    sorties = []
    for xyz, camera in paths:
        if np.linalg.norm(xyz[-1] - model.home) > 1e-6:
            back = model.return_path(xyz[-1])
            xyz = np.vstack([xyz, back[1:]])
            camera = np.r_[camera, np.zeros(len(back) - 1, bool)]
        sorties.append(Sortie(xyz=xyz, camera=camera))
    return model, sorties
