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
frame k while the flight process films frame k + 1 (the backend's `iter_leg` hands over
each capture as it is taken; the grid backend streams, others by default hand over their
`fly_leg` list). The planner still waits for the
move's detections before it chooses the next move, as the world model's step needs them.
Each frame's true pose travels with it: the position, and the camera's rotation when the
backend's camera is body-fixed (the backend's `camera_rotation(telemetry)`, None for a
gimbal-stabilised nadir camera), so vision geolocates a tilted frame along its tilted rays.

Frames travel through one `multiprocessing.shared_memory` segment (`flight.ring.FrameRing`,
named `windscout-<pid>-<token>`, a ring of slots of every requested stream); the pipes carry
only small named tuples (`flight.messages`). Every message carries the move's sequence
number: the planner discards any reply whose number is not the move it is waiting for
(`stale` counts them), so it never acts on an old frame. Vision releases a slot by advancing
a counter in the segment's header; the flight process never overwrites a slot vision has
not read.

Faults. Every wait has a timeout and also wakes when a child dies (its process sentinel).
If a child dies, the planner stops the other one (stop message, then SIGTERM, then SIGKILL;
within 2 s in all) and unlinks the segment; if the planner dies, each child sees its parent
change within `POLL_S` and exits, unlinking the segment. A backend that raises, or takes
longer than its timeout, is reported to the planner. The planner raises `FlightFault` whose
`exit_code` says what happened (`EXIT_CODES`); Ctrl-C (SIGINT) reaches only the planner (the
children ignore it) and stops everything the same way (exit code 130; `windscout fly` treats
SIGTERM alike, 143). A planner killed outright (SIGKILL) keeps the steps it finished in its
journal (`flight.log`, `windscout fly recover`); the children still stop and unlink the
segment.

Speed. Every waiting process waits on one `select.poll` registered once (`Waiter`);
points, poses, detections and telemetry travel as Python floats (pickled several times
faster than numpy arrays). `benchmarks/bench_fly.py` measures moves per second; `profile_dir`
runs each child under cProfile.

The modules: this one is the planner's side (`FlightPipeline`, exit codes, `FlightFault`);
`flight.processes` the two children, `flight.ring` the shared memory, `flight.messages` what
the pipes carry. The children are forked (the scenario and the ring's layout are inherited;
each flight's backend is opened in the flight process by `flight.backend.make_backend` from
its name and options, which travel in the `Begin` message), so this module runs where
`fork` exists (Linux, macOS). A forked child must not reconfigure OpenCV's thread pool
(`cv2.setNumThreads` never returns in a process forked after the parent ran it).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing import connection
from typing import Any

import numpy as np

from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.flight.backend import STREAMS, Telemetry, check_backend
from windscout.flight.messages import (
    Begin,
    Detections,
    Error,
    Leg,
    NewFlight,
    Stop,
    receive,
    send,
    unwire_telemetry,
)
from windscout.flight.processes import (
    POLL_S,
    Waiter,
    flight_main,
    one_opencv_thread,
    profiled,
    vision_main,
)
from windscout.flight.ring import (
    SHM_FOLDER,
    SHM_PREFIX,
    FrameRing,
    RingSpec,
    frame_shape,
    remove_stale_segments,
)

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


class FlightFault(RuntimeError):
    """The pipeline stopped before the flight ended: `exit_code` (one of `EXIT_CODES`) says
    why; the message says what to do."""

    def __init__(self, exit_code: int, message: str) -> None:
        super().__init__(message)
        self.exit_code = exit_code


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
        self._waiters: dict[str, Waiter] = {}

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
                target=profiled, name="windscout-flight", daemon=True,
                args=(flight_main, profiles[0], cmd_child, tel_child, frames_flight,
                      self.ring.spec, pid, self.backend, self.cfg, self.vision_timeout_s))
            self.vision = ctx.Process(
                target=profiled, name="windscout-vision", daemon=True,
                args=(vision_main, profiles[1], frames_vision, ctl_child, det_child,
                      self.ring.spec, pid, self.cfg))
            with one_opencv_thread():  # inherited by the children; the parent's comes back
                self.flight.start()
                self.vision.start()
            self._waiters = {
                name: Waiter(conn, self.flight.sentinel, self.vision.sentinel,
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
                    send(conn, Stop(-1))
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
        send(self._ctl, NewFlight(self.seq))
        send(self._cmd, Begin(self.seq, float(wind_level), int(layout),
                              {**self.options, **(options or {})},
                              np.asarray(start_m, float).tolist()))
        return unwire_telemetry(self._await(self._tel, self.start_timeout_s,
                                            "take-off").telemetry)

    def fly_move(self, points_m: np.ndarray, speed_mps: float) -> MoveResult:
        """Fly one move through its frame points (k, 3) m at `speed_mps`; wait for its
        telemetry and its detections (raises `FlightFault` on a fault)."""
        started = time.perf_counter()
        self.seq += 1
        # Floats as Python lists: pickled several times faster than a numpy array.
        send(self._cmd, Leg(self.seq, np.asarray(points_m, float).tolist(),
                            float(speed_mps), self.streams, self.leg_timeout_s))
        found: Detections = self._await(self._det, self.leg_timeout_s + self.grace_s,
                                        "the leg", errors=self._tel)
        return MoveResult(self.seq, np.array(found.positions_m, float).reshape(-1, 2),
                          found.new, unwire_telemetry(found.telemetry), found.frames,
                          found.flight_s, found.vision_s, time.perf_counter() - started)

    def _raise_if_error(self, msg: tuple, what: str) -> None:
        """A child's `Error` message as the FlightFault it means."""
        if type(msg) is Error:
            code = EXIT_TIMEOUT if msg.kind == "timeout" else EXIT_BACKEND_FAILED
            raise FlightFault(code, f"backend {self.backend!r} failed during {what}: "
                              f"{msg.text}")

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
                    msg = receive(errors)
                except EOFError:
                    ready = connection.wait(sentinels, 1.0)
                else:
                    self._raise_if_error(msg, what)
                    self.stale += 1  # an old reply
                    continue
            if conn in ready:
                try:
                    msg = receive(conn)
                except EOFError:  # the sender is gone: say which one
                    ready = connection.wait(sentinels, 1.0)
                else:
                    self._raise_if_error(msg, what)
                    if msg.seq != self.seq:
                        self.stale += 1
                        continue
                    return msg
            for proc, code in ((self.flight, EXIT_FLIGHT_DIED), (self.vision, EXIT_VISION_DIED)):
                if proc.sentinel in ready or not proc.is_alive():
                    proc.join(0.1)
                    raise FlightFault(code, f"the {proc.name.split('-')[1]} process died "
                                      f"(exit code {proc.exitcode}) during {what}")


__all__ = ["EXIT_BACKEND_FAILED", "EXIT_CODES", "EXIT_FLIGHT_DIED", "EXIT_INTERRUPTED",
           "EXIT_OK", "EXIT_TERMINATED", "EXIT_TIMEOUT", "EXIT_VISION_DIED", "POLL_S",
           "SHM_FOLDER", "SHM_PREFIX", "STOP_GRACE_S", "FlightFault", "FlightPipeline",
           "FrameRing", "MoveResult", "RingSpec", "frame_shape", "remove_stale_segments"]
