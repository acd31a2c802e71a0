"""The paper's three processes (section 3.3): planner (this, the parent), flight (a child that
moves the vehicle through a `FlightBackend`) and vision (a child that reads the frames and
returns the detections), in step through shared memory and small pipes.

    planner ──leg(seq, frame points)──► flight ──fly_leg──► backend
       ▲                                  │ frames → shared-memory ring (no pickling)
       │◄───────errors(seq)───────────────┤
       │                                  └──frames(seq, slots, true poses, telemetry)─► vision
       └◄──detections(seq, ground positions, new labels, telemetry)─────────────────────┘

The leg's telemetry rides with its frames through vision, so the planner wakes once per move.
Each frame's true pose travels with it: the position, and the camera's rotation when the
backend's camera is body-fixed (the backend's `camera_rotation(telemetry)`, None for a
gimbal-stabilised nadir camera), so vision geolocates a tilted frame along its tilted rays.

Frames travel through one `multiprocessing.shared_memory` segment (`FrameRing`, named
`windscout-<pid>-<token>`, a ring of slots of every requested stream); the pipes carry only
small tuples. Every message carries the move's sequence number: the planner discards any
reply whose number is not the move it is waiting for (`stale` counts them), so it never acts
on an old frame. Vision releases a slot by advancing a counter in the segment's header; the
flight process never overwrites a slot vision has not read.

Faults. Every wait has a timeout and also wakes when a child dies (its process sentinel).
If a child dies, the planner stops the other one (stop message, then SIGTERM, then SIGKILL;
within 2 s in all) and unlinks the segment; if the planner dies, each child sees its parent
change within `POLL_S` and exits, unlinking the segment. A backend that raises, or takes
longer than its timeout, is reported to the planner. The planner raises `FlightFault` whose
`exit_code` says what happened (`EXIT_CODES`); Ctrl-C (SIGINT) reaches only the planner (the
children ignore it) and stops everything the same way (exit code 130; `windscout fly` treats
SIGTERM alike, 143). A planner killed outright (SIGKILL) keeps no log: the children still
stop and unlink the segment.

The children are forked (the scenario and the ring's layout are inherited; each flight's
backend is opened in the flight process from its name and options, which travel in the
`begin` message), so this module runs where `fork` exists (Linux, macOS). A forked child
must not reconfigure OpenCV's thread pool (`cv2.setNumThreads` never returns in a process
forked after the parent ran it).
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import secrets
import signal
import time
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import connection, shared_memory
from typing import Any

import numpy as np

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.flight.backend import BACKENDS, STREAMS, BackendTimeout, Telemetry, make_backend

SHM_PREFIX = "windscout-"
POLL_S = 0.05  # how often a waiting child checks that its parent is alive
STOP_GRACE_S = 0.6  # a child asked to stop gets this long before SIGTERM, then as long again

# Exit codes of `windscout fly` (and `FlightFault.exit_code`); 2 is bad input, as everywhere.
EXIT_OK = 0
EXIT_FLIGHT_DIED = 3
EXIT_VISION_DIED = 4
EXIT_TIMEOUT = 5
EXIT_BACKEND_FAILED = 6
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143
EXIT_CODES = {
    EXIT_OK: "the flights finished",
    EXIT_FLIGHT_DIED: "the flight process died",
    EXIT_VISION_DIED: "the vision process died",
    EXIT_TIMEOUT: "the backend (or a process) did not answer within its timeout",
    EXIT_BACKEND_FAILED: "the backend raised an error",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C)",
    EXIT_TERMINATED: "terminated (SIGTERM)",
}

_FRAME_DTYPES = {"segmentation": np.uint8, "depth": np.float32, "scene": np.uint8}
_HEADER_BYTES = 64  # int64 [0]: frames vision has released


class FlightFault(RuntimeError):
    """The pipeline stopped before the flight ended: `exit_code` (one of `EXIT_CODES`) says
    why; the message says what to do."""

    def __init__(self, exit_code: int, message: str) -> None:
        super().__init__(message)
        self.exit_code = exit_code


def frame_shape(cfg: ScenarioConfig, stream: str) -> tuple[int, ...]:
    """The (H, W, 3) or (H, W) shape of one frame of `stream` for the scenario's camera."""
    h, w = cfg.camera.height_px, cfg.camera.width_px
    return (h, w) if stream == "depth" else (h, w, 3)


