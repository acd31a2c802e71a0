"""The README a newcomer reads: short, and its block of every command runs as written.

`benchmarks/bench_readme.py` runs the block from a fresh clone and times it; these tests keep
it from rotting between those runs: every line parses through the real click tree (option
names, types, required values, choices), every command and subcommand windscout has appears
in it, and the links point at files that exist."""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

import typer

from windscout.cli import app

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_readme import block_lines  # noqa: E402

MAX_LINES = 250


def _argvs() -> list[list[str]]:
    """Each `windscout ...` invocation of the block (a line may chain several with & or ;)."""
    out = []
    for command, _ in block_lines(README):
        for part in re.split(r"\s*(?:&|;)\s*", command):
            words = shlex.split(part)
            if words and words[0] == "windscout":
                out.append(words)
    return out


def _parse(argv: list[str]):
    """`argv` through the click tree with every check a run makes before the command's body:
    the leaf command's path and context."""
    command, args, ctx, name, path = typer.main.get_command(app), argv[1:], None, "windscout", []
    while hasattr(command, "commands") and args and not args[0].startswith("-"):
        ctx = command.make_context(name, list(args), parent=ctx)
        name, args = args[0], ctx.args
        command = command.commands[name]
        path.append(name)
    return path, command.make_context(name, list(args), parent=ctx)


def _every_command() -> set[tuple[str, ...]]:
    root, out = typer.main.get_command(app), set()
    for name, command in root.commands.items():
        subs = getattr(command, "commands", None)
        out |= {(name, sub) for sub in subs} if subs else {(name,)}
    return out


def test_the_readme_is_short():
    assert len(README.read_text().splitlines()) <= MAX_LINES


def test_every_line_of_the_block_parses():
    argvs = _argvs()
    assert len(argvs) >= 20
    for argv in argvs:
        if argv[1:] == ["--version"]:
            continue
        _parse(argv)  # a wrong option, value or command raises here


def test_the_block_lists_every_command():
    listed = {tuple(_parse(argv)[0]) for argv in _argvs() if argv[1:] != ["--version"]}
    missing = _every_command() - listed
    assert not missing, f"commands the README's block does not run: {sorted(missing)}"


def test_the_links_point_at_files():
    text = README.read_text()
    links = re.findall(r"\]\(([^)#]+)\)", text)
    assert links and all((ROOT / link).exists() for link in links), links


def test_no_issue_numbers_in_the_readme():
    assert not re.search(r"(?i)issue #?\d+|#\d+\b", README.read_text())
