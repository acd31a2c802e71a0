"""physics/frames.py: the wind's conventions round-trip (grid level <-> vector <-> S@D), give
the floats the callers computed before they called it, and are the only place the callers
convert a wind: the seven modules that used to write the trigonometry out hold none."""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import windscout
from windscout.config import WindConfig
from windscout.errors import WindscoutError
from windscout.mission.wind import parse_wind
from windscout.physics.frames import (
    format_speed_at,
    grid_direction_deg,
    grid_from_vector,
    grid_turn,
    level_unit,
    met_from_vector,
    parse_speed_at,
    units_from_angles,
    vector_from_level,
    vector_from_met,
    vectors_from_met,
    wind_axis_deg,
)
from windscout.physics.wind import wind_vector

SRC = Path(windscout.__file__).parent
# The modules that convert winds between the grid's and the forecast's conventions (#25).
CONVERTERS = ("physics/wind.py", "viz/maps.py", "mission/wind.py", "mission/agent_plan.py",
              "flight/mission_fly.py", "mission/sweep.py", "mission/sorties.py")
TRIG = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "arcsin", "arccos", "arctan",
        "arctan2", "radians", "degrees", "deg2rad", "rad2deg", "hypot"}
WINDY = re.compile(r"wind|toward|direction|from_deg|turn|gust", re.IGNORECASE)
RE_CALLS = {"compile", "match", "fullmatch", "search", "findall", "finditer", "split", "sub"}
STR_CALLS = {"split", "rsplit", "partition", "rpartition", "index", "rindex", "find", "rfind"}

levels = st.floats(-1.0, 1.0, allow_nan=False)
max_speeds = st.floats(0.1, 40.0)
angles = st.floats(0.0, 360.0, exclude_max=True)
speeds = st.floats(0.0, 40.0)


def close_deg(a: float, b: float, tol: float = 1e-6) -> bool:
    return abs((a - b + 180.0) % 360.0 - 180.0) < tol


# -- round trips -------------------------------------------------------------------------------

@given(levels, max_speeds, angles)
def test_level_to_vector_to_grid_and_back(level, max_mps, direction):
    v = vector_from_level(level, max_mps, direction)
    speed, back = grid_from_vector(v)
    assert speed == pytest.approx(abs(level) * max_mps, rel=1e-12, abs=1e-12)
    if speed > 1e-9:
        assert close_deg(back, direction if level > 0 else direction + 180.0)
        np.testing.assert_allclose(vector_from_level(1.0, speed, back), v, atol=1e-9)
        np.testing.assert_allclose(level_unit(level, direction) * speed, v, atol=1e-9)
        assert close_deg(2 * wind_axis_deg(v), 2 * back)  # the axis, either way along it
    else:
        assert back == 0.0 or speed > 0


@given(levels, max_speeds, angles)
def test_level_to_vector_to_speed_at_and_back(level, max_mps, direction):
    v = vector_from_level(level, max_mps, direction)
    speed, from_deg = met_from_vector(v)
    text = format_speed_at(speed, from_deg)
    s, d, h = parse_speed_at(text, "--wind")
    assert (s, d, h) == (speed, from_deg, None)  # the text reads back to the same floats
    np.testing.assert_allclose(vector_from_met(s, d), v, atol=1e-9)
    wind = parse_wind(text)
    np.testing.assert_allclose(wind.vector_mps, v, atol=1e-9)
    if speed > 1e-9:  # blowing from D is blowing toward D + 180 (compass), math 90 - that
        assert close_deg(grid_direction_deg(v), 90.0 - (from_deg + 180.0))


@given(speeds, angles, st.one_of(st.none(), st.floats(0.5, 200.0)))
def test_speed_at_text_round_trips(speed, from_deg, height):
    assert parse_speed_at(format_speed_at(speed, from_deg, height), "--wind") == (
        speed, from_deg, height)
    v = vector_from_met(speed, from_deg)
    back, d = met_from_vector(v)
    assert back == pytest.approx(speed, rel=1e-12, abs=1e-12)
    if speed > 1e-9:
        assert close_deg(d, from_deg)
    np.testing.assert_array_equal(vectors_from_met(np.array([speed]), np.array([from_deg]))[0],
                                  v)


