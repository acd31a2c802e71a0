"""Atomic file writing: a crash never leaves a half-written result behind.

Everything windscout writes goes to a temporary file in the same folder first and is then
moved into place with `os.replace`, which is atomic on POSIX and Windows.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call `write(tmp_path)` and move the result to `path` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        with open(tmp, "rb+") as fh:  # on disk before it takes the final name
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def write_png(path: str | Path, rgb: np.ndarray) -> Path:
    """Save an (H, W, 3) uint8 RGB image as PNG."""
    import cv2

    def _write(tmp: Path) -> None:
        if not cv2.imwrite(str(tmp), cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR)):
            raise OSError(f"could not write {path}")

    return atomic_write(path, _write)


def write_figure(path: str | Path, fig, **savefig_kwargs) -> Path:
    """Save a matplotlib figure atomically (format from the path's suffix)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, **savefig_kwargs))


def write_gif(path: str | Path, frames: list[np.ndarray], fps: float = 4.0) -> Path:
    """Save RGB frames as an animated GIF."""
    import imageio.v3 as iio

    return atomic_write(
        path, lambda tmp: iio.imwrite(tmp, np.stack(frames), extension=".gif",
                                      duration=1000.0 / fps, loop=0))


@contextmanager
def folder_writer(path: str | Path) -> Iterator[Path]:
    """Write a whole folder atomically: yields a temporary folder beside `path`, which
    replaces `path` (and whatever was there) when the block ends without an exception; on
    an exception the temporary folder is removed and `path` is left as it was."""
    import shutil

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if path.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old.", dir=path.parent))
        os.replace(path, old / path.name)
    os.replace(tmp, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
