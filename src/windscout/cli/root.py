"""The `windscout` command line: the root app, its entry point and its one error and signal
path.

    windscout scenarios                      list the presets with their sizes
    windscout show planar-5x5                the resolved config as YAML
    windscout render planar-5x5 --out DIR    the map and the three camera streams as PNG
    windscout demo --out DIR                 render a scenario and fly a short random episode

Every command takes `--set key=value` overrides (values are YAML: `--set world.start=[2,2,0]`).
Bad input gets a one-line error and exit code 2; Ctrl-C (SIGINT) exits 130 and SIGTERM 143,
with one line, keeping the work already finished (checkpoints, finished cells). Output cut
off by its reader (`windscout plan --help | head -1`) ends quietly with exit code 141
(`PIPE_CLOSED`, 128 + SIGPIPE as a shell reports a command the pipe stopped): no traceback,
no error line, nothing at the interpreter's exit.

Help is rendered through `cli.help.teach` (paragraphs reflowed to the terminal, flags
without a type, an example ending every command's help): `run` applies it to the tree.

`run(argv)` is the one place that turns what a command raises into an exit code and a line on
stderr, and the one place a SIGTERM handler is installed (`sigterm_raises`, around every
command): SIGTERM becomes `errors.Terminated` in the main thread, which a command may catch
to stop cleanly (`fly agent` writes its log, `flight.run`) and `run` otherwise maps to 143.
"""

import io
import os
import select
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated, Any

import typer
from typer.exceptions import TyperException

from windscout.cli import energy, experiments, flight, learn, mission, scenarios
from windscout.cli.common import console
from windscout.cli.help import teach
from windscout.errors import Terminated, WindscoutError

app = typer.Typer(  # its help is the callback's docstring (`_options`)
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
PIPE_CLOSED = 141  # stdout's reader went away (`| head`): 128 + SIGPIPE, as a shell reports it
STOPPED = ("the work already finished is kept (checkpoints, finished cells); run the same "
           "command again (train: with --resume) to continue")
# The command modules in the order their commands are listed in `windscout --help`.
COMMAND_MODULES = (scenarios, learn, energy, flight, mission, experiments)


def _version(given: bool) -> None:
    if given:
        from windscout import __version__

        console.print(f"windscout {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _options(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True,
        help="Print the version and exit.")] = False) -> None:
    """windscout: energy-aware visual exploration with drones (wind, drag-based energy, a
    camera and detector, RL flight planning).

    Start with `windscout scenarios` (the presets) and `windscout demo` (a first look);
    `windscout COMMAND --help` says what a command does and writes, with an example. Exit
    codes: 0 done, 1 failed cells, 2 bad input (one line "error: ..."), 3-6 a flight fault
    (see `windscout fly --help`), 130 Ctrl-C, 141 output cut off by a closed pipe, 143
    SIGTERM.

    \b
    Example:
        windscout demo planar-5x5 --out runs/demo
    """


for _module in COMMAND_MODULES:
    _module.register(app)


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated


@contextmanager
def sigterm_raises() -> Iterator[None]:
    """SIGTERM raises `errors.Terminated` in the main thread while the block runs (the
    handler before it is put back after)."""
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run(argv: list[str] | None = None) -> int:
    """Run the CLI on `argv` (default: the process's arguments) and return the exit code:
    0 done, 1 failed cells, 2 bad input (one line on stderr: "error: ..."), 130 Ctrl-C,
    143 SIGTERM, 141 stdout closed by its reader (`windscout plan --help | head -1`: the rest
    of the output is dropped quietly); a command's own codes (`fly`: 3-6) pass through."""
    args = list(sys.argv[1:] if argv is None else argv)
    stdout = _stdout_file()
    try:
        code = _run(args, stdout)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return code
    except (BrokenPipeError, SystemExit) as exc:  # rich exits 1 on a closed pipe
        if not _pipe_closed(stdout):
            if isinstance(exc, SystemExit):
                raise
            return _error(f"{type(exc).__name__}: {exc}")
        return _drop_output()


