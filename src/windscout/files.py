"""Atomic file writing: a crash never leaves a half-written result behind.

Everything windscout writes goes to a temporary file in the same folder first and is then
moved into place with `os.replace`, which is atomic on POSIX and Windows. Temporary names
carry `TMP_MARK` (".<name>.partial-XXXX"), so what a killed run left is recognised and
removed by the next run that locks the folder (`out_lock`).

A run that writes into an output folder over time (train, experiment, reproduce) holds the
folder's lock (`out_lock`): a second run into the same folder is refused with one line
naming the first, and a lock left by a killed run is taken over (the lock is the kernel's
`flock`, released when its process dies, kill -9 included).

`json_safe` makes a document JSON can hold (NaN and infinity become null, numpy scalars plain
numbers): what every `--json` output, summary and stored flight writes.
"""

from __future__ import annotations

import errno
import json
import math
import os
import secrets
import shutil
import socket
import stat
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from windscout.errors import ConfigError

TMP_MARK = ".partial-"  # in every temporary name: ".<name>.partial-XXXX<suffix>"
LOCK_FILE = ".windscout-lock"  # JSON: the run that holds (or last held) the folder
FOLDER_MARK = ".windscout-folder"  # JSON: what windscout wrote into a folder it wrote whole


def _new_temp(path: Path, make: Callable[[Path], None], named: list[Path],
              tag: str = "") -> Path:
    """Create a temporary file or folder beside `path` with `make` (`os.mkdir`, or an
    O_EXCL open) and return it. Its name is put in `named` before it exists: the CLI turns
    SIGINT/SIGTERM into exceptions, which may land between any two bytecodes, also between
    creating a file and learning its name (`mkstemp` and `mkdtemp` have that window), and
    the caller's cleanup must know the name."""
    while True:
        named[:] = [path.parent / f".{path.name}{tag}{TMP_MARK}{secrets.token_hex(8)}"
                                  f"{path.suffix}"]
        try:
            make(named[0])
            return named[0]
        except FileExistsError:  # another writer's name (2^-64): not ours to remove
            named.clear()


def _new_file(tmp: Path) -> None:
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))


def atomic_write(path: str | Path, write: Callable[[Path], None], durable: bool = True
                 ) -> Path:
    """Call `write(tmp_path)` and move the result to `path` atomically. A signal or an
    error at any point leaves `path` as it was and no temporary file. `durable`: the bytes
    reach the disk (fsync) before the file takes its name, so a power loss leaves the old
    file or the new one; without it only a crash of the process is covered (for files whose
    reader checks them anyway: a results store's sealed cells, `experiments.store`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    named: list[Path] = []
    try:
        tmp = _new_temp(path, _new_file, named)
        write(tmp)
        if durable:
            with open(tmp, "rb+") as fh:  # on disk before it takes the final name
                os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # created 0600; give the usual mode
        os.replace(tmp, path)
    finally:
        if named and os.path.exists(named[0]):
            os.unlink(named[0])
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def json_safe(value: Any) -> Any:
    """Floats that JSON can hold (NaN/inf become None), recursively."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.generic):
        return json_safe(value.item())
    return value


def write_text(path: str | Path, text: str, durable: bool = True) -> Path:
    """Write `text` to `path` as `write_output` does (atomically for a regular file)."""
    return write_output(path, text.encode(), durable)


def write_output(path: str | Path, data: bytes, durable: bool = True) -> Path:
    """Write `data` to a path a user named (`--json PATH`, `--out FILE`) without replacing
    what is there by something else:

    - `-`: standard output;
    - a FIFO: opened non-blocking, so that a FIFO no one reads is a clear error and never a
      hang, then switched to blocking so that output larger than the pipe's buffer goes whole;
    - a character device (a terminal, /dev/null, /dev/full): written to directly;
    - a symbolic link: written through to its target, atomically there; the link stays;
    - a regular file or a new path: a temporary file beside it, renamed onto it
      (`atomic_write`);
    - anything else (a folder, a socket, a block device): refused with a ConfigError."""
    text = str(path)
    if text == "-":
        sys.stdout.flush()
        binary = getattr(sys.stdout, "buffer", None)
        if binary is None:  # a text stream standing in for stdout (a test's capture)
            sys.stdout.write(data.decode())
        else:
            binary.write(data)
        sys.stdout.flush()
        return Path("-")
    path = Path(path)
    target, mode = _output_target(path, path)
    return _write_special_or_atomic(target, mode, data, durable, shown=path)


