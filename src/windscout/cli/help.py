"""How `windscout` help reads: one pass over the command tree Typer builds (`teach`, called
by `root.run` for every run and by `fly`'s old spellings), so every command, group and
option renders the same way, at any terminal width.

- A paragraph (text between blank lines) is reflowed: its line breaks become spaces and the
  terminal's width alone decides where lines break. Typer's rich help would keep every line
  break of a docstring after its first paragraph, breaking sentences in a wide terminal.
- A literal paragraph is kept as written, line by line with its indentation: one whose first
  line is `\\b` alone (click's convention), e.g. an example's command line or a table.
- A flag (`--resume/--no-resume`, `--help`) shows no type (Typer would print `<bool>`); an
  option with a fixed set of values lists them in its metavar (`common.choices`).

Every command's help ends with one example, a literal paragraph of two lines, which
tests/test_help_render.py parses through this tree (so a renamed option fails it):

    \\b
    Example:
        windscout plan src/windscout/data/fields/example.geojson --wind 8@250 --out runs/m
"""

from __future__ import annotations

import inspect
import re
from typing import Any

LITERAL = "\b"  # click's marker of a paragraph kept as written
EXAMPLE = "Example:"  # the first line of the literal paragraph that ends a command's help
_BLANK_LINES = re.compile(r"\n[ \t]*\n")


def reflow(text: str) -> str:
    """`text` as Typer's rich help should get it: each paragraph on one line, paragraphs
    apart by a blank line; a literal paragraph's lines each start with the marker, so the
    dedent Typer applies to the text after the first paragraph cannot shift them (rich
    drops the control character when it prints)."""
    paragraphs = []
    for block in _BLANK_LINES.split(inspect.cleandoc(text)):
        lines = block.split("\n")
        if lines[0].strip() == LITERAL:
            paragraphs.append("\n".join(LITERAL + line.rstrip() for line in lines[1:]))
        else:
            paragraphs.append(" ".join(line.strip() for line in lines if line.strip()))
    return "\n\n".join(p for p in paragraphs if p)


def example(text: str | None) -> str | None:
    """The command line of the example that ends a help text (None: it ends otherwise)."""
    last = _BLANK_LINES.split(inspect.cleandoc(text or ""))[-1].split("\n")
    if len(last) == 3 and last[0].strip() == LITERAL and last[1].strip() == EXAMPLE:
        return last[2].strip()
    return None


def _no_type(ctx: Any) -> None:
    return None


def teach(command: Any) -> Any:
    """`command` (Typer's click command or group) and everything under it made to render
    as this module says; returns it. Cheap: it touches strings and attributes only."""
    import typer

    if command.help:
        command.help = reflow(command.help)
    ctx = typer.Context(command)
    for param in command.get_params(ctx):  # the --help option too (made on first call)
        if getattr(param, "help", None):
            param.help = reflow(param.help)
        if getattr(param, "is_flag", False):
            param.display_type_rich = _no_type  # `--x/--no-x` says it all
    for sub in getattr(command, "commands", {}).values():
        teach(sub)
    return command
