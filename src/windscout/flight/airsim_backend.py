"""The `airsim` flight backend: AirSim / Cosys-AirSim / Colosseum through `cosysairsim`.

The paper flew its drone in Unreal Engine + AirSim; this backend points windscout at such a
world. It speaks AirSim's msgpack-rpc API through the maintained client `cosysairsim` (the
original `airsim` 1.8.1 package does not build on current Python): enableApiControl,
armDisarm, takeoff, moveToPosition / moveOnPath at the leg's ground speed, getMultirotorState,
simSetWind and simGetImages (Segmentation, DepthPerspective, Scene) of the downward camera.

Lockstep: the backend pauses AirSim's clock and steps it (`simContinueForTime`, `step_s` of sim
time, shorter to land on a frame point's closest approach), reading the state after each step,
so frames are taken where the plan puts them whatever the speed of the machine, and the same
run gives the same flight. AirSim's ClockType `SteppableClock` suits this best.

Frames (at the vehicle's *true* pose, one `Capture` per frame point, at closest approach):
`segmentation` (H, W, 3) uint8 RGB, `depth` (H, W) float32 metres, `scene` (H, W, 3) uint8 RGB.
AirSim sends uncompressed images in BGR byte order; they are turned to RGB here. With
`ball_mesh` (a regex of the balls' mesh names in the Unreal map) the backend gives the balls
segmentation ID `ball_segmentation_id` and everything else ID 0, and maps AirSim's colours to
windscout's class colours (balls `Palette.ball_seg`, all else `ground_seg`), so the scenario's
colour detector reads AirSim's frames unchanged.

Coordinates: windscout's world frame (docs/model.md §1: x east, y north, z up, metres) against
AirSim's NED frame, whose origin is where the vehicle spawned: world = origin_m + (e, n, −d).
`origin_m` defaults to the ground under the take-off position. The vehicle keeps yaw 0 (facing
north), so a nadir camera's image columns grow with +x and rows with −y, as windscout's camera.

Energy — AirSim has no battery API in standard builds, so the energy is an ESTIMATE, not a
measurement: the scenario's power model (docs/model.md §2, `SurveyModel.power`) integrated over the
flown track, step by step: each step's horizontal displacement d along its heading u in the
wind w set at the vehicle costs `power.lateral_cost(u, d, w)` (the model's airspeed is
|V_g·u − w| at the scenario's ground speed V_g, not the speed flown), climbs cost the scenario's
climb cost per layer pro rata (descents `descend_factor` of it; a planar scenario has no
layers, so no climb cost), in percent of the scenario's battery (`energy_pct`, the grid's
unit): the world's rule of a move's cost (`world.dynamics.straight_costs`, what
`SurveyModel.move_costs` is built from) applied to each step; `energy_j` is that percent of
`power.battery_wh` (`world.dynamics.pct_to_joules`). A straight leg flown exactly at the
ground speed therefore costs what the grid predicts; what differs is the track AirSim flew.
`energy_source` says so.

Timeouts: every RPC has one (rpc-msgpack's timer ticks once a second, so a call to a server
that never answers fails after between timeout_s − 1 and timeout_s seconds; timeout_s is a
whole number >= 2), raising `BackendTimeout`; a leg that does not pass all its frame points
within its `timeout_s` of wall time (or of sim time) does too. No server: one-line
`WindscoutError` naming what to start; `windscout fly` asks before anything flies
(`AirSimBackend.check_reachable`: nothing listening at host:port is refused with exit code 2
and nothing written, as bad input is).

Options (`make_backend("airsim", cfg, wind_level, layout, **options)`, or `windscout fly
--backend airsim --option name=value`):

- `host` ("127.0.0.1"), `port` (41451): AirSim's RPC server;
- `timeout_s` (10): whole seconds every RPC may take;
- `vehicle_name` ("" = the first vehicle), `camera_name` ("bottom_center");
- `step_s` (0.05): sim seconds per clock step; `climb_speed_mps` (5): the climb to the start;
- `origin_m` (None = the ground under the take-off position): the world point of AirSim's
  NED origin (the vehicle's spawn point);
- `capture_radius_m` (None = a quarter of the smaller cell side): how far from a frame point
  the vehicle may pass before the leg fails;
- `ball_mesh` (None), `ball_segmentation_id` (1): recolour segmentation (above);
- `fake` (False): True starts windscout's fake AirSim (`flight.airsim_fake`) in this process
  on a loopback port and flies against it (host and port unused); `fake_response_s` (0) is
  its vehicle's velocity time constant (> 0: a lagging, corner-cutting vehicle).
  `windscout airsim-fake SCENARIO` serves the fake on its own (port 41451) for runs from
  another terminal.

Against a real AirSim/Colosseum instance (see docs/missions-and-flight.md, "Flying in AirSim"):

1. settings.json (Documents/AirSim/settings.json, or `-settings=...` on the command line):
   `windscout airsim-settings SCENARIO --out settings.json` writes it (`airsim_settings`): a
   SimpleFlight multirotor, ClockType SteppableClock, and the camera `bottom_center` looking
   down (Pitch −90, gimbal-stabilised) with CaptureSettings for Scene, DepthPerspective and
   Segmentation at the scenario's Width, Height and FOV_Degrees (docs/model.md §3). SettingsVersion
   1.2 is AirSim's and Colosseum's; Cosys-AirSim documents its own.
2. Start the Unreal map with AirSim (e.g. `./Blocks.sh -windowed`); its RPC server listens on
   port 41451. Put the balls (meshes named e.g. Ball_0, Ball_1, ...) where the scenario's
   layout has them, in metres from the spawn point.
3. `windscout fly agent planar-5x5 --agent RUN --backend airsim --option host=127.0.0.1 --out DIR`
   (options as `make_backend` keys above; `--option ball_mesh="Ball_.*"` to recolour the
   segmentation).
"""

