"""A template for your own flight backend: the smallest real one, to copy and change.

    windscout fly agent planar-5x5 --agent runs/q \
        --backend windscout.flight.backend_template:PointBackend
    windscout fly agent planar-5x5 --agent runs/q --backend mypackage.drones:MyBackend \
        --option calm=true

`PointBackend` is a kinematic point: it flies each leg in straight lines from where it is
through the frame points, at the commanded speed, with no dynamics (it is at each point
exactly, level, and stops at the leg's end), films each point with windscout's renderer
and charges the world's energy: every straight piece costs what the world model's rule says
(`world.dynamics.straight_costs`, the rule the grid's move costs are built from, with the
wind at the piece's midpoint), in percent of the scenario's battery
(`world.dynamics.battery_pct`; joules by `world.dynamics.pct_to_joules`).

To make it yours, copy this file into your package and change the four places marked
"YOUR SIMULATOR":
1. `__init__(cfg, wind_level, layout, **options)`: connect to your simulator; `cfg` is the
   scenario (`config.ScenarioConfig`), `wind_level` the normalised wind (the scenario's field
   is `SurveyModel(cfg).wind_field(wind_level)`), `layout` the goal layout
   (`world.goals.goal_layout`). Declare every keyword option in `OPTIONS` (name ->
   `BackendOption`: the rule shown to a user, and the test of a value): `fly --option
   NAME=VALUE` values are checked against it before anything flies.
2. `take_off(position_m)`: put the vehicle at `position_m` (x, y, z world metres, docs/model.md
   §1); its time and energy start at 0 there.
3. `fly_leg(points_m, speed_mps, streams, timeout_s)`: fly through the (k, 3) points without
   stopping at the intermediate ones; return one `Capture` per point, the telemetry where the
   vehicle passed it and the frames of `streams` taken there (segmentation (H, W, 3) uint8,
   depth (H, W) float32, scene (H, W, 3) uint8, the scenario camera's size). Raise
   `BackendTimeout` rather than take longer than `timeout_s` seconds.
4. `close()`: hand the simulator back.
Optional, with defaults in `FlightBackend`: `iter_leg` (yield each capture as it is taken,
into the arrays `frame_buffers()` gives, so vision reads a frame while you film the next),
`camera_rotation(telemetry)` (a body-fixed camera's rotation; the default None is a
gimbal-stabilised nadir camera), `telemetry()` (the state now, for `fly mission`).
tests/test_backend_template.py flies this class through the pipeline; do the same with yours.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError, WindscoutError
from windscout.flight.backend import (
    STREAMS,
    BackendOption,
    Capture,
    FlightBackend,
    Telemetry,
)
from windscout.world.dynamics import battery_pct, pct_to_joules, straight_costs
from windscout.world.goals import goal_layout
from windscout.world.model import SurveyModel

_LEVEL_QUAT = np.array([0.0, 0.0, 0.0, 1.0])  # x, y, z, w: level, yaw 0


class PointBackend(FlightBackend):
    """A kinematic point flying straight lines in the scenario's wind (see the module text).
    Option `calm` (false): fly and charge in calm air whatever the wind level."""

    name = "point"
    OPTIONS: ClassVar[dict[str, BackendOption]] = {
        "calm": BackendOption("true or false", lambda v: isinstance(v, bool)),
    }

    def __init__(self, cfg: ScenarioConfig, wind_level: float, layout: int = 0, *,
                 calm: bool = False) -> None:
        self.check_own_options(locals())  # OPTIONS' rules, before anything else is bound
        # YOUR SIMULATOR (1): connect here, and keep what the flight needs.
        self.cfg = cfg
        self.model = SurveyModel(cfg)
        self.wind = self.model.wind_field(0.0 if calm else wind_level)
        self.balls = goal_layout(cfg, layout)
        altitudes = np.asarray(self.model.grid.altitudes_m, float)
        # A climb costs the world's climb cost per layer of the grid's mean layer height.
        self.layer_m = float(np.diff(altitudes).mean()) if len(altitudes) > 1 else None
        self.films = {"segmentation": self.model.renderer.segmentation,
                      "depth": self.model.renderer.depth, "scene": self.model.renderer.scene}
        self.position_m: np.ndarray | None = None
        self.time_s = 0.0
        self.energy_pct = 0.0

    def take_off(self, position_m: np.ndarray) -> Telemetry:
        # YOUR SIMULATOR (2): take off and climb to the start; time and energy start there.
        self.position_m = np.asarray(position_m, float).reshape(3).copy()
        self.time_s, self.energy_pct = 0.0, 0.0
        return self._telemetry(np.zeros(3), self._wind_at(self.position_m))

    def fly_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                timeout_s: float) -> list[Capture]:
        # YOUR SIMULATOR (3): fly through the points, film each one.
        if self.position_m is None:
            raise WindscoutError("take off before the first leg (take_off)")
        if not speed_mps > 0:
            raise ConfigError(f"speed_mps must be > 0, got {speed_mps}")
        unknown = [s for s in streams if s not in STREAMS]
        if unknown:
            raise ConfigError(f"unknown camera streams {unknown}; choose from {STREAMS}")
        points = np.asarray(points_m, float).reshape(-1, 3)
        captures = []
        for n, point in enumerate(points):
            offset = point - self.position_m
            length_m = float(np.linalg.norm(offset))
            wind = self._wind_at(self.position_m + 0.5 * offset)
            self.energy_pct += self._cost_pct(offset, wind)
            self.time_s += length_m / speed_mps
            self.position_m = point.copy()
            moving = n < len(points) - 1 and length_m > 0  # it stops at the leg's end
            velocity = offset / length_m * speed_mps if moving else np.zeros(3)
            frames = {s: self.films[s](point, self.balls) for s in streams}
            captures.append(Capture(self._telemetry(velocity, wind), frames))
        return captures

    def close(self) -> None:
        # YOUR SIMULATOR (4): hand the simulator back.
        self.position_m = None

    # -- the world's energy ---------------------------------------------------------------

    def _wind_at(self, position_m: np.ndarray) -> np.ndarray:
        """The scenario's wind (3,) m/s at a point now (horizontal; no vertical wind)."""
        w = self.wind.velocity(position_m.reshape(1, 3), self.time_s)[0]
        return np.array([w[0], w[1], 0.0])

    def _cost_pct(self, offset_m: np.ndarray, wind_mps: np.ndarray) -> float:
        """Battery percent of one straight piece in one wind: the world model's rule."""
        layers = np.array([offset_m[2] / self.layer_m if self.layer_m else 0.0])
        cost = straight_costs(self.model.power, offset_m.reshape(1, 3),
                              lambda moving: wind_mps[None, :2][moving], layers,
                              self.model.climb_cost, self.cfg.power.descend_factor)
        return float(battery_pct(cost[0], self.model.capacity))

    def _telemetry(self, velocity_mps: np.ndarray, wind_mps: np.ndarray) -> Telemetry:
        return Telemetry(time_s=self.time_s, position_m=self.position_m.copy(),
                         velocity_mps=velocity_mps, attitude_quat=_LEVEL_QUAT.copy(),
                         wind_mps=wind_mps,
                         energy_j=pct_to_joules(self.energy_pct, self.cfg.power.battery_wh),
                         energy_pct=self.energy_pct)
