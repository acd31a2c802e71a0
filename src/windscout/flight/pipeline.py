"""The paper's three processes (section 3.3): planner (this, the parent), flight (a child that
moves the vehicle through a `FlightBackend`) and vision (a child that reads the frames and
returns the detections), in step through shared memory and small pipes.

    planner ──leg(seq, frame points)──► flight ──iter_leg / fly_leg──► backend
       ▲                                  │ frames → shared-memory ring (no pickling)
       │◄───────errors(seq)───────────────┤
       │                                  ├──frame(seq, slot, true pose)──────────► vision
       │                                  └──frames(seq, last slot, telemetry)────► vision
       └◄──detections(seq, ground positions, new labels, telemetry)─────────────────┘

The leg's telemetry rides with its last frame through vision, so the planner wakes once per
move. Each frame but the last is announced as soon as it is in the ring, so vision reads
frame k while the flight process films frame k + 1 (a backend with `iter_leg` hands over
each capture as it is taken; the grid backend has one). The planner still waits for the
move's detections before it chooses the next move, as the world model's step needs them.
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
SIGTERM alike, 143). A planner killed outright (SIGKILL) keeps the steps it finished in its
journal (`flight.log`, `windscout fly --recover`); the children still stop and unlink the
segment.

Speed. Every waiting process waits on one `select.poll` registered once (`_Waiter`);
points, poses, detections and telemetry travel as Python floats (pickled several times
faster than numpy arrays). `benchmarks/bench_fly.py` measures moves per second; `profile_dir`
runs each child under cProfile.

The children are forked (the scenario and the ring's layout are inherited; each flight's
backend is opened in the flight process from its name and options, which travel in the
`begin` message), so this module runs where `fork` exists (Linux, macOS). A forked child
must not reconfigure OpenCV's thread pool (`cv2.setNumThreads` never returns in a process
forked after the parent ran it).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import re
import secrets
import select
import signal
import time
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import connection, shared_memory
from pathlib import Path
from typing import Any

import numpy as np

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.flight.backend import (
    STREAMS,
    BackendTimeout,
    Telemetry,
    check_backend,
    make_backend,
)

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


_SEGMENT = re.compile(rf"^{re.escape(SHM_PREFIX)}(\d+)-[0-9a-f]{{8}}$")
SHM_FOLDER = Path("/dev/shm")


def remove_stale_segments(folder: Path = SHM_FOLDER) -> list[str]:
    """Remove the shared-memory segments of windscout runs whose planner is gone (killed with
    its children, kill -9: nothing unlinked them). A segment's name carries its planner's pid
    (`FrameRing.create`); one whose pid no process has is removed, and nothing else: no
    other program's segment, no live run's. Returns the names removed."""
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:  # no /dev/shm (not Linux): nothing to look at
        return removed
    for name in names:
        match = _SEGMENT.match(name)
        if not match:
            continue
        try:
            os.kill(int(match[1]), 0)
            continue  # alive
        except ProcessLookupError:
            pass
        except (PermissionError, OverflowError):  # another user's process, or no pid
            continue
        try:
            (folder / name).unlink()
            removed.append(name)
        except OSError:
            pass
    return removed


def open_backend(spec: str, cfg: ScenarioConfig, wind_level: float, layout: int,
                 options: dict[str, Any]):
    """The backend `spec`: a name of `BACKENDS`, or `module:Factory` (your own class with the
    `FlightBackend` protocol, called as the registered ones are)."""
    return make_backend(spec, cfg, wind_level=wind_level, layout=layout, **options)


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


class _Waiter:
    """Waits on a fixed set of pipe ends and process sentinels: one `select.poll` registered
    once, so a wait costs a system call, not the selector `connection.wait` builds anew on
    every call (tens of µs, a good part of a move's budget)."""

    def __init__(self, *ends: connection.Connection | int) -> None:
        self._poll = select.poll()
        self._ends: dict[int, connection.Connection | int] = {}
        for end in ends:
            fd = end if isinstance(end, int) else end.fileno()
            self._ends[fd] = end
            self._poll.register(fd, select.POLLIN | select.POLLHUP | select.POLLERR)

    def wait(self, timeout_s: float) -> list[connection.Connection | int]:
        """The ends that are ready (readable, closed or a process that ended) within
        `timeout_s` seconds (>= 0), in the order they were registered."""
        ready = {fd for fd, _ in self._poll.poll(max(0.0, timeout_s) * 1e3)}
        return [end for fd, end in self._ends.items() if fd in ready]


def _profiled(main, profile_path: str | None, *args) -> None:
    """Run a child's `main(*args)`, under cProfile when `profile_path` is given (the stats
    are written there, `pstats` format, when the child stops)."""
    if profile_path is None:
        main(*args)
        return
    import cProfile

    profile = cProfile.Profile()
    try:
        profile.runcall(main, *args)
    finally:
        profile.dump_stats(profile_path)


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


def _streams_its_legs(backend: Any) -> bool:
    """True when the backend's `iter_leg` flies its legs: it has one, defined where its
    `fly_leg` is or below (a subclass that overrides only `fly_leg`, e.g. to slow a leg,
    is flown through its `fly_leg`)."""
    def definer(name: str) -> type | None:
        return next((k for k in type(backend).__mro__ if name in k.__dict__), None)

    streams, flies = definer("iter_leg"), definer("fly_leg")
    return streams is not None and (flies is None or issubclass(streams, flies))


class _SlotTimeout(Exception):
    """Vision did not release a frame slot in time (the flight process stops)."""


def _fly_leg(backend: Any, points: np.ndarray, speed_mps: float, streams: Sequence[str],
             timeout_s: float, seq: int, ring: FrameRing, frame_no: int,
             tel: connection.Connection, frames: connection.Connection, parent_pid: int,
             release_timeout_s: float, started: float) -> int:
    """Fly one leg and hand its frames to vision as they come (the flight process's part of
    a move): each capture is written into the next free slot of the ring and, but the last,
    announced at once ("frame"), so vision reads it while the next one is filmed; the last
    goes with the leg's telemetry ("frames") when the backend has finished the leg. A
    backend with `iter_leg` yields its captures one by one (`_streams_its_legs`) and is
    given the next free slot to film into (`frame_buffers`: no copy when it does);
    otherwise `fly_leg`'s list, copied into the ring.
    Returns the next frame number, or -1 when vision stopped releasing slots. Errors go to
    the planner on `tel`."""
    held: list[tuple] = []
    last_capture = None
    n_slots = ring.spec.n_slots
    next_no = frame_no

    def free_slot() -> dict[str, np.ndarray]:
        """The views of the slot of the next frame, once vision has released it."""
        deadline = time.monotonic() + release_timeout_s
        while next_no - int(ring.released[0]) >= n_slots:  # vision still reads it
            if time.monotonic() > deadline or _parent_gone(parent_pid):
                raise _SlotTimeout
            time.sleep(0.0002)
        return ring.views[next_no % n_slots]

    try:
        if _streams_its_legs(backend):
            captures = backend.iter_leg(points, speed_mps, streams, timeout_s,
                                        frame_buffers=free_slot)
        else:
            captures = iter(backend.fly_leg(points, speed_mps, streams, timeout_s))
        last = len(points) - 1
        for n, capture in enumerate(captures):
            views = free_slot()
            bad = _bad_frames(capture.frames, views, streams)
            if bad:
                tel.send(("error", seq, "backend", bad))
                return next_no
            for stream in streams:
                frame = capture.frames[stream]
                if frame is not views[stream]:  # filmed elsewhere: into the ring
                    views[stream][...] = frame
            item = (next_no, next_no % n_slots,
                    np.asarray(capture.telemetry.position_m, float).tolist(),
                    _camera_rotation(backend, capture.telemetry))
            next_no += 1
            last_capture = capture
            if n < last:
                frames.send(("frame", seq, item))
            else:
                held.append(item)
    except _SlotTimeout:
        tel.send(("error", seq, "timeout", "vision did not release a frame slot within "
                  f"{release_timeout_s} s"))
        return -1
    except Exception as exc:  # noqa: BLE001 - reported to the planner
        tel.send(("error", seq, *_error_message(exc)))
        return next_no
    telemetry = _wire(last_capture.telemetry) if last_capture is not None else None
    frames.send(("frames", seq, held, telemetry, time.perf_counter() - started))
    return next_no


def _flight_main(cmd: connection.Connection, tel: connection.Connection,
                 frames: connection.Connection, spec: RingSpec, parent_pid: int,
                 backend_spec: str, cfg: ScenarioConfig, release_timeout_s: float) -> None:
    """The flight process: take off, fly legs, write their frames into the ring."""
    _quiet_children()
    ring = FrameRing(spec)
    backend = None
    frame_no = 0
    waiter = _Waiter(cmd)
    try:
        while True:
            if not waiter.wait(POLL_S):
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
                    tel.send(("ready", seq, _wire(backend.take_off(np.asarray(start_m,
                                                                              float)))))
                except Exception as exc:  # noqa: BLE001 - reported to the planner
                    tel.send(("error", seq, *_error_message(exc)))
                continue
            # kind == "leg"
            _, _, points_m, speed_mps, streams, timeout_s = msg
            points = np.asarray(points_m, float)
            started = time.perf_counter()
            frame_no = _fly_leg(backend, points, speed_mps, streams, timeout_s, seq, ring,
                                frame_no, tel, frames, parent_pid, release_timeout_s,
                                started)
            if frame_no < 0:
                return  # vision stopped releasing slots: reported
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
    waiter = _Waiter(ctl, frames)
    seq, found, count, vision_s = -1, [], 0, 0.0  # the move being read
    try:
        while True:
            ready = waiter.wait(POLL_S)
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
            msg = frames.recv()
            if msg[1] != seq:  # a new move (a move cut short by a fault is dropped)
                seq, found, count, vision_s = msg[1], [], 0, 0.0
            started = time.perf_counter()
            items = [msg[2]] if msg[0] == "frame" else msg[2]
            for frame_no, slot, pose_m, rotation in items:
                seg = ring.views[slot]["segmentation"]
                if rotation is None:  # a nadir camera: the docs/model.md §3 formula, as in the env
                    positions = detector.detect(seg, pose_m).positions_m
                else:
                    positions = detector.detect(seg, pose_m,
                                                np.array(rotation).reshape(3, 3)).positions_m
                if len(positions):
                    found.extend(positions.tolist())
                ring.released[0] = frame_no + 1
            count += len(items)
            if msg[0] == "frame":
                vision_s += time.perf_counter() - started
                continue
            _, _, _, telemetry, flown_s = msg
            new = labels.add(np.array(found, float)) if found else 0
            vision_s += time.perf_counter() - started
            det.send(("detections", seq, found, new, vision_s, telemetry, flown_s, count))
            seq = -1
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
    frame slot. `options`: keyword options of the backend's constructor. `profile_dir`: run
    each child under cProfile and write its stats there when it stops (`flight.prof`,
    `vision.prof`; read them with `python -m pstats`)."""

    def __init__(self, cfg: ScenarioConfig, backend: str = "grid",
                 options: dict[str, Any] | None = None,
                 streams: Sequence[str] = ("segmentation",), leg_timeout_s: float = 60.0,
                 start_timeout_s: float = 60.0, vision_timeout_s: float = 10.0,
                 grace_s: float = 2.0, profile_dir: str | os.PathLike | None = None) -> None:
        check_backend(backend, options)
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
        self.profile_dir = None if profile_dir is None else os.fspath(profile_dir)
        self.seq = 0
        self.stale = 0  # replies discarded because their sequence number was not awaited
        self.ring: FrameRing | None = None
        self.flight: mp.Process | None = None
        self.vision: mp.Process | None = None
        self._waiters: dict[str, _Waiter] = {}

    # -- lifetime --------------------------------------------------------------------------

    def start(self) -> FlightPipeline:
        if "fork" not in mp.get_all_start_methods():
            raise ConfigError("windscout fly forks its flight and vision processes; this "
                              "platform has no fork (use Linux or macOS)")
        ctx = mp.get_context("fork")
        n_slots = 2 * max(1, self.cfg.camera.frames_per_move)
        remove_stale_segments()
        self.ring = FrameRing.create(self.cfg, self.streams, n_slots)
        try:
            self._cmd, cmd_child = ctx.Pipe(duplex=False)[::-1]
            tel_parent, tel_child = ctx.Pipe(duplex=False)
            frames_vision, frames_flight = ctx.Pipe(duplex=False)
            self._ctl, ctl_child = ctx.Pipe(duplex=False)[::-1]
            det_parent, det_child = ctx.Pipe(duplex=False)
            self._tel, self._det = tel_parent, det_parent
            pid = os.getpid()
            profiles = (None, None) if self.profile_dir is None else tuple(
                os.path.join(self.profile_dir, f"{name}.prof") for name in ("flight", "vision"))
            self.flight = ctx.Process(
                target=_profiled, name="windscout-flight", daemon=True,
                args=(_flight_main, profiles[0], cmd_child, tel_child, frames_flight,
                      self.ring.spec, pid, self.backend, self.cfg, self.vision_timeout_s))
            self.vision = ctx.Process(
                target=_profiled, name="windscout-vision", daemon=True,
                args=(_vision_main, profiles[1], frames_vision, ctl_child, det_child,
                      self.ring.spec, pid, self.cfg))
            with _one_opencv_thread():  # inherited by the children; the parent's comes back
                self.flight.start()
                self.vision.start()
            self._waiters = {
                name: _Waiter(conn, self.flight.sentinel, self.vision.sentinel,
                              *([self._tel] if name == "leg" else []))
                for name, conn in (("start", self._tel), ("leg", self._det))}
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
        self._waiters = {}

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
                        {**self.options, **(options or {})},
                        np.asarray(start_m, float).tolist()))
        return _unwire(self._await(self._tel, self.start_timeout_s, "take-off")[2])

    def fly_move(self, points_m: np.ndarray, speed_mps: float) -> MoveResult:
        """Fly one move through its frame points (k, 3) m at `speed_mps`; wait for its
        telemetry and its detections (raises `FlightFault` on a fault)."""
        started = time.perf_counter()
        self.seq += 1
        # Floats as Python lists: pickled several times faster than a numpy array.
        self._cmd.send(("leg", self.seq, np.asarray(points_m, float).tolist(),
                        float(speed_mps), self.streams, self.leg_timeout_s))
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
        waiter = self._waiters["start" if errors is None else "leg"]
        sentinels = [self.flight.sentinel, self.vision.sentinel]
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise FlightFault(EXIT_TIMEOUT, f"no answer for {what} within {timeout_s:g} s "
                                  f"(backend {self.backend!r}); raise the timeout or check "
                                  "the backend")
            ready = waiter.wait(left)
            if errors is not None and errors in ready:
                try:
                    msg = errors.recv()
                except EOFError:
                    ready = connection.wait(sentinels, 1.0)
                else:
                    self._raise_if_error(msg, what)
                    self.stale += 1  # an old reply
                    continue
            if conn in ready:
                try:
                    msg = conn.recv()
                except EOFError:  # the sender is gone: say which one
                    ready = connection.wait(sentinels, 1.0)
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
