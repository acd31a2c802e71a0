"""The `grid` flight backend: the simulator itself, behind the `FlightBackend` protocol.

It flies exactly the world model's moves: a leg is one move between neighbouring cell
centres (`world.grid.Grid`), its frame points are the poses the pipeline passes (the poses of
`world.perception.MovePoses`), the vehicle is at each point exactly, the frames are rendered
there by windscout's renderer (`vision.render.NumpyRenderer`, the same one the environment's
perception uses; its segmentation frames drawn by `flight.segment`, the same frames bit for
bit in a fraction of the time), and the energy of a move is what `world.dynamics.step` draws
for it, computed by `step` itself on the backend's own battery: the move's cost
(`WorldTables.move_cost`, battery percent), except that the move that empties the battery
draws only what was left (its rule 5: no flight draws more than a battery holds), and the
charger refills the battery (rule 7). So `fly --backend grid` gives `evaluate`'s rollout, bit
for bit, and its flown energy is the rollout's energy, move for move.

Telemetry: `time_s` is the flight time (distance / speed, as the world model counts it),
`energy_pct` the energy drawn so far in battery percent and `energy_j` the same share of the
scenario's `power.battery_wh`. The wind is the scenario's field at the point and time.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator, Sequence

import numpy as np

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.flight.backend import STREAMS, BackendTimeout, Capture, FlightBackend, Telemetry
from windscout.physics import WindField
from windscout.vision import batch
from windscout.world.dynamics import EpisodeState, pct_to_joules, step
from windscout.world.labels import LabelSet

_LEVEL_QUAT = np.array([0.0, 0.0, 0.0, 1.0])  # x, y, z, w: level, yaw 0
_STILL = np.zeros(3)
# A point within this many metres of a cell centre is that centre (frame points are built by
# the same arithmetic as the grid's centres, so they match exactly; this is for callers).
_CENTRE_TOLERANCE_M = 1e-6


_MAX_LEGS = 100_000  # legs whose fixed facts a backend keeps (every move of a large grid)

_LAST_MODEL: list = [None, None]  # (cfg, SurveyModel): a flight process flies one scenario
_NOTHING = np.zeros((0, 2))


class _Unseen:
    """The perception of the backend's battery state (`GridBackend._draw`): nothing is
    detected. What a move draws does not depend on what it sees; the planner's own state,
    with the vision process's detections, decides when the flight ends."""

    def __init__(self, balls) -> None:
        self.balls = balls

    def move(self, cell: int, action: int) -> np.ndarray:
        return _NOTHING


def _model(cfg: ScenarioConfig):
    """The scenario's `SurveyModel`, kept for the next flight of the same config (its tables
    are memoised per wind and layout, so a new flight costs no table build)."""
    from windscout.world.model import SurveyModel

    if _LAST_MODEL[0] is not cfg:
        _LAST_MODEL[:] = [cfg, SurveyModel(cfg)]
    return _LAST_MODEL[1]