@dataclass(frozen=True)
class RingSpec:
    """What a process needs to attach to a `FrameRing`: the segment's name, the streams in
    each slot with their shapes, and the number of slots."""

    name: str
    streams: tuple[str, ...]
    shapes: tuple[tuple[int, ...], ...]
    n_slots: int

    @property
    def slot_bytes(self) -> int:
        return sum(int(np.prod(s)) * np.dtype(_FRAME_DTYPES[n]).itemsize
                   for n, s in zip(self.streams, self.shapes))

    @property
    def size_bytes(self) -> int:
        return _HEADER_BYTES + self.n_slots * self.slot_bytes


class FrameRing:
    """A ring of `n_slots` frame slots in one shared-memory segment (one frame of every
    stream per slot) and a header counter of the frames the reader has released.

    `create(...)` makes a new segment (the planner); `FrameRing(spec)` attaches to it (the
    children). `views[slot][stream]` are numpy arrays over the segment itself."""

    def __init__(self, spec: RingSpec, create: bool = False) -> None:
        self.spec = spec
        self.shm = shared_memory.SharedMemory(name=spec.name, create=create,
                                              size=spec.size_bytes if create else 0)
        buf = self.shm.buf
        self.released = np.ndarray((1,), np.int64, buf, 0)
        if create:
            self.released[0] = 0
        self.views: list[dict[str, np.ndarray]] = []
        offset = _HEADER_BYTES
        for _ in range(spec.n_slots):
            slot = {}
            for stream, shape in zip(spec.streams, spec.shapes):
                dtype = np.dtype(_FRAME_DTYPES[stream])
                slot[stream] = np.ndarray(shape, dtype, buf, offset)
                offset += int(np.prod(shape)) * dtype.itemsize
            self.views.append(slot)

    @classmethod
    def create(cls, cfg: ScenarioConfig, streams: Sequence[str], n_slots: int) -> FrameRing:
        name = f"{SHM_PREFIX}{os.getpid()}-{secrets.token_hex(4)}"
        spec = RingSpec(name, tuple(streams), tuple(frame_shape(cfg, s) for s in streams),
                        int(n_slots))
        return cls(spec, create=True)

    def close(self) -> None:
        """Drop this process's views and mapping (the segment stays)."""
        self.views = []
        self.released = None  # type: ignore[assignment]
        try:
            self.shm.close()
        except BufferError:  # a view is still alive somewhere; the mapping goes at exit
            pass

    def unlink(self) -> None:
        """Remove the segment from /dev/shm (once; later calls do nothing)."""
        try:
            self.shm.unlink()
        except FileNotFoundError:
            pass


def _factory(spec: str):
    """The class of a `module:Factory` backend (ConfigError when it cannot be imported)."""
    module, _, factory = spec.partition(":")
    try:
        return getattr(importlib.import_module(module), factory)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"backend {spec!r}: cannot import {factory} from {module} ({exc}); "
                          f"give a registered name ({', '.join(BACKENDS)}) or an importable "
                          "module:Factory") from exc


def open_backend(spec: str, cfg: ScenarioConfig, wind_level: float, layout: int,
                 options: dict[str, Any]):
    """The backend `spec`: a name of `BACKENDS`, or `module:Factory` (your own class with the
    `FlightBackend` protocol, called as the registered ones are)."""
    if spec not in BACKENDS and ":" in spec:
        return _factory(spec)(cfg, wind_level=wind_level, layout=layout, **options)
    return make_backend(spec, cfg, wind_level=wind_level, layout=layout, **options)


def check_backend_name(spec: str) -> None:
    """Refuse a backend that is neither registered nor an importable module:Factory."""
    if spec in BACKENDS:
        return
    if ":" not in spec:
        raise ConfigError(f"unknown flight backend '{spec}'; choose one of "
                          f"{', '.join(BACKENDS)} (or module:Factory)")
    _factory(spec)


@contextmanager
def _one_opencv_thread():
    """OpenCV on one thread while the children are forked, so they read their frames on
    one thread (the frames are small: OpenCV's pool, spinning between jobs, costs more than
    it gains). A forked child cannot change it itself (`cv2.setNumThreads` can hang in a
    process forked after its parent ran the pool), and neither can this process if it is
    such a child (a multiprocessing child): then the children keep the pool."""
    import cv2

    if mp.parent_process() is not None:
        yield
        return
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(threads)