def check_output(path: str | Path, option: str = "--json") -> Path:
    """Refuse (ConfigError, one line), before any work, a path the user named that
    `write_output` would refuse for what is there (a folder, a socket, a block device, a
    symbolic link it cannot write through, a file where a folder of the path would be) or
    whose nearest existing folder cannot be written. Creates nothing, and opens no FIFO (its
    reader would read an end of file)."""
    if str(path) == "-":
        return Path("-")
    path = Path(path)
    target, mode = _output_target(path, f"{option} {path}")
    if mode is None:  # a new file: the nearest folder that exists must take it
        folder = target.parent
        while not folder.exists() and folder != folder.parent:
            folder = folder.parent
        if not os.access(folder, os.W_OK | os.X_OK):
            raise ConfigError(f"{option} {path}: cannot write in {folder}; choose a folder "
                              "you can write")
    return path


def _output_target(path: Path, shown: object) -> tuple[Path, int | None]:
    """Where `write_output` writes for `path` (a symbolic link's target) and what is there
    (its stat mode, None: nothing); a ConfigError naming `shown` for a path it refuses."""
    if path.is_symlink():
        target = Path(os.path.realpath(path))
        if target.is_symlink() or not target.parent.is_dir():
            raise ConfigError(f"{shown}: a symbolic link to {target}, which cannot be written "
                              "(a loop, or its folder is missing)")
        path = target
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise ConfigError(f"{shown}: cannot write there ({exc.strerror or exc})") from None
    if mode is not None and not (stat.S_ISREG(mode) or stat.S_ISFIFO(mode)
                                 or stat.S_ISCHR(mode)):
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file, FIFO or device"
        raise ConfigError(f"{shown}: is {kind}; give a file name")
    return path, mode


def _write_special_or_atomic(path: Path, mode: int | None, data: bytes, durable: bool,
                             shown: Path) -> Path:
    if mode is None or stat.S_ISREG(mode):
        atomic_write(path, lambda tmp: tmp.write_bytes(data), durable)
        return shown
    if stat.S_ISFIFO(mode):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
        except OSError as exc:
            if exc.errno == errno.ENXIO:
                raise ConfigError(f"{shown}: a FIFO that no process is reading; start the "
                                  "reader first") from None
            raise ConfigError(f"{shown}: cannot open the FIFO ({exc.strerror})") from None
        import fcntl  # POSIX (a FIFO is too)

        try:
            flags = fcntl.fcntl(fd, fcntl.F_GETFL)
            fcntl.fcntl(fd, fcntl.F_SETFL, flags & ~os.O_NONBLOCK)
            _write_all(fd, data, shown)
        finally:
            os.close(fd)
        return shown
    try:  # a character device, the one kind `_output_target` lets through besides
        fd = os.open(path, os.O_WRONLY)
    except OSError as exc:
        raise ConfigError(f"{shown}: cannot open the device ({exc.strerror})") from None
    try:
        _write_all(fd, data, shown)
    finally:
        os.close(fd)
    return shown


def _write_all(fd: int, data: bytes, shown: Path) -> None:
    view = memoryview(data)
    while view:
        try:
            n = os.write(fd, view)
        except OSError as exc:
            raise ConfigError(f"{shown}: writing failed ({exc.strerror})") from None
        view = view[n:]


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


