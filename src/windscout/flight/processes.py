"""The pipeline's two children (see `flight.pipeline`): the flight process, which flies
each leg through its `FlightBackend` and films its frames into the frame ring, and the vision
process, which reads them and sends the move's detections back. Both are forked by the
planner (`FlightPipeline.start`) and run `flight_main` / `vision_main` until a `Stop`
message, their pipe closing, or their parent dying (checked every `POLL_S`; the child then
unlinks the ring). Their messages are `flight.messages`'.

The flight process flies every leg through the backend's `iter_leg`: each capture is
written into the next free slot of the ring and, but the last, announced at once (`Frame`),
so vision reads frame k while frame k + 1 is filmed; the last goes with the leg's telemetry
(`LegEnd`). A backend that raises, or takes longer than its timeout, is reported to the
planner (`Error`); so is vision not releasing a slot within `vision_timeout_s` (the flight
process then stops).

The vision process segments each frame, finds connected components and geolocates them from
the capture's true pose (`vision.detect.ColourDetector`, the environment's detector; a
body-fixed camera's frames along their tilted rays), labels them (`world.labels.LabelSet`)
and sends `Detections` once per move.

Both wait on one `select.poll` registered once (`Waiter`). A forked child must not
reconfigure OpenCV's thread pool (`cv2.setNumThreads` never returns in a process forked
after the parent ran it): the planner forks them inside `one_opencv_thread`.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import select
import signal
import time
from collections.abc import Sequence
from contextlib import contextmanager
from multiprocessing import connection

import numpy as np

from windscout.config import ScenarioConfig
from windscout.flight.backend import FlightBackend, Telemetry, make_backend
from windscout.flight.messages import (
    Begin,
    Detections,
    Error,
    Frame,
    FrameItem,
    LegEnd,
    Ready,
    Stop,
    error_of,
    receive,
    send,
    wire_telemetry,
)
from windscout.flight.ring import FrameRing, RingSpec

POLL_S = 0.05  # how often a waiting child checks that its parent is alive


@contextmanager
def one_opencv_thread():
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


class Waiter:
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


def profiled(main, profile_path: str | None, *args) -> None:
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


def _camera_rotation(backend: FlightBackend, telemetry: Telemetry
                     ) -> tuple[float, ...] | None:
    """The camera's rotation at a capture, as 9 floats (the (3, 3) matrix row by row,
    nadir camera frame to world, `vision.camera.as_rotation`) when the backend's camera is
    tilted (a body-fixed one: its `camera_rotation(telemetry)`); None for a
    gimbal-stabilised nadir camera (`FlightBackend.camera_rotation`'s default)."""
    rotation = backend.camera_rotation(telemetry)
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


class _SlotTimeout(Exception):
    """Vision did not release a frame slot in time (the flight process stops)."""


def _fly_leg(backend: FlightBackend, points: np.ndarray, speed_mps: float,
             streams: Sequence[str], timeout_s: float, seq: int, ring: FrameRing, frame_no: int,
             tel: connection.Connection, frames: connection.Connection, parent_pid: int,
             release_timeout_s: float, started: float) -> int:
    """Fly one leg and hand its frames to vision as they come (the flight process's part of
    a move): each capture is written into the next free slot of the ring and, but the last,
    announced at once (`Frame`), so vision reads it while the next one is filmed; the last
    goes with the leg's telemetry (`LegEnd`) when the backend has finished the leg. The
    backend's `iter_leg` yields the captures and is given the next free slot to film into
    (`frame_buffers`: no copy when it films there; a capture filmed elsewhere is copied in).
    Returns the next frame number, or -1 when vision stopped releasing slots. Errors go to
    the planner on `tel`."""
    held: list[FrameItem] = []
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
        captures = backend.iter_leg(points, speed_mps, streams, timeout_s,
                                    frame_buffers=free_slot)
        last = len(points) - 1
        for n, capture in enumerate(captures):
            views = free_slot()
            bad = _bad_frames(capture.frames, views, streams)
            if bad:
                send(tel, Error(seq, "backend", bad))
                return next_no
            for stream in streams:
                frame = capture.frames[stream]
                if frame is not views[stream]:  # filmed elsewhere: into the ring
                    views[stream][...] = frame
            item = FrameItem(next_no, next_no % n_slots,
                             np.asarray(capture.telemetry.position_m, float).tolist(),
                             _camera_rotation(backend, capture.telemetry))
            next_no += 1
            last_capture = capture
            if n < last:
                send(frames, Frame(seq, item))
            else:
                held.append(item)
    except _SlotTimeout:
        send(tel, Error(seq, "timeout", "vision did not release a frame slot within "
                       f"{release_timeout_s} s"))
        return -1
    except Exception as exc:  # noqa: BLE001 - reported to the planner
        send(tel, error_of(seq, exc))
        return next_no
    telemetry = wire_telemetry(last_capture.telemetry) if last_capture is not None else None
    send(frames, LegEnd(seq, held, telemetry, time.perf_counter() - started))
    return next_no


def flight_main(cmd: connection.Connection, tel: connection.Connection,
                frames: connection.Connection, spec: RingSpec, parent_pid: int,
                backend_spec: str, cfg: ScenarioConfig, release_timeout_s: float) -> None:
    """The flight process: open the backend (`make_backend`, from the `Begin` message's
    options), take off, fly legs, write their frames into the ring."""
    _quiet_children()
    ring = FrameRing(spec)
    backend: FlightBackend | None = None
    frame_no = 0
    waiter = Waiter(cmd)
    try:
        while True:
            if not waiter.wait(POLL_S):
                if _parent_gone(parent_pid):
                    ring.unlink()
                    return
                continue
            msg = receive(cmd)
            if type(msg) is Stop:
                return
            if type(msg) is Begin:
                try:
                    if backend is not None:
                        backend.close()
                        backend = None
                    backend = make_backend(backend_spec, cfg, wind_level=msg.wind_level,
                                           layout=msg.layout, **msg.options)
                    send(tel, Ready(msg.seq, wire_telemetry(
                        backend.take_off(np.asarray(msg.start_m, float)))))
                except Exception as exc:  # noqa: BLE001 - reported to the planner
                    send(tel, error_of(msg.seq, exc))
                continue
            # a Leg
            points = np.asarray(msg.points_m, float)
            started = time.perf_counter()
            frame_no = _fly_leg(backend, points, msg.speed_mps, msg.streams, msg.timeout_s,
                                msg.seq, ring, frame_no, tel, frames, parent_pid,
                                release_timeout_s, started)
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


def vision_main(frames: connection.Connection, ctl: connection.Connection,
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
    waiter = Waiter(ctl, frames)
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
                if type(receive(ctl)) is Stop:
                    return
                labels.clear()  # NewFlight
                continue
            msg = receive(frames)
            if msg.seq != seq:  # a new move (a move cut short by a fault is dropped)
                seq, found, count, vision_s = msg.seq, [], 0, 0.0
            started = time.perf_counter()
            single = type(msg) is Frame
            items = [msg.item] if single else msg.items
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
            if single:
                vision_s += time.perf_counter() - started
                continue
            new = labels.add(np.array(found, float)) if found else 0
            vision_s += time.perf_counter() - started
            send(det, Detections(seq, found, new, vision_s, msg.telemetry, msg.flight_s, count))
            seq = -1
    except (EOFError, BrokenPipeError, KeyboardInterrupt):
        return
    finally:
        ring.close()

