"""Energy check and calibration: fly legs on the rotorpy backend, fit the `rotary` power model
(Zeng, Xu & Zhang 2019, eq. 12) to the flown power, and write a vehicle profile.

    legs = fly_calibration_legs(cfg, headings=8, levels=(0.0, 0.5, 1.0))
    fit = fit_rotary(legs, vehicle_constants(backend_params))
    profile = calibrated_profile(cfg, fit)         # physics.vehicle.VehicleProfile

Each leg is a straight flight at the scenario's ground speed V_g along one of `headings`
compass directions, in the scenario's wind at one level; the flown figure is the mean
electrical power over the cruise window (after the speed ramp and `SETTLE_S` of controller
transient, before the braking ramp), so ramps and stops do not enter the fit. The airspeed of
a leg is |V_g·u − w̄|, w̄ the mean wind the vehicle met in the window.

The fit: P(V) = P0·(1 + 3V²/U²) + P_i·(√(1 + V⁴/4v0⁴) − V²/2v0²)^½ + ½·d0·ρ·s·A·V³ is linear
in (P0, P_i, d0) once U (the rotor tip speed in hover, ω_hover·R), v0 (the hover induced
velocity √(m g / 2ρA)), ρ, s and A (the four discs) are fixed by the vehicle; it is solved by
bounded least squares (`scipy.optimize.lsq_linear`, all three > 0). A leg's energy in the
profile is then P(V)·d / V_g (`VehicleProfile.energy_wh`), so the profile's Wh per leg is the
fit's.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import lsq_linear

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.flight.quadrotor import (
    AIR_DENSITY_KGM3,
    GRAVITY_MPS2,
    MOTOR_EFFICIENCY,
    VEHICLE_NAME,
    hover_rotor_speed,
)
from windscout.flight.rotorpy_backend import RotorpyBackend
from windscout.physics.power import RotaryWingParameters, RotaryWingPowerModel
from windscout.physics.vehicle import RotaryParams, VehiclePower, VehicleProfile

SETTLE_S = 1.0  # controller transient after the speed ramp, left out of the window
ROTOR_SOLIDITY = RotaryWingParameters.rotor_solidity  # Zeng's s (only d0·s·A is fitted)
PROFILE_NAME = f"rotorpy-{VEHICLE_NAME}"


@dataclass(frozen=True)
class CalibrationLeg:
    """One flown leg: heading (deg, 0 = +x, counter-clockwise), wind level, mean wind (m/s),
    airspeed (m/s), cruise window (s), distance (m) and mean electrical power (W) in it."""

    heading_deg: float
    wind_level: float
    wind_mps: tuple[float, float]
    airspeed_mps: float
    window_s: float
    distance_m: float
    power_w: float

    @property
    def wh_per_km(self) -> float:
        """Flown energy per kilometre of ground track (Wh/km)."""
        return self.power_w * self.window_s / 3600.0 / (self.distance_m / 1000.0)


@dataclass(frozen=True)
class VehicleConstants:
    """What the fit keeps fixed: tip speed U (m/s), hover induced velocity v0 (m/s), air
    density (kg/m³), rotor solidity s, total disc area A (m²), mass (kg), efficiency."""

    tip_speed_mps: float
    mean_induced_velocity_mps: float
    air_density_kgm3: float
    rotor_solidity: float
    rotor_disc_area_m2: float
    mass_kg: float
    motor_efficiency: float


def vehicle_constants(params: dict, motor_efficiency: float = MOTOR_EFFICIENCY
                      ) -> VehicleConstants:
    """The fixed constants of the rotary model for rotorpy `params`."""
    radius = params["rotor_radius"]
    area = params["num_rotors"] * np.pi * radius**2
    v0 = np.sqrt(params["mass"] * GRAVITY_MPS2 / (2 * AIR_DENSITY_KGM3 * area))
    return VehicleConstants(float(hover_rotor_speed(params) * radius), float(v0),
                            AIR_DENSITY_KGM3, ROTOR_SOLIDITY, float(area),
                            float(params["mass"]), motor_efficiency)


@dataclass(frozen=True)
class RotaryFit:
    """The fitted coefficients (W, W, −), the constants, and how well they fit the legs."""

    blade_profile_w: float
    induced_w: float
    fuselage_drag_ratio: float
    constants: VehicleConstants
    legs: tuple[CalibrationLeg, ...]
    predicted_w: np.ndarray  # (n,) the fitted power of each leg
    r_squared: float

    @property
    def residual_pct(self) -> np.ndarray:
        """(n,) (flown − fitted) / flown, percent."""
        flown = np.array([leg.power_w for leg in self.legs])
        return 100.0 * (flown - self.predicted_w) / flown

    def residuals_by_heading(self) -> dict[float, float]:
        """RMS residual (percent) of the legs of each heading."""
        res = self.residual_pct
        out: dict[float, float] = {}
        for h in sorted({leg.heading_deg for leg in self.legs}):
            pick = [i for i, leg in enumerate(self.legs) if leg.heading_deg == h]
            out[h] = float(np.sqrt(np.mean(res[pick] ** 2)))
        return out

    def rotary_params(self) -> RotaryParams:
        c = self.constants
        return RotaryParams(blade_profile_w=self.blade_profile_w, induced_w=self.induced_w,
                            tip_speed_mps=c.tip_speed_mps,
                            mean_induced_velocity_mps=c.mean_induced_velocity_mps,
                            fuselage_drag_ratio=self.fuselage_drag_ratio,
                            air_density_kgm3=c.air_density_kgm3, rotor_solidity=c.rotor_solidity,
                            rotor_disc_area_m2=c.rotor_disc_area_m2)


def _basis(airspeed_mps: np.ndarray, c: VehicleConstants) -> np.ndarray:
    """(n, 3) the model's three terms per unit coefficient."""
    v = np.asarray(airspeed_mps, float)
    v0 = c.mean_induced_velocity_mps
    blade = 1.0 + 3.0 * v**2 / c.tip_speed_mps**2
    induced = np.sqrt(np.sqrt(1.0 + v**4 / (4.0 * v0**4)) - v**2 / (2.0 * v0**2))
    parasite = 0.5 * c.air_density_kgm3 * c.rotor_solidity * c.rotor_disc_area_m2 * v**3
    return np.stack([blade, induced, parasite], axis=1)


