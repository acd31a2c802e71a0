"""How `windscout` help reads: `teach` hooks every command of the tree Typer builds (called
by `root.run` for every run, and by `fly`'s old spellings), so every command, group and
option renders its help the same way, at any terminal width.

- A paragraph (text between blank lines) is reflowed: its line breaks become spaces and the
  terminal's width alone decides where lines break. Typer's rich help would keep every line
  break of a docstring after its first paragraph, breaking sentences in a wide terminal.
- A literal paragraph is kept as written, line by line with its indentation: one whose first
  line is `\\b` alone (click's convention), e.g. an example's command line or a table.
- A flag (`--resume/--no-resume`, `--help`) shows no type (Typer would print `<bool>`); an
  option with a fixed set of values lists them in its metavar (`common.choices`).

Every command's help ends with one example, a literal paragraph: "Example:" and a command
line (a line ending in a backslash goes on, as in a shell; each fits in 80 columns), which
tests/test_help_render.py parses through this tree (so a renamed option fails it):

    \\b
    Example:
        windscout plan src/windscout/data/fields/example.geojson --wind 8@250 \\
            --out runs/mission
"""

from __future__ import annotations

import inspect
import re
from typing import Any

LITERAL = "\b"  # click's marker of a paragraph kept as written
_BLANK_LINES = re.compile(r"\n[ \t]*\n")


def reflow(text: str) -> str:
    """`text` as Typer's rich help should get it: each paragraph on one line, paragraphs
    apart by a blank line; a literal paragraph's lines each start with the marker, so the
    dedent Typer applies to the text after the first paragraph cannot shift them (rich
    drops the control character when it prints). Reflowing twice changes nothing."""
    paragraphs = []
    for block in _BLANK_LINES.split(inspect.cleandoc(text)):
        lines = block.split("\n")
        if all(line.startswith(LITERAL) for line in lines):  # reflowed already
            paragraphs.append(block)
        elif lines[0].strip() == LITERAL:
            paragraphs.append("\n".join(LITERAL + line.rstrip() for line in lines[1:]))
        else:
            paragraphs.append(" ".join(line.strip() for line in lines if line.strip()))
    return "\n\n".join(p for p in paragraphs if p)


def teach(command: Any) -> Any:
    """`command` (Typer's click command or group) and every command under it made to render
    their help as this module says; returns it. Costs nothing until a help is rendered:
    each command's `format_help` first reflows what that one help shows."""
    command.format_help = _taught(command, command.format_help)
    for sub in getattr(command, "commands", {}).values():
        teach(sub)
    return command


def _taught(command: Any, render: Any) -> Any:
    def format_help(ctx: Any, formatter: Any) -> None:
        for shown in (command, *getattr(command, "commands", {}).values()):
            if shown.help:  # a group lists its commands' first paragraphs
                shown.help = reflow(shown.help)
        for param in command.get_params(ctx):  # the --help option too
            if getattr(param, "help", None):
                param.help = reflow(param.help)
            if getattr(param, "is_flag", False):
                param.display_type_rich = _no_type  # `--x/--no-x` says it all
        return render(ctx, formatter)

    return format_help


def _no_type(ctx: Any) -> None:
    return None