def write_png_and_svg(path: str | Path, fig, dpi: float = 110, svg: bool = True
                      ) -> list[Path]:
    """Save a matplotlib figure as PNG (at `dpi`) and, with `svg`, as SVG beside it
    (`path`'s suffix replaced), trimmed to what is drawn plus savefig's pad, atomically;
    returns the paths written. The figure is laid out and rendered once: the PNG is the
    rendered canvas cut to the tight box (`bbox_inches="tight"` would lay the figure out
    and render it twice per file), unless something is drawn outside the canvas, which
    only savefig's own trimming can show."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    path = Path(path)
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    box = fig.get_tightbbox(canvas.get_renderer()).padded(
        matplotlib.rcParams["savefig.pad_inches"])
    fig.set_layout_engine("none")  # laid out once, for both files
    x0, y0, x1, y1 = np.round(np.array(box.extents) * dpi).astype(int)
    pixels = np.asarray(canvas.buffer_rgba())
    height, width = pixels.shape[:2]
    pad = int(np.ceil(matplotlib.rcParams["savefig.pad_inches"] * dpi)) + 1
    png = path.with_suffix(".png")
    if x0 >= -pad and y0 >= -pad and x1 <= width + pad and y1 <= height + pad:
        # the canvas holds everything: cut it to the box, the pad in the figure's colour
        out = np.empty((y1 - y0, x1 - x0, 4), np.uint8)
        out[:] = np.round(np.array(matplotlib.colors.to_rgba(fig.get_facecolor())) * 255)
        top, left = height - y1, x0  # image rows run down from the top
        src = pixels[max(top, 0):min(height - y0, height), max(left, 0):min(x1, width)]
        out[max(-top, 0):max(-top, 0) + src.shape[0],
            max(-left, 0):max(-left, 0) + src.shape[1]] = src
        # zlib level 1: half the encoding time of the default 6 for ~8 % more bytes
        atomic_write(png, lambda tmp: Image.fromarray(out).save(tmp, format="png",
                                                               compress_level=1))
    else:
        write_figure(png, fig, dpi=dpi, bbox_inches=box)
    if not svg:
        return [png]
    return [png, write_figure(path.with_suffix(".svg"), fig, bbox_inches=box)]


def write_gif(path: str | Path, frames: list[np.ndarray], fps: float = 4.0) -> Path:
    """Save RGB frames as an animated GIF."""
    import imageio.v3 as iio

    return atomic_write(
        path, lambda tmp: iio.imwrite(tmp, np.stack(frames), extension=".gif",
                                      duration=1000.0 / fps, loop=0))


def _listing(folder: Path) -> list[str]:
    """Every file and folder under `folder`, as sorted paths relative to it."""
    out = []
    for root, dirs, files in os.walk(folder):
        rel = Path(root).relative_to(folder)
        out.extend(str(rel / name) for name in [*dirs, *files])
    return sorted(out)


def check_replaceable(path: str | Path, option: str = "--out") -> Path:
    """A folder `folder_writer` may replace: missing, empty, or one windscout wrote whole and
    nobody has added to since (its `FOLDER_MARK` lists everything in it). Anything else —
    a file, a folder of the user's, a windscout folder holding a file of the user's — is a
    ConfigError naming a file that is not windscout's: nothing of the user's is ever
    removed."""
    path = Path(path)
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        kind = "a symbolic link" if path.is_symlink() else "a file"
        raise ConfigError(f"{option} {path}: is {kind}, not a folder windscout wrote; give a "
                          "new folder name")
    if not path.exists():
        return path
    present = _listing(path)
    if not present:
        return path
    mark = path / FOLDER_MARK
    try:
        record = json.loads(mark.read_text()) if mark.is_file() else None
    except (OSError, ValueError):
        record = None
    ours = set(record.get("files", [])) if isinstance(record, dict) else None
    if ours is None:
        raise ConfigError(f"{option} {path}: not a folder windscout wrote (it holds "
                          f"{present[0]!r}, and no {FOLDER_MARK}: folders windscout wrote "
                          "before it marked them are refused too); choose a new folder")
    foreign = [p for p in present if p != FOLDER_MARK and p not in ours]
    if foreign:
        raise ConfigError(f"{option} {path}: holds {foreign[0]!r}, which windscout did not "
                          "write; move it out or choose a new folder")
    return path


@contextmanager
def folder_writer(path: str | Path, option: str = "--out") -> Iterator[Path]:
    """Write a whole folder atomically: yields a temporary folder beside `path`, which
    replaces `path` when the block ends without an exception — only if `path` is missing,
    empty, or a folder windscout wrote and nobody has added to (`check_replaceable`, before
    and after the block); the new folder gets a `FOLDER_MARK` listing what is in it. On an
    exception the temporary folder is removed and `path` is left as it was."""
    path = check_replaceable(path, option)
    path.parent.mkdir(parents=True, exist_ok=True)
    named: list[Path] = []
    try:
        tmp = _new_temp(path, os.mkdir, named)
        yield tmp
        listing = _listing(tmp)
        (tmp / FOLDER_MARK).write_text(json.dumps(
            {"written_by": "windscout", "files": listing}, indent=1) + "\n")
        check_replaceable(path, option)  # a file added while the run flew is kept too
    except BaseException:
        if named:
            shutil.rmtree(named[0], ignore_errors=True)
        raise
    old: list[Path] = []
    if path.exists():
        os.replace(path, _new_temp(path, os.mkdir, old, ".old") / path.name)
    os.replace(tmp, path)
    if old:
        shutil.rmtree(old[0], ignore_errors=True)


def remove_partial(folder: str | Path) -> list[Path]:
    """Remove the temporary files and folders (`TMP_MARK`) that killed writers left anywhere
    under `folder`; only call it while holding the folder's lock. Returns what it removed."""
    removed = []
    for root, dirs, files in os.walk(folder):
        for name in [*files, *dirs]:
            if name.startswith(".") and TMP_MARK in name:
                path = Path(root) / name
                if path.is_dir():
                    shutil.rmtree(path, ignore_errors=True)
                    dirs.remove(name)
                else:
                    path.unlink(missing_ok=True)
                removed.append(path)
    return removed


