"""An in-process AirSim/Colosseum stand-in: the same msgpack-rpc on loopback, real behaviour.

`FakeAirSim(cfg, layout=0)` serves, on 127.0.0.1 and an ephemeral port, the methods the
`airsim` backend calls, with the message framing of rpc-msgpack's own server classes (request
[0, msgid, method, params], response [1, msgid, error, result]; the `cosysairsim` client
cannot tell it from AirSim):

- a multirotor that starts landed at the NED origin (the world point `origin_m`, by default
  the ground under the scenario's start cell) and flies first-order kinematics in *sim time*:
  commanded positions (`takeoff`, `moveToPosition`, `moveOnPath`) are flown in straight lines
  at the commanded speed, corners exactly; or, with `response_s` > 0, with the velocity
  lagging the command by that time constant (corners cut, a little overshoot: a drifting
  vehicle); a new command preempts the last (whose call then returns False), reaching the
  end returns True;
- a clock that advances only through `simContinueForTime` (AirSim paused, as the backend runs
  it), so a 62 m leg takes a fraction of a second of wall time, with no sleeps;
- `simSetWind`: stored (NED) and returned by `wind_ned`; it moves nothing;
- `simGetImages` for Scene, Segmentation and DepthPerspective: windscout's own renderer
  (`vision.render.NumpyRenderer` with the scenario's camera and the layout's balls) at the
  vehicle's position, packed as AirSim packs ImageResponses: uncompressed uint8 bytes in BGR
  order for Scene and Segmentation (or PNG when `compress`), a list of floats for depth.
  Segmentation paints the balls in the ball class colour of the palette, or, once
  `simSetSegmentationObjectID` gave meshes named `Ball_<n>` an ID, in AirSim's colour of that
  ID (`cosysairsim`'s colormap), and the ground (the mesh `Ground`) likewise.

`stall()` makes every later call go unanswered (a hung simulator, for timeout tests);
`SilentServer` accepts connections and never answers at all.

    cfg = load_scenario("planar-5x5")
    with FakeAirSim(cfg) as fake:
        backend = make_backend("airsim", cfg, wind_level=0.5, port=fake.port)
"""

from __future__ import annotations

import asyncio
import math
import re
import socket
import threading
from typing import Any

import cv2
import msgpackrpc
import numpy as np
from msgpackrpc.server import AsyncResult
from msgpackrpc.transport import tcp
from tornado.iostream import StreamClosedError
from tornado.netutil import bind_sockets

from windscout.config import ScenarioConfig
from windscout.errors import WindscoutError
from windscout.vision import Balls
from windscout.world.goals import goal_layout
from windscout.world.model import SurveyModel

SCENE, DEPTH_PERSPECTIVE, SEGMENTATION = 0, 2, 5  # AirSim's ImageType values
TAKEOFF_HEIGHT_M = 3.0  # AirSim's takeoff: 3 m above the ground
TAKEOFF_SPEED_MPS = 1.0
_SUBSTEP_S = 0.01  # the lagged vehicle's integration step (s)
_ARRIVED_M, _ARRIVED_MPS = 0.05, 0.1  # the lagged vehicle has reached its last waypoint


def enu_to_ned(enu: np.ndarray) -> np.ndarray:
    """(..., 3) east-north-up offsets -> north-east-down (an involution: the same swap)."""
    enu = np.asarray(enu, float)
    return np.stack([enu[..., 1], enu[..., 0], -enu[..., 2]], axis=-1)


ned_to_enu = enu_to_ned


def _vec(v: np.ndarray) -> dict[str, float]:
    return {"x_val": float(v[0]), "y_val": float(v[1]), "z_val": float(v[2])}


def _quat(w: float, x: float, y: float, z: float) -> dict[str, float]:
    return {"w_val": w, "x_val": x, "y_val": y, "z_val": z}


_LEVEL = _quat(1.0, 0.0, 0.0, 0.0)
_NADIR = _quat(float(np.sqrt(0.5)), 0.0, -float(np.sqrt(0.5)), 0.0)  # pitch −90° (looks down)
_ZERO = np.zeros(3)