def fit_rotary(legs: Sequence[CalibrationLeg], constants: VehicleConstants) -> RotaryFit:
    """Least-squares fit of (P0, P_i, d0) to the legs' flown power (>= 3 legs needed)."""
    if len(legs) < 3:
        raise ConfigError(f"the fit has three coefficients and needs at least 3 legs, got "
                          f"{len(legs)}; fly more headings or wind levels")
    airspeed = np.array([leg.airspeed_mps for leg in legs])
    flown = np.array([leg.power_w for leg in legs])
    basis = _basis(airspeed, constants)
    solution = lsq_linear(basis, flown, bounds=(1e-6, np.inf), method="bvls")
    predicted = basis @ solution.x
    total = float(np.sum((flown - flown.mean()) ** 2))
    r2 = 1.0 - float(np.sum((flown - predicted) ** 2)) / total if total > 0 else 1.0
    p0, pi, d0 = (float(x) for x in solution.x)
    return RotaryFit(p0, pi, d0, constants, tuple(legs), predicted, r2)


def fly_calibration_legs(cfg: ScenarioConfig, headings: int = 8,
                         levels: Sequence[float] = (0.0, 0.5, 1.0), cruise_s: float = 5.0,
                         seed: int = 0, progress: Callable[[CalibrationLeg], None] | None = None,
                         **options) -> tuple[list[CalibrationLeg], dict]:
    """Fly `headings` × `levels` straight legs at the scenario's ground speed with a cruise
    window of `cruise_s` s each; returns the legs and the backend's rotorpy params.
    `options` go to `RotorpyBackend` (e.g. accel_mps2)."""
    if headings < 1:
        raise ConfigError(f"--headings must be at least 1, got {headings}")
    if not cruise_s > 0:
        raise ConfigError(f"--cruise-s must be positive seconds, got {cruise_s}")
    speed = cfg.uav.ground_speed_mps
    altitude = cfg.world.altitudes_m[0]
    centre = np.array([cfg.world.size_cells[0] * cfg.world.cell_m[0] / 2,
                       cfg.world.size_cells[1] * cfg.world.cell_m[1] / 2, altitude])
    legs: list[CalibrationLeg] = []
    params: dict = {}
    for level in levels:
        for k in range(headings):
            heading = 360.0 * k / headings
            backend = RotorpyBackend(cfg, wind_level=level, seed=seed, **options)
            params = backend.params
            u = np.array([np.cos(np.radians(heading)), np.sin(np.radians(heading)), 0.0])
            # Both smoothstep ramps cover 1.5 V² / a; the cruise lasts SETTLE_S + cruise_s.
            length = 1.5 * speed**2 / backend.accel_mps2 + speed * (SETTLE_S + cruise_s)
            start = centre - u * length / 2
            backend.take_off(start)
            backend.fly_leg((start + u * length)[None, :], speed, (), timeout_s=3600.0)
            leg = _cruise_leg(backend, heading, level, u, speed)
            legs.append(leg)
            if progress is not None:
                progress(leg)
            backend.close()
    return legs, params