@given(max_speeds, angles, angles)
def test_grid_turn_lays_the_grid_direction_along_the_wind(speed, grid_deg, toward_deg):
    v = vector_from_level(1.0, speed, toward_deg)
    turn = grid_turn(v, grid_deg)
    # (360.0, not 0, where the turn is a hair below 0: the floats agent_plan always printed)
    assert 0.0 <= turn.deg <= 360.0 and close_deg(turn.deg, toward_deg - grid_deg)
    along = turn.matrix @ vector_from_level(1.0, 1.0, grid_deg)
    np.testing.assert_allclose(along * speed, v, atol=1e-9)
    assert grid_turn(np.zeros(2), grid_deg).rad == -math.radians(grid_deg)  # calm: to east


def test_the_conventions_on_known_winds():
    np.testing.assert_allclose(vector_from_met(5.0, 270.0), [5.0, 0.0], atol=1e-12)  # westerly
    np.testing.assert_allclose(vector_from_level(1.0, 10.0, 90.0), [0.0, 10.0], atol=1e-12)
    np.testing.assert_allclose(level_unit(-0.5, 0.0), [-1.0, 0.0], atol=1e-12)
    assert grid_from_vector(np.array([0.0, -3.0])) == (3.0, 270.0)
    assert met_from_vector(np.zeros(2)) == (0.0, 0.0) and wind_axis_deg(np.zeros(2)) is None
    assert wind_axis_deg(np.array([-1.0, -1.0])) == pytest.approx(45.0)
    np.testing.assert_allclose(units_from_angles(np.array([0.0, np.pi / 2])),
                               [[1.0, 0.0], [0.0, 1.0]], atol=1e-12)
    with pytest.raises(WindscoutError, match="--wind '6@'"):
        parse_speed_at("6@", "--wind")
    with pytest.raises(WindscoutError, match="EXTRA"):
        parse_speed_at("2@20/3", "--wind-margin", third=False, form="EXTRA@DEGREES")


# -- the same floats as the expressions the callers had ----------------------------------------

@given(levels, max_speeds, st.floats(-720.0, 720.0))
def test_the_moved_expressions_give_the_same_floats(level, max_mps, direction):
    speed = level * max_mps
    a = np.radians(direction)
    assert wind_vector(WindConfig(max_mps=max_mps, direction_deg=direction), level) == (
        float(speed * np.cos(a)), float(speed * np.sin(a)))  # physics/wind.py's
    a = np.radians(direction) + (np.pi if speed < 0 else 0.0)
    assert tuple(level_unit(speed, direction)) == (np.cos(a), np.sin(a))  # viz/maps.py's
    v = vector_from_level(level, max_mps, direction)
    if np.hypot(*v) > 0:  # mission/sweep.py's, mission/agent_plan.py's
        assert wind_axis_deg(v) == math.degrees(math.atan2(v[1], v[0])) % 180.0
        turn = math.atan2(v[1], v[0]) - math.radians(direction)
        assert grid_turn(v, direction).rad == turn
        assert grid_turn(v, direction).deg == math.degrees(turn) % 360
        c, s = math.cos(turn), math.sin(turn)
        np.testing.assert_array_equal(grid_turn(v, direction).matrix, [[c, -s], [s, c]])
    assert grid_from_vector(v)[0] == float(np.hypot(*v))  # flight/mission_fly.py's
    angle = np.array([direction, level])
    np.testing.assert_array_equal(units_from_angles(angle),
                                  np.stack([np.cos(angle), np.sin(angle)], 1))


# -- no conversion outside frames.py -----------------------------------------------------------

def _called(node: ast.Call) -> str | None:
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None


def _words(node: ast.AST) -> set[str]:
    out = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Name):
            out.add(n.id)
        elif isinstance(n, ast.Attribute):
            out.add(n.attr)
        elif isinstance(n, ast.arg):
            out.add(n.arg)
    return out


