"""`windscout plan` and `windscout score` without the command line: plan a field, write the
mission folder atomically, score a mission file."""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from windscout.errors import WindscoutError
from windscout.files import write_text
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
from windscout.mission.read import mission_path, read_mission
from windscout.mission.score import mission_report
from windscout.mission.sorties import FlightModel, Sortie, split_sorties
from windscout.mission.sweep import (
    SweepPattern,
    best_sweep,
    check_altitude,
    check_overlap,
    lane_spacing_m,
    paper_camera,
    trigger_distance_m,
)
from windscout.mission.wind import WindCase
from windscout.physics.vehicle import VehicleProfile, vehicle_to_yaml

PLANNERS = ("best-sweep", "agent")
SUMMARY = "summary.json"


@dataclass(frozen=True)
class PlannedMission:
    """A planned survey: the whole path (n, 3) with camera flags, its sorties and figures;
    `pattern` is best-sweep's choice (None for the agent planner, see `notes`)."""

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

    @property
    def lane_heading_deg(self) -> float | None:
        """Compass direction (deg, [0, 180)) the lanes run along (best-sweep)."""
        return None if self.pattern is None else (90.0 - self.pattern.angle_deg) % 180.0


def check_out_folder(out: Path) -> None:
    """`out` must be new, empty or an earlier mission folder (which is replaced)."""
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                              and not (out / SUMMARY).is_file())):
        raise WindscoutError(f"--out {out} exists and is not a windscout mission folder "
                             f"(no {SUMMARY}); choose a new folder")


def plan_mission(field: Field, vehicle: VehicleProfile, winds: WindCase, altitude_m: float,
                 side_overlap: float, forward_overlap: float, planner: str = "best-sweep",
                 agent: str | Path | None = None) -> PlannedMission:
    """Plan the survey of `field` with `planner` (best-sweep: `windscout.mission.sweep`;
    agent: `windscout.mission.agent_plan`, flying the agent file or run folder `agent`) and
    split it into sorties."""
    if planner not in PLANNERS:
        raise WindscoutError(f"--planner '{planner}': allowed {', '.join(PLANNERS)}")
    if (planner == "agent") != (agent is not None):
        raise WindscoutError("--planner agent needs --agent RUN (a trained agent's folder or "
                             ".npz), and --agent needs --planner agent")
    altitude_m = check_altitude(altitude_m)
    side_overlap = check_overlap(side_overlap, "--overlap")
    forward_overlap = check_overlap(forward_overlap, "--front-overlap")
    camera = paper_camera()
    model = FlightModel(vehicle, field, winds)
    if planner == "agent":
        from windscout.mission.agent_plan import agent_path

        xyz, cam, notes = agent_path(model, agent)
        altitude_m = float(xyz[1, 2])
        sorties = split_sorties(model, xyz, cam)
        pattern, candidates = None, 1
    else:
        spacing = lane_spacing_m(altitude_m, side_overlap, camera)
        sweep = best_sweep(model, altitude_m, spacing, camera.footprint_m(altitude_m)[0])
        xyz, cam, sorties = sweep.xyz, sweep.camera, sweep.sorties
        pattern, candidates, notes = sweep.pattern, sweep.candidates, {}
    spacing = lane_spacing_m(altitude_m, side_overlap, camera)
    trigger = trigger_distance_m(altitude_m, forward_overlap, camera)
    report = mission_report(model, sorties, camera)
    return PlannedMission(field, model, planner, xyz, cam, sorties, pattern, candidates,
                          altitude_m, side_overlap, forward_overlap, spacing, trigger, report,
                          notes)


def summary_document(p: PlannedMission, field_path: str) -> dict:
    doc = {
        "field": field_path, "planner": p.planner,
        "altitude_m": p.altitude_m, "side_overlap": p.side_overlap,
        "forward_overlap": p.forward_overlap, "lane_spacing_m": round(p.spacing_m, 6),
        "trigger_distance_m": round(p.trigger_m, 6),
    }
    if p.pattern is not None:
        doc["pattern"] = {"lane_heading_deg": round(p.lane_heading_deg, 3),
                          "from_far_side": p.pattern.from_far_side,
                          "first_lane_reversed": p.pattern.first_reversed,
                          "lanes": p.pattern.lanes,
                          "patterns_tried": p.candidates}
    if p.notes:
        doc["agent"] = p.notes
    doc.update(p.report)
    return doc


def write_mission_folder(out: Path, p: PlannedMission, field_path: str, title: str
                         ) -> list[Path]:
    """Write every file of the mission into `out`, all at once: into a temporary folder
    beside it, renamed at the end (an earlier mission folder there is replaced)."""
    check_out_folder(out)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        names = _write_all(tmp, p, field_path, title)
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            out.rename(old / "previous")
        tmp.rename(out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return [out / n for n in names]


def _write_all(folder: Path, p: PlannedMission, field_path: str, title: str) -> list[str]:
    field, speed = p.field, p.model.vehicle.cruise_speed_mps
    names = []

    def plan_file(name: str, xyz: np.ndarray, camera: np.ndarray) -> list[dict]:
        items = mission_items(field, xyz, camera, speed, p.trigger_m)
        write_json(folder / name, plan_document(field, items, speed))
        names.append(name)
        return items

    plan_file("mission.plan", p.xyz, p.camera)
    for n, s in enumerate(p.sorties, start=1):
        items = plan_file(f"mission-sortie-{n}.plan", s.xyz, s.camera)
        write_text(folder / f"mission-sortie-{n}.waypoints", waypoints_text(field, items))
        names.append(f"mission-sortie-{n}.waypoints")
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
    names.append(SUMMARY)
    write_json(folder / SUMMARY, {**summary_document(p, field_path), "files": names})
    return names


def score_mission(mission_file: Path, field: Field, vehicle: VehicleProfile,
                  winds: WindCase) -> dict:
    """`windscout score`: the mission split into sorties, with every figure of
    `score.mission_report`, for the mission's own home."""
    model, sorties = scored_sorties(mission_file, field, vehicle, winds)
    doc = {"mission": str(mission_file)}
    doc.update(mission_report(model, sorties, paper_camera()))
    return doc


def scored_sorties(mission_file: Path, field: Field, vehicle: VehicleProfile,
                   winds: WindCase) -> tuple[FlightModel, list[Sortie]]:
    """The mission file read (`read.read_mission`), put in the field's local metric frame
    (x east, y north, m; z above home) with the mission's own home, and split into the
    sorties the battery needs: what `score_mission` scores (`sorties.leg_reports` gives
    each leg's predicted energy)."""
    mission = read_mission(mission_file)
    xyz, camera, home = mission_path(mission, field.to_xy)
    scored = dataclasses.replace(field, home_xy=home)
    model = FlightModel(vehicle, scored, winds)
    return model, split_sorties(model, xyz, camera)