async def _reply(result: AsyncResult, value: Any) -> None:
    """Answer a deferred call; a client that has gone by then gets nothing."""
    try:
        await result.set_result(value)
    except StreamClosedError:
        pass


class _Vehicle:
    """A point multirotor in NED: a queue of waypoints flown at one speed (first order).

    `response_s` 0: the velocity is the command (straight lines, exact corners). > 0: the
    velocity follows the command with that time constant (sub-steps of `_SUBSTEP_S`): an
    intermediate waypoint is passed on `speed · response_s` before it (the corner is cut),
    the last one is approached at min(speed, distance / response_s) and reached within
    `_ARRIVED_M`, so the vehicle lags, overshoots a little and drifts off the plan's lines."""

    def __init__(self, response_s: float = 0.0) -> None:
        self.response_s = float(response_s)
        self.position = np.zeros(3)
        self.velocity = np.zeros(3)
        self.api_control = False
        self.armed = False
        self.flying = False
        self.waypoints: list[np.ndarray] = []
        self.speed = 0.0
        self.result: AsyncResult | None = None

    def command(self, waypoints: list[np.ndarray], speed: float) -> AsyncResult:
        if not self.api_control:
            raise RuntimeError("Vehicle cannot be controlled because EnableApiControl was not "
                               "called")
        if not self.armed:
            raise RuntimeError("Vehicle is not armed; call armDisarm(True) first")
        if not speed > 0:
            raise RuntimeError(f"velocity must be > 0, got {speed}")
        self.finish(False)  # a new command preempts the last one
        self.waypoints = [np.asarray(w, float) for w in waypoints]
        self.speed = float(speed)
        self.result = AsyncResult()
        self.flying = True
        if not self.waypoints:
            self.finish(True)
        return self.result

    def finish(self, ok: bool) -> None:
        if self.result is not None:
            asyncio.ensure_future(_reply(self.result, ok))
        self.result = None
        self.waypoints = []
        if self.response_s == 0.0:
            self.velocity = np.zeros(3)  # an exact vehicle stops dead; a lagged one drifts

    def advance(self, dt: float) -> None:
        """Fly `dt` seconds along the waypoints."""
        if self.response_s > 0.0:
            n = max(1, math.ceil(dt / _SUBSTEP_S))
            for _ in range(n):
                self._lagged(dt / n)
            return
        left = self.speed * dt
        while self.waypoints and left > 0.0:
            offset = self.waypoints[0] - self.position
            gap = float(np.linalg.norm(offset))
            if gap <= left:
                self.position = self.waypoints.pop(0).copy()
                left -= gap
                if gap > 0:
                    self.velocity = offset / gap * self.speed
            else:
                self.velocity = offset / gap * self.speed
                self.position = self.position + self.velocity * (left / self.speed)
                left = 0.0
        if self.result is not None and not self.waypoints:
            self.finish(True)  # arrived: hover

    def _lagged(self, h: float) -> None:
        """One sub-step of h seconds of the lagged vehicle (see the class)."""
        tau = self.response_s
        command = np.zeros(3)
        while self.waypoints:
            offset = self.waypoints[0] - self.position
            gap = float(np.linalg.norm(offset))
            if len(self.waypoints) > 1:
                if gap <= self.speed * tau:
                    self.waypoints.pop(0)  # turn for the next one: cut the corner
                    continue
                command = offset / gap * self.speed
            elif gap <= _ARRIVED_M and float(np.linalg.norm(self.velocity)) <= _ARRIVED_MPS:
                self.waypoints.pop(0)
                self.finish(True)
            else:
                command = offset / gap * min(self.speed, gap / tau)
            break
        self.velocity = self.velocity + (command - self.velocity) * (1.0 - math.exp(-h / tau))
        self.position = self.position + self.velocity * h


