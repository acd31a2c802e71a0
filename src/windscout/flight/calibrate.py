"""Calibration on the 6-DoF quadrotor: fly a calibration flight on rotorpy, log it as a
`energy.log.FlightLog` and fit every term of the vehicle model to it with `energy.fit` — the
same split into phases and the same fit `windscout energy fit` runs on a real drone's logs.

    logs = fly_calibration(cfg)                         # one flight per wind level
    result = calibrated_profile(cfg, logs)              # energy.fit.FitResult
    result.profile                                      # physics.vehicle.VehicleProfile

The flight (`calibration_flight`), at one wind level of the scenario's wind: hover on the
"ground" (rotorpy has none: the vehicle starts and ends hovering at z = 0, and those two
samples stand for the ground), climb to `altitude_m` at `climb_mps`, then for each speed of
`speeds` and each of `headings` directions (evenly over 180°) a rest-to-rest leg out and one
back, long enough for `cruise_s` seconds at full speed, each stopping where it ends
(the backend settles there, as it does at every waypoint of a mission), step down to half
the altitude and up again (climbs and descents of two heights), and descend at
`descent_mps`. Every sample of every leg is logged at the backend's 100 Hz: position,
velocity, attitude, the wind the vehicle met (the log's own wind, as a PX4 or ArduPilot log
has its estimate) and the electrical power Σ k_m·ω³ / efficiency.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from windscout.config import ScenarioConfig
from windscout.energy.check import prepare
from windscout.energy.fit import FitResult, fit_profile
from windscout.energy.log import FlightLog, FlightMeta
from windscout.errors import ConfigError
from windscout.flight.backend import make_backend
from windscout.flight.quadrotor import VEHICLE_NAME
from windscout.flight.rotorpy_backend import LegLog, RotorpyBackend

PROFILE_NAME = f"rotorpy-{VEHICLE_NAME}"
# The default recipe: leg speeds (m/s), headings over 180°, wind levels, altitude (m), climb
# and descent speeds (m/s), seconds at full speed per leg.
SPEEDS_MPS, HEADINGS, LEVELS = (10.0, 16.0, 22.0), 4, (0.0, 0.5, 1.0)
ALTITUDE_M, CLIMB_MPS, DESCENT_MPS, CRUISE_S = 30.0, 5.0, 3.0, 5.0
# Bounds checked before anything flies (a typo here would fly for hours). Each alone, and
# the whole: at most MAX_LEGS legs (the default flies 84) and MAX_CRUISE_TOTAL_S seconds at
# full speed over all of them (the default 360 s) — some 20 minutes here at most.
MAX_HEADINGS, MAX_SPEEDS, MAX_LEVELS, MAX_CRUISE_S, MAX_ALTITUDE_M = 36, 8, 8, 120.0, 500.0
MAX_LEGS, MAX_CRUISE_TOTAL_S = 600, 3600.0


def check_recipe(speeds: Sequence[float], headings: int, levels: Sequence[float],
                 altitude_m: float, climb_mps: float, descent_mps: float, cruise_s: float,
                 max_speed_mps: float | None = None) -> None:
    """Refuse a calibration recipe outside its stated bounds (each value's, MAX_LEGS and
    MAX_CRUISE_TOTAL_S), before any flight."""
    def finite_positive(label: str, value: float, top: float) -> None:
        if not (np.isfinite(value) and 0 < value <= top):
            raise ConfigError(f"{label} {value:g}: allowed 0 < value <= {top:g}")

    if not 1 <= headings <= MAX_HEADINGS:
        raise ConfigError(f"--headings {headings}: allowed 1..{MAX_HEADINGS}")
    if not 1 <= len(speeds) <= MAX_SPEEDS:
        raise ConfigError(f"--speeds: give 1..{MAX_SPEEDS} speeds, got {len(speeds)}")
    if not 1 <= len(levels) <= MAX_LEVELS:
        raise ConfigError(f"--levels: give 1..{MAX_LEVELS} wind levels, got {len(levels)}")
    for v in speeds:
        finite_positive("--speeds", v, max_speed_mps or 100.0)
    finite_positive("--altitude", altitude_m, MAX_ALTITUDE_M)
    finite_positive("--climb-speed", climb_mps, 30.0)
    finite_positive("--descent-speed", descent_mps, 30.0)
    finite_positive("--cruise-s", cruise_s, MAX_CRUISE_S)
    runs = len(levels) * 2 * len(speeds) * headings  # the legs out and back, all levels
    if runs + 4 * len(levels) > MAX_LEGS:
        raise ConfigError(f"{len(levels)} levels x (2 x {len(speeds)} speeds x {headings} "
                          f"headings + 4) = {runs + 4 * len(levels)} legs, more than the "
                          f"{MAX_LEGS} a calibration flies; give fewer --levels, --speeds or "
                          "--headings")
    if runs * cruise_s > MAX_CRUISE_TOTAL_S:
        raise ConfigError(f"{runs} legs x --cruise-s {cruise_s:g} = {runs * cruise_s:g} s at "
                          f"full speed, more than the {MAX_CRUISE_TOTAL_S:g} s a calibration "
                          "flies; give a shorter --cruise-s or fewer legs")


def calibration_flight(cfg: ScenarioConfig, level: float,
                       speeds: Sequence[float] = SPEEDS_MPS, headings: int = HEADINGS,
                       altitude_m: float = ALTITUDE_M, climb_mps: float = CLIMB_MPS,
                       descent_mps: float = DESCENT_MPS, cruise_s: float = CRUISE_S,
                       seed: int = 0, progress: Callable[[str], None] | None = None,
                       **options) -> FlightLog:
    """One calibration flight at wind `level` (see the module text); `options` go to
    `RotorpyBackend` (e.g. accel_mps2)."""
    backend: RotorpyBackend = make_backend("rotorpy", cfg, wind_level=level, seed=seed,
                                           **options)
    centre = np.array([cfg.world.size_cells[0] * cfg.world.cell_m[0] / 2,
                       cfg.world.size_cells[1] * cfg.world.cell_m[1] / 2, 0.0])
    top = centre + [0.0, 0.0, altitude_m]
    logs: list[LegLog] = []

    def fly(point: np.ndarray, speed: float, what: str) -> None:
        sim_s = float(np.linalg.norm(point - backend.hold_m)) / speed + 30.0
        backend.fly_leg(point[None, :], speed, (), timeout_s=max(600.0, 20.0 * sim_s))
        logs.append(backend.last_leg)
        if progress is not None:
            progress(what)

    try:
        backend.take_off(centre)
        fly(top, climb_mps, "climb")
        for speed in speeds:
            length = 1.5 * speed**2 / backend.accel_mps2 + speed * cruise_s
            for k in range(headings):
                angle = np.radians(180.0 * k / headings)
                u = np.array([np.cos(angle), np.sin(angle), 0.0])
                fly(top + u * length, speed, f"{speed:g} m/s out at {np.degrees(angle):.0f}°")
                fly(top, speed, f"{speed:g} m/s back")
        # a step down and up again: climbs and descents of two heights pin the vertical
        # acceleration apart from the vertical speed
        fly(top - [0.0, 0.0, altitude_m / 2], descent_mps, "step down")
        fly(top, climb_mps, "step up")
        fly(centre, descent_mps, "descent")
        params = backend.params
    finally:
        backend.close()
    return _flight_log(logs, level, cfg, params, climb_mps, descent_mps)


def _flight_log(legs: list[LegLog], level: float, cfg: ScenarioConfig, params: dict,
                climb_mps: float, descent_mps: float) -> FlightLog:
    t = np.concatenate([leg.time_s for leg in legs])
    keep = np.r_[True, np.diff(t) > 1e-9]  # consecutive legs share their boundary sample
    cat = {name: np.concatenate([getattr(leg, name) for leg in legs])[keep]
           for name in ("position_m", "velocity_mps", "wind_mps", "power_w")}
    quat = np.concatenate([leg.attitude_quat for leg in legs])[keep]
    yaw_enu = Rotation.from_quat(quat).as_euler("zyx", degrees=True)[:, 0]
    airborne = np.ones(int(keep.sum()), bool)
    airborne[[0, -1]] = False  # the hover at z = 0 before the climb and after the descent
    return FlightLog(
        flight=f"level-{level:g}", source=f"rotorpy {VEHICLE_NAME} ({cfg.name})",
        format="rotorpy", time_s=t[keep], position_m=cat["position_m"],
        velocity_mps=cat["velocity_mps"], power_w=cat["power_w"],
        wind_mps=cat["wind_mps"][:, :2], yaw_deg=(90.0 - yaw_enu) % 360.0, airborne=airborne,
        meta=FlightMeta(route="calibration", payload_g=0.0, vehicle_type="multirotor",
                        climb_speed_mps=climb_mps, descent_speed_mps=descent_mps,
                        notes=(f"mass {params['mass']:g} kg",)))


def fly_calibration(cfg: ScenarioConfig, levels: Sequence[float] = LEVELS, **recipe
                    ) -> list[FlightLog]:
    """A calibration flight per wind level (see `calibration_flight`)."""
    return [calibration_flight(cfg, level, **recipe) for level in levels]


def calibrated_profile(cfg: ScenarioConfig, logs: list[FlightLog], name: str = PROFILE_NAME,
                       scenario: str = "", mass_kg: float | None = None) -> FitResult:
    """Fit the vehicle model to the calibration flights: `energy.fit.fit_profile` on them,
    the rotorpy vehicle's mass, the scenario's battery and ground speed (the cruise speed),
    the fastest calibration airspeed as the maximum."""
    from windscout.flight.quadrotor import hover_rotor_speed, paper_quad_params

    planned, skipped = prepare(logs)
    if skipped:
        raise ConfigError(f"calibration flight {skipped[0].flight} could not be split into "
                          f"phases: {skipped[0].reason}")
    params = paper_quad_params()
    mass = mass_kg if mass_kg is not None else float(params["mass"])
    # the tip speed in hover at the profile's mass (Zeng's U at m0)
    tip = hover_rotor_speed(dict(params, mass=mass)) * float(params["rotor_radius"])
    levels = ", ".join(log.flight.removeprefix("level-") for log in logs)
    source = (f"windscout calibrate --backend rotorpy {scenario or cfg.name}: calibration "
              f"flights of the rotorpy {VEHICLE_NAME} (flight/quadrotor.py) at wind levels "
              f"{levels}, fitted by energy fit's model (physics/vehicle.py)")
    return fit_profile(
        planned, name, mass, cfg.power.battery_wh, cruise_speed_mps=cfg.uav.ground_speed_mps,
        description=f"The rotorpy {VEHICLE_NAME} quadrotor, calibrated in flight "
                    "(windscout calibrate).",
        source=source, tip_speed_mps=tip,
        given={"mass_kg": "the rotorpy vehicle's mass (flight/quadrotor.py)",
               "tip_speed_mps": "the rotorpy vehicle's rotors: hover rotor speed × radius "
                                "(flight/quadrotor.py)",
               "battery_wh": "the scenario's power.battery_wh",
               "cruise_speed_mps": "the scenario's uav.ground_speed_mps"})