def _run(args: list[str], stdout: tuple | None) -> int:
    command = teach(typer.main.get_command(app))
    try:
        with sigterm_raises():
            if _show_help(command, args):
                return 0
            _check_empty_values(args)
            with command.make_context("windscout", args) as ctx:
                command.invoke(ctx)
        return 0
    except typer.Exit as exc:
        return exc.exit_code
    except TyperException as exc:  # click's usage errors, one line instead of a usage box
        if type(exc).__name__ == "NoArgsIsHelpError":
            exc.show()
            return 0
        ctx = getattr(exc, "ctx", None)
        where = ctx.command_path if ctx is not None else "windscout"
        return _error(f"{exc.format_message()} (see `{where} --help`)")
    except BrokenPipeError:
        if _pipe_closed(stdout):
            return _drop_output()
        raise
    except (WindscoutError, OSError, UnicodeDecodeError) as exc:
        message = str(exc)
        if not isinstance(exc, WindscoutError):
            message = f"{type(exc).__name__}: {message}"
        return _error(message)
    except (KeyboardInterrupt, typer.Abort):
        return _error(f"interrupted (Ctrl-C); {STOPPED}", 130)
    except Terminated:
        return _error(f"terminated (SIGTERM); {STOPPED}", 143)


def _show_help(command: Any, args: list[str]) -> bool:
    """Print the help `args` ask for when they are command names then `--help` alone
    (`windscout plan --help`, `windscout fly agent --help`), and say whether they were. It is
    the help `--help`'s own callback prints, rendered without parsing: Typer's parse builds
    a value converter for every option of the command first (pydantic), which a help never
    uses (tests/test_help_render.py: the same text as the parsed path's, every command)."""
    if not args or args[-1] != "--help":
        return False
    ctx = command.context_class(command, info_name="windscout")
    for name in args[:-1]:
        sub = getattr(command, "commands", {}).get(name)
        if sub is None:
            return False
        command, ctx = sub, sub.context_class(sub, info_name=name, parent=ctx)
    typer.echo(ctx.get_help(), color=ctx.color)
    return True


def _stdout_file() -> tuple | None:
    """What stdout is (device, inode), None where it is no file (a test's StringIO)."""
    try:
        st = os.fstat(sys.stdout.fileno())
    except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
        return None
    return st.st_dev, st.st_ino


def _pipe_closed(before: tuple | None) -> bool:
    """Whether stdout's reader has gone: the pipe reports an error to poll, or rich has
    already pointed stdout at the null device (its answer to a closed pipe). A broken pipe
    elsewhere (a flight process, a socket) is not this."""
    if before is None:
        return False
    now = _stdout_file()
    null = os.stat(os.devnull)
    if now != before and now == (null.st_dev, null.st_ino):
        return True
    if not hasattr(select, "poll"):
        return True  # no way to ask (Windows): the error came from stdout, most likely
    poll = select.poll()
    poll.register(sys.stdout.fileno(), select.POLLOUT)
    return any(events & (select.POLLERR | select.POLLHUP) for _, events in poll.poll(0))


def _drop_output() -> int:
    """Point stdout at the null device, so what is left in its buffer does not raise again
    at exit ("Exception ignored ... BrokenPipeError"), and say nothing."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    return PIPE_CLOSED


def _error(message: str, code: int = 2) -> int:
    console.file.flush()
    sys.stderr.write(f"error: {' '.join(message.split())}\n")  # one line, never wrapped
    return code


def _check_empty_values(args: list[str]) -> None:
    """An option given an empty value (`--out ''`, `--json=`) is refused before parsing:
    an empty path would silently mean the current folder."""
    for n, arg in enumerate(args):
        if arg == "--":
            return
        name, eq, value = arg.partition("=")
        if not name.startswith("--"):
            continue
        if (eq and not value.strip()) or (not eq and n + 1 < len(args)
                                           and args[n + 1].strip() == ""
                                           and not args[n + 1]):
            raise WindscoutError(f"{name} '': an empty value; give one (see `windscout "
                                 "--help`)")


def main() -> None:
    sys.exit(run())


if __name__ == "__main__":
    main()