from __future__ import annotations

import math
import socket
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError, WindscoutError
from windscout.flight.backend import STREAMS, BackendTimeout, Capture, FlightBackend, Telemetry
from windscout.world.dynamics import battery_pct, pct_to_joules, straight_costs
from windscout.world.model import SurveyModel

try:  # the `fly` extra
    import cosysairsim as airsim
    import msgpackrpc.error as rpc_error
except ImportError as exc:  # pragma: no cover - the extra is installed by `make test`
    raise WindscoutError("the airsim backend needs the 'fly' extra: pip install "
                         "'windscout[fly]' (cosysairsim)") from exc

HOST, PORT, TIMEOUT_S = "127.0.0.1", 41451, 10.0  # AirSim's RPC server, the RPC timeout
_IMAGE_TYPES = {"segmentation": airsim.ImageType.Segmentation,
                "depth": airsim.ImageType.DepthPerspective,
                "scene": airsim.ImageType.Scene}
_AT_POINT_M = 1e-6  # this close to a frame point is at it
_AT_TIME_S = 1e-6  # a closest approach this soon is now
_TAKEOFF_S = 20.0  # AirSim's take-off timeout (s); the climb adds it to distance / speed
# NED world <-> ENU world (a matrix for vectors), and FRD body <-> FLU body.
_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_NED_TO_ENU_Q = np.array([math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0])  # as quaternions
_FLU_TO_FRD_Q = np.array([1.0, 0.0, 0.0, 0.0])


def _no_server(address: str, within_s: int | None = None) -> str:
    """The one line of no AirSim server at `address` (none answered within `within_s`)."""
    where = (f"at {address}" if within_s is None
             else f"answered at {address} within {within_s} s")
    return (f"no AirSim server {where}; start AirSim/Colosseum (its RPC port is {PORT}) or "
            "`windscout airsim-fake SCENARIO` (windscout's stand-in), or point the backend "
            "at yours (fly --option host=... --option port=...)")


def ned_from_world(offset_m: np.ndarray) -> np.ndarray:
    """(..., 3) world (east, north, up) offsets -> AirSim NED (north, east, down)."""
    return np.asarray(offset_m, float) @ _NED_ENU.T


