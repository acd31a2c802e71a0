"""Fly an exported mission (`windscout plan`'s sorties, or any .plan / .waypoints file)
through a flight backend and set the energy it measured beside the energy `windscout score`
predicts, leg by leg.

    files = mission_files(Path("runs/mission"))          # mission-sortie-1.plan, ...
    flight = fly_mission(files, field, vehicle, WindCase(parse_wind("6@250")), max_legs=3)
    flight.sorties[0].flown_wh, flight.sorties[0].predicted_wh

What is flown: each file is read and split exactly as `windscout score` reads and splits it
(`mission.plan.scored_sorties`: the mission package's reader, the field's azimuthal
equidistant frame, x east / y north / z above home, m), and each sortie's legs are flown in
order — take off hovering at home on the ground (z = 0; rotorpy has no ground, so the climb
leg is flown like any other), then one `fly_leg` per leg to its end point (`leg_speed_mps`:
climbs and descents at the vehicle's vertical speeds, other legs at the ground speed the
model planned; a leg starts and ends at rest: its ramps and settling are flown and paid
for), no camera streams. Predicted per leg: `sorties.leg_reports`' `energy_wh` (the turn into the
leg included), the numbers of `windscout score --json`'s `legs`. Flown per leg: the
backend's electrical energy over that `fly_leg` (Wh).

Wind: the forecast S@D becomes the backend scenario's steady wind (`wind.kind` constant,
`max_mps` S, level 1, `direction_deg` the math angle of the vector it blows toward, as
`physics.wind.wind_vector` reads it); S@D/H becomes a sheared wind (1/7 power law, reference
height H, as the mission model scales it). The backend's scenario is `BASE_SCENARIO` with the
vehicle's cruise speed and battery (only its wind, speed, battery and camera matter to a
backend flying metric legs).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from windscout.config import ScenarioConfig, load_scenario
from windscout.errors import ConfigError, WindscoutError
from windscout.mission.field import Field
from windscout.mission.plan import WHOLE_PLAN
from windscout.mission.wind import Wind, WindCase
from windscout.physics.frames import grid_from_vector
from windscout.physics.vehicle import VehicleProfile

BASE_SCENARIO = "planar-5x5"
MISSION_BACKENDS = ("rotorpy",)
# A leg's wall-clock budget: this many seconds per simulated second, and at least the floor.
LEG_TIMEOUT_PER_SIM_S = 10.0
LEG_TIMEOUT_FLOOR_S = 60.0
_SORTIE_FILE = re.compile(r"^mission-sortie-(\d+)\.(plan|waypoints)$")


@dataclass(frozen=True)
class FlownLeg:
    """One leg flown: its sortie (1-based over the whole run) and index in the sortie, kind
    (climb, descend, survey, transit), distance_m (horizontal), predicted_wh (score's),
    flown_wh (the backend's), flown_s (simulated time over the `fly_leg`), predicted_s
    (distance / cruise speed, score's), the end point end_m (3,) and where the vehicle
    stopped, error_m (its distance from the end point)."""

    sortie: int
    leg: int
    kind: str
    distance_m: float
    predicted_wh: float
    flown_wh: float
    predicted_s: float
    flown_s: float
    end_m: np.ndarray
    error_m: float


@dataclass(frozen=True)
class FlownSortie:
    """A sortie of `file`: its legs flown (the first `max_legs`, or all), legs_total, and the
    predicted energy of the whole sortie (`windscout score`'s sortie energy_wh, by its own
    rule, `mission.score.sortie_figures`)."""

    sortie: int
    file: str
    legs: list[FlownLeg]
    legs_total: int
    sortie_predicted_wh: float

    @property
    def predicted_wh(self) -> float:
        """Predicted energy (Wh) of the legs flown."""
        return float(sum(leg.predicted_wh for leg in self.legs))

    @property
    def flown_wh(self) -> float:
        """Flown energy (Wh) of the legs flown."""
        return float(sum(leg.flown_wh for leg in self.legs))

    @property
    def ratio(self) -> float:
        """flown / predicted (NaN when nothing was predicted)."""
        return self.flown_wh / self.predicted_wh if self.predicted_wh > 0 else math.nan


@dataclass(frozen=True)
class MissionFlight:
    backend: str
    vehicle: str
    wind: str
    max_legs: int | None
    sorties: list[FlownSortie]
    wall_s: float
    battery_wh: float = 0.0
    reserve_wh: float = 0.0


def mission_files(path: Path) -> list[Path]:
    """The mission files to fly: `path` itself if it is a file; in a folder, its
    mission-sortie-N.plan files in order of N (else its mission.plan)."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise WindscoutError(f"fly mission {path}: no such file or folder; give a .plan or "
                             ".waypoints file or a `windscout plan` --out folder")
    numbered = sorted((int(m[1]), p) for p in path.iterdir()
                       if (m := _SORTIE_FILE.match(p.name)) and m[2] == "plan")
    if numbered:
        return [p for _, p in numbered]
    if (path / WHOLE_PLAN).is_file():
        return [path / WHOLE_PLAN]
    raise WindscoutError(f"fly mission {path}: the folder has no mission-sortie-N.plan or "
                         "mission.plan; give the --out folder of `windscout plan`")


def backend_scenario(vehicle: VehicleProfile, wind: Wind, base: str = BASE_SCENARIO
                     ) -> ScenarioConfig:
    """The scenario a backend flies the mission in: `base` with the forecast wind at level 1
    (see the module text), the vehicle's cruise speed and battery."""
    speed, direction = grid_from_vector(wind.vector_mps)
    overrides: dict[str, Any] = {
        "wind.kind": "constant" if wind.height_m is None else "shear",
        "wind.max_mps": speed if wind_level(wind) > 0 else 1.0,  # calm: level 0
        "wind.direction_deg": direction,
        "uav.ground_speed_mps": vehicle.cruise_speed_mps,
        "power.battery_wh": vehicle.battery_wh,
    }
    if wind.height_m is not None:
        overrides["wind.reference_height_m"] = wind.height_m
        overrides["wind.shear_exponent"] = 1.0 / 7.0
    return load_scenario(base, overrides)


def wind_level(wind: Wind) -> float:
    """The backend's normalised wind level for `backend_scenario`: 1, or 0 in calm air."""
    return 1.0 if wind.speed_mps > 0 else 0.0


def check_mission_backend(name: str, options: dict[str, Any] | None = None) -> None:
    """Refuse a backend that cannot fly a mission's metric legs with a measured energy, or
    options it does not take (`flight.backend.check_backend`)."""
    from windscout.flight.backend import check_backend

    check_backend(name, options)
    if name not in MISSION_BACKENDS:
        raise ConfigError(f"--backend {name}: fly mission flies on {', '.join(MISSION_BACKENDS)} "
                          "only (grid flies cell moves; airsim's energy is the model's own "
                          "estimate, nothing to check the prediction against)")


def fly_mission(files: list[Path], field: Field, vehicle: VehicleProfile, winds: WindCase,
                backend: str = "rotorpy", max_legs: int | None = None,
                options: dict[str, Any] | None = None,
                progress: Callable[[FlownLeg], None] | None = None) -> MissionFlight:
    """Fly every sortie of `files` (see the module text) on `backend`, the first `max_legs`
    legs of each (all when None); `progress` is called after each leg."""
    import time

    from windscout.flight.backend import make_backend
    from windscout.mission.plan import scored_sorties
    from windscout.mission.score import sortie_figures
    from windscout.mission.sorties import leg_reports
    from windscout.world.dynamics import JOULES_PER_WH

    check_mission_backend(backend, options)
    if max_legs is not None and max_legs < 1:
        raise WindscoutError(f"--max-legs {max_legs}: must be >= 1")
    cfg = backend_scenario(vehicle, winds.wind)
    started = time.perf_counter()
    flown: list[FlownSortie] = []
    for path in files:
        model, sorties = scored_sorties(path, field, vehicle, winds)
        for sortie in sorties:
            number = len(flown) + 1
            reports = leg_reports(model, sortie, number)
            chosen = reports if max_legs is None else reports[:max_legs]
            fly = make_backend(backend, cfg, wind_level=wind_level(winds.wind),
                               **(options or {}))
            try:
                last = fly.take_off(sortie.xyz[0])
                legs = []
                for rep in chosen:
                    speed = leg_speed_mps(vehicle, rep)
                    timeout = max(LEG_TIMEOUT_FLOOR_S, LEG_TIMEOUT_PER_SIM_S * rep.time_s)
                    captures = fly.fly_leg(rep.end[None, :], speed, (), timeout)
                    now = fly.telemetry()  # after the leg settled; None: the captures'
                    if now is None:
                        now = captures[-1].telemetry
                    leg = FlownLeg(
                        sortie=number, leg=rep.index, kind=rep.kind, distance_m=rep.distance_m,
                        predicted_wh=rep.energy_wh,
                        flown_wh=(now.energy_j - last.energy_j) / JOULES_PER_WH,
                        predicted_s=rep.time_s, flown_s=now.time_s - last.time_s,
                        end_m=np.asarray(rep.end, float),
                        error_m=float(np.linalg.norm(now.position_m - rep.end)))
                    legs.append(leg)
                    last = now
                    if progress is not None:
                        progress(leg)
            finally:
                fly.close()
            # score's figure of the sortie, by score's own rule (`score.sortie_figures`)
            scored = sortie_figures(model, sortie, number, reports)["energy_wh"]
            flown.append(FlownSortie(number, path.name, legs, len(reports), scored))
    return MissionFlight(backend, vehicle.name, winds.wind.label(), max_legs, flown,
                         time.perf_counter() - started, vehicle.battery_wh,
                         vehicle.battery_wh - vehicle.usable_wh)


def leg_speed_mps(vehicle: VehicleProfile, rep) -> float:
    """The speed a leg is commanded at: a climb or descent at the vehicle's vertical speed, a
    leg that moves across at the ground speed the model planned it at (the survey's, or
    lower where the wind would need more than the maximum airspeed)."""
    if rep.distance_m > 1e-6 or rep.end[2] == rep.start[2]:
        return float(rep.ground_speed_mps) if rep.ground_speed_mps > 0 else 1.0
    return float(vehicle.climb_speed_mps if rep.end[2] > rep.start[2]
                 else vehicle.descent_speed_mps)


def legs_frame(flight: MissionFlight):
    """The per-leg log as a pandas DataFrame: sortie, file, leg, kind, distance_m,
    predicted_wh, flown_wh, flown_over_predicted, predicted_s, flown_s, end_x_m, end_y_m,
    end_z_m, end_error_m."""
    import pandas as pd

    rows = []
    for s in flight.sorties:
        for leg in s.legs:
            rows.append({
                "sortie": leg.sortie, "file": s.file, "leg": leg.leg, "kind": leg.kind,
                "distance_m": leg.distance_m, "predicted_wh": leg.predicted_wh,
                "flown_wh": leg.flown_wh,
                "flown_over_predicted": (leg.flown_wh / leg.predicted_wh
                                         if leg.predicted_wh > 0 else math.nan),
                "predicted_s": leg.predicted_s, "flown_s": leg.flown_s,
                "end_x_m": float(leg.end_m[0]), "end_y_m": float(leg.end_m[1]),
                "end_z_m": float(leg.end_m[2]), "end_error_m": leg.error_m})
    return pd.DataFrame(rows, columns=[
        "sortie", "file", "leg", "kind", "distance_m", "predicted_wh", "flown_wh",
        "flown_over_predicted", "predicted_s", "flown_s", "end_x_m", "end_y_m", "end_z_m",
        "end_error_m"])


def flight_document(flight: MissionFlight, mission: str, field: str) -> dict:
    """The run as JSON-ready data: per sortie flown_wh, predicted_wh (the legs flown),
    sortie_predicted_wh (score's whole sortie), legs flown / total, and per leg."""
    def num(x: float, nd: int = 6) -> float | None:
        return None if not math.isfinite(x) else round(float(x), nd)

    sorties = []
    for s in flight.sorties:
        kinds = []
        for kind in dict.fromkeys(leg.kind for leg in s.legs):
            pick = [leg for leg in s.legs if leg.kind == kind]
            pred = sum(leg.predicted_wh for leg in pick)
            got = sum(leg.flown_wh for leg in pick)
            kinds.append({"kind": kind, "legs": len(pick), "predicted_wh": num(pred),
                          "flown_wh": num(got),
                          "flown_over_predicted": num(got / pred if pred > 0 else math.nan),
                          "predicted_s": num(sum(leg.predicted_s for leg in pick), 3),
                          "flown_s": num(sum(leg.flown_s for leg in pick), 3)})
        sorties.append({
            "sortie": s.sortie, "file": s.file, "legs_flown": len(s.legs),
            "legs_total": s.legs_total, "predicted_wh": num(s.predicted_wh),
            "flown_wh": num(s.flown_wh), "flown_over_predicted": num(s.ratio),
            "sortie_predicted_wh": num(s.sortie_predicted_wh),
            "reserve_left_wh": (num(flight.battery_wh - s.flown_wh)
                                if len(s.legs) == s.legs_total else None),
            "phases": kinds,
            "legs": [{"leg": leg.leg, "kind": leg.kind, "distance_m": num(leg.distance_m, 3),
                      "predicted_wh": num(leg.predicted_wh), "flown_wh": num(leg.flown_wh),
                      "predicted_s": num(leg.predicted_s, 3), "flown_s": num(leg.flown_s, 3),
                      "end_error_m": num(leg.error_m, 3)} for leg in s.legs]})
    predicted = sum(s.predicted_wh for s in flight.sorties)
    flown = sum(s.flown_wh for s in flight.sorties)
    return {"mission": mission, "field": field, "backend": flight.backend,
            "vehicle": flight.vehicle, "wind": flight.wind, "max_legs": flight.max_legs,
            "battery_wh": num(flight.battery_wh), "reserve_wh": num(flight.reserve_wh),
            "predicted_wh": num(predicted), "flown_wh": num(flown),
            "flown_over_predicted": num(flown / predicted if predicted > 0 else math.nan),
            "wall_s": num(flight.wall_s, 3), "sorties": sorties}
