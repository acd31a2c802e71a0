"""Output files a user names (`--json PATH`): a FIFO gets the whole document through its
reader, a symbolic link is written through to its target and stays a link, a character
device is written to and stays a device, `-` is standard output, and a path that is none of
these nor a regular file is refused. The special files are made here, in a temporary folder,
never in /dev (CI runs as root)."""

from __future__ import annotations

import json
import os
import stat
import threading
import time

import pytest

from tests.cli_run import cli
from windscout.errors import ConfigError
from windscout.files import check_output, write_output, write_text

BIG = ["coverage", "exploration-630", "--set", "world.size_cells=[30,30]"]  # JSON > 64 KiB


def _wait_for_reader(path) -> None:
    """Until the reader thread has the FIFO open (open for writing would otherwise fail with
    no reader, which is the case tested below)."""
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
            return
        except OSError:
            time.sleep(0.01)
    raise AssertionError("the reader never opened the FIFO")


def test_json_onto_a_fifo_with_a_reader_arrives_whole(tmp_path):
    regular = tmp_path / "regular.json"
    assert cli(*BIG, "--json", str(regular)).returncode == 0
    expected = regular.read_bytes()
    assert len(expected) > 64 * 1024  # larger than a pipe's buffer
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    # The probe open in _wait_for_reader closes again at once, which the reader would take
    # as the end; so the reader opens in a loop until it has read something.
    def read() -> None:
        while not got or not got[-1]:
            with open(fifo, "rb") as fh:
                got.append(fh.read())

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    _wait_for_reader(fifo)
    result = cli(*BIG, "--json", str(fifo))
    thread.join(10)
    assert result.returncode == 0, result.stderr
    assert len(got[-1]) > 64 * 1024
    flown, reference = json.loads(got[-1]), json.loads(expected)  # whole: it parses
    assert flown["rollouts"][0]["path"] == reference["rollouts"][0]["path"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # still a FIFO, nothing renamed onto it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe", "regular.json"]


def test_json_onto_a_fifo_nobody_reads_is_refused_at_once(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    started = time.monotonic()
    result = cli("optimum", "planar-5x5", "--wind", "1", "--json", str(fifo))
    assert time.monotonic() - started < 10  # never a hang
    assert result.returncode == 2 and "no process is reading" in result.stderr
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_json_onto_a_symlink_changes_its_target_and_leaves_the_link(tmp_path):
    target = tmp_path / "real" / "figures.json"
    target.parent.mkdir()
    target.write_text("old\n")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert cli("optimum", "planar-5x5", "--wind", "1", "--json", str(link)).returncode == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text())["rollouts"]
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(tmp_path / "missing" / "x.json")
    with pytest.raises(ConfigError, match="folder is missing"):
        write_text(dangling, "{}")
    assert dangling.is_symlink()
    loop = tmp_path / "loop.json"
    loop.symlink_to(loop)
    with pytest.raises(ConfigError, match="symbolic link"):
        write_text(loop, "{}")


@pytest.mark.skipif(os.geteuid() != 0, reason="os.mknod of a device needs root (CI's user)")
def test_json_onto_a_character_device_writes_to_it_and_leaves_it_a_device(tmp_path):
    null = tmp_path / "null"
    try:
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # /dev/null's numbers
    except PermissionError:
        pytest.skip("no CAP_MKNOD here")
    result = cli("optimum", "planar-5x5", "--wind", "1", "--json", str(null))
    assert result.returncode == 0, result.stderr
    assert stat.S_ISCHR(os.stat(null).st_mode) and os.stat(null).st_rdev == os.makedev(1, 3)
    full = tmp_path / "full"
    os.mknod(full, stat.S_IFCHR | 0o666, os.makedev(1, 7))  # /dev/full: every write fails
    result = cli("optimum", "planar-5x5", "--wind", "1", "--json", str(full))
    assert result.returncode == 2 and "No space left" in result.stderr, result.stderr
    assert stat.S_ISCHR(os.stat(full).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full", "null"]


def test_json_dash_is_standard_output(tmp_path):
    result = cli("optimum", "planar-5x5", "--wind", "1", "--json", "-")
    assert result.returncode == 0, result.stderr
    start = result.stdout.index('{\n  "rollouts"')
    document, _ = json.JSONDecoder().raw_decode(result.stdout[start:])
    assert document["rollouts"][0]["detected"] == document["rollouts"][0]["goals"]
    assert not (tmp_path / "-").exists() and not os.path.exists("-")


def test_check_output_refuses_before_any_work_what_write_output_refuses(tmp_path):
    """The same rule, asked before a run: a folder or socket is refused naming the option;
    a new path (in new folders), a file, `-`, a FIFO and a device pass, and nothing is made
    or opened (a FIFO's reader would read an end of file)."""
    import socket

    with pytest.raises(ConfigError, match=f"^--json {tmp_path}: is a folder"):
        check_output(tmp_path)
    sock_path = tmp_path / "s"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(sock_path))
        with pytest.raises(ConfigError, match="^--png .*: is not a regular file"):
            check_output(sock_path, "--png")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "old.json").write_text("{}")
    before = sorted(tmp_path.iterdir())
    for path in (tmp_path / "a" / "b" / "c.json", tmp_path / "old.json", "-", fifo,
                 os.devnull):
        check_output(path)
    assert sorted(tmp_path.iterdir()) == before and (tmp_path / "old.json").read_text() == "{}"


def test_a_folder_or_socket_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="a folder"):
        write_output(tmp_path, b"{}")
    import socket

    sock_path = tmp_path / "s"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(sock_path))
        with pytest.raises(ConfigError, match="not a regular file"):
            write_output(sock_path, b"{}")