def world_from_ned(ned_m: np.ndarray) -> np.ndarray:
    """(..., 3) AirSim NED -> world (east, north, up); the same swap (an involution)."""
    return np.asarray(ned_m, float) @ _NED_ENU.T


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (x, y, z, w)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz])


def attitude_world(q_ned_xyzw: np.ndarray) -> np.ndarray:
    """AirSim's attitude (FRD body to NED world, quaternion x, y, z, w) as windscout's (FLU
    body to ENU world, x, y, z, w): R = NED->ENU · R_airsim · FLU->FRD, both axis swaps
    being half turns (about (x + y)/√2 and about x). Yaw 0 in AirSim (facing north) is +90°
    about z here."""
    q = _quat_mul(_quat_mul(_NED_TO_ENU_Q, np.asarray(q_ned_xyzw, float)), _FLU_TO_FRD_Q)
    q = q / np.linalg.norm(q)
    return -q if q[3] < 0 else q  # the w >= 0 half of the double cover


def airsim_settings(cfg: ScenarioConfig, vehicle_name: str = "drone",
                    camera_name: str = "bottom_center") -> dict[str, Any]:
    """An AirSim settings.json (as a dict) for this backend and scenario `cfg`: a SimpleFlight
    multirotor spawned at the NED origin, the steppable clock, and a downward, gimbal-
    stabilised camera whose three streams have the scenario's size and field of view."""
    cam = cfg.camera
    capture = [{"ImageType": kind, "Width": cam.width_px, "Height": cam.height_px,
                "FOV_Degrees": cam.hfov_deg}
               for kind in (airsim.ImageType.Scene, airsim.ImageType.DepthPerspective,
                            airsim.ImageType.Segmentation)]
    camera = {"CaptureSettings": capture, "X": 0.0, "Y": 0.0, "Z": 0.1,
              "Pitch": -90.0, "Roll": 0.0, "Yaw": 0.0,
              "Gimbal": {"Stabilization": 1.0, "Pitch": -90.0, "Roll": 0.0, "Yaw": 0.0}}
    return {"SettingsVersion": 1.2, "SimMode": "Multirotor", "ClockType": "SteppableClock",
            "Vehicles": {vehicle_name: {"VehicleType": "SimpleFlight", "AutoCreate": True,
                                        "X": 0.0, "Y": 0.0, "Z": 0.0,
                                        "Cameras": {camera_name: camera}}}}


def _vector(v: Any) -> np.ndarray:
    return np.array([v.x_val, v.y_val, v.z_val], float)