class GridBackend(FlightBackend):
    """Flies the world model's moves exactly (see the module docstring).

    `wind`: this flight's own wind field (a gust field drawn for the episode); default the
    scenario's field at `wind_level`."""

    name = "grid"
    energy_source = ("the grid backend flies world.dynamics.step's moves, so it draws the "
                     "world model's energy move for move (the move that empties the battery "
                     "only what was left)")

    def __init__(self, cfg: ScenarioConfig, wind_level: float, layout: int = 0,
                 wind: WindField | None = None) -> None:
        self.model = _model(cfg)
        self.tables = self.model.tables(wind_level, layout, wind=wind)
        self.balls = self.tables.perception.balls
        self.renderer = self.model.renderer
        # A subclass that films its own frames (`_frame`) is filmed through them.
        self._fast_seg = (batch.draws_like_renderer(self.renderer)
                          and type(self)._frame is GridBackend._frame)
        self.battery_wh = float(cfg.power.battery_wh)
        self._cell = -1
        self._time_s = 0.0
        self._energy_pct = 0.0
        self._battery_pct = self.tables.full_battery_pct
        self._battery_tables = dataclasses.replace(self.tables, perception=_Unseen(self.balls))
        self._open = np.ones_like(self.tables.base_mask)  # every move may be flown again
        self._centres = {tuple(c): n for n, c in enumerate(self.tables.grid.centres_m.tolist())}
        self._legs: dict[tuple[int, bytes], tuple] = {}

    def _cell_at(self, position_m: np.ndarray) -> int:
        found = self._centres.get(tuple(np.asarray(position_m, float).tolist()))
        if found is not None:
            return found
        centres = self.tables.grid.centres_m
        gaps = np.abs(centres - np.asarray(position_m, float)[None, :]).max(axis=1)
        cell = int(np.argmin(gaps))
        if gaps[cell] > _CENTRE_TOLERANCE_M:
            raise ConfigError(f"the grid backend flies between cell centres; "
                              f"{np.asarray(position_m).tolist()} m is no cell centre")
        return cell

    def _telemetry(self, position_m: np.ndarray, time_s: float, energy_pct: float,
                   wind: np.ndarray | None = None) -> Telemetry:
        if wind is None:
            wind = self.tables.wind.velocity(position_m[None, :], time_s)[0]
        return Telemetry(time_s=time_s, position_m=np.array(position_m, float),
                         velocity_mps=_STILL, attitude_quat=_LEVEL_QUAT,
                         wind_mps=np.array([wind[0], wind[1], 0.0]),
                         energy_j=pct_to_joules(energy_pct, self.battery_wh),
                         energy_pct=energy_pct)

    def take_off(self, position_m: np.ndarray) -> Telemetry:
        """At the cell centre `position_m` (x, y, z metres), time and energy 0."""
        self._cell = self._cell_at(position_m)
        self._time_s = 0.0
        self._energy_pct = 0.0
        self._battery_pct = self.tables.full_battery_pct
        return self._telemetry(self.tables.grid.centres_m[self._cell], 0.0, 0.0)

    def fly_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                timeout_s: float) -> list[Capture]:
        """One move from the current cell to the cell centre `points_m[-1]`, through the
        frame points `points_m` (k, 3) on the segment between them; one `Capture` per point.
        The move draws what `world.dynamics.step` draws (`_draw`) at the flight time before
        it; a point along the way has drawn its share of the move's cost, up to that."""
        return list(self._captures(points_m, speed_mps, streams, timeout_s))

    def iter_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                 timeout_s: float, frame_buffers: Callable[[], dict[str, np.ndarray]] | None
                 = None) -> Iterator[Capture]:
        """`fly_leg`, one `Capture` at a time as the vehicle passes each frame point (the
        pipeline hands each frame to the vision process while the next one is filmed). The
        backend's clock, energy and cell advance when the last capture has been taken.

        `frame_buffers`: called before each capture, where to draw its frames (a dict of
        (H, W, 3) uint8 / (H, W) float32 arrays by stream, e.g. a shared-memory slot); the
        capture's frames are then those very arrays (segmentation drawn in place, the other
        streams rendered and copied in)."""
        return self._captures(points_m, speed_mps, streams, timeout_s, frame_buffers)

    def _captures(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                  timeout_s: float, frame_buffers: Callable[[], dict[str, np.ndarray]] | None
                  = None) -> Iterator[Capture]:
        """The generator behind `fly_leg` and `iter_leg` (a subclass that redefines
        `fly_leg` alone streams through its own `fly_leg`, see `FlightBackend`)."""
        started = time.perf_counter()
        if self._cell < 0:
            raise ConfigError("take_off before fly_leg")
        unknown = [s for s in streams if s not in STREAMS]
        if unknown:
            raise ConfigError(f"unknown camera streams {unknown}; choose from {STREAMS}")
        points = np.asarray(points_m, float).reshape(-1, 3)
        src = self._cell
        dst, action, distance_m, shares, winds = self._leg(src, points)
        cost = self.tables.move_cost(src, action, self._time_s)
        drawn, battery = self._draw(src, action)
        last = len(points) - 1
        for n, point in enumerate(points):
            at_s = self._time_s + shares[n] * distance_m / speed_mps
            energy = self._energy_pct + (drawn if n == last else min(shares[n] * cost, drawn))
            if frame_buffers is None:
                frames = {s: self._frame(s, point) for s in streams}
            else:
                frames = self._frames_into(frame_buffers(), streams, point)
            # An unsteady wind is read at the point's own time (`_telemetry`).
            yield Capture(self._telemetry(point, at_s, energy,
                                          None if winds is None else winds[n]), frames)
            if time.perf_counter() - started > timeout_s:
                raise BackendTimeout(f"grid leg took longer than {timeout_s} s")
        # As world.dynamics.step counts them: time += distance / speed, energy += what it drew.
        self._time_s += distance_m / speed_mps
        self._energy_pct += drawn
        self._battery_pct = battery
        self._cell = dst

    def _draw(self, src: int, action: int) -> tuple[float, float]:
        """The battery percent move (src, action) draws and the battery after it:
        `world.dynamics.step` (the one statement of the battery's rules) on a state holding
        this backend's battery, cell and flight time."""
        tables = self._battery_tables
        state = EpisodeState(src, self._battery_pct, LabelSet(tables.match_radius_m),
                             self._open, [src], [self._battery_pct],
                             flight_time_s=self._time_s)
        drawn = step(tables, state, action).cost
        self._open[src, action] = 1  # step pruned the move; the backend flies what it is sent
        return drawn, state.battery

    def _leg(self, src: int, points: np.ndarray) -> tuple:
        """What does not change between two flights of the same leg: the cell reached, the
        action, the world model's distance, each point's share of the way (1 at the last
        point) and, for a steady wind, the wind at each point (None otherwise)."""
        key = (src, points.tobytes())
        leg = self._legs.get(key)
        if leg is not None:
            return leg
        tables = self.tables
        dst = self._cell_at(points[-1])
        actions = np.flatnonzero(tables.next_cell[src] == dst)
        if not len(actions):
            raise ConfigError(f"the grid backend flies one move between neighbouring cells; "
                              f"cell {tables.grid.cell(dst)} is not next to "
                              f"{tables.grid.cell(src)}")
        action = int(actions[0])
        a = tables.grid.centres_m[src].tolist()
        length_m = math.dist(a, tables.grid.centres_m[dst].tolist())
        last = len(points) - 1
        shares = [1.0 if n == last or length_m == 0.0 else math.dist(p, a) / length_m
                  for n, p in enumerate(points.tolist())]
        # A steady wind is read once for all the points (it does not depend on the time).
        winds = tables.wind.velocity(points, 0.0) if tables.wind.steady else None
        leg = (dst, action, float(tables.distance_m[src, action]), shares, winds)
        if len(self._legs) < _MAX_LEGS:
            self._legs[key] = leg
        return leg

    def _frames_into(self, buffers: dict[str, np.ndarray], streams: Sequence[str],
                     point: np.ndarray) -> dict[str, np.ndarray]:
        frames = {}
        for s in streams:
            if s == "segmentation" and self._fast_seg:
                frames[s] = batch.segmentation_frame(self.renderer, point, self.balls, buffers[s])
                continue
            frame = self._frame(s, point)
            out = buffers[s]
            if np.shape(frame) != out.shape or np.asarray(frame).dtype != out.dtype:
                frames[s] = frame  # not the camera's frame: left for the caller to refuse
                continue
            out[...] = frame
            frames[s] = out
        return frames

    def _frame(self, stream: str, point: np.ndarray) -> np.ndarray:
        if stream == "segmentation":
            if self._fast_seg:
                return batch.segmentation_frame(self.renderer, point, self.balls)
            return self.renderer.segmentation(point, self.balls)
        if stream == "depth":
            return self.renderer.depth(point, self.balls)
        return self.renderer.scene(point, self.balls)

    def close(self) -> None:
        self._cell = -1
