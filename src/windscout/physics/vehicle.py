"""Vehicle profiles: what a real drone flies at, carries and spends (Wh), read from YAML.

One file format for the mission planner (`windscout plan --vehicle`), the scorer and the
flight calibration (`windscout calibrate` writes one). A profile states:

- `cruise_speed_mps`, `battery_wh`, `reserve_fraction` (kept for landing; never planned on);
- `power`: the shape of power against heading and wind — `paper` (the CFD drag table,
  docs/model.md §2)
  or `rotary` (Zeng, Xu & Zhang 2019, eq. 12, with its eight parameters);
- `endurance_min`: calm-air endurance at cruise speed, which scales the model to Wh — calm
  cruise draws `battery_wh` over `endurance_min` (for `rotary` it may be left out: the
  model's own P(V_g) then gives it);
- `climb_wh_per_m` and `turn_wh_per_90deg`: what climbs and turns cost beyond the lateral move.

`energy_wh(heading, distance, wind)` is the one statement of the energy of a leg in Wh:
Wh per metre in calm air times the power model's cost at that heading and wind over its calm
cost. Shipped profiles live in `windscout/data/vehicles/`; `load_vehicle` takes their name or
a path.
"""

from __future__ import annotations

from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from windscout.config import NonNegative, Positive, format_validation_error, rule
from windscout.errors import ConfigError
from windscout.physics.drag import DragTable
from windscout.physics.power import (
    PaperPowerModel,
    PowerModel,
    RotaryWingParameters,
    RotaryWingPowerModel,
)

Fraction = Annotated[float, rule(lambda v: 0 <= v < 1, "must be in [0, 1)")]
DEFAULT_VEHICLE = "paper-drone"


