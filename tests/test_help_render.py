"""Help that teaches (issue #27, Build item 5): `windscout --help` and the help of every
command and group under it, rendered as a user sees them, at 80 and at 200 columns.

The tree is walked, not listed: a new command is checked the day it is added. Each help has
no `<bool>` (a flag is `--x/--no-x`), no equation label (`eq:`), ends with one example that
parses through the command tree as written, and at 200 columns every line break of a
paragraph is the renderer's (the next word would not have fitted on the line): a docstring's
own line breaks never show. Plus: output cut off by a closed pipe ends quietly.
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import typer

from windscout.cli import app, run

ROOT = Path(__file__).resolve().parents[1]
FRAME = "│╭╮╰╯─"
TYPER_EXTRAS = ("[default:", "[required]", "[env var:")  # Typer's notes after an option's help


def _tree() -> list[tuple[list[str], object]]:
    """Every visible command and group as (its path under `windscout`, its click object)."""
    found = []

    def walk(command, path: list[str]) -> None:
        found.append((path, command))
        for name, sub in getattr(command, "commands", {}).items():
            if not sub.hidden:
                walk(sub, [*path, name])

    walk(typer.main.get_command(app), [])
    return found


COMMANDS = [path for path, _ in _tree()]
LEAVES = [path for path, command in _tree() if not hasattr(command, "commands")]


def _help(path: list[str], columns: int, monkeypatch) -> str:
    """`windscout PATH --help` as printed to a pipe COLUMNS wide (no colour)."""
    monkeypatch.setenv("COLUMNS", str(columns))
    for name in ("FORCE_COLOR", "PY_COLORS", "GITHUB_ACTIONS", "TERMINAL_WIDTH"):
        monkeypatch.delenv(name, raising=False)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run([*path, "--help"])
    assert code == 0 and err.getvalue() == "", (path, code, err.getvalue())
    return out.getvalue()


def _name(path: list[str]) -> str:
    return " ".join(["windscout", *path])


@pytest.mark.parametrize("columns", [80, 200])
@pytest.mark.parametrize("path", COMMANDS, ids=_name)
def test_help_has_no_type_on_flags_and_ends_with_an_example(path, columns, monkeypatch):
    text = _help(path, columns, monkeypatch)
    assert "<bool>" not in text
    assert f"Usage: {_name(path)}" in text
    words = " ".join(_description(text).split())
    assert re.search(r"Example: windscout \S+( \S+)*$", words), words[-300:]


@pytest.mark.parametrize("path", COMMANDS, ids=_name)
def test_a_help_alone_prints_what_the_parsed_help_prints(path, monkeypatch):
    """`windscout PATH --help` is rendered without parsing (root._show_help: Typer's parse
    builds every option's converter first); its text is the one `--help`'s own callback
    prints after a full parse (`--help` given twice is no help alone, so it is parsed)."""
    alone = _help(path, 120, monkeypatch)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run([*path, "--help", "--help"])
    assert code == 0 and out.getvalue() == alone and alone.strip()


def test_no_internal_labels_in_help(monkeypatch):
    """No equation label (eq:QQQ) reaches a reader, in any help (both widths print the same
    words); the `train` options' help is the training settings' descriptions
    (agents/fields.py), written in words."""
    leaks = {}
    for path in COMMANDS:
        for columns in (80, 200):
            text = _help(path, columns, monkeypatch)
            if "eq:" in text:
                leaks[_name(path)] = [line.strip(FRAME + " ") for line in text.splitlines()
                                      if "eq:" in line]
    assert not leaks, f"equation labels in help: {leaks}"


# ---------------------------------------------------------------------------------------------
# Paragraphs: at 200 columns a line break inside a paragraph is the renderer's


def _description(text: str) -> str:
    """The help's own text: what comes before the first panel, the usage line left out."""
    lines = []
    for line in text.splitlines():
        if line.startswith("╭"):
            break
        if not line.strip().startswith("Usage:"):
            lines.append(line)
    return "\n".join(lines)


def _literal(path: list[str]) -> list[str]:
    """The lines of `path`'s literal paragraphs as printed (click's `\\b` convention), from
    the help of the command and of its options: these keep their line breaks."""
    command = dict((tuple(p), c) for p, c in _tree())[tuple(path)]
    texts = [command.help or ""] + [getattr(p, "help", None) or ""
                                    for p in command.get_params(typer.Context(command))]
    kept = []
    for text in texts:
        for block in re.split(r"\n[ \t]*\n", text):
            lines = block.split("\n")
            if lines[0].strip() == "\b":
                kept += [line.strip() for line in lines[1:] if line.strip()]
    return kept


def _breaks(text: str, columns: int, literal: list[str]) -> tuple[list[str], int]:
    """The line breaks of `text` (help printed `columns` wide) inside a paragraph or a panel
    cell where the next word would have fitted on the line, and how many breaks were
    checked in all."""
    bad: list[str] = []
    checked = 0

    def kept(line: str) -> bool:
        return any(line.strip() and line.strip() in lit for lit in literal)

    def check(prev: str, nxt: str, width: int) -> None:
        nonlocal checked
        if kept(prev) or kept(nxt) or nxt.lstrip().startswith(TYPER_EXTRAS):
            return
        checked += 1
        word = nxt.split()[0]
        if len(prev.rstrip()) + 1 + len(word) <= width:
            bad.append(f"{prev.strip()!r} / {word!r}")

    lines = text.splitlines()
    panel: list[str] = []
    prev: str | None = None
    for line in lines:
        if line.startswith("╭"):
            panel = []
            prev = None
        elif line.startswith("╰"):
            _panel_breaks(panel, check)
        elif line.startswith("│"):
            panel.append(line)
        elif not line.strip():
            prev = None
        else:  # the help's own paragraphs: one space of padding each side
            if prev is not None:
                check(prev[1:], line[1:], columns - 2)
            prev = line
    return bad, checked


def _panel_breaks(panel: list[str], check) -> None:
    """A panel's rows: its columns are apart by two spaces or more (the table's padding), so
    a line holding one indented run of text without such a gap continues the last column's
    cell above it (an option's help, a command's description); that cell runs from where
    the continuation starts to the panel's padding."""
    inner = [line[1:-1] for line in panel]

    def indent(x: str) -> int:
        return len(x) - len(x.lstrip())

    cont = [n for n, x in enumerate(inner)
            if n and x.strip() and indent(x) > 1 and "  " not in x.strip()]
    if not cont:
        return
    start = min(indent(inner[n]) for n in cont)
    width = len(inner[0]) - 1 - start
    for n in cont:
        above, line = inner[n - 1], inner[n]
        assert indent(line) == start and above[start - 1] == " ", (above, line)
        check(above[start:], line[start:], width)


@pytest.mark.parametrize("path", COMMANDS, ids=_name)
def test_paragraphs_break_only_where_the_terminal_does(path, monkeypatch):
    text = _help(path, 200, monkeypatch)
    bad, _ = _breaks(text, 200, _literal(path))
    assert not bad, "\n".join(bad)


def test_the_paragraph_check_checks_something(monkeypatch):
    """Not vacuous: at 200 columns the helps have many wrapped lines to check, and a
    paragraph broken by hand is caught."""
    total = sum(_breaks(_help(p, 200, monkeypatch), 200, _literal(p))[1] for p in COMMANDS)
    assert total >= 30, total

    def box(*rows: str) -> str:  # a panel 40 columns wide, its help column at 6
        edge = "─" * 38
        return "\n".join([f"╭{edge}╮", *(f"│ {r:<36} │" for r in rows), f"╰{edge}╯"])

    wrapped = box("--x  A paragraph the renderer", "     wrapped, as the terminal",
                  "     needed.")
    assert not _breaks(wrapped, 40, [])[0]
    assert _breaks(box("--x  A paragraph broken", "     by hand.", "--y  Another."), 40, [])[0]
    assert _breaks(" Train a tabular planner\n (Q-learning) and more.\n", 200, [])[0]


# ---------------------------------------------------------------------------------------------
# Examples: every one parses through the command tree as written


def _example(path: list[str], monkeypatch) -> list[str]:
    """The example command line that ends `path`'s help at 200 columns (its lines joined
    where one ends in a backslash, as a shell joins them), as argv."""
    shown = [line.rstrip() for line in _description(_help(path, 200, monkeypatch)).splitlines()
             if line.strip()]
    first = max(n for n, line in enumerate(shown) if line.strip() == "Example:") + 1
    assert all(len(line) < 80 for line in shown[first:]), shown  # unwrapped at 80 columns
    command = [line.strip() for line in shown[first:]]
    assert all(line.endswith(" \\") for line in command[:-1]), command
    return shlex.split(" ".join(line.removesuffix("\\") for line in command))


@functools.cache
def _examples() -> dict[tuple[str, ...], list[str]]:
    """Every command's example, by its path."""
    with pytest.MonkeyPatch.context() as mp:
        return {tuple(path): _example(path, mp) for path in COMMANDS}


def _parse(argv: list[str]):
    """`argv` (windscout ...) through the click tree with every check a run makes before
    the command's body (option names, types, required values): the leaf's context."""
    assert argv[0] == "windscout"
    command, args, ctx = typer.main.get_command(app), argv[1:], None
    name = "windscout"
    while hasattr(command, "commands"):
        ctx = command.make_context(name, list(args), parent=ctx)
        name, args = args[0], ctx.args
        command = command.commands[name]
    return command.make_context(name, list(args), parent=ctx)


OUTPUTS = ("out", "json_", "json_file", "png", "readme")  # what a command writes


@pytest.mark.parametrize("path", COMMANDS, ids=_name)
def test_each_example_parses_and_reads_what_exists(path, monkeypatch):
    """The example runs the command it documents, its options are the command's, and what
    it reads is in the checkout or written by another command's example (e.g. `evaluate
    runs/q` reads what `train`'s example writes)."""
    monkeypatch.chdir(ROOT)
    argv = _examples()[tuple(path)]
    assert argv[1:1 + len(path)] == path, argv  # a group's example runs one of its commands
    ctx = _parse(argv)
    written = set()
    for other in _examples().values():
        params = _parse(other).params
        written |= {Path(params[k]) for k in OUTPUTS if params.get(k) is not None}
    for key, value in ctx.params.items():
        values = value if isinstance(value, (list, tuple)) else [value]
        for v in values:
            if isinstance(v, Path) and key not in OUTPUTS:
                assert v.exists() or v in written or any(w in v.parents for w in written), (
                    f"{_name(path)}'s example reads {v}, which no example writes")


def test_every_flag_is_a_pair():
    """A bool option is `--x/--no-x` (or another pair, like --split/--as-written); only the
    actions --help and --version are one name."""
    for path, command in _tree():
        for param in command.get_params(typer.Context(command)):
            if getattr(param, "is_flag", False) and param.name not in ("help", "version"):
                assert param.secondary_opts, (_name(path), param.opts)


def test_options_with_fixed_values_list_them(monkeypatch):
    """Each option that takes one of a fixed set of values lists the set its checker takes."""
    from windscout.agents.fields import TIES
    from windscout.cli.common import choices
    from windscout.energy.readers import FORMATS
    from windscout.mission.decompose import LANE_MODES
    from windscout.mission.plan import PLANNERS

    metavars = {(tuple(p), param.name): param.metavar for p, c in _tree()
                for param in getattr(c, "params", [])}
    assert metavars[("evaluate",), "ties"] == choices(TIES)
    assert metavars[("plan",), "planner"] == choices(PLANNERS)
    assert metavars[("plan",), "lanes"] == choices(LANE_MODES)
    for sub in ("fit", "check"):
        assert metavars[("energy", sub), "fmt"] == choices(FORMATS)


# ---------------------------------------------------------------------------------------------
# A closed pipe: `windscout plan --help | head -1` ends quietly


def _piped(args: list[str], lines: int, columns: int = 80) -> subprocess.CompletedProcess:
    """`windscout ARGS | head -LINES`: the reader takes LINES lines, then closes the pipe."""
    env = {**os.environ, "COLUMNS": str(columns), "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "windscout", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, cwd=ROOT)
    head = [proc.stdout.readline() for _ in range(lines)]
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    return subprocess.CompletedProcess(args, proc.returncode, b"".join(head).decode(), err)


def test_a_closed_pipe_ends_quietly():
    """The reader closes after one line, the help still being written (4000 columns: more
    than a pipe holds), or before the command wrote anything: no traceback, no error line,
    no "Exception ignored" at exit; exit code 141 (root.PIPE_CLOSED, as a shell reports a
    command SIGPIPE stopped)."""
    from windscout.cli.root import PIPE_CLOSED

    for args, lines, columns in ((["plan", "--help"], 1, 4000), (["--help"], 1, 4000),
                                 (["show", "exploration-630"], 0, 80)):
        result = _piped(args, lines, columns)
        assert result.stderr == "", (args, result.stderr)
        assert result.returncode == PIPE_CLOSED, (args, result.returncode)


def test_a_broken_pipe_elsewhere_is_still_an_error(monkeypatch, capsys):
    """A BrokenPipeError that is not stdout's (a flight process, a socket) is reported."""
    from windscout.cli import scenarios

    def broken(*_):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(scenarios, "scenario_from_cli", broken)
    assert run(["show", "planar-5x5"]) == 2
    assert capsys.readouterr().err.startswith("error: BrokenPipeError")