class _Dispatcher:
    """The AirSim RPC methods (names and arguments as the `cosysairsim` client sends them)."""

    def __init__(self, cfg: ScenarioConfig, layout: int, origin_m: np.ndarray,
                 response_s: float = 0.0) -> None:
        model = SurveyModel(cfg)
        self.renderer = model.renderer
        self.balls: Balls = goal_layout(cfg, layout)
        self.origin_m = origin_m
        self.vehicle = _Vehicle(response_s)
        self.time_ns = 0
        self.paused = False
        self.wind_ned = np.zeros(3)
        self.ball_id: int | None = None
        self.ground_id: int | None = None
        self.stalled = False
        self.calls: dict[str, int] = {}

    def _count(self, name: str) -> None:
        self.calls[name] = self.calls.get(name, 0) + 1

    # -- connection ----------------------------------------------------------------------
    def ping(self) -> bool:
        return True

    def getServerVersion(self) -> int:  # noqa: N802 (AirSim's RPC names)
        return 4

    def getMinRequiredClientVersion(self) -> int:  # noqa: N802
        return 4

    def enableApiControl(self, is_enabled: bool, vehicle_name: str = "") -> None:  # noqa: N802
        self.vehicle.api_control = bool(is_enabled)

    def isApiControlEnabled(self, vehicle_name: str = "") -> bool:  # noqa: N802
        return self.vehicle.api_control

    def armDisarm(self, arm: bool, vehicle_name: str = "") -> bool:  # noqa: N802
        if not self.vehicle.api_control:
            raise RuntimeError("Vehicle cannot be armed because EnableApiControl was not called")
        self.vehicle.armed = bool(arm)
        return True

    # -- clock and wind ------------------------------------------------------------------
    def simPause(self, is_paused: bool) -> None:  # noqa: N802
        self.paused = bool(is_paused)

    def simIsPaused(self) -> bool:  # noqa: N802
        return self.paused

    def simContinueForTime(self, seconds: float) -> None:  # noqa: N802
        dt = float(seconds)
        if not dt >= 0:
            raise RuntimeError(f"seconds must be >= 0, got {seconds}")
        self.vehicle.advance(dt)
        self.time_ns += int(round(dt * 1e9))
        self.paused = True

    def simSetWind(self, wind: dict[str, float]) -> None:  # noqa: N802
        self.wind_ned = np.array([wind["x_val"], wind["y_val"], wind["z_val"]], float)

    # -- flight --------------------------------------------------------------------------
    def takeoff(self, timeout_sec: float, vehicle_name: str = "") -> AsyncResult:
        self._count("takeoff")
        target = self.vehicle.position.copy()
        target[2] = min(target[2], -TAKEOFF_HEIGHT_M)
        return self.vehicle.command([target], TAKEOFF_SPEED_MPS)

    def moveToPosition(self, x: float, y: float, z: float, velocity: float,  # noqa: N802
                       timeout_sec: float, drivetrain: int, yaw_mode: dict, lookahead: float,
                       adaptive_lookahead: float, vehicle_name: str = "") -> AsyncResult:
        self._count("moveToPosition")
        return self.vehicle.command([np.array([x, y, z], float)], velocity)

    def moveOnPath(self, path: list[dict], velocity: float, timeout_sec: float,  # noqa: N802
                   drivetrain: int, yaw_mode: dict, lookahead: float,
                   adaptive_lookahead: float, vehicle_name: str = "") -> AsyncResult:
        self._count("moveOnPath")
        points = [np.array([p["x_val"], p["y_val"], p["z_val"]], float) for p in path]
        return self.vehicle.command(points, velocity)

    def hover(self, vehicle_name: str = "") -> bool:
        self.vehicle.finish(False)
        return True

    def cancelLastTask(self, vehicle_name: str = "") -> None:  # noqa: N802
        self.vehicle.finish(False)

    def getMultirotorState(self, vehicle_name: str = "") -> dict[str, Any]:  # noqa: N802
        v = self.vehicle
        kinematics = {"position": _vec(v.position), "orientation": _LEVEL,
                      "linear_velocity": _vec(v.velocity), "angular_velocity": _vec(_ZERO),
                      "linear_acceleration": _vec(_ZERO), "angular_acceleration": _vec(_ZERO)}
        return {"kinematics_estimated": kinematics, "timestamp": self.time_ns,
                "landed_state": 1 if v.flying else 0, "ready": True, "ready_message": "",
                "can_arm": True}

    # -- camera --------------------------------------------------------------------------
    def simSetSegmentationObjectID(self, mesh_name: str, object_id: int,  # noqa: N802
                                   is_name_regex: bool = False) -> bool:
        names = [f"Ball_{i}" for i in range(len(self.balls))]
        pattern = mesh_name if is_name_regex else re.escape(mesh_name)
        matched = [n for n in names if re.fullmatch(pattern, n, flags=re.IGNORECASE)]
        if matched:
            self.ball_id = int(object_id)
        if re.fullmatch(pattern, "Ground", flags=re.IGNORECASE):
            self.ground_id = int(object_id)
        return bool(matched) or self.ground_id == int(object_id)

    def _camera_world(self) -> np.ndarray:
        return self.origin_m + ned_to_enu(self.vehicle.position)

    def _segmentation(self, camera_xyz: np.ndarray) -> np.ndarray:
        seg = self.renderer.segmentation(camera_xyz, self.balls)
        if self.ball_id is None and self.ground_id is None:
            return seg
        from cosysairsim.utils import load_colormap  # AirSim's colour of each object ID

        colours = load_colormap().astype(np.uint8)
        ball = (seg == np.asarray(self.renderer.palette.ball_seg, np.uint8)).all(axis=2)
        out = seg.copy()
        if self.ball_id is not None:
            out[ball] = colours[self.ball_id]
        if self.ground_id is not None:
            out[~ball] = colours[self.ground_id]
        return out

    def simGetImages(self, requests: list[dict], vehicle_name: str = "") -> list[dict]:  # noqa: N802
        self._count("simGetImages")
        xyz = self._camera_world()
        cam = self.renderer.camera
        responses = []
        for req in requests:
            kind = int(req["image_type"])
            response = {"image_data_uint8": b"", "image_data_float": [],
                        "camera_position": _vec(self.vehicle.position),
                        "camera_orientation": _NADIR, "time_stamp": self.time_ns,
                        "message": "", "pixels_as_float": bool(req["pixels_as_float"]),
                        "compress": bool(req["compress"]), "width": cam.width_px,
                        "height": cam.height_px, "image_type": kind,
                        "annotation_name": req.get("annotation_name", "")}
            if req["camera_name"] not in ("bottom_center", "3"):
                raise RuntimeError(f"Camera with name {req['camera_name']!r} doesn't exist "
                                   "(the fake has bottom_center only)")
            if kind == DEPTH_PERSPECTIVE:
                response["image_data_float"] = self.renderer.depth(xyz, self.balls).ravel(
                    ).tolist()
            elif kind in (SCENE, SEGMENTATION):
                rgb = (self._segmentation(xyz) if kind == SEGMENTATION
                       else self.renderer.scene(xyz, self.balls))
                bgr = np.ascontiguousarray(rgb[..., ::-1])  # AirSim's byte order
                if req["compress"]:
                    response["image_data_uint8"] = cv2.imencode(".png", bgr)[1].tobytes()
                else:
                    response["image_data_uint8"] = bgr.tobytes()
            else:
                raise RuntimeError(f"the fake serves image types 0, 2 and 5, not {kind}")
            responses.append(response)
        return responses


