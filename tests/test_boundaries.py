"""No private name crosses a module boundary under src/windscout (issue #25, Build item 7).

A name with a leading underscore (not a dunder) is its module's own: another module may not
import it (`from windscout.a import _x`, `from . import _x`), nor read it as an attribute of
an imported windscout module (`mod._x`, `getattr(mod, "_x")`), nor import from a private
module (`windscout.viz._pyplot`) outside the package that holds it. What is shared gets a
public name where its users are. The scan reads the source (AST), it imports nothing.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "windscout"



def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _module_of(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_module(dotted: str) -> bool:
    """Whether `dotted` names a windscout module or package (a file of the tree)."""
    base = SRC.joinpath(*dotted.split("."))
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def _source(node: ast.ImportFrom, path: Path) -> str:
    """The absolute module an `from ... import` reads from (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    package = _module_of(path).split(".")
    if path.name != "__init__.py":
        package.pop()
    package = package[:len(package) - (node.level - 1)]
    return ".".join(package + ([node.module] if node.module else []))


def _private_module_outside(source: str, importer: str) -> bool:
    """Whether `source` has a private module in its path that `importer` is not inside."""
    parts = source.split(".")
    for i, part in enumerate(parts):
        if _private(part) and not (importer + ".").startswith(".".join(parts[:i]) + "."):
            return True
    return False


def crossings(path: Path) -> set[str]:
    """The private names `path` reaches in other windscout modules, as "module.name"."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    importer = _module_of(path)
    found: set[str] = set()
    modules: dict[str, str] = {}  # local name -> the windscout module it is bound to
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            source = _source(node, path)
            if source.split(".")[0] != "windscout":
                continue
            for alias in node.names:
                if _private(alias.name) or _private_module_outside(source, importer):
                    found.add(f"{source}.{alias.name}")
                if _is_module(f"{source}.{alias.name}"):
                    modules[alias.asname or alias.name] = f"{source}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] != "windscout":
                    continue
                if _private_module_outside(alias.name, importer):
                    found.add(alias.name)
                if alias.asname:
                    modules[alias.asname] = alias.name
                else:
                    modules["windscout"] = "windscout"
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            target = _dotted(node.value, modules)
            if target is not None:
                found.add(f"{target}.{node.attr}")
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id == "getattr" and len(node.args) >= 2
              and isinstance(node.args[1], ast.Constant) and isinstance(node.args[1].value, str)
              and _private(node.args[1].value)):
            target = _dotted(node.args[0], modules)
            if target is not None:
                found.add(f"{target}.{node.args[1].value}")
    return found


def _dotted(node: ast.expr, modules: dict[str, str]) -> str | None:
    """The windscout module an expression names (`mod`, `windscout.a.b`), else None."""
    chain = []
    while isinstance(node, ast.Attribute):
        chain.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name) or node.id not in modules:
        return None
    dotted = ".".join([modules[node.id], *reversed(chain)])
    return dotted if _is_module(dotted) else None


def all_crossings() -> set[tuple[str, str]]:
    return {(path.relative_to(PACKAGE).as_posix(), name)
            for path in sorted(PACKAGE.rglob("*.py")) for name in crossings(path)}


def test_no_private_name_crosses_a_module_boundary():
    new = all_crossings()
    assert not new, ("private names used across modules; give each a public name where its "
                     "users are: " + ", ".join(f"{f}: {n}" for f, n in sorted(new)))


@pytest.mark.parametrize("code, found", [
    ("from windscout.mission.field import _polygons", {"windscout.mission.field._polygons"}),
    ("from windscout.vision import render as r\nx = r._BOX_SIGN",
     {"windscout.vision.render._BOX_SIGN"}),
    ("import windscout.vision.render\nx = windscout.vision.render._BOX_SIGN",
     {"windscout.vision.render._BOX_SIGN"}),
    ("import windscout.vision.detect as d\nx = getattr(d, '_MAX_BANDS')",
     {"windscout.vision.detect._MAX_BANDS"}),
    ("from . import _helper", {"windscout.mission._helper"}),
    ("from .field import _polygons", {"windscout.mission.field._polygons"}),
    ("from windscout.viz._pyplot import pyplot", {"windscout.viz._pyplot.pyplot"}),
    # allowed: public names, dunders, private attributes of objects, other packages' names
    ("from windscout.mission.field import polygons_of\nfrom windscout import __version__",
     set()),
    ("from windscout.mission import field\nx = field.Field._cache\ny = obj._x", set()),
    ("from numpy import _core\nimport os\nos._exit", set()),
])
def test_the_scan_finds_each_kind_of_crossing(tmp_path, monkeypatch, code, found):
    root = tmp_path / "src"
    monkeypatch.setitem(globals(), "SRC", root)  # a small tree of the modules named
    for module in ("vision/render", "vision/detect", "mission/field", "viz/_pyplot"):
        file = root / "windscout" / f"{module}.py"
        file.parent.mkdir(parents=True, exist_ok=True)
        file.write_text("")
        (file.parent / "__init__.py").write_text("")
    (root / "windscout" / "__init__.py").write_text("")
    probe = root / "windscout" / "mission" / "probe.py"
    probe.write_text(code + "\n")
    assert crossings(probe) == found