def check_out_folder(folder: str | Path, option: str = "--out") -> Path:
    """An output folder from the user: not empty, not a file; created if missing."""
    text = str(folder)
    if not text.strip():
        raise ConfigError(f"{option} {text!r}: give a folder name")
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{option} {path}: is a file, not a folder; give a folder name")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=path, prefix=f".probe{TMP_MARK}")
        probe.close()
    except OSError as exc:
        raise ConfigError(f"{option} {path}: cannot write there ({exc.strerror or exc}); "
                          "choose a folder you can write") from None
    return path


def _read_lock(fd: int) -> dict[str, Any] | None:
    os.lseek(fd, 0, os.SEEK_SET)
    raw = os.read(fd, 65536)
    try:
        record = json.loads(raw)
    except ValueError:
        return None
    return record if isinstance(record, dict) else None


def _write_lock(fd: int, record: dict[str, Any]) -> None:
    os.lseek(fd, 0, os.SEEK_SET)
    os.ftruncate(fd, 0)
    os.write(fd, json.dumps(record).encode())
    os.fsync(fd)


@contextmanager
def out_lock(folder: str | Path, command: str, run: str, option: str = "--out",
             check: Callable[[dict[str, Any] | None], None] | None = None,
             ) -> Iterator[dict[str, Any] | None]:
    """Hold the lock of output folder `folder` (created if missing) for one run.

    `command` says what runs (shown to a second run, which is refused with `ConfigError`);
    `run` is the run's identity (a hash of what decides its result) that `--resume` checks.
    Yields the record of the run that held the folder before (None if none): its
    `command`, `run`, `pid`, `host`, `started` and `ended` (False: it was killed).
    `check(previous)` may refuse the run (raise) before the folder's record names it. Taking
    the lock removes the temporary files killed writers left (`remove_partial`)."""
    path = check_out_folder(folder, option)
    try:
        import fcntl
    except ImportError:  # no flock (Windows): no lock, the rest as usual
        fcntl = None
    fd = os.open(path / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                other = _read_lock(fd) or {}
                raise ConfigError(
                    f"{option} {path} is in use by another windscout run (`"
                    f"{other.get('command', '?')}`, pid {other.get('pid', '?')} on "
                    f"{other.get('host', '?')}); wait for it to end or choose another "
                    f"{option}") from None
        previous = _read_lock(fd)
        if check is not None:
            check(previous)
        record = {"command": command, "run": run, "pid": os.getpid(),
                  "host": socket.gethostname(), "started": time.time(), "ended": False}
        _write_lock(fd, record)
        remove_partial(path)
        try:
            yield previous
        finally:  # any end this process sees (an error, Ctrl-C); not kill -9
            _write_lock(fd, {**record, "ended": True})
    finally:
        os.close(fd)  # releases the flock
