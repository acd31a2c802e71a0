"""Reading and writing windscout's YAML, hardened: what a scenario or experiment file may be.

`parse_yaml` reads a text with PyYAML's safe loader (libyaml's where installed) and refuses,
with a one-line `ConfigError` naming the source, where and why, what windscout does not read:
more than MAX_YAML_BYTES, malformed YAML, a Python tag (never constructed), a key given twice,
nesting deeper than MAX_YAML_DEPTH, or more than MAX_YAML_VALUES values once aliases are
expanded (an "alias bomb"), all checked before anything is constructed. `read_text_file`
size-checks a file before reading it; `read_yaml` wants a mapping of sections.

`preset_names` and `scenario_source` find a scenario (a preset shipped in
`windscout/scenarios/` or a path); `scenario_to_yaml` writes a resolved `ScenarioConfig`
back, in the text cell ids hash.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from windscout.config.presets import preset_file, preset_names
from windscout.config.schema import ScenarioConfig
from windscout.errors import ConfigError

# What a YAML input may be, checked while it is read (before any of it is used): its size,
# how deep it nests, and how many values it holds once its aliases are expanded (an "alias
# bomb" of nine nested aliases is 10^9 values from a few hundred bytes). Scenario and
# experiment files are a few kB; these are far above that and far below trouble.
MAX_YAML_BYTES = 100_000
MAX_YAML_DEPTH = 64
MAX_YAML_VALUES = 100_000


class _Refused(yaml.MarkedYAMLError):
    """A YAML input windscout does not read (too deep, too many values, a key twice)."""


class _StrictLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """PyYAML's safe loader (libyaml's where PyYAML has it; no Python tag is ever
    constructed) that also refuses a key given twice in one mapping."""

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: dict[tuple[str, str], Any] = {}
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
                    continue
                key = (key_node.tag, key_node.value)
                if key in seen:
                    raise _Refused(problem=f"the key {key_node.value!r} is given twice (first "
                                   f"at line {seen[key].start_mark.line + 1}); give each key once",
                                   problem_mark=key_node.start_mark)
                seen[key] = key_node
        return super().construct_mapping(node, deep)


def _check_graph(root: Any) -> None:
    """Refuse a node graph nested deeper than MAX_YAML_DEPTH or holding more than
    MAX_YAML_VALUES values with every alias expanded (counted memoised per node, so an
    alias bomb is counted without being expanded)."""
    sizes: dict[int, int] = {}

    def size(node: Any, depth: int) -> int:
        if depth > MAX_YAML_DEPTH:
            raise _Refused(problem=f"nested more than {MAX_YAML_DEPTH} levels deep",
                           problem_mark=node.start_mark)
        if id(node) not in sizes:
            if isinstance(node, yaml.SequenceNode):
                total = 1 + sum(size(n, depth + 1) for n in node.value)
            elif isinstance(node, yaml.MappingNode):
                total = 1 + sum(size(k, depth + 1) + size(v, depth + 1) for k, v in node.value)
            else:
                total = 1
            sizes[id(node)] = min(total, MAX_YAML_VALUES + 1)
        return sizes[id(node)]

    if size(root, 1) > MAX_YAML_VALUES:
        raise _Refused(problem=f"more than {MAX_YAML_VALUES:,} values once its aliases are "
                       "expanded", problem_mark=root.start_mark)


def _check_flow_depth(text: str, source: str) -> None:
    """Refuse flow collections (`[`, `{`) nested deeper than MAX_YAML_DEPTH before PyYAML
    sees them: its scanner looks ahead over a whole run of openers, in time quadratic in
    their number (100 000 `[` take seconds before the composer's own depth check)."""
    depth, quote, line = 0, "", 1
    comment = False
    previous = "\n"
    for char in text:
        if char == "\n":
            line += 1
            comment = False
        elif comment:
            pass
        elif quote:
            if char == quote:
                quote = ""
        elif char in "'\"":
            quote = char
        elif char == "#" and previous in " \t\n":
            comment = True
        elif char in "[{":
            depth += 1
            if depth > MAX_YAML_DEPTH:
                raise ConfigError(f"{source} at line {line}: nested more than "
                                  f"{MAX_YAML_DEPTH} levels deep")
        elif char in "]}":
            depth = max(0, depth - 1)
        previous = char


def parse_yaml(text: str, source: str) -> Any:
    """The value of a YAML text, or a one-line `ConfigError` naming `source`, where and why:
    more than MAX_YAML_BYTES, malformed, a Python tag (never constructed), a key given
    twice, nested more than MAX_YAML_DEPTH levels, or more than MAX_YAML_VALUES values after
    alias expansion (all checked before anything is constructed)."""
    if len(text) > MAX_YAML_BYTES:
        raise ConfigError(f"{source}: {len(text):,} characters is more than the "
                          f"{MAX_YAML_BYTES:,} a windscout YAML may have")
    _check_flow_depth(text, source)
    loader = None
    try:
        loader = _StrictLoader(text)  # its reader refuses control characters at once
        node = loader.get_single_node()
        if node is not None:
            _check_graph(node)
        return None if node is None else loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "not valid YAML"
        if isinstance(exc, _Refused):
            raise ConfigError(f"{source}{where}: {problem}") from None
        if "constructor for the tag" in problem:
            problem = f"{problem}; windscout reads plain YAML, without tags"
        raise ConfigError(f"{source}: malformed YAML{where}: {problem}") from None
    finally:
        if loader is not None:
            loader.dispose()


def read_text_file(path: Path, what: str) -> str:
    """The UTF-8 text of a YAML input file `path`, size-checked before it is read."""
    size = path.stat().st_size
    if size > MAX_YAML_BYTES:
        raise ConfigError(f"{what} {path} is {size:,} bytes, more than the "
                          f"{MAX_YAML_BYTES:,} a windscout YAML may have")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {path} is not UTF-8 text (byte {exc.start}); give a YAML "
                          "file") from None


