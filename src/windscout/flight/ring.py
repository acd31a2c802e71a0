"""The frame ring: the shared memory the pipeline's frames travel through (no pickling).

One `multiprocessing.shared_memory` segment per pipeline, named `windscout-<pid>-<token>`
(the planner's pid, so `remove_stale_segments` can tell a dead run's segment from a live
one's), laid out as a 64-byte header and `n_slots` slots:

    header  int64 [0]: the frames the reader (vision) has released
    slot k  one frame of every requested stream, in `RingSpec.streams` order:
            segmentation (H, W, 3) uint8, depth (H, W) float32, scene (H, W, 3) uint8

Frame n goes to slot n mod n_slots; the writer (the flight process) never writes frame n
while n − released >= n_slots, so it never overwrites a slot the reader has not read. The
planner creates the segment (`FrameRing.create`) and unlinks it; the children attach
(`FrameRing(spec)`), and a child whose parent died unlinks it too (`unlink` is idempotent).
"""

from __future__ import annotations

import os
import re
import secrets
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing import shared_memory
from pathlib import Path

import numpy as np

from windscout.config import ScenarioConfig

SHM_PREFIX = "windscout-"
SHM_FOLDER = Path("/dev/shm")
_FRAME_DTYPES = {"segmentation": np.uint8, "depth": np.float32, "scene": np.uint8}
_HEADER_BYTES = 64  # int64 [0]: frames vision has released
_SEGMENT = re.compile(rf"^{re.escape(SHM_PREFIX)}(\d+)-[0-9a-f]{{8}}$")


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
