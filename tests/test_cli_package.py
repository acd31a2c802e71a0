"""The shape of the command line (issue #25, item 4): a `cli/` package of one module per
command group, no `cli_*.py` left at the package top, no private name imported across the
CLI's files, services that never import the CLI, one SIGTERM handler, and `fly`'s three
subcommands with the old spellings still running, after a one-line warning, for one release.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.cli_run import cli

SRC = Path(__file__).parents[1] / "src" / "windscout"
CLI = SRC / "cli"
SERVICES = (SRC / "flight" / "run.py", SRC / "mission" / "service.py")


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), str(path))


def _windscout_imports(path: Path):
    """(line, module, name) of every `from windscout... import name` in `path` (at any depth:
    the CLI imports lazily inside its commands)."""
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("windscout"):
            for alias in node.names:
                yield node.lineno, node.module, alias.name


def test_no_cli_module_is_left_at_the_package_top():
    assert sorted(p.name for p in SRC.glob("cli*.py")) == []
    assert {p.stem for p in CLI.glob("*.py")} >= {"root", "common", "scenarios", "learn",
                                                  "experiments", "mission", "energy",
                                                  "flight"}


@pytest.mark.parametrize("path", [*sorted(CLI.glob("*.py")), *SERVICES],
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_private_name_is_imported_across_the_cli_files(path):
    private = [f"{path.name}:{line}: {name} from {module}"
               for line, module, name in _windscout_imports(path)
               if name.startswith("_") and not name.startswith("__")]
    assert private == []


def test_services_never_import_the_cli():
    for path in SRC.rglob("*.py"):
        if CLI in path.parents or path.name == "__main__.py":
            continue
        for node in ast.walk(_tree(path)):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n == "windscout.cli" or n.startswith("windscout.cli.")
                           for n in names), f"{path.relative_to(SRC)}:{node.lineno}"


def _sigterm_handlers() -> list[str]:
    """Where under src/ a handler is installed for SIGTERM: every `signal.signal(SIGTERM, X)`
    whose X is not SIG_DFL or SIG_IGN (a forked child's reset to the default installs no
    handler), as 'file:function'."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        tree = _tree(path)
        for func in ast.walk(tree):
            if not isinstance(func, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for call in ast.walk(func):
                if not (isinstance(call, ast.Call) and ast.unparse(call.func) == "signal.signal"
                        and call.args and ast.unparse(call.args[0]).endswith("SIGTERM")):
                    continue
                handler = ast.unparse(call.args[1])
                if not handler.endswith(("SIG_DFL", "SIG_IGN")):
                    found.append(f"{path.relative_to(SRC)}:{func.name}")
    return sorted(set(found))


def test_one_sigterm_handler_for_every_command():
    """SIGTERM becomes `errors.Terminated` in one place, around every command (fly too:
    `flight.run` catches that exception, and installs nothing of its own)."""
    assert _sigterm_handlers() == ["cli/root.py:sigterm_raises"]
    root = (CLI / "root.py").read_text()
    assert root.count("signal.signal(signal.SIGTERM, _raise_terminated)") == 1
    assert "with sigterm_raises():" in root


@pytest.mark.parametrize("sub, words", [
    ("agent", ("--agent", "Normalised wind level w/Wmax", "fly recover --out OUT")),
    ("mission", ("--field", "SPEED@FROM", "as for `plan`", "--max-legs")),
    ("recover", ("--out", "OUT.journal.jsonl")),
])
def test_the_fly_subcommands_have_their_own_help(sub, words):
    result = cli("fly", sub, "--help")
    assert result.returncode == 0 and result.stderr == "", result.stderr
    text = " ".join(result.stdout.translate({ord(c): " " for c in "│╭╮╰╯─"}).split())
    assert f"Usage: windscout fly {sub}" in text
    for word in words:
        assert word in text, word
    group = cli("fly", "--help")
    assert group.returncode == 0 and all(s in group.stdout for s in ("agent", "mission",
                                                                     "recover"))


OLD_SPELLINGS = {  # an old spelling, the subcommand the warning names, the error it then gives
    "agent": (["fly", "planar-5x5", "--out", "f"], "`windscout fly agent SCENARIO --agent RUN`",
              "give SCENARIO and --agent RUN"),
    "mission": (["fly", "--mission", "m", "--wind", "6@250", "--out", "f"],
                "`windscout fly mission DIR`", "--mission needs --field"),
    "recover": (["fly", "--recover", "--out", "f"], "`windscout fly recover --out DIR`",
                "no flight journal at"),
    "options first": (["fly", "--out", "f", "--agent", "a"],
                      "`windscout fly agent SCENARIO --agent RUN`",
                      "give SCENARIO and --agent RUN"),
}


@pytest.mark.parametrize("case", OLD_SPELLINGS)
def test_the_old_spellings_still_run_and_warn_in_one_line(case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args, new, error = OLD_SPELLINGS[case]
    result = cli(*args)
    warning, message = result.stderr.splitlines()
    assert result.returncode == 2
    assert warning.startswith("warning: `windscout fly ") and "is deprecated" in warning
    assert f"use {new}" in warning
    assert message.startswith("error: ") and error in message, message
    assert list(tmp_path.iterdir()) == []


def test_the_new_spellings_do_not_warn(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for args in (["fly", "agent", "planar-5x5", "--agent", "nowhere", "--out", "f"],
                 ["fly", "recover", "--out", "f"]):
        result = cli(*args)
        assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
        assert result.stderr.startswith("error: ") and "warning" not in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_fly_agent_takes_a_level_and_fly_mission_a_forecast(tmp_path, monkeypatch):
    """One meaning of --wind per subcommand: a level, as in evaluate; S@D, as in plan."""
    monkeypatch.chdir(tmp_path)
    level = cli("fly", "agent", "planar-5x5", "--agent", "a", "--wind", "6@250", "--out", "f")
    assert level.returncode == 2 and "Invalid value for '--wind'" in level.stderr
    far = cli("fly", "agent", "planar-5x5", "--agent", "a", "--wind", "50", "--out", "f")
    assert far.returncode == 2 and "--wind 50.0: give a normalised level" in far.stderr
    forecast = cli("fly", "mission", "m", "--field", "f.geojson", "--wind", "1", "--out", "f")
    assert forecast.returncode == 2 and "--wind '1': expected SPEED@FROM" in forecast.stderr
    assert list(tmp_path.iterdir()) == []
