"""The messages between the pipeline's three processes: one `typing.NamedTuple` each.

Every message carries `seq`, the number of the move (or flight) it belongs to: the planner
discards a reply whose `seq` is not the one it waits for. A process tells messages apart by
their type. Numbers travel as Python floats and lists (pickled several times faster than
numpy arrays; the values are exact, float64 to float and back).

    pipe                     message        fields
    planner -> flight (cmd)  Begin          seq, wind_level, layout, options, start_m
                             Leg            seq, points_m, speed_mps, streams, timeout_s
                             Stop           seq
    planner -> vision (ctl)  NewFlight      seq
                             Stop           seq
    flight -> planner (tel)  Ready          seq, telemetry            (after take-off)
                             Error          seq, kind, text           (kind: ERROR_KINDS)
    flight -> vision         Frame          seq, item                 (a frame but the last)
                             LegEnd         seq, items, telemetry, flight_s
    vision -> planner (det)  Detections     seq, positions_m, new, vision_s, telemetry,
                                            flight_s, frames

`item` is a `FrameItem` (frame number, ring slot, true position, camera rotation or None);
`telemetry` is a `Telemetry` as the flat tuple of `wire_telemetry` (None when a leg had no
capture).

On the wire (`send`, `receive`) a message is a plain tuple, the index of its type in
`MESSAGES` first, and its FrameItems plain tuples too: a NamedTuple is pickled with its
class's name, several times slower than a tuple (~10 µs a message, a few % of a move).
"""

from __future__ import annotations

from multiprocessing import connection
from typing import Any, NamedTuple

import numpy as np

from windscout.flight.backend import BackendTimeout, Telemetry

ERROR_KINDS = ("timeout", "backend")  # an Error's kind: a timeout, or the backend raised


class FrameItem(NamedTuple):
    """One frame in the ring: its number, its slot, where it was taken (the vehicle's true
    position, 3 floats) and the camera's rotation there (9 floats, row by row, nadir camera
    frame to world) or None for a nadir camera."""

    frame_no: int
    slot: int
    position_m: list[float]
    rotation: tuple[float, ...] | None


class Begin(NamedTuple):
    """A new flight: open the backend at this wind and layout with these options and take
    off at `start_m`."""

    seq: int
    wind_level: float
    layout: int
    options: dict[str, Any]
    start_m: list[float]


class Leg(NamedTuple):
    """Fly one move through `points_m` (k lists of 3 floats) at `speed_mps`, filming
    `streams`, within `timeout_s`."""

    seq: int
    points_m: list[list[float]]
    speed_mps: float
    streams: tuple[str, ...]
    timeout_s: float


class Stop(NamedTuple):
    """Stop the process (the pipeline closes)."""

    seq: int


class NewFlight(NamedTuple):
    """A new flight begins: vision forgets its labels."""

    seq: int


class Ready(NamedTuple):
    """The backend is open and took off: its take-off telemetry."""

    seq: int
    telemetry: tuple | None


class Error(NamedTuple):
    """The flight process could not do `seq`: `kind` one of ERROR_KINDS, `text` one line."""

    seq: int
    kind: str
    text: str


class Frame(NamedTuple):
    """A frame of the move `seq` is in the ring (all but the move's last)."""

    seq: int
    item: FrameItem


class LegEnd(NamedTuple):
    """The move's last frames (`items`, FrameItem) and the telemetry at its last frame
    point; `flight_s` the time the flight process spent on the leg."""

    seq: int
    items: list[FrameItem]
    telemetry: tuple | None
    flight_s: float


class Detections(NamedTuple):
    """What vision found in the move `seq`: ground positions (lists of 2 floats), the labels
    it counted as new, its time, and the leg's telemetry, flight time and frame count."""

    seq: int
    positions_m: list[list[float]]
    new: int
    vision_s: float
    telemetry: tuple | None
    flight_s: float
    frames: int


def error_of(seq: int, exc: BaseException) -> Error:
    """The `Error` message of an exception raised while doing `seq`."""
    kind = "timeout" if isinstance(exc, BackendTimeout | TimeoutError) else "backend"
    return Error(seq, kind, f"{type(exc).__name__}: {' '.join(str(exc).split())}")


def wire_telemetry(t: Telemetry | None) -> tuple | None:
    """A `Telemetry` as a flat tuple of floats: pickled many times faster than the record
    with its arrays (the values are exact: float64 to Python float and back)."""
    if t is None:
        return None
    return (float(t.time_s), *np.asarray(t.position_m, float).tolist(),
            *np.asarray(t.velocity_mps, float).tolist(),
            *np.asarray(t.attitude_quat, float).tolist(), *np.asarray(t.wind_mps, float).tolist(),
            float(t.energy_j), float(t.energy_pct))


def unwire_telemetry(w: tuple | None) -> Telemetry | None:
    """The `Telemetry` of `wire_telemetry`."""
    if w is None:
        return None
    return Telemetry(time_s=w[0], position_m=np.array(w[1:4]), velocity_mps=np.array(w[4:7]),
                     attitude_quat=np.array(w[7:11]), wind_mps=np.array(w[11:14]),
                     energy_j=w[14], energy_pct=w[15])


MESSAGES = (Begin, Leg, Stop, NewFlight, Ready, Error, Frame, LegEnd, Detections)
_KIND = {kind: n for n, kind in enumerate(MESSAGES)}
_FRAME, _LEG_END = _KIND[Frame], _KIND[LegEnd]


def send(conn: connection.Connection, msg: tuple) -> None:
    """Send one message of `MESSAGES` down a pipe (as the plain tuple of the module text)."""
    kind = type(msg)
    if kind is Frame:
        conn.send((_FRAME, msg.seq, tuple(msg.item)))
    elif kind is LegEnd:
        conn.send((_LEG_END, msg.seq, [tuple(i) for i in msg.items], msg.telemetry,
                   msg.flight_s))
    else:
        conn.send((_KIND[kind], *msg))


def receive(conn: connection.Connection, _new=tuple.__new__) -> tuple:
    """The next message `send` sent down the pipe, as its NamedTuple."""
    wire = conn.recv()
    kind = MESSAGES[wire[0]]
    if kind is Frame:
        return Frame(wire[1], _new(FrameItem, wire[2]))
    if kind is LegEnd:
        return LegEnd(wire[1], [_new(FrameItem, i) for i in wire[2]], wire[3], wire[4])
    return _new(kind, wire[1:])