class RotaryParams(BaseModel):
    """Zeng, Xu & Zhang (2019) eq. 12 parameters (their Table I by default)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    blade_profile_w: Positive = RotaryWingParameters.blade_profile_w
    induced_w: Positive = RotaryWingParameters.induced_w
    tip_speed_mps: Positive = RotaryWingParameters.tip_speed_mps
    mean_induced_velocity_mps: Positive = RotaryWingParameters.mean_induced_velocity_mps
    fuselage_drag_ratio: NonNegative = RotaryWingParameters.fuselage_drag_ratio
    air_density_kgm3: Positive = RotaryWingParameters.air_density_kgm3
    rotor_solidity: Positive = RotaryWingParameters.rotor_solidity
    rotor_disc_area_m2: Positive = RotaryWingParameters.rotor_disc_area_m2


class VehiclePower(BaseModel):
    """`paper`: drag table (`drag_file`, null = the paper's CFD table); `rotary`: `rotary`."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    model: Literal["paper", "rotary"] = "paper"
    drag_file: str | None = Field(None, description="paper: drag CSV; null = the paper's")
    rotary: RotaryParams = RotaryParams()


class VehicleProfile(BaseModel):
    """A drone as a mission planner sees it; every energy in Wh."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    name: str = Field(..., min_length=1)
    description: str = ""
    source: str = Field("", description="where the numbers come from")
    cruise_speed_mps: Positive = 22.0
    battery_wh: Positive = 89.2
    endurance_min: Positive | None = Field(
        None, description="calm-air endurance at cruise speed; null = from the rotary model")
    reserve_fraction: Fraction = 0.2
    power: VehiclePower = VehiclePower()
    climb_wh_per_m: NonNegative = 0.0
    turn_wh_per_90deg: NonNegative = 0.0

    @model_validator(mode="after")
    def _endurance_known(self) -> VehicleProfile:
        if self.endurance_min is None and self.power.model != "rotary":
            raise ValueError("endurance_min is needed with power model 'paper' (the drag "
                             "table gives the shape of power, not watts)")
        return self

    @cached_property
    def model(self) -> PowerModel:
        """The power model at this vehicle's cruise speed (its cost units cancel in Wh)."""
        if self.power.model == "rotary":
            return RotaryWingPowerModel(
                ground_speed_mps=self.cruise_speed_mps, battery_wh=self.battery_wh,
                params=RotaryWingParameters(**self.power.rotary.model_dump()))
        drag = (DragTable.from_csv(self.power.drag_file) if self.power.drag_file
                else DragTable.paper())
        return PaperPowerModel(drag=drag, ground_speed_mps=self.cruise_speed_mps)

    @property
    def endurance_s(self) -> float:
        """Calm-air endurance at cruise speed (s)."""
        if self.endurance_min is not None:
            return self.endurance_min * 60.0
        calm_w = float(self.model.power_w(np.array([self.cruise_speed_mps]))[0])
        return self.battery_wh * 3600.0 / calm_w

    @property
    def calm_wh_per_m(self) -> float:
        """Energy of one metre of calm cruise (Wh)."""
        return self.battery_wh / (self.endurance_s * self.cruise_speed_mps)

    @property
    def usable_wh(self) -> float:
        """The battery minus the reserve (Wh): what a sortie may plan to spend."""
        return self.battery_wh * (1.0 - self.reserve_fraction)

    def energy_wh(
        self, heading_unit: np.ndarray, distance_m: np.ndarray, wind_mps: np.ndarray
    ) -> np.ndarray:
        """(n,) energy (Wh) of flying `distance_m` (n,) along `heading_unit` (n, 2) in
        `wind_mps` (n, 2), level flight, no turn or climb."""
        u = np.atleast_2d(np.asarray(heading_unit, float))
        d = np.atleast_1d(np.asarray(distance_m, float))
        w = np.atleast_2d(np.asarray(wind_mps, float))
        cell = self.model.cell_m
        cost = self.model.lateral_cost(u, np.full(len(u), cell), w)
        calm = self.model.lateral_cost(u, np.full(len(u), cell), np.zeros_like(w))
        return self.calm_wh_per_m * d * cost / calm

    def turn_wh(self, turn_rad: np.ndarray) -> np.ndarray:
        """Energy (Wh) of heading changes of `turn_rad` (absolute, radians)."""
        return self.turn_wh_per_90deg * np.abs(np.asarray(turn_rad, float)) / (np.pi / 2)

    def climb_wh(self, climb_m: np.ndarray) -> np.ndarray:
        """Energy (Wh) of climbing `climb_m` metres (descents free)."""
        return self.climb_wh_per_m * np.maximum(np.asarray(climb_m, float), 0.0)


def vehicle_names() -> list[str]:
    """Names of the shipped vehicle profiles."""
    folder = resources.files("windscout") / "data" / "vehicles"
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_vehicle(name_or_path: str | Path | None = None) -> VehicleProfile:
    """A shipped profile by name (None = the paper's drone) or a YAML file's profile."""
    text_name = DEFAULT_VEHICLE if name_or_path is None else str(name_or_path)
    if text_name in vehicle_names():
        text = (resources.files("windscout") / "data" / "vehicles" / f"{text_name}.yaml"
                ).read_text()
    else:
        path = Path(text_name)
        if not path.is_file():
            raise ConfigError(f"unknown vehicle '{text_name}'; shipped: "
                              f"{', '.join(vehicle_names())} (or give a path to a .yaml file)")
        text = path.read_text()
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        raise ConfigError(f"vehicle {text_name}: not valid YAML") from None
    if not isinstance(data, dict):
        raise ConfigError(f"vehicle {text_name}: the top level must be a mapping")
    try:
        return VehicleProfile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(
            exc, f"vehicle {text_name}", unknown="unknown field; see windscout/physics/vehicle.py")
        ) from None


def vehicle_to_yaml(profile: VehicleProfile) -> str:
    """The profile as YAML that `load_vehicle` reads back to an equal profile."""
    return yaml.safe_dump(profile.model_dump(), sort_keys=False)