def _targets(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _own(scope: ast.AST):
    """The nodes of `scope` outside the functions defined in it (their own scopes)."""
    todo = list(ast.iter_child_nodes(scope))
    while todo:
        n = todo.pop()
        yield n
        if not isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            todo.extend(ast.iter_child_nodes(n))


def wind_trigonometry(source: str) -> list[str]:
    """The trigonometric calls (TRIG) of `source` whose arguments mention a wind: a name
    matching WINDY, or a name assigned (in the same function or at module level) from an
    expression that mentions one."""
    tree = ast.parse(source)
    scopes = [tree] + [n for n in ast.walk(tree)
                       if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)]
    found = []
    for scope in scopes:
        tainted: set[str] = set()
        assigns = [(n.targets if isinstance(n, ast.Assign) else [n.target], n.value)
                   for n in _own(scope)
                   if isinstance(n, ast.Assign | ast.AugAssign | ast.AnnAssign | ast.NamedExpr)
                   and getattr(n, "value", None) is not None]
        assigns += [([n.target], n.iter) for n in _own(scope)
                    if isinstance(n, ast.For | ast.comprehension)]
        while True:  # to a fixed point: a name assigned from a windy one is windy
            more = {t for targets, value in assigns
                    if any(WINDY.search(w) or w in tainted for w in _words(value))
                    for target in targets for t in _targets(target)} - tainted
            if not more:
                break
            tainted |= more
        for n in _own(scope):
            if isinstance(n, ast.Call) and _called(n) in TRIG:
                words = set().union(*(_words(a) for a in n.args)) if n.args else set()
                if any(WINDY.search(w) or w in tainted for w in words):
                    found.append(f"line {n.lineno}: {ast.unparse(n)}")
    return sorted(set(found))


def speed_at_parsing(source: str) -> list[str]:
    """Places in `source` that take an 'S@D' text apart: a regular expression with an '@',
    a string method splitting or searching on one, or `'@' in text`."""
    found = []
    for n in ast.walk(ast.parse(source)):
        operands = n.args if isinstance(n, ast.Call) else [n.left] if isinstance(
            n, ast.Compare) else []
        at = [a for a in operands
              if isinstance(a, ast.Constant) and isinstance(a.value, str) and "@" in a.value]
        if isinstance(n, ast.Call) and at:
            f = n.func
            module = f.value.id if isinstance(f, ast.Attribute) and isinstance(
                f.value, ast.Name) else None
            if (module == "re" and f.attr in RE_CALLS) or (
                    module != "re" and _called(n) in STR_CALLS):
                found.append(f"line {n.lineno}: {ast.unparse(n)}")
        if isinstance(n, ast.Compare) and at and any(
                isinstance(op, ast.In | ast.NotIn) for op in n.ops):
            found.append(f"line {n.lineno}: {ast.unparse(n)}")
    return found


def test_the_scanners_find_the_conversions_they_look_for():
    old = '''
def draw(ax, cfg, level):
    a = np.radians(cfg.wind.direction_deg) + 0.0
    x = np.cos(a)
def sweep(wind_vector):
    return math.degrees(math.atan2(wind_vector[1], wind_vector[0])) % 180.0
def lay(wind, cfg):
    toward = wind.vector_mps
    t = math.atan2(toward[1], toward[0]) - math.radians(cfg.wind.direction_deg)
    c = math.cos(t)
def fine(d, angle_deg):
    return np.hypot(*d), math.cos(math.radians(angle_deg))
'''
    got = wind_trigonometry(old)
    assert len(got) == 7 and not any("angle_deg" in g or "(*d)" in g for g in got), got
    parse = '''
def a(text):
    s, d = text.split("@")
    m = re.match(r"(\\d+)@(\\d+)", text)
    return "@" in text, text.partition("@"), str.split(text, "@")
def fine(text):
    return ValueError(f"{text}: expected SPEED@FROM, e.g. 6@250"), text.split("/")
'''
    assert len(speed_at_parsing(parse)) == 5


@pytest.mark.parametrize("module", CONVERTERS)
def test_no_wind_trigonometry_or_speed_at_parsing_outside_frames(module):
    source = (SRC / module).read_text(encoding="utf-8")
    assert wind_trigonometry(source) == [], (
        f"{module} converts a wind itself: call windscout.physics.frames")
    assert speed_at_parsing(source) == [], (
        f"{module} parses S@D itself: call windscout.physics.frames.parse_speed_at")