def read_yaml(text: str, source: str) -> dict[str, Any]:
    """The top-level mapping of a YAML text (`parse_yaml`), or a one-line `ConfigError`:
    empty, or not a mapping of sections."""
    data = parse_yaml(text, source)
    if data is None:
        raise ConfigError(f"{source} is empty; give the sections to change (see `windscout "
                          "show planar-5x5`) or name a preset (`windscout scenarios`)")
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: the top level must be a mapping of sections, got "
                          f"{type(data).__name__}")
    return data


def scenario_source(name_or_path: str | Path) -> tuple[dict[str, Any], str]:
    """The raw mapping of a preset name or a YAML path, and a label of where it came from."""
    text_name = str(name_or_path)
    if text_name in preset_names():
        return read_yaml(preset_file(text_name).read_text(), f"preset {text_name}"), text_name
    path = Path(text_name)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise ConfigError(f"scenario file {text_name} does not exist")
        return read_yaml(read_text_file(path, "scenario file"), text_name), text_name
    raise ConfigError(
        f"unknown scenario '{text_name}'; presets: {', '.join(preset_names())} "
        f"(or give a path to a .yaml file)"
    )


def scenario_to_yaml(cfg: ScenarioConfig) -> str:
    """The resolved config as YAML (lists, not tuples), loadable again by `load_scenario`;
    the goal keys the layout does not read are left out (`check_effective`)."""
    data = cfg.model_dump()
    if cfg.goals.layout == "fixed":
        del data["goals"]["count"]  # the others a fixed layout does not read are null
    # libyaml's emitter where there is one: the same text (the cell ids hash it, and a test
    # holds them equal) in a quarter of the time; a run resolves a hundred scenarios
    return yaml.dump(_plain(data), Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper),
                     sort_keys=False)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and math.isfinite(value) and value == int(value):
        return float(value)
    return value