class AirSimBackend(FlightBackend):
    """Flies legs in AirSim/Colosseum (see the module docstring for frames, units, energy)."""

    name = "airsim"
    energy_source = ("estimate: the scenario's power model over the flown track and the wind "
                     "set in AirSim (AirSim has no battery API)")

    def __init__(self, cfg: ScenarioConfig, wind_level: float, layout: int = 0, *,
                 host: str = HOST, port: int = PORT, timeout_s: float = TIMEOUT_S,
                 vehicle_name: str = "", camera_name: str = "bottom_center",
                 step_s: float = 0.05, origin_m: Sequence[float] | None = None,
                 climb_speed_mps: float = 5.0, capture_radius_m: float | None = None,
                 ball_mesh: str | None = None, ball_segmentation_id: int = 1,
                 fake: bool = False, fake_response_s: float = 0.0) -> None:
        self.check_own_options(locals())  # before anything else is bound
        self._fake = None
        self._gone = False  # the server stopped answering: send nothing more
        if fake:  # windscout's stand-in for AirSim, served from this process
            from windscout.flight.airsim_fake import FakeAirSim

            self._fake = FakeAirSim(cfg, layout, origin_m, response_s=fake_response_s).start()
            host, port = "127.0.0.1", self._fake.port
        self.cfg = cfg
        self.model = SurveyModel(cfg)
        self.wind = self.model.wind_field(wind_level)
        self.layout = int(layout)
        self.address = f"{host}:{port}"
        self.timeout_s = int(timeout_s)
        self.vehicle_name = vehicle_name
        self.camera_name = camera_name
        self.step_s = float(step_s)
        self.climb_speed_mps = float(climb_speed_mps)
        self.capture_radius_m = (0.25 * min(self.model.grid.cell_m) if capture_radius_m is None
                                 else float(capture_radius_m))
        self.origin_m = None if origin_m is None else np.asarray(origin_m, float).reshape(3)
        self._ball_rgb: np.ndarray | None = None
        altitudes = np.asarray(self.model.grid.altitudes_m, float)
        # A climb is costed per layer of the grid's mean layer height (none with one layer).
        self._layer_m = float(np.diff(altitudes).mean()) if len(altitudes) > 1 else None
        self._wind_set: np.ndarray | None = None
        self._energy_pct = 0.0
        self._pieces: list[np.ndarray] = []  # (dx, dy, dz, wind x, wind y) flown, not costed
        self._t0_ns: int | None = None
        # rpc-msgpack fires a timeout on the tick after its count runs out: n -> (n, n + 1] s.
        self.client = airsim.MultirotorClient(ip=host, port=port,
                                              timeout_value=self.timeout_s - 1)
        try:
            self._connect(ball_mesh, ball_segmentation_id)
        except BaseException:
            self.client.client.close()
            if self._fake is not None:
                self._fake.close()
            raise

    @classmethod
    def check_reachable(cls, options: dict[str, Any]) -> None:
        """Refuse, before anything flies, a host:port where nothing listens (a TCP connect
        within timeout_s): the one-line error of no server. `fake` serves its own."""
        if options.get("fake"):
            return
        host, port = options.get("host", HOST), options.get("port", PORT)
        try:
            socket.create_connection((host, port), options.get("timeout_s", TIMEOUT_S)).close()
        except OSError:
            raise WindscoutError(_no_server(f"{host}:{port}")) from None

    def _connect(self, ball_mesh: str | None, ball_segmentation_id: int) -> None:
        vehicle_name = self.vehicle_name
        self._rpc("ping", self.client.ping, connecting=True)
        self._rpc("enableApiControl", self.client.enableApiControl, True, vehicle_name)
        self._rpc("armDisarm", self.client.armDisarm, True, vehicle_name)
        if ball_mesh is not None:
            self._rpc("simSetSegmentationObjectID", self.client.simSetSegmentationObjectID,
                      ".*", 0, True)
            if not self._rpc("simSetSegmentationObjectID",
                             self.client.simSetSegmentationObjectID, ball_mesh,
                             int(ball_segmentation_id), True):
                raise ConfigError(f"no mesh in the AirSim map matches ball_mesh "
                                  f"{ball_mesh!r}; give the regex of the balls' mesh names")
            self._ball_rgb = airsim.load_colormap()[int(ball_segmentation_id)].astype(np.uint8)

    # -- RPC -----------------------------------------------------------------------------

    def _rpc(self, what: str, call: Callable[..., Any], *args: Any,
             connecting: bool = False) -> Any:
        """`call(*args)` with AirSim's errors as windscout's: a timeout `BackendTimeout`, no
        server (or none answering while connecting) a one-line `WindscoutError`."""
        if self._gone:
            raise BackendTimeout(f"AirSim at {self.address} stopped answering earlier; "
                                 f"{what} not sent")
        try:
            return call(*args)
        except rpc_error.TimeoutError:
            self._gone = True
            if connecting:
                raise WindscoutError(_no_server(self.address, self.timeout_s)) from None
            raise BackendTimeout(f"AirSim at {self.address}: {what} did not answer within "
                                 f"{self.timeout_s} s") from None
        except rpc_error.TransportError:
            self._gone = True
            raise WindscoutError(_no_server(self.address)) from None
        except rpc_error.RPCError as exc:
            raise WindscoutError(f"AirSim at {self.address}: {what} failed: "
                                 f"{str(exc).splitlines()[0] if str(exc) else exc!r}") from None

    def _start(self, what: str, call: Callable[..., Any], *args: Any) -> list[Any]:
        """Start an async AirSim task; the returned list gets one item when it ends."""
        done: list[Any] = []
        future = self._rpc(what, call, *args)

        def ended(f: Any) -> None:
            # The client's own timer gives up on a call after timeout_s of wall time; a long
            # task goes on in AirSim, and our deadlines (sim and wall time) bound it.
            if not isinstance(f.error, rpc_error.TimeoutError):
                done.append(f.error)

        future.attach_callback(ended)
        return done

    # -- clock, state, wind --------------------------------------------------------------

    def _step(self, dt_s: float, deadline: float) -> None:
        """Advance AirSim's clock by dt_s and wait until it pauses again."""
        self._rpc("simContinueForTime", self.client.simContinueForTime, float(dt_s))
        while not self._rpc("simIsPaused", self.client.simIsPause):
            if time.monotonic() > deadline:
                raise BackendTimeout(f"AirSim at {self.address}: the clock did not pause again "
                                     f"after simContinueForTime({dt_s})")
            time.sleep(0.001)

    def _state(self) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """(timestamp ns, world position (3,), world velocity (3,), attitude x, y, z, w)."""
        state = self._rpc("getMultirotorState", self.client.getMultirotorState,
                          self.vehicle_name)
        k = state.kinematics_estimated
        q = k.orientation
        position = self.origin_m + world_from_ned(_vector(k.position))
        velocity = world_from_ned(_vector(k.linear_velocity))
        attitude = attitude_world(np.array([q.x_val, q.y_val, q.z_val, q.w_val], float))
        return int(state.timestamp), position, velocity, attitude

    def _wind_at(self, position_m: np.ndarray, t_s: float) -> np.ndarray:
        """The scenario's wind at the vehicle (3,) m/s, set in AirSim when it changed."""
        w = np.zeros(3)
        w[:2] = self.wind.velocity(position_m.reshape(1, 3), t_s)[0]
        if self._wind_set is None or not np.array_equal(w, self._wind_set):
            self._rpc("simSetWind", self.client.simSetWind, airsim.Vector3r(*ned_from_world(w)))
            self._wind_set = w
        return w

    def _sim_s(self, stamp_ns: int) -> float:
        return 0.0 if self._t0_ns is None else (stamp_ns - self._t0_ns) * 1e-9

    def _telemetry(self, state: tuple[int, np.ndarray, np.ndarray, np.ndarray],
                   wind: np.ndarray) -> Telemetry:
        stamp, position, velocity, attitude = state
        pct = self._energy()
        return Telemetry(time_s=self._sim_s(stamp), position_m=position, velocity_mps=velocity,
                         attitude_quat=attitude, wind_mps=wind,
                         energy_j=pct_to_joules(pct, self.cfg.power.battery_wh), energy_pct=pct)

    def _spend(self, a_m: np.ndarray, b_m: np.ndarray, wind: np.ndarray) -> None:
        """Book the straight piece a -> b flown in `wind` (costed in bulk by `_energy`)."""
        self._pieces.append(np.concatenate([b_m - a_m, wind[:2]]))

    def _energy(self) -> float:
        """Battery percent since take-off: the world's cost of every booked piece
        (`world.dynamics.straight_costs`, the rule of the grid's move costs: its horizontal
        displacement along its heading in its wind, plus its climb in layers; see module)."""
        if self._pieces:
            pieces = np.array(self._pieces)
            self._pieces.clear()
            layers = (pieces[:, 2] / self._layer_m if self._layer_m is not None
                      else np.zeros(len(pieces)))
            cost = straight_costs(self.model.power, pieces[:, :3],
                                  lambda moving: pieces[moving, 3:5], layers,
                                  self.model.climb_cost, self.cfg.power.descend_factor)
            self._energy_pct += float(battery_pct(float(cost.sum()), self.model.capacity))
        return self._energy_pct

    def _run_until(self, done: list[Any], what: str, timeout_s: float,
                   target_m: np.ndarray | None = None) -> None:
        """Step the clock until the task `done` ends, or the vehicle rests at `target_m`
        (within 0.1 m, below 0.1 m/s); sim and wall time both bounded by timeout_s."""
        wall = time.monotonic() + timeout_s
        sim_end = None
        while not done:
            stamp, position, velocity, _ = self._state()
            if (target_m is not None and np.linalg.norm(position - target_m) < 0.1
                    and np.linalg.norm(velocity) < 0.1):
                return
            sim_end = stamp + timeout_s * 1e9 if sim_end is None else sim_end
            if time.monotonic() > wall or stamp > sim_end:
                raise BackendTimeout(f"AirSim at {self.address}: {what} did not finish within "
                                     f"{timeout_s} s")
            self._step(self.step_s, wall)
        if done[0] is not None:
            raise WindscoutError(f"AirSim at {self.address}: {what} failed: {done[0]}")

    # -- the protocol --------------------------------------------------------------------

    def take_off(self, position_m: np.ndarray) -> Telemetry:
        """Take off and climb to `position_m` (3,) world metres; the energy and the clock
        start there."""
        target = np.asarray(position_m, float).reshape(3)
        if self.origin_m is None:
            self.origin_m = np.array([target[0], target[1], 0.0])
        c, name = self.client, self.vehicle_name
        self._rpc("simPause", c.simPause, True)
        self._wind_at(target, 0.0)
        _, position, _, _ = self._state()
        if position[2] - self.origin_m[2] < 1.0:  # on the ground: AirSim's take-off first
            self._run_until(self._start("takeoff", c.takeoffAsync, _TAKEOFF_S, name),
                            "takeoff", _TAKEOFF_S)
        climb_s = (float(np.linalg.norm(target - self._state()[1])) / self.climb_speed_mps
                   + _TAKEOFF_S)
        done = self._start("moveToPosition", c.moveToPositionAsync,
                           *ned_from_world(target - self.origin_m), self.climb_speed_mps,
                           climb_s, airsim.DrivetrainType.MaxDegreeOfFreedom,
                           airsim.YawMode(False, 0.0), -1, 1, name)
        self._run_until(done, "the climb to the start", climb_s, target)
        state = self._state()
        self._t0_ns = state[0]
        self._energy_pct = 0.0
        self._pieces.clear()
        return self._telemetry(state, self._wind_at(state[1], 0.0))

    def fly_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                timeout_s: float) -> list[Capture]:
        """Fly through `points_m` (k, 3) world metres at `speed_mps` ground speed
        (moveOnPath), one `Capture` per point at its closest approach, with `streams`."""
        points = np.asarray(points_m, float).reshape(-1, 3)
        unknown = [s for s in streams if s not in STREAMS]
        if unknown:
            raise ConfigError(f"unknown camera streams {unknown}; choose from {STREAMS}")
        if self._t0_ns is None:
            raise WindscoutError("fly_leg before take_off: take off first")
        if not speed_mps > 0:
            raise ConfigError(f"speed_mps must be > 0, got {speed_mps}")
        if not len(points):
            return []
        path = [airsim.Vector3r(*ned_from_world(p - self.origin_m)) for p in points]
        done = self._start("moveOnPath", self.client.moveOnPathAsync, path, float(speed_mps),
                           float(timeout_s), airsim.DrivetrainType.MaxDegreeOfFreedom,
                           airsim.YawMode(False, 0.0), -1, 1, self.vehicle_name)
        wall = time.monotonic() + timeout_s
        state = self._state()
        sim_end = state[0] + timeout_s * 1e9
        wind = self._wind_at(state[1], self._sim_s(state[0]))
        captures: list[Capture] = []
        approached = False
        closest = math.inf
        while len(captures) < len(points):
            i = len(captures)
            _, position, velocity, _ = state
            r = position - points[i]
            dist = float(np.linalg.norm(r))
            closest = min(closest, dist)
            speed_sq = float(velocity @ velocity)
            t_ca = -float(r @ velocity) / speed_sq if speed_sq > 1e-12 else 0.0
            approached = approached or t_ca > _AT_TIME_S
            # At the point, or moving away from it (closest approach now or just past: the
            # vehicle approached it, the leg ended, or it was already receding nearby).
            receding = t_ca <= _AT_TIME_S
            if dist <= _AT_POINT_M or receding and (
                    approached or done or dist <= self.capture_radius_m):
                if dist > self.capture_radius_m:
                    raise WindscoutError(
                        f"AirSim at {self.address}: the vehicle passed frame point {i + 1} of "
                        f"{len(points)} {dist:.1f} m away (capture_radius_m "
                        f"{self.capture_radius_m:g}); check the vehicle's controller, or "
                        "raise capture_radius_m")
                captures.append(Capture(self._telemetry(state, wind), self._frames(streams)))
                approached, closest = False, math.inf
                continue
            if time.monotonic() > wall or state[0] > sim_end:
                raise BackendTimeout(
                    f"AirSim at {self.address}: the leg did not pass frame point {i + 1} of "
                    f"{len(points)} within {timeout_s} s (closest {closest:.1f} m)")
            dt = min(self.step_s, t_ca) if t_ca > _AT_TIME_S else self.step_s
            self._step(dt, wall)
            before = position
            state = self._state()
            self._spend(before, state[1], wind)
            wind = self._wind_at(state[1], self._sim_s(state[0]))
        return captures

    def _frames(self, streams: Sequence[str]) -> dict[str, np.ndarray]:
        """The requested streams of the camera now, decoded as the AirSim docs decode them."""
        if not streams:
            return {}
        requests = [airsim.ImageRequest(self.camera_name, _IMAGE_TYPES[s], s == "depth", False)
                    for s in streams]
        responses = self._rpc("simGetImages", self.client.simGetImages, requests,
                              self.vehicle_name)
        cam = self.model.camera
        frames = {}
        for stream, response in zip(streams, responses, strict=True):
            if not response.width or not response.height:
                raise ConfigError(
                    f"AirSim returned no {stream} image from camera {self.camera_name!r} "
                    f"({response.message or 'empty response'}); check camera_name and the "
                    "camera's CaptureSettings in settings.json")
            if (response.width, response.height) != (cam.width_px, cam.height_px):
                raise ConfigError(
                    f"AirSim camera {self.camera_name!r} gives {stream} images of "
                    f"{response.width}x{response.height} px, the scenario's camera is "
                    f"{cam.width_px}x{cam.height_px}; set Width/Height/FOV_Degrees in the "
                    "camera's CaptureSettings in settings.json")
            if stream == "depth":
                frames[stream] = airsim.get_pfm_array(response).astype(np.float32, copy=False)
                continue
            bgr = airsim.string_to_uint8_array(response.image_data_uint8).reshape(
                response.height, response.width, 3)
            rgb = np.ascontiguousarray(bgr[..., ::-1])
            if stream == "segmentation" and self._ball_rgb is not None:
                rgb = self._recolour(rgb)
            frames[stream] = rgb
        return frames

    def _recolour(self, rgb: np.ndarray) -> np.ndarray:
        """AirSim's segmentation colours -> windscout's two classes (balls, all else)."""
        palette = self.model.renderer.palette
        out = np.empty_like(rgb)
        ball = (rgb == self._ball_rgb).all(axis=2)
        out[...] = np.asarray(palette.ground_seg, np.uint8)
        out[ball] = np.asarray(palette.ball_seg, np.uint8)
        return out

    def close(self) -> None:
        """Hand AirSim back (hover, clock running, API control off) and close the client;
        errors while closing are dropped (the simulator may be the reason for closing)."""
        c, name = self.client, self.vehicle_name
        for call, args in ((c.hoverAsync, (name,)), (c.simPause, (False,)),
                           (c.enableApiControl, (False, name))):
            if self._gone:
                break
            try:
                call(*args)
            except (rpc_error.RPCError, OSError):
                break
        c.client.close()
        loop = getattr(c.client, "_loop", None)  # rpc-msgpack leaves its 1 s timer running
        if loop is not None:
            loop.dettach_periodic_callback()
        if self._fake is not None:
            self._fake.close()