class _StallingServer(msgpackrpc.Server):
    """rpc-msgpack's server; once `stalled`, requests are read and never answered."""

    async def dispatch(self, method, param, responder):  # noqa: ANN001 (library signature)
        if self._dispatcher.stalled:
            return
        await super().dispatch(method, param, responder)


class _LoopbackTransport(tcp.ServerTransport):
    """rpc-msgpack's TCP transport bound to 127.0.0.1 (its own binds every interface), on
    the address's port (0: an ephemeral one, read back as `port`)."""

    port = 0

    def listen(self, server: msgpackrpc.Server) -> None:
        self._server = server
        self._mp_server = tcp.MessagePackServer(self)
        sockets = bind_sockets(self._address.port, "127.0.0.1")
        self._mp_server.add_sockets(sockets)
        self.port = sockets[0].getsockname()[1]


class _Builder:
    ServerTransport = _LoopbackTransport


class FakeAirSim:
    """The fake server on its own thread and event loop; `port` once started. `response_s`:
    the vehicle's velocity time constant (0: it flies the commanded lines exactly)."""

    def __init__(self, cfg: ScenarioConfig, layout: int = 0,
                 origin_m: np.ndarray | None = None, port: int = 0,
                 response_s: float = 0.0) -> None:
        if not response_s >= 0:
            raise WindscoutError(f"the fake's response_s must be >= 0 s, got {response_s}")
        if origin_m is None:
            from windscout.world.grid import Grid

            origin_m = Grid.from_config(cfg.world).centre_m(cfg.world.start) * [1.0, 1.0, 0.0]
        self.dispatcher = _Dispatcher(cfg, layout, np.asarray(origin_m, float), response_s)
        self.port = int(port)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._server: msgpackrpc.Server | None = None

    def start(self) -> FakeAirSim:
        ready = threading.Event()
        failure: list[BaseException] = []

        def run() -> None:
            loop = asyncio.new_event_loop()
            asyncio.set_event_loop(loop)
            try:
                server = _StallingServer(self.dispatcher, builder=_Builder)
                server.listen(msgpackrpc.Address("127.0.0.1", self.port))
            except BaseException as exc:  # reported to the starting thread
                failure.append(exc)
                ready.set()
                return
            self._server, self._loop = server, loop
            self.port = server._listeners[0].port
            ready.set()
            loop.run_forever()
            server.close()
            # Connections still open hold reading tasks: end them before the loop goes.
            pending = asyncio.all_tasks(loop)
            for task in pending:
                task.cancel()
            loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            loop.close()

        self._thread = threading.Thread(target=run, name="fake-airsim", daemon=True)
        self._thread.start()
        ready.wait(10.0)
        if failure:
            if isinstance(failure[0], OSError):
                raise WindscoutError(f"the fake AirSim server cannot listen on 127.0.0.1:"
                                     f"{self.port} ({failure[0].strerror}); choose another "
                                     "--port") from None
            raise failure[0]
        return self

    def serve_forever(self) -> None:
        """Serve until interrupted (Ctrl-C), then close."""
        try:
            while self._thread is not None and self._thread.is_alive():
                self._thread.join(0.5)
        finally:
            self.close()

    def stall(self) -> None:
        """Stop answering: every later request is read and never answered."""
        self.dispatcher.stalled = True

    @property
    def wind_ned(self) -> np.ndarray:
        """The last wind `simSetWind` set (NED, m/s)."""
        return self.dispatcher.wind_ned.copy()

    def close(self) -> None:
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._loop.stop)
        if self._thread is not None:
            self._thread.join(5.0)
        self._loop = self._thread = None

    def __enter__(self) -> FakeAirSim:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


class SilentServer:
    """Accepts TCP connections on 127.0.0.1 and never answers (a simulator hung at start)."""

    def __init__(self) -> None:
        self._socket = socket.create_server(("127.0.0.1", 0))
        self.port = self._socket.getsockname()[1]
        self._connections: list[socket.socket] = []
        self._thread = threading.Thread(target=self._accept, daemon=True)
        self._thread.start()

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self._socket.accept()
            except OSError:  # closed
                return
            self._connections.append(conn)

    def close(self) -> None:
        self._socket.close()
        for conn in self._connections:
            conn.close()

    def __enter__(self) -> SilentServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
