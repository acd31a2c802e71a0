"""`windscout ARGS` run inside the test process: the same `windscout.cli.main` a shell runs,
with its exit code, stdout and stderr, but without a new interpreter importing numpy, numba
and matplotlib for every case (a few seconds each). Use a subprocess where the test is about
the process itself (signals, kill -9, a clean interpreter)."""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys
import traceback

import pytest

from windscout.cli import main


def cli(*args: str) -> subprocess.CompletedProcess:
    """Run the CLI in-process; an exception `main` lets through is exit code 1 with its
    traceback on stderr, as the interpreter would print it."""
    out, err = io.StringIO(), io.StringIO()
    code = 0
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        mp.setattr(sys, "argv", ["windscout", *args])
        try:
            main()
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except Exception:  # what a shell would see: a traceback and exit 1
            traceback.print_exc(file=err)
            code = 1
    return subprocess.CompletedProcess(["windscout", *args], code, out.getvalue(),
                                       err.getvalue())


def table_rows(output: str) -> list[dict[str, str]]:
    """The rows of the first rich table in `output` as {header: cell} (a table printed wide
    enough that no cell wraps: one line per row)."""
    lines = output.splitlines()
    head = next(n for n, line in enumerate(lines) if line.lstrip().startswith("┃"))
    header = [c.strip() for c in lines[head].strip().strip("┃").split("┃")]
    rows = []
    for line in lines[head + 1:]:
        text = line.strip()
        if text.startswith("└"):
            break
        if text.startswith("│"):
            cells = [c.strip() for c in text.strip("│").split("│")]
            rows.append(dict(zip(header, cells, strict=True)))
    return rows