def _parent_gone(parent_pid: int) -> bool:
    return os.getppid() != parent_pid


def _quiet_children() -> None:
    """Ctrl-C goes to the planner, which stops the children itself."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _error_message(exc: BaseException) -> tuple[str, str]:
    kind = "timeout" if isinstance(exc, BackendTimeout | TimeoutError) else "backend"
    return kind, f"{type(exc).__name__}: {' '.join(str(exc).split())}"


def _wire(t: Telemetry | None) -> tuple | None:
    """A `Telemetry` as a flat tuple of floats: pickled many times faster than the record
    with its arrays (the values are exact: float64 to Python float and back)."""
    if t is None:
        return None
    return (float(t.time_s), *np.asarray(t.position_m, float).tolist(),
            *np.asarray(t.velocity_mps, float).tolist(),
            *np.asarray(t.attitude_quat, float).tolist(), *np.asarray(t.wind_mps, float).tolist(),
            float(t.energy_j), float(t.energy_pct))


def _unwire(w: tuple | None) -> Telemetry | None:
    """The `Telemetry` of `_wire`."""
    if w is None:
        return None
    return Telemetry(time_s=w[0], position_m=np.array(w[1:4]), velocity_mps=np.array(w[4:7]),
                     attitude_quat=np.array(w[7:11]), wind_mps=np.array(w[11:14]),
                     energy_j=w[14], energy_pct=w[15])


def _camera_rotation(backend: Any, telemetry: Telemetry) -> tuple[float, ...] | None:
    """The camera's rotation at a capture, as 9 floats (the (3, 3) matrix row by row,
    nadir camera frame to world, `vision.camera.as_rotation`) when the backend's camera is
    tilted (a body-fixed one: `camera_rotation(telemetry)` of the backend returns it); None
    for a gimbal-stabilised nadir camera or a backend without the method."""
    rotate = getattr(backend, "camera_rotation", None)
    rotation = rotate(telemetry) if rotate is not None else None
    if rotation is None:
        return None
    return tuple(np.asarray(rotation, float).reshape(9).tolist())


def _bad_frames(frames: dict[str, np.ndarray], views: dict[str, np.ndarray],
                streams: Sequence[str]) -> str:
    """Why a capture's frames do not fit the ring's slot ("" when they do)."""
    for stream in streams:
        frame = frames.get(stream)
        if frame is None:
            return f"the backend's capture has no {stream!r} frame (it has {sorted(frames)})"
        view = views[stream]
        if np.shape(frame) != view.shape or np.asarray(frame).dtype != view.dtype:
            return (f"the backend's {stream} frame is {np.shape(frame)} "
                    f"{np.asarray(frame).dtype}, not the camera's {view.shape} {view.dtype}")
    return ""


def _flight_main(cmd: connection.Connection, tel: connection.Connection,
                 frames: connection.Connection, spec: RingSpec, parent_pid: int,
                 backend_spec: str, cfg: ScenarioConfig, release_timeout_s: float) -> None:
    """The flight process: take off, fly legs, write their frames into the ring."""
    _quiet_children()
    ring = FrameRing(spec)
    backend = None
    frame_no = 0
    try:
        while True:
            if not cmd.poll(POLL_S):
                if _parent_gone(parent_pid):
                    ring.unlink()
                    return
                continue
            msg = cmd.recv()
            kind, seq = msg[0], msg[1]
            if kind == "stop":
                return
            if kind == "begin":
                _, _, wind_level, layout, options, start_m = msg
                try:
                    if backend is not None:
                        backend.close()
                        backend = None
                    backend = open_backend(backend_spec, cfg, wind_level, layout, options)
                    tel.send(("ready", seq, _wire(backend.take_off(start_m))))
                except Exception as exc:  # noqa: BLE001 - reported to the planner
                    tel.send(("error", seq, *_error_message(exc)))
                continue
            # kind == "leg"
            _, _, points_m, speed_mps, streams, timeout_s = msg
            started = time.perf_counter()
            try:
                captures = backend.fly_leg(points_m, speed_mps, streams, timeout_s)
            except Exception as exc:  # noqa: BLE001 - reported to the planner
                tel.send(("error", seq, *_error_message(exc)))
                continue
            flown_s = time.perf_counter() - started
            if len(captures) > spec.n_slots:
                tel.send(("error", seq, "backend", f"{len(captures)} frames in one leg, more "
                          f"than the ring's {spec.n_slots} slots"))
                continue
            items = []
            for capture in captures:
                slot = frame_no % spec.n_slots
                deadline = time.monotonic() + release_timeout_s
                while frame_no - int(ring.released[0]) >= spec.n_slots:  # vision still reads it
                    if time.monotonic() > deadline or _parent_gone(parent_pid):
                        tel.send(("error", seq, "timeout", "vision did not release a frame "
                                  f"slot within {release_timeout_s} s"))
                        return
                    time.sleep(0.0005)
                views = ring.views[slot]
                bad = _bad_frames(capture.frames, views, streams)
                if bad:
                    tel.send(("error", seq, "backend", bad))
                    break
                for stream in streams:
                    views[stream][...] = capture.frames[stream]
                items.append((frame_no, slot,
                              np.asarray(capture.telemetry.position_m, float).tolist(),
                              _camera_rotation(backend, capture.telemetry)))
                frame_no += 1
            if len(items) < len(captures):
                continue  # a frame did not fit: reported above
            # The leg's telemetry rides with its frames: vision answers the planner once.
            last = _wire(captures[-1].telemetry) if captures else None
            frames.send(("frames", seq, items, last, flown_s))
    except (EOFError, BrokenPipeError, KeyboardInterrupt):
        return
    finally:
        if backend is not None:
            try:
                backend.close()
            except Exception:  # noqa: BLE001 - closing on the way out
                pass
        ring.close()


def _vision_main(frames: connection.Connection, ctl: connection.Connection,
                 det: connection.Connection, spec: RingSpec, parent_pid: int,
                 cfg: ScenarioConfig) -> None:
    """The vision process: segment each frame in the ring, connected components, geolocate
    (`vision.detect.ColourDetector`, the environment's detector, from the capture's true
    position and, for a tilted body-fixed camera, its rotation), label
    (`world.labels.LabelSet`), and send the move's detections back."""
    _quiet_children()
    from windscout.world.labels import LabelSet
    from windscout.world.model import SurveyModel

    # No cv2.setNumThreads here: in a process forked after the parent ran OpenCV's thread
    # pool it never returns (tests/test_flight_pipeline.py checks the pipeline then).
    ring = FrameRing(spec)
    detector = SurveyModel(cfg).detector
    labels = LabelSet(cfg.detector.match_radius_m)
    empty = np.zeros((0, 2))
    try:
        while True:
            ready = connection.wait([ctl, frames], POLL_S)
            if not ready:
                if _parent_gone(parent_pid):
                    ring.unlink()
                    return
                continue
            if ctl in ready:
                msg = ctl.recv()
                if msg[0] == "stop":
                    return
                labels.clear()  # "begin": a new flight
                continue
            _, seq, items, telemetry, flown_s = frames.recv()
            started = time.perf_counter()
            found = []
            for frame_no, slot, pose_m, rotation in items:
                seg = ring.views[slot]["segmentation"]
                if rotation is None:  # a nadir camera: the docs/model.md §3 formula, as in the env
                    positions = detector.detect(seg, np.array(pose_m)).positions_m
                else:
                    positions = detector.detect(seg, np.array(pose_m),
                                                np.array(rotation).reshape(3, 3)).positions_m
                if len(positions):
                    found.append(positions)
                ring.released[0] = frame_no + 1
            positions = np.concatenate(found) if found else empty
            new = labels.add(positions) if len(positions) else 0
            det.send(("detections", seq, positions.tolist(), new,
                      time.perf_counter() - started, telemetry, flown_s, len(items)))
    except (EOFError, BrokenPipeError, KeyboardInterrupt):
        return
    finally:
        ring.close()


