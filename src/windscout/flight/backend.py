"""Flight backends: what flies the vehicle and films the field, behind one small protocol.

Like rotorpy's winds (one class, one method), a backend is swapped by name:

    backend = make_backend("rotorpy", cfg, wind_level=1.0, layout=0)
    tel = backend.take_off(start_m)
    captures = backend.fly_leg(points_m, speed_mps, STREAMS[:1], timeout_s=30.0)

`fly_leg` flies through `points_m` (k, 3) in order without stopping at the intermediate ones
and returns one `Capture` per point: the telemetry when the vehicle passed it (closest
approach) and the camera frames taken there, from the vehicle's *true* pose. The pipeline
passes the poses where a move takes its frames (`world.perception.MovePoses`), so the vision
process sees what a drifting vehicle sees. A backend may also have `iter_leg` (the same
arguments and `frame_buffers=None`), yielding the same captures one at a time as they are
taken: the pipeline then hands each frame to the vision process while the next one is
filmed, and passes `frame_buffers`, a callable giving the arrays (a shared-memory slot) to
film the next capture into (a capture whose frames are those arrays is not copied). The grid
backend has one; `flight.pipeline._streams_its_legs` says when it is used.

Frames: `segmentation` (H, W, 3) uint8 RGB class colours, `depth` (H, W) float32 metres,
`scene` (H, W, 3) uint8 RGB. Coordinates: the world frame of docs/model.md §1 (x, y metres on the
field, z metres up). Energy: `energy_j` is the electrical energy the backend measured since
take-off, `energy_pct` the same as percent of the scenario's battery (the grid backend's is
the world model's cost, exactly).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from windscout.errors import ConfigError

STREAMS = ("segmentation", "depth", "scene")

# name -> "module:factory"; imported on first use so `grid` needs neither rotorpy nor AirSim.
BACKENDS = {
    "grid": "windscout.flight.grid:GridBackend",
    "rotorpy": "windscout.flight.rotorpy_backend:RotorpyBackend",
    "airsim": "windscout.flight.airsim_backend:AirSimBackend",
}


@dataclass(frozen=True)
class Telemetry:
    """The vehicle's state as the backend measured it."""

    time_s: float  # since take-off
    position_m: np.ndarray  # (3,) x, y, z
    velocity_mps: np.ndarray  # (3,)
    attitude_quat: np.ndarray  # (4,) x, y, z, w (body to world)
    wind_mps: np.ndarray  # (3,) the wind at the vehicle
    energy_j: float  # electrical energy since take-off
    energy_pct: float  # the same, percent of the scenario's battery


@dataclass(frozen=True)
class Capture:
    """The telemetry at one frame point of a leg and the frames taken there."""

    telemetry: Telemetry
    frames: dict[str, np.ndarray] = field(default_factory=dict)


class FlightBackend(Protocol):
    """Takes off, flies legs through frame points, films, lands. Calls may time out
    (`BackendTimeout`); a backend never blocks forever."""

    name: str

    def take_off(self, position_m: np.ndarray) -> Telemetry: ...

    def fly_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                timeout_s: float) -> list[Capture]: ...

    def close(self) -> None: ...


class BackendTimeout(TimeoutError):
    """A backend call took longer than its timeout."""


def make_backend(name: str, cfg: Any, wind_level: float, layout: int = 0,
                 **options: Any) -> FlightBackend:
    """The backend `name` for scenario `cfg` at `wind_level` over goal layout `layout`."""
    if name not in BACKENDS:
        raise ConfigError(f"unknown flight backend '{name}'; choose one of "
                          f"{', '.join(BACKENDS)}")
    module, factory = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module), factory)(
        cfg, wind_level=wind_level, layout=layout, **options)
