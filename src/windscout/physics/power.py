"""Power models: what one move costs, in units of a reference battery (docs/model.md §2).

Two models share one interface (`PowerModel`), so a scenario swaps them with one config line:

- `PaperPowerModel` — the paper's: drag force times distance, from the CFD drag table,
  normalised so that one straight cell into the maximum headwind costs 18.5 (the paper's lowest
  r_movement). Costs are battery percent of the paper's drone.
- `RotaryWingPowerModel` — Zeng, Xu & Zhang, "Energy minimization for wireless communication
  with rotary-wing UAV", IEEE TWC 18(4), 2019, eq. (12), with its published parameters. Energy
  in joules is P(V)·d / V_g; costs are percent of a battery of `battery_wh` watt-hours.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from windscout.physics.drag import DragTable


def airspeed_and_angle(
    heading_unit: np.ndarray, wind_mps: np.ndarray, ground_speed_mps: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Airspeed V = |V_g·u − w| (m/s), θ = angle(u, w) in [0°, 180°], and a calm-air mask.

    heading_unit (n, 2) unit ground directions; wind_mps (n, 2). θ is 0 for a tailwind and
    180 for a headwind; where |w| = 0 it is undefined (calm is True there).
    """
    u = np.asarray(heading_unit, float)
    w = np.asarray(wind_mps, float)
    airspeed = np.hypot(*(ground_speed_mps * u - w).T)
    speed_w = np.hypot(w[:, 0], w[:, 1])
    calm = speed_w < 1e-12
    cos_theta = np.einsum("ij,ij->i", u, w) / np.where(calm, 1.0, speed_w)
    theta = np.degrees(np.arccos(np.clip(cos_theta, -1.0, 1.0)))
    return airspeed, theta, calm


class PowerModel(Protocol):
    """Cost of moves in battery units (100 = one full reference battery)."""

    def lateral_cost(
        self, heading_unit: np.ndarray, distance_m: np.ndarray, wind_mps: np.ndarray
    ) -> np.ndarray:
        """(n,) costs of flying `distance_m` (n,) along `heading_unit` (n, 2) in `wind_mps`."""
        ...

    def straight_calm_cost(self) -> float:
        """Cost of one straight cell in calm air (the climb cost's default)."""
        ...


@dataclass(frozen=True)
class PaperPowerModel:
    """cost = headwind_cost · c_d(θ, V)·V²·(d / cell) / (c_d(180°, V_ref)·V_ref²), docs/model.md §2,
    with V_ref = V_g + Wmax (32 m/s in the paper)."""

    drag: DragTable
    ground_speed_mps: float = 22.0
    wind_max_mps: float = 10.0
    cell_m: float = 62.0
    headwind_cost: float = 18.5

    @property
    def _reference(self) -> float:
        v_ref = self.ground_speed_mps + self.wind_max_mps
        return float(self.drag.coefficient(np.array([180.0]), np.array([v_ref]))[0]) * v_ref**2

    def lateral_cost(
        self, heading_unit: np.ndarray, distance_m: np.ndarray, wind_mps: np.ndarray
    ) -> np.ndarray:
        airspeed, theta, calm = airspeed_and_angle(heading_unit, wind_mps, self.ground_speed_mps)
        cd = np.where(calm, self.drag.mean_coefficient(airspeed),
                      self.drag.coefficient(theta, airspeed))
        drag_work = cd * airspeed**2 * (np.asarray(distance_m, float) / self.cell_m)
        return self.headwind_cost * drag_work / self._reference

    def straight_calm_cost(self) -> float:
        return float(self.lateral_cost(np.array([[1.0, 0.0]]), np.array([self.cell_m]),
                                       np.zeros((1, 2)))[0])


@dataclass(frozen=True)
class RotaryWingParameters:
    """Zeng, Xu & Zhang (2019), Table I."""

    blade_profile_w: float = 79.8563  # P0
    induced_w: float = 88.6279  # P_i
    tip_speed_mps: float = 120.0  # U_tip
    mean_induced_velocity_mps: float = 4.03  # v0
    fuselage_drag_ratio: float = 0.6  # d0
    air_density_kgm3: float = 1.225  # rho
    rotor_solidity: float = 0.05  # s
    rotor_disc_area_m2: float = 0.503  # A


@dataclass(frozen=True)
class RotaryWingPowerModel:
    """P(V) = P0(1 + 3V²/U_tip²) + P_i(√(1 + V⁴/4v0⁴) − V²/2v0²)^½ + ½·d0·ρ·s·A·V³ (their
    eq. 12), V the airspeed; energy = P(V)·d / V_g; cost = energy / battery energy · 100."""

    ground_speed_mps: float = 22.0
    cell_m: float = 62.0
    battery_wh: float = 89.2
    params: RotaryWingParameters = RotaryWingParameters()

    def power_w(self, airspeed_mps: np.ndarray) -> np.ndarray:
        p = self.params
        v = np.asarray(airspeed_mps, float)
        v0 = p.mean_induced_velocity_mps
        blade = p.blade_profile_w * (1.0 + 3.0 * v**2 / p.tip_speed_mps**2)
        induced = p.induced_w * np.sqrt(np.sqrt(1.0 + v**4 / (4.0 * v0**4)) - v**2 / (2.0 * v0**2))
        parasite = 0.5 * p.fuselage_drag_ratio * p.air_density_kgm3 * p.rotor_solidity
        return blade + induced + parasite * p.rotor_disc_area_m2 * v**3

    def energy_j(
        self, heading_unit: np.ndarray, distance_m: np.ndarray, wind_mps: np.ndarray
    ) -> np.ndarray:
        airspeed, _, _ = airspeed_and_angle(heading_unit, wind_mps, self.ground_speed_mps)
        return self.power_w(airspeed) * np.asarray(distance_m, float) / self.ground_speed_mps

    def lateral_cost(
        self, heading_unit: np.ndarray, distance_m: np.ndarray, wind_mps: np.ndarray
    ) -> np.ndarray:
        return self.energy_j(heading_unit, distance_m, wind_mps) / (self.battery_wh * 36.0)

    def straight_calm_cost(self) -> float:
        return float(self.lateral_cost(np.array([[1.0, 0.0]]), np.array([self.cell_m]),
                                       np.zeros((1, 2)))[0])