@dataclass(frozen=True)
class MoveResult:
    """What one flown move brought back: the ground positions (m, 2) the vision process
    detected (frame by frame), the labels it counted as new, the telemetry at the last frame
    point, the frames, and timings (s): backend leg, vision, and the planner's whole wait."""

    seq: int
    positions_m: np.ndarray
    vision_new: int
    telemetry: Telemetry | None
    frames: int
    flight_s: float
    vision_s: float
    wait_s: float


class FlightPipeline:
    """The flight and vision processes and the frame ring, for one scenario and backend.

        with FlightPipeline(cfg, "grid") as pipe:
            pipe.begin(wind_level, layout, start_m)      # a new flight: take off
            result = pipe.fly_move(points_m, speed_mps)  # one move, its detections

    `streams`: camera streams per frame (segmentation always; depth and scene are optional
    and slower). Timeouts (s): `leg_timeout_s` is given to the backend for each leg and the
    planner waits that long plus `grace_s` for the move's detections; `start_timeout_s` for
    take-off; `vision_timeout_s` is how long the flight process waits for vision to free a
    frame slot. `options`: keyword options of the backend's constructor."""

    def __init__(self, cfg: ScenarioConfig, backend: str = "grid",
                 options: dict[str, Any] | None = None,
                 streams: Sequence[str] = ("segmentation",), leg_timeout_s: float = 60.0,
                 start_timeout_s: float = 60.0, vision_timeout_s: float = 10.0,
                 grace_s: float = 2.0) -> None:
        check_backend_name(backend)
        streams = tuple(dict.fromkeys(("segmentation", *streams)))
        unknown = [s for s in streams if s not in STREAMS]
        if unknown:
            raise ConfigError(f"unknown camera streams {unknown}; choose from {STREAMS}")
        for name, value in (("leg_timeout_s", leg_timeout_s), ("start_timeout_s",
                            start_timeout_s), ("vision_timeout_s", vision_timeout_s)):
            if not value > 0:
                raise ConfigError(f"{name} must be > 0 s, got {value}")
        self.cfg = cfg
        self.backend = backend
        self.options = dict(options or {})
        self.streams = streams
        self.leg_timeout_s = float(leg_timeout_s)
        self.start_timeout_s = float(start_timeout_s)
        self.vision_timeout_s = float(vision_timeout_s)
        self.grace_s = float(grace_s)
        self.seq = 0
        self.stale = 0  # replies discarded because their sequence number was not awaited
        self.ring: FrameRing | None = None
        self.flight: mp.Process | None = None
        self.vision: mp.Process | None = None

    # -- lifetime --------------------------------------------------------------------------

    def start(self) -> FlightPipeline:
        if "fork" not in mp.get_all_start_methods():
            raise ConfigError("windscout fly forks its flight and vision processes; this "
                              "platform has no fork (use Linux or macOS)")
        ctx = mp.get_context("fork")
        n_slots = 2 * max(1, self.cfg.camera.frames_per_move)
        self.ring = FrameRing.create(self.cfg, self.streams, n_slots)
        try:
            self._cmd, cmd_child = ctx.Pipe(duplex=False)[::-1]
            tel_parent, tel_child = ctx.Pipe(duplex=False)
            frames_vision, frames_flight = ctx.Pipe(duplex=False)
            self._ctl, ctl_child = ctx.Pipe(duplex=False)[::-1]
            det_parent, det_child = ctx.Pipe(duplex=False)
            self._tel, self._det = tel_parent, det_parent
            pid = os.getpid()
            self.flight = ctx.Process(
                target=_flight_main, name="windscout-flight", daemon=True,
                args=(cmd_child, tel_child, frames_flight, self.ring.spec, pid,
                      self.backend, self.cfg, self.vision_timeout_s))
            self.vision = ctx.Process(
                target=_vision_main, name="windscout-vision", daemon=True,
                args=(frames_vision, ctl_child, det_child, self.ring.spec, pid, self.cfg))
            with _one_opencv_thread():  # inherited by the children; the parent's comes back
                self.flight.start()
                self.vision.start()
            for end in (cmd_child, tel_child, frames_flight, frames_vision, ctl_child,
                        det_child):
                end.close()  # the children hold these; a dead child's pipe then reads EOF
        except BaseException:
            self.close()
            raise
        return self

    def __enter__(self) -> FlightPipeline:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def pids(self) -> dict[str, int | None]:
        """The children's process ids (None before start)."""
        return {"flight": self.flight.pid if self.flight else None,
                "vision": self.vision.pid if self.vision else None}

    def close(self) -> None:
        """Stop both children (a stop message, then SIGTERM, then SIGKILL; at most about
        2·STOP_GRACE_S) and unlink the shared memory. Safe to call again."""
        for conn in (getattr(self, "_cmd", None), getattr(self, "_ctl", None)):
            if conn is not None:
                try:
                    conn.send(("stop", -1))
                except (OSError, ValueError):
                    pass
        children = [p for p in (self.flight, self.vision) if p is not None and p.pid]
        for escalate in ("terminate", "kill"):  # each after a grace of STOP_GRACE_S
            deadline = time.monotonic() + STOP_GRACE_S
            for p in children:
                p.join(max(0.0, deadline - time.monotonic()))
            for p in children:
                if p.is_alive():
                    getattr(p, escalate)()
        for p in children:
            p.join(0.5)
        if self.ring is not None:
            self.ring.unlink()
            self.ring.close()
            self.ring = None
        for name in ("_cmd", "_ctl", "_tel", "_det"):
            conn = getattr(self, name, None)
            if conn is not None:
                conn.close()
                setattr(self, name, None)
        self.flight = self.vision = None

    # -- one flight ------------------------------------------------------------------------

    def begin(self, wind_level: float, layout: int, start_m: np.ndarray,
              options: dict[str, Any] | None = None) -> Telemetry:
        """A new flight: the flight process opens the backend at this wind and layout (with
        `options` on top of the pipeline's) and takes off at `start_m`; vision clears its
        labels. Returns the take-off telemetry."""
        if self.flight is None:
            raise RuntimeError("start the pipeline first (FlightPipeline.start or `with`)")
        self.seq += 1
        self._ctl.send(("begin", self.seq))
        self._cmd.send(("begin", self.seq, float(wind_level), int(layout),
                        {**self.options, **(options or {})}, np.asarray(start_m, float)))
        return _unwire(self._await(self._tel, self.start_timeout_s, "take-off")[2])

    def fly_move(self, points_m: np.ndarray, speed_mps: float) -> MoveResult:
        """Fly one move through its frame points (k, 3) m at `speed_mps`; wait for its
        telemetry and its detections (raises `FlightFault` on a fault)."""
        started = time.perf_counter()
        self.seq += 1
        self._cmd.send(("leg", self.seq, np.asarray(points_m, float), float(speed_mps),
                        self.streams, self.leg_timeout_s))
        _, _, positions, new, vision_s, telemetry, flight_s, frames = self._await(
            self._det, self.leg_timeout_s + self.grace_s, "the leg", errors=self._tel)
        return MoveResult(self.seq, np.array(positions, float).reshape(-1, 2), new,
                          _unwire(telemetry), frames, flight_s, vision_s,
                          time.perf_counter() - started)

    def _raise_if_error(self, msg: tuple, what: str) -> None:
        """A child's ("error", seq, kind, text) message as the FlightFault it means."""
        if msg[0] == "error":
            code = EXIT_TIMEOUT if msg[2] == "timeout" else EXIT_BACKEND_FAILED
            raise FlightFault(code, f"backend {self.backend!r} failed during {what}: {msg[3]}")

    def _await(self, conn: connection.Connection, timeout_s: float, what: str,
               errors: connection.Connection | None = None) -> tuple:
        """The reply to the current sequence number on `conn`; wakes on a child's death
        and on an error reported on `errors` (the flight process's channel)."""
        deadline = time.monotonic() + timeout_s
        watch = [conn, self.flight.sentinel, self.vision.sentinel]
        if errors is not None:
            watch.append(errors)
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise FlightFault(EXIT_TIMEOUT, f"no answer for {what} within {timeout_s:g} s "
                                  f"(backend {self.backend!r}); raise the timeout or check "
                                  "the backend")
            ready = connection.wait(watch, left)
            if errors is not None and errors in ready:
                try:
                    msg = errors.recv()
                except EOFError:
                    ready = connection.wait(watch[1:3], 1.0)
                else:
                    self._raise_if_error(msg, what)
                    self.stale += 1  # an old reply
                    continue
            if conn in ready:
                try:
                    msg = conn.recv()
                except EOFError:  # the sender is gone: say which one
                    ready = connection.wait(watch[1:3], 1.0)
                else:
                    self._raise_if_error(msg, what)
                    if msg[1] != self.seq:
                        self.stale += 1
                        continue
                    return msg
            for proc, code in ((self.flight, EXIT_FLIGHT_DIED), (self.vision, EXIT_VISION_DIED)):
                if proc.sentinel in ready or not proc.is_alive():
                    proc.join(0.1)
                    raise FlightFault(code, f"the {proc.name.split('-')[1]} process died "
                                      f"(exit code {proc.exitcode}) during {what}")