def _cruise_leg(backend: RotorpyBackend, heading: float, level: float, u: np.ndarray,
                speed: float) -> CalibrationLeg:
    log = backend.last_leg
    ref = log.reference
    if ref.peak_mps < speed - 1e-9:
        raise ConfigError("the calibration leg is too short to reach the cruise speed")
    t0, t1 = ref.ramp_s + SETTLE_S, ref.ramp_s + ref.cruise_s
    i0, i1 = np.searchsorted(log.time_s, [t0, t1])
    window = float(log.time_s[i1] - log.time_s[i0])
    power = float((log.energy_j[i1] - log.energy_j[i0]) / window)
    wind = log.wind_mps[i0:i1 + 1, :2].mean(axis=0)
    airspeed = float(np.hypot(*(speed * u[:2] - wind)))
    distance = float(np.dot(log.position_m[i1] - log.position_m[i0], u))
    return CalibrationLeg(heading, float(level), (float(wind[0]), float(wind[1])), airspeed,
                          window, distance, power)


def calibrated_profile(cfg: ScenarioConfig, fit: RotaryFit, name: str = PROFILE_NAME,
                       scenario: str = "") -> VehicleProfile:
    """The vehicle profile of the fit: rotary power model in watts (endurance from P(V_g)),
    the scenario's cruise speed and battery, climb = m g / efficiency per metre."""
    c = fit.constants
    climb_wh_per_m = c.mass_kg * GRAVITY_MPS2 / c.motor_efficiency / 3600.0
    levels = sorted({leg.wind_level for leg in fit.legs})
    headings = len({leg.heading_deg for leg in fit.legs})
    source = (
        f"windscout calibrate --backend rotorpy {scenario or cfg.name}: {len(fit.legs)} legs "
        f"({headings} headings x wind levels {', '.join(f'{lv:g}' for lv in levels)}) of the "
        f"rotorpy {VEHICLE_NAME} (flight/quadrotor.py; 1.5 kg, power = sum k_m w^3 / "
        f"{c.motor_efficiency:g}) at {cfg.uav.ground_speed_mps:g} m/s; Zeng et al. 2019 eq. 12 "
        f"fitted by least squares on P0, P_i, d0 (tip speed, hover induced velocity, disc area "
        f"from the vehicle), R^2 = {fit.r_squared:.4f}. Climb: m g / efficiency per metre "
        "(potential energy only). Battery: the scenario's power.battery_wh.")
    return VehicleProfile(
        name=name, description=f"The rotorpy {VEHICLE_NAME} quadrotor, calibrated in flight.",
        source=source, cruise_speed_mps=cfg.uav.ground_speed_mps,
        battery_wh=cfg.power.battery_wh, endurance_min=None, reserve_fraction=0.2,
        power=VehiclePower(model="rotary", rotary=fit.rotary_params()),
        climb_wh_per_m=round(climb_wh_per_m, 6), turn_wh_per_90deg=0.0)


def fit_model(fit: RotaryFit, ground_speed_mps: float) -> RotaryWingPowerModel:
    """The fitted power model (for checks against `VehicleProfile.energy_wh`)."""
    return RotaryWingPowerModel(ground_speed_mps=ground_speed_mps,
                                params=RotaryWingParameters(**fit.rotary_params().model_dump()))


def fit_record(fit: RotaryFit) -> dict:
    """The fit as JSON-ready data: coefficients, R², legs with flown and fitted power."""
    legs = []
    for leg, pred, res in zip(fit.legs, fit.predicted_w, fit.residual_pct, strict=True):
        legs.append({**asdict(leg), "wh_per_km": leg.wh_per_km, "fitted_w": float(pred),
                     "residual_pct": float(res)})
    return {"blade_profile_w": fit.blade_profile_w, "induced_w": fit.induced_w,
            "fuselage_drag_ratio": fit.fuselage_drag_ratio, "r_squared": fit.r_squared,
            "constants": asdict(fit.constants),
            "residual_rms_pct_by_heading": {f"{h:g}": v
                                            for h, v in fit.residuals_by_heading().items()},
            "legs": legs}
