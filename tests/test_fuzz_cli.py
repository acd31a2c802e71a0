"""The second fuzz (issue 26): the command line's input classes, each tried with many values
and forms. Every case asserts what a user must see within 10 s: exit code 2 and ONE line on
stderr ("error: ...") saying what to change, no traceback — or, where the input is valid, the
right answer.

Classes (one test function each; `CASES_PER_CLASS` counts them):

1. `S@D` winds: `--wind` and `--wind-margin` of plan, score and fly mission;
2. mission files read by score and fly mission (.plan and .waypoints);
3. GeoJSON fields read by plan (and the antimeridian, planned as anywhere else);
4. fly's backend: `--backend`, `--option`, and `fly recover`'s journal;
5. calibrate's recipe.

`fly`'s cases run through its subcommands (`fly agent`, `fly mission`, `fly recover`) and
through the old spellings they replace (`fly SCENARIO --agent RUN`, `fly --mission DIR`, `fly
--recover --out DIR`), which for one release still run and first print one line of
deprecation warning on stderr (`_refused` expects that line exactly for an old spelling).

Cases that would hang or exhaust memory if their bound regressed run in a child interpreter
with an address-space limit (RLIMIT_AS) and a timeout (`_bounded`), so a regression fails
the test instead of taking the machine down.
"""

from __future__ import annotations

import copy
import json
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point

from tests.cli_run import cli
from tests.mission_fields import small_field
from windscout.flight.log import COLUMNS, JOURNAL_VERSION
from windscout.mission.field import MAX_FIELD_VERTICES, load_field
from windscout.mission.inputs import MAX_INPUT_BYTES, MAX_JSON_DEPTH
from windscout.mission.read import MAX_MISSION_ITEMS

CASE_S = 10.0  # every case answers within this
CHILD_MEMORY = 2 << 30  # bytes of address space a bounded case's interpreter may map
CHILD_TIMEOUT_S = 120.0  # the child's import (a few seconds) and its cases together
WIND = "5@250"


FLY_SUBCOMMANDS = ("agent", "mission", "recover")


def _old_fly_spelling(args) -> bool:
    """Whether `args` are one of fly's old spellings (which warn first)."""
    return len(args) > 1 and args[0] == "fly" and args[1] not in FLY_SUBCOMMANDS


def _one_line_error(code: int, err: str, needles: tuple[str, ...], seconds: float,
                    warned: bool = False) -> None:
    assert seconds < CASE_S, f"{seconds:.1f} s"
    assert code == 2, err
    if warned:  # an old spelling: one line of deprecation warning, then the error's line
        warning, _, err = err.partition("\n")
        assert warning.startswith("warning: `windscout fly ") and "deprecated" in warning, err
    assert "Traceback" not in err, err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, (needle, err)


def _refused(*args, needles: tuple[str, ...] = ()) -> str:
    """Run `windscout ARGS` in this process; assert exit 2, one 'error:' line holding every
    needle, no traceback, within CASE_S."""
    start = time.monotonic()
    result = cli(*(str(a) for a in args))
    _one_line_error(result.returncode, result.stderr, needles, time.monotonic() - start,
                    warned=_old_fly_spelling([str(a) for a in args]))
    return result.stderr


def _help(*command: str) -> str:
    """`windscout COMMAND --help` as one line of words (the boxes and wrapping taken out)."""
    text = _ran(*command, "--help")
    return " ".join(text.translate({ord(c): " " for c in "│╭╮╰╯─"}).split())


def _ran(*args) -> str:
    """Run `windscout ARGS` in this process; assert it succeeds within CASE_S; its stdout."""
    start = time.monotonic()
    result = cli(*(str(a) for a in args))
    assert time.monotonic() - start < CASE_S
    assert result.returncode == 0, result.stderr
    return result.stdout


_CHILD = """
import contextlib, io, json, sys, time
from windscout.cli import run
for args in json.loads(sys.argv[1]):
    err = io.StringIO()
    start = time.monotonic()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = run(args)
    print(json.dumps({"code": code, "err": err.getvalue(), "s": time.monotonic() - start}),
          flush=True)
"""


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (CHILD_MEMORY, CHILD_MEMORY))


def _bounded(cases: list[tuple[list, tuple[str, ...]]]) -> None:
    """Each (args, needles) refused as `_refused` asserts, run one after another in a child
    interpreter limited to CHILD_MEMORY of address space and CHILD_TIMEOUT_S in all."""
    proc = subprocess.run([sys.executable, "-c", _CHILD,
                           json.dumps([[str(a) for a in args] for args, _ in cases])],
                          capture_output=True, text=True, timeout=CHILD_TIMEOUT_S,
                          preexec_fn=_limit_memory, env={**os.environ, "COLUMNS": "160"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(results) == len(cases), proc.stderr[-2000:]
    for (_, needles), got in zip(cases, results):
        _one_line_error(got["code"], got["err"], needles, got["s"])


# ---------------------------------------------------------------------------------------------
# Shared inputs: a field and one planned mission


@pytest.fixture(scope="module")
def field_file(tmp_path_factory) -> Path:
    return small_field(tmp_path_factory.mktemp("fuzz-field") / "f.geojson")


@pytest.fixture(scope="module")
def mission(field_file, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fuzz-mission") / "m"
    _ran("plan", field_file, "--wind", WIND, "--out", out)
    return out


def _doc(field_file: Path) -> dict:
    return json.loads(field_file.read_text())


# ---------------------------------------------------------------------------------------------
# 1. S@D winds

FORM = "expected SPEED@FROM"
MARGIN_FORM = "expected EXTRA@DEGREES"
WIND_CASES = {
    ".@90": FORM, "8@1e": FORM, "8@250/e": FORM, "nan@5": FORM, "inf@5": FORM,
    "8@-inf": FORM, "8@nan": FORM, "@": FORM, "8@@9": FORM, "8@": FORM, "@90": FORM,
    "8": FORM, "8 90": FORM, "8@90@1": FORM, "8@90/10/2": FORM, "8@90/nan": FORM,
    "8_0@90": FORM, "0x8@90": FORM, "²@90": FORM, "٣@x": FORM, "8@90 m/s": FORM,
    "8,5@90": FORM,
    "1e999@9": "1e999 is too large", "8@9e999": "9e999 is too large",
    "8@90/1e400": "1e400 is too large",
    "-1@5": "speed -1 m/s outside 0..40", "40.0001@0": "speed 40.0001 m/s outside 0..40",
    "8@361": "direction 361 outside 0-360", "8@-1": "direction -1 outside 0-360",
    "8@90/0": "measurement height 0 m must be > 0", "8@90/-2": "height -2 m must be > 0",
}
MARGIN_CASES = {
    "1e@5": MARGIN_FORM, "nan@5": MARGIN_FORM, "1@nan": MARGIN_FORM, "@": MARGIN_FORM,
    "1@5/3": MARGIN_FORM, "2": MARGIN_FORM, "1e999@0": "1e999 is too large",
    "-1@0": "extra speed -1 outside 0..40", "40.0001@0": "extra speed 40.0001 outside",
    "1@181": "181 degrees off outside 0..180", "1@-1": "-1 degrees off outside 0..180",
}
SUM_CASES = {("30@250", "10.0001@0"): "plans for 40.0001 m/s, above 40",
             ("30@250", "40@0"): "plans for 70 m/s, above 40",
             ("40@0", "0.5@10"): "plans for 40.5 m/s, above 40"}
WIND_COMMANDS = {
    "plan": lambda f, m, o: ["plan", f, "--out", o],
    "score": lambda f, m, o: ["score", m / "mission-sortie-1.plan", "--field", f],
    "fly": lambda f, m, o: ["fly", "mission", m, "--field", f, "--backend", "rotorpy",
                            "--out", o],
    "fly-old": lambda f, m, o: ["fly", "--mission", m, "--field", f, "--backend", "rotorpy",
                                "--out", o],
}
# score and fly mission read --wind with plan's parser: each of its refusals once there
EVERY_REFUSAL = (".@90", "8@1e", "8@250/e", "inf@5", "8@@9", "٣@x", "1e999@9", "-1@5", "8@361",
                 "8@90/0")
S_AT_D = ([("wind", "plan", t, n) for t, n in WIND_CASES.items()]
          + [("wind", c, t, WIND_CASES[t]) for c in ("score", "fly", "fly-old")
             for t in EVERY_REFUSAL]
          + [("margin", c, t, n) for c in ("plan", "score") for t, n in MARGIN_CASES.items()]
          + [("sum", c, t, n) for c in ("plan", "score") for t, n in SUM_CASES.items()])


@pytest.mark.parametrize("kind, command, text, needle", S_AT_D,
                         ids=[f"{k}-{c}-{t}" for k, c, t, _ in S_AT_D])
def test_s_at_d_winds_are_refused_with_what_to_give(kind, command, text, needle, field_file,
                                                    mission, tmp_path):
    args = WIND_COMMANDS[command](field_file, mission, tmp_path / "out")
    if kind == "wind":
        args += ["--wind", text]
    elif kind == "margin":
        args += ["--wind", WIND, "--wind-margin", text]
    else:
        args += ["--wind", text[0], "--wind-margin", text[1]]
    option = "--wind-margin" if kind == "margin" else "--wind"
    _refused(*args, needles=(option, needle))
    assert not (tmp_path / "out").exists()


def test_s_at_d_valid_forms_read_as_the_same_wind(mission, field_file, tmp_path):
    from windscout.mission.wind import WindCase, parse_margin, parse_wind

    assert parse_wind(" 8 @ 90 ") == parse_wind("8@90") == parse_wind("8.0@90.0")
    assert parse_wind("٣@٩٠") == parse_wind("3@90")  # decimal digits of another script
    assert parse_wind("-0@90").speed_mps == 0.0 and parse_wind("-0@90").label() == "0@90"
    assert parse_margin(" 2 @ 20 ") == parse_margin("2@20")
    assert WindCase(parse_wind("30@250"), parse_margin("10@0")).bounds[0] == (30.0, 40.0)
    # the bound is on forecast + margin: 30 + 10 passes it (and meets the vehicle's own limit)
    err = _refused("plan", field_file, "--wind", "30@250", "--wind-margin", "10@0", "--out",
                   tmp_path / "o", needles=("maximum airspeed",))
    assert "above 40" not in err
    # a margin read from summary.json is named as such when it is bad
    broken = tmp_path / "copy"
    broken.mkdir()
    (broken / "m.plan").write_text((mission / "mission-sortie-1.plan").read_text())
    (broken / "summary.json").write_text(json.dumps({"wind_margin": "1e@5"}))
    _refused("score", broken / "m.plan", "--field", field_file, "--wind", WIND,
             needles=("summary.json wind_margin '1e@5'", MARGIN_FORM))
    for command in ("plan", "score"):
        assert "At most 40 m/s, with --wind-margin's EXTRA added" in _help(command)
    assert "SPEED + EXTRA at most 40 m/s" in _help("plan")
    assert "SPEED@FROM (m/s, at most 40;" in _help("fly", "mission")
    assert "as for `plan`" in _help("fly", "mission")
    assert "SPEED@FROM (m/s, at most 40;" in _help("fly", "--mission", "m")  # the old spelling
    assert "Normalised wind level w/Wmax" in _help("fly", "agent")  # a level, as in evaluate


# ---------------------------------------------------------------------------------------------
# 2. Mission files


def _items(doc: dict) -> list:
    """The mission's simple items in flight order, those inside a survey's ComplexItem too."""
    out = []
    for it in doc["mission"]["items"]:
        if it.get("type") == "ComplexItem":
            out.extend(it["TransectStyleComplexItem"]["Items"])
        else:
            out.append(it)
    return out


def _first(doc: dict, command: int) -> dict:
    return next(it for it in _items(doc) if it["command"] == command)


def _set(key, value, command: int = 16):
    def change(doc):
        _first(doc, command)[key] = value
    return change


def _drop(key, command: int = 16):
    def change(doc):
        del _first(doc, command)[key]
    return change


def _param(index, value, command: int = 16):
    def change(doc):
        _first(doc, command)["params"][index] = value
    return change


def _every_alt(value):
    def change(doc):
        for it in _items(doc):
            if it["command"] in (16, 22):
                it["params"][6] = value
    return change


def _nest(depth: int):
    def change(doc):
        items = _items(doc)
        for _ in range(depth):
            items = [{"type": "ComplexItem", "complexItemType": "survey",
                      "TransectStyleComplexItem": {"Items": items}}]
        doc["mission"]["items"] = items
    return change


PLAN_CASES = {
    "no-command": (_drop("command"), "no command"),
    "null-command": (_set("command", None), "no command"),
    "inf-command": (_set("command", 1e999), "command inf is not a whole number"),
    "nan-command": (_set("command", math.nan), "command nan is not a whole number"),
    "float-command": (_set("command", 16.5), "command 16.5 is not a whole number in 0..65535"),
    "bool-command": (_set("command", True), "command True is not a number"),
    "string-command": (_set("command", "16"), "command '16' is not a number"),
    "list-command": (_set("command", [16]), "command [16] is not a number"),
    "negative-command": (_set("command", -16), "command -16 is not a whole number"),
    "huge-command": (_set("command", 70000), "command 70000 is not a whole number"),
    "null-frame": (_set("frame", None), "no frame"),
    "no-frame": (_drop("frame"), "no frame"),
    "string-frame": (_set("frame", "3"), "frame '3' is not a number"),
    "float-frame": (_set("frame", 3.5), "frame 3.5 is not a whole number in 0..255"),
    "local-frame": (_set("frame", 1), "frame 1 is not a global frame"),
    "mission-frame": (_set("frame", 2), "frame 2 is not a global frame"),
    "six-params": (_set("params", [0, 0, 0, 0, 52.0, 5.0]), "needs exactly 7 params"),
    "string-param": (_param(4, "52"), "expected a number, got '52'"),
    "inf-param": (_param(6, 1e999), "inf is not a finite number"),
    "lat-out": (_param(4, 91.0), "latitude 91.0 outside -90..90"),
    "no-lat": (_param(4, None), "waypoint without a latitude and longitude"),
    "no-alt": (_param(6, None), "no altitude"),
    "below-ground": (_every_alt(-5.0), "altitude -5 m above home is at or below the ground"),
    "on-ground": (_every_alt(0.0), "altitude 0 m above home is at or below the ground"),
    "one-below": (_param(6, -0.5), "altitude -0.5 m above home is at or below"),
    "takeoff-on-ground": (_param(6, 0.0, 22), "item 0: altitude 0 m above home"),
    "terrain-below": (lambda d: (_set("frame", 10)(d), _param(6, -1.0)(d)),
                      "-1 m above the terrain is at or below the ground"),
    "amsl-below-home": (lambda d: (d["mission"].__setitem__("plannedHomePosition",
                                                            [51.9988, 5.0, 100.0]),
                                   _set("frame", 0)(d), _param(6, 80.0)(d)),
                        "80 m AMSL, -20 m above home (100 m AMSL)"),
    "complex-without-items": (lambda d: d["mission"]["items"].append(
        {"type": "ComplexItem", "complexItemType": "survey"}),
        "a ComplexItem (survey) without its Items"),
    "complex-items-not-list": (lambda d: d["mission"]["items"].append(
        {"type": "ComplexItem", "TransectStyleComplexItem": {"Items": 3}}), "without its Items"),
    "complex-nested-30": (_nest(30), f"more than the {MAX_JSON_DEPTH} windscout reads"),
    "item-not-object": (lambda d: d["mission"]["items"].append(16), "not an object"),
    "items-not-list": (lambda d: d["mission"].__setitem__("items", {}), "no mission.items"),
    "no-mission": (lambda d: d.pop("mission"), "no mission.items list"),
    "wrong-file-type": (lambda d: d.__setitem__("fileType", "Mission"),
                        "fileType must be 'Plan', got 'Mission'"),
    "bool-home": (lambda d: d["mission"].__setitem__("plannedHomePosition", [True, 5.0, 0]),
                  "expected a number, got True"),
    "home-out": (lambda d: d["mission"].__setitem__("plannedHomePosition", [95.0, 5.0, 0]),
                 "out of range"),
    "string-cruise": (lambda d: d["mission"].__setitem__("cruiseSpeed", "fast"),
                      "cruiseSpeed 'fast' is not a speed"),
}
RAW_CASES = {  # whole files: bytes, and what the error says
    "not-json": (b"{ not json", "invalid JSON at line 1 column 3"),
    "top-list": (b'[{"fileType": "Plan"}]', "the JSON is an array, not a QGroundControl plan"),
    "top-number": (b"3", "neither a QGroundControl .plan"),
    "top-string": (b'"Plan"', "neither a QGroundControl .plan"),
    "empty": (b"", "neither a QGroundControl .plan"),
    "garbage-bytes": (bytes(range(128, 256)), "not UTF-8 text"),
    "deep-json": (b"[" * 5000 + b"]" * 5000, "nested 5000 deep"),
    "wpl-header-only": (b"QGC WPL 110\n", "no waypoints"),
}


def _wpl_change(row: int, col: int, value: str):
    def change(lines):
        cols = lines[row].split("\t")
        cols[col] = value
        lines[row] = "\t".join(cols)
    return change


def _wpl_first_waypoint(lines: list[str]) -> int:
    return next(k for k, line in enumerate(lines) if k > 1 and line.split("\t")[3] == "16")


WPL_CASES = {
    "nan-command": (3, "nan", "command nan is not a whole number"),
    "inf-command": (3, "inf", "command inf is not a whole number"),
    "float-command": (3, "16.5", "command 16.5 is not a whole number"),
    "huge-command": (3, "1e30", "command 1e+30 is not a whole number"),
    "nan-frame": (2, "nan", "frame nan is not a whole number"),
    "inf-frame": (2, "-inf", "frame -inf is not a whole number"),
    "local-frame": (2, "1", "frame 1 is not a global frame"),
    "nan-lat": (8, "nan", "waypoint without a latitude"),
    "inf-lon": (9, "inf", "inf is not a finite number"),
    "inf-alt": (10, "-inf", "-inf is not a finite number"),
    "below-ground": (10, "-3", "altitude -3 m above home is at or below the ground"),
    "text": (4, "abc", "not all numbers"),
}


def _plan_file(mission: Path, tmp_path: Path, change) -> Path:
    doc = json.loads((mission / "mission-sortie-1.plan").read_text())
    change(doc)
    path = tmp_path / "bad.plan"
    path.write_text(json.dumps(doc))
    return path


MISSION_FILES = ([("plan", k) for k in PLAN_CASES] + [("raw", k) for k in RAW_CASES]
                 + [("wpl", k) for k in WPL_CASES]
                 + [(fly, k) for fly in ("fly", "fly-old")
                    for k in ("no-command", "below-ground", "top-list")])


@pytest.mark.parametrize("kind, case", MISSION_FILES, ids=[f"{k}-{c}" for k, c in MISSION_FILES])
def test_mission_files_are_refused_with_what_is_wrong(kind, case, mission, field_file,
                                                      tmp_path):
    if kind in ("plan", "fly", "fly-old") and case in PLAN_CASES:
        change, needle = PLAN_CASES[case]
        path = _plan_file(mission, tmp_path, change)
    elif case in RAW_CASES:
        data, needle = RAW_CASES[case]
        path = tmp_path / "bad.plan"
        path.write_bytes(data)
    else:
        col, value, needle = WPL_CASES[case]
        lines = (mission / "mission-sortie-1.waypoints").read_text().splitlines()
        _wpl_change(_wpl_first_waypoint(lines), col, value)(lines)
        path = tmp_path / "bad.waypoints"
        path.write_text("\n".join(lines) + "\n")
    if kind in ("fly", "fly-old"):
        fly = ["fly", "mission"] if kind == "fly" else ["fly", "--mission"]
        _refused(*fly, path, "--field", field_file, "--wind", WIND, "--backend", "rotorpy",
                 "--out", tmp_path / "out", needles=(path.name, needle))
        assert not (tmp_path / "out").exists()
    else:
        _refused("score", path, "--field", field_file, "--wind", WIND,
                 needles=(f"mission {path.name}", needle))


def test_mission_files_too_big_or_deep_are_refused_before_any_work(mission, field_file,
                                                                   tmp_path):
    doc = json.loads((mission / "mission-sortie-1.plan").read_text())
    waypoint = _first(doc, 16)

    def many(n: int) -> Path:
        big = copy.deepcopy(doc)
        big["mission"]["items"] = _items(doc)[:3] + [waypoint] * n + _items(doc)[-1:]
        path = tmp_path / f"many-{n}.plan"
        path.write_text(json.dumps(big))
        return path

    lines = (mission / "mission-sortie-1.waypoints").read_text().splitlines()
    row = lines[_wpl_first_waypoint(lines)]
    wpl = tmp_path / "many.waypoints"
    wpl.write_text("\n".join(lines[:2] + [row] * 100_000) + "\n")
    padded = tmp_path / "padded.plan"
    padded.write_text(json.dumps(doc) + " " * MAX_INPUT_BYTES)
    nested = tmp_path / "nested.plan"  # written as text: json.dumps itself would overflow
    complex_item = ('{"type": "ComplexItem", "complexItemType": "survey", '
                    '"TransectStyleComplexItem": {"Items": [')
    doc_text = json.dumps({**doc, "mission": {**doc["mission"], "items": "ITEMS"}})
    nested.write_text(doc_text.replace('"ITEMS"', "[" + complex_item * 500
                                       + json.dumps(_items(doc))[1:-1] + "]}}" * 500 + "]"))
    score = ["score", "--field", field_file, "--wind", WIND]
    over = MAX_MISSION_ITEMS + 1000
    _bounded([
        ([*score, many(100_000)], ("more than the 16,777,216 windscout reads",)),
        ([*score, many(over)], (f"{over + 4:,} items, more than the 20,000",)),
        ([*score, wpl], ("100,000 lines of items, more than the 20,000",)),
        ([*score, padded], ("bytes, more than the 16,777,216",)),
        ([*score, nested], ("nested 1505 deep, more than the 64",)),
    ])


# ---------------------------------------------------------------------------------------------
# 3. GeoJSON fields


def _no_fly_square(value) -> dict:
    ring = [[4.9999, 52.0], [5.0001, 52.0], [5.0001, 52.0001], [4.9999, 52.0001], [4.9999, 52.0]]
    return {"type": "Feature", "properties": {"no_fly": value},
            "geometry": {"type": "Polygon", "coordinates": [ring]}}


def _ring(doc: dict) -> list:
    return doc["features"][0]["geometry"]["coordinates"][0]


def _home(doc: dict) -> dict:
    return doc["features"][1]


def _ring_of(positions):
    def change(doc):
        doc["features"][0]["geometry"]["coordinates"] = [positions(_ring(doc))]
    return change


FIELD_CASES = {
    "no-fly-string-false": (lambda d: d["features"].append(_no_fly_square("false")),
                            '"no_fly" must be true or false (JSON booleans), got "false" (a '
                            'string)'),
    "no-fly-string-true": (lambda d: d["features"].append(_no_fly_square("true")),
                           'got "true" (a string)'),
    "no-fly-number": (lambda d: d["features"].append(_no_fly_square(1)), '"no_fly" must be'),
    "no-fly-zero": (lambda d: d["features"].append(_no_fly_square(0)), "got 0"),
    "no-fly-list": (lambda d: d["features"].append(_no_fly_square([])), "got []"),
    "field-no-fly-string": (lambda d: d["features"][0]["properties"].__setitem__(
        "no_fly", "false"), 'feature 0: "no_fly" must be true or false'),
    "home-string-false": (lambda d: _home(d)["properties"].__setitem__("home", "false"),
                          '"home" must be true or false (JSON booleans), got "false"'),
    "home-string-true": (lambda d: _home(d)["properties"].__setitem__("home", "true"),
                         '"home" must be true or false'),
    "home-number": (lambda d: _home(d)["properties"].__setitem__("home", 1), "got 1"),
    "bool-lat": (lambda d: _ring(d)[1].__setitem__(1, True),
                 "position 1: coordinates must be two finite numbers"),
    "bool-lon": (lambda d: _ring(d)[2].__setitem__(0, False), "position 2: coordinates"),
    "bool-home-lat": (lambda d: _home(d)["geometry"]["coordinates"].__setitem__(1, True),
                      "feature 1: coordinates must be two finite numbers"),
    "nan-lon": (lambda d: _ring(d)[1].__setitem__(0, math.nan), "not true/false, NaN"),
    "inf-lat": (lambda d: _ring(d)[1].__setitem__(1, math.inf), "finite numbers"),
    "string-lat": (lambda d: _ring(d)[1].__setitem__(1, "52"), "finite numbers"),
    "lat-out": (lambda d: _ring(d)[1].__setitem__(1, 91), "latitude 91 outside -90..90"),
    "lon-out": (lambda d: _ring(d)[1].__setitem__(0, 181), "longitude 181 outside -180..180"),
    "two-distinct": (_ring_of(lambda r: [r[0], r[1], r[0], r[1], r[0]]),
                     "at least 3 distinct positions, got 2"),
    "one-distinct": (_ring_of(lambda r: [r[0]] * 5), "at least 3 distinct positions, got 1"),
    "bow-tie": (_ring_of(lambda r: [r[0], r[2], r[1], r[3], r[0]]), "self-intersection"),
    "not-closed": (_ring_of(lambda r: r[:-1] + [r[1]]), "the ring is not closed"),
    "three-positions": (_ring_of(lambda r: r[:3]), "at least 4 positions (closed), got 3"),
    "ring-number": (lambda d: d["features"][0]["geometry"].__setitem__("coordinates", [5]),
                    "a ring is an array of [lon, lat] positions, got 5"),
    "short-position": (lambda d: _ring(d).__setitem__(1, [5.0]), "expected [lon, lat]"),
    "line-string": (lambda d: d["features"][0]["geometry"].__setitem__("type", "LineString"),
                    "a LineString is neither a Polygon"),
    "no-home": (lambda d: d["features"].pop(1), "no home point"),
    "two-homes": (lambda d: d["features"].append(copy.deepcopy(_home(d))),
                  '2 Point features have "home": true'),
    "no-features": (lambda d: d.pop("features"), "without a 'features' list"),
    "feature-without-geometry": (lambda d: d["features"][0].pop("geometry"),
                                 "a Feature needs a 'geometry'"),
    "only-no-fly": (lambda d: d["features"][0]["properties"].__setitem__("no_fly", True),
                    "no field polygon"),
    "deep-nesting": (lambda d: d["features"][0]["geometry"].__setitem__(
        "coordinates", json.loads("[" * 70 + "]" * 70)), "nested 74 deep, more than the 64"),
}
FIELD_RAW = {
    "not-json": (b'{"type": ', "invalid JSON"),
    "top-list": (b"[]", "not GeoJSON (expected an object with a 'type')"),
    "top-number": (b"7", "not GeoJSON"),
    "garbage-bytes": (b"\xff\xfe\x00\x01", "not UTF-8 text"),
    "empty": (b"", "invalid JSON at line 1 column 1"),
}
FIELD_ARGS = {"home-option-out": (["--home", "91,5"], "--home: latitude 91.0 outside"),
              "home-option-text": (["--home", "north"], "expected LAT,LON in degrees"),
              "home-option-nan": (["--home", "nan,5"], "finite numbers")}
FIELDS = ([("doc", k) for k in FIELD_CASES] + [("raw", k) for k in FIELD_RAW]
          + [("args", k) for k in FIELD_ARGS])


@pytest.mark.parametrize("kind, case", FIELDS, ids=[f"{k}-{c}" for k, c in FIELDS])
def test_geojson_fields_are_refused_with_what_is_wrong(kind, case, field_file, tmp_path):
    path, extra = tmp_path / "bad.geojson", []
    if kind == "doc":
        doc = _doc(field_file)
        change, needle = FIELD_CASES[case]
        change(doc)
        path.write_text(json.dumps(doc))
    elif kind == "raw":
        data, needle = FIELD_RAW[case]
        path.write_bytes(data)
    else:
        path = field_file
        extra, needle = FIELD_ARGS[case]
    _refused("plan", path, "--wind", WIND, "--out", tmp_path / "out", *extra,
             needles=(needle,))
    assert not (tmp_path / "out").exists()


def _round_field(path: Path, n: int, polygons: int = 1) -> Path:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    rings = []
    for k in range(polygons):
        ring = np.column_stack([5.0 + 0.01 * k + 0.002 * np.cos(t), 52.0 + 0.001 * np.sin(t)])
        rings.append([np.vstack([ring, ring[:1]]).tolist()])
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {},
         "geometry": {"type": "MultiPolygon", "coordinates": rings}},
        {"type": "Feature", "properties": {"home": True},
         "geometry": {"type": "Point", "coordinates": [5.0, 51.9985]}}]}))
    return path


def test_geojson_fields_too_big_or_deep_are_refused_before_any_work(field_file, tmp_path):
    deep = tmp_path / "deep.geojson"
    deep.write_text('{"type": "FeatureCollection", "features": [' + "[" * 100_000
                    + "]" * 100_000 + "]}")
    padded = tmp_path / "padded.geojson"
    padded.write_text(field_file.read_text() + " " * MAX_INPUT_BYTES)
    plan = ["plan", "--wind", WIND, "--out", tmp_path / "out"]
    limit = f"more than the {MAX_FIELD_VERTICES:,} windscout plans with"
    _bounded([
        ([*plan, _round_field(tmp_path / "r200k.geojson", 200_000)], ("200,002 positions", limit)),
        ([*plan, _round_field(tmp_path / "r25k.geojson", 25_000)], ("25,002 positions", limit)),
        ([*plan, _round_field(tmp_path / "r10k.geojson", MAX_FIELD_VERTICES)], (limit,)),
        ([*plan, _round_field(tmp_path / "many.geojson", 10, 1000)], ("11,001 positions",)),
        ([*plan, deep], ("nested 100002 deep, more than the 64",)),
        ([*plan, padded], ("bytes, more than the 16,777,216",)),
    ])
    assert not (tmp_path / "out").exists()


def test_geojson_booleans_mean_what_they_say(field_file, tmp_path):
    doc = _doc(field_file)
    for value, no_fly in ((False, 0), (None, 0), (True, 1)):
        case = copy.deepcopy(doc)
        case["features"].append(_no_fly_square(value))
        path = tmp_path / f"f-{value}.geojson"
        path.write_text(json.dumps(case))
        assert len(load_field(path).no_fly) == no_fly


def _rectangle(path: Path, lon0: float, width_m: float = 300.0, height_m: float = 200.0) -> Path:
    """`small_field`'s rectangle and home, centred on 52 N and longitude `lon0`, every
    longitude written in [-180, 180)."""
    doc = json.loads(small_field(path, width_m, height_m).read_text())

    def moved(pos):
        return [(pos[0] - 5.0 + lon0 + 180.0) % 360.0 - 180.0, pos[1]]

    ring = doc["features"][0]["geometry"]["coordinates"][0]
    doc["features"][0]["geometry"]["coordinates"] = [[moved(p) for p in ring]]
    home = doc["features"][1]["geometry"]
    home["coordinates"] = moved(home["coordinates"])
    path.write_text(json.dumps(doc))
    return path


def test_a_field_across_the_antimeridian_plans_as_it_does_anywhere_else(tmp_path):
    planned = {}
    for name, lon0 in (("greenwich", 0.0), ("antimeridian", 180.0)):
        field = _rectangle(tmp_path / f"{name}.geojson", lon0)
        ring = json.loads(field.read_text())["features"][0]["geometry"]["coordinates"][0]
        lons = sorted({p[0] for p in ring})
        if name == "antimeridian":  # the file itself straddles ±180
            assert lons[0] < -179.99 and lons[-1] > 179.99
        _ran("plan", field, "--wind", "6@250", "--out", tmp_path / name)
        planned[name] = (field, json.loads((tmp_path / name / "summary.json").read_text()))
    a, b = planned["greenwich"][1], planned["antimeridian"][1]
    assert a["sorties"] == b["sorties"] == 1
    for key in ("distance_m", "energy_wh", "flight_time_s"):
        assert b[key] == pytest.approx(a[key], rel=1e-4), key
    assert b["coverage"] == pytest.approx(a["coverage"], abs=1e-3)
    assert b["distance_m"] < 3000.0  # a 300 x 200 m field, not 21 km
    # the written waypoints (the lanes' ends): longitudes in [-180, 180], on the field, and
    # where the same field's are at Greenwich in its own frame
    local = {}
    for name, (path, _) in planned.items():
        area = load_field(path)
        plan = json.loads((tmp_path / name / "mission.plan").read_text())
        points = np.array([(it["params"][5], it["params"][4]) for it in _items(plan)
                           if it["command"] == 16])
        assert len(points) and (np.abs(points[:, 0]) <= 180.0).all()
        local[name] = area.to_xy(points[:, 0], points[:, 1])
        inside = area.area.buffer(1.0)
        assert all(inside.contains(Point(*p)) for p in local[name])
    assert np.allclose(local["antimeridian"], local["greenwich"], atol=0.01)


# ---------------------------------------------------------------------------------------------
# 4. fly: --backend, --option, --recover

BACKEND_CASES = {
    ":": "give a registered name (grid, rotorpy, airsim) or module:Factory",
    ".x:Y": "or module:Factory", "a:": "or module:Factory", ":b": "or module:Factory",
    "a b:C": "or module:Factory", "mod:Bad-Name": "or module:Factory",
    "nope": "unknown flight backend 'nope'",
    "no.such.module:X": "cannot import X from no.such.module",
    "math:nothing": "cannot import nothing from math",
    "math:pi": "pi is a float, not a class",
    "os:system": "system is a builtin_function_or_method, not a class",
    "os.path:sep": "sep is a str, not a class",
    "windscout:__version__": "is a str, not a class",
    "collections:OrderedDict": "a class without take_off, fly_leg, close",
    "fuzz_raises_on_import:Backend": "importing fuzz_raises_on_import raised ZeroDivisionError",
    "fuzz_exits_on_import:Backend": "raised SystemExit",
}
OPTION_CASES = {
    ("airsim", "timeout_s=.inf"): "airsim option timeout_s must be a whole number of seconds",
    ("airsim", "timeout_s=abc"): "got 'abc'",
    ("airsim", "timeout_s=-1"): "got -1",
    ("airsim", "timeout_s=.nan"): "got nan",
    ("airsim", "timeout_s=1.5"): "got 1.5",
    ("airsim", "timeout_s=100000"): "<= 3600",
    ("airsim", "port=abc"): "airsim option port must be an integer in 1..65535, got 'abc'",
    ("airsim", "port=0"): "got 0",
    ("airsim", "port=70000"): "got 70000",
    ("airsim", "port=true"): "got True",
    ("airsim", "port=41451.5"): "got 41451.5",
    ("airsim", "nosuch=1"): "airsim has no option 'nosuch'; it takes ball_mesh",
    ("airsim", "origin_m=[1,2]"): "origin_m must be three numbers",
    ("airsim", "step_s=0"): "step_s must be > 0",
    ("airsim", "fake=maybe"): "fake must be true or false",
    ("rotorpy", "camera=top"): "camera must be one of nadir, body",
    ("rotorpy", "dt_s=0"): "dt_s must be a number in (0, 0.1]",
    ("rotorpy", "settle_s=.inf"): "settle_s must be a number in [0, 600]",
    ("rotorpy", "seed=-1"): "seed must be an integer",
    ("rotorpy", "motor_efficiency=1.5"): "motor_efficiency must be a number in (0, 1]",
    ("rotorpy", "leg_s=1"): "rotorpy has no option 'leg_s'",
    ("grid", "wind=1"): "grid option wind must be a physics.wind.WindField",
    ("grid", "speed=3"): "grid has no option 'speed'; it takes wind",
    ("tests.flight_backends:Slow", "nosuch=1"): "has no option 'nosuch'; it takes leg_s, "
                                                "legs_file, wind",
}


def _journal_header(meta=None) -> bytes:
    return (json.dumps({"windscout_flight_journal": JOURNAL_VERSION, "columns": list(COLUMNS),
                        "meta": {"scenario": "planar-5x5"} if meta is None else meta})
            + "\n").encode()


def _step(**changes) -> bytes:
    row = {c: "" if c in ("action_name", "termination") else
           [] if c in ("detections_x_m", "detections_y_m") else 0 for c in COLUMNS}
    row.update(changes)
    return (json.dumps({"step": row}) + "\n").encode()


JOURNAL_CASES = {
    "a-list": (b"[1, 2]\n", "line 1 is list JSON, not a flight journal line"),
    "a-number": (b"3\n", "line 1 is int JSON"),
    "a-string": (b'"journal"\n', "line 1 is str JSON"),
    "null": (b"null\n", "line 1 is NoneType JSON"),
    "garbage": (bytes(range(200, 256)) + b"\n", "line 1 is not a flight journal line"),
    "empty": (b"", "is empty: the run stopped before its first line"),
    "no-newline": (b'{"windscout_flight_journal": 1', "holds no whole line"),
    "other-version": (b'{"windscout_flight_journal": 99}\n', "is not a windscout flight journal"),
    "meta-list": (_journal_header([1]), "its meta is not an object"),
    "step-a-list": (_journal_header() + b'{"step": [1]}\n', "line 2: a step that is not a row"),
    "step-missing-column": (_journal_header() + b'{"step": {"flight": 0}}\n', "not a row"),
    "step-string-number": (_journal_header() + _step(reward="high"),
                           "step column reward holds 'high'"),
    "step-bad-flight": (_journal_header() + _step(flight=-1), "step column flight holds -1"),
    "flight-garbage": (_journal_header() + b'{"flight": 3, "measured": {}}\n',
                       "a flight line needs its flight and measured objects"),
    "flight-unknown-keys": (_journal_header() + b'{"flight": {"x": 1}, "measured": {}}\n',
                            "not a flight record"),
    "neither": (_journal_header() + b'{"other": 1}\n', "neither a step nor a flight"),
    "cut-mid-file": (_journal_header() + _step()[:30] + b"\n" + _step(), "line 2 is not"),
}
FLY = [(spelling, kind, case) for spelling in ("new", "old") for kind, case in (
    [("backend", k) for k in BACKEND_CASES] + [("option", k) for k in OPTION_CASES]
    + [("journal", k) for k in JOURNAL_CASES] + [("mission-option", "dt_s=abc"),
                                                 ("mission-backend", "math:pi")])]
# each subcommand, and the old spelling it replaces
FLY_SPELLINGS = {"new": {"agent": ["fly", "agent"], "recover": ["fly", "recover"],
                         "mission": ["fly", "mission"]},
                 "old": {"agent": ["fly"], "recover": ["fly", "--recover"],
                         "mission": ["fly", "--mission"]}}


@pytest.mark.parametrize("spelling, kind, case", FLY, ids=[f"{s}-{k}-{c}" for s, k, c in FLY])
def test_fly_backend_options_and_journals_are_refused_at_the_command_line(
        spelling, kind, case, mission, field_file, tmp_path, monkeypatch):
    out = tmp_path / "out"
    fly = FLY_SPELLINGS[spelling]
    agent = [*fly["agent"], "planar-5x5", "--agent", tmp_path / "no-agent", "--out", out]
    if kind == "backend":
        (tmp_path / "fuzz_raises_on_import.py").write_text("raise ZeroDivisionError('x')\n")
        (tmp_path / "fuzz_exits_on_import.py").write_text("raise SystemExit(3)\n")
        monkeypatch.syspath_prepend(str(tmp_path))
        _refused(*agent, "--backend", case, needles=(f"backend {case!r}"
                                                     if case != "nope" else "",
                                                     BACKEND_CASES[case]))
    elif kind == "option":
        backend, option = case
        _refused(*agent, "--backend", backend, "--option", option,
                 needles=(OPTION_CASES[case],))
    elif kind == "journal":
        data, needle = JOURNAL_CASES[case]
        (tmp_path / "out.journal.jsonl").write_bytes(data)
        _refused(*fly["recover"], "--out", out, needles=("out.journal.jsonl", needle))
        assert (tmp_path / "out.journal.jsonl").read_bytes() == data  # kept as it was
    else:
        flag = "--option" if kind == "mission-option" else "--backend"
        backend = ["--backend", "rotorpy"] if flag == "--option" else []
        _refused(*fly["mission"], mission, "--field", field_file, "--wind", WIND, *backend,
                 flag, case, "--out", out, needles=("dt_s must be a number" if flag == "--option"
                                                    else "pi is a float, not a class",))
    assert not out.exists()


def test_a_journal_cut_short_keeps_its_whole_lines_and_says_so(tmp_path):
    journal = tmp_path / "out.journal.jsonl"
    journal.write_bytes(_journal_header() + _step(step=1) + _step(step=2)[:25])
    stdout = _ran("fly", "recover", "--out", tmp_path / "out")
    assert "recovered 1 step (0 finished flights)" in stdout
    assert "last line was cut short (25 bytes" in " ".join(stdout.split())
    import pandas as pd

    log = pd.read_parquet(tmp_path / "out" / "flight.parquet")
    assert log["step"].tolist() == [1] and not journal.exists()


def test_backend_options_are_the_constructors_keywords():
    """The declared options of each registered backend are exactly its constructor's
    keywords, so a name the constructor takes is never refused and no other is let by."""
    import importlib
    import inspect

    from windscout.flight.backend import BACKEND_OPTIONS, BACKENDS

    for name, spec in BACKENDS.items():
        module, factory = spec.split(":")
        cls = getattr(importlib.import_module(module), factory)
        params = inspect.signature(cls.__init__).parameters
        assert set(BACKEND_OPTIONS[name]) == set(params) - {"self", "cfg", "wind_level",
                                                            "layout"}, name


# ---------------------------------------------------------------------------------------------
# 5. calibrate

CALIBRATE_CASES = {
    "cruise-inf": (["--cruise-s", "inf"], "--cruise-s inf: allowed 0 < value <= 120"),
    "cruise-nan": (["--cruise-s", "nan"], "--cruise-s nan"),
    "cruise-zero": (["--cruise-s", "0"], "--cruise-s 0: allowed"),
    "cruise-negative": (["--cruise-s", "-1"], "--cruise-s -1"),
    "cruise-121": (["--cruise-s", "121"], "--cruise-s 121"),
    "headings-zero": (["--headings", "0"], "--headings 0: allowed 1..36"),
    "headings-37": (["--headings", "37"], "--headings 37"),
    "headings-text": (["--headings", "many"], "--headings"),
    "levels-zeros": (["--levels", "0,0,0"], "0 is given twice"),
    "levels-minus-zero": (["--levels", "0,-0"], "0 is given twice"),
    "levels-same-written-twice": (["--levels", "0.5,5e-1"], "0.5 is given twice"),
    "levels-spaced": (["--levels", " 1 , 1.0 "], "1 is given twice"),
    "levels-nan": (["--levels", "0,nan"], "--levels nan: give a normalised level"),
    "levels-out": (["--levels", "0,3"], "within ±2"),
    "levels-text": (["--levels", "calm"], "give comma-separated numbers"),
    "levels-nine": (["--levels", "0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8"], "1..8 wind levels"),
    "speeds-twice": (["--speeds", "10,10"], "10 is given twice"),
    "speeds-zero": (["--speeds", "0"], "--speeds 0: allowed"),
    "speeds-inf": (["--speeds", "inf"], "--speeds inf"),
    "altitude-nan": (["--altitude", "nan"], "--altitude nan"),
    "climb-zero": (["--climb-speed", "0"], "--climb-speed 0"),
    "backend": (["--backend", "grid"], "calibrate flies on rotorpy only"),
}


@pytest.mark.parametrize("case", CALIBRATE_CASES)
def test_calibration_recipes_are_refused_before_anything_flies(case, tmp_path):
    args, needle = CALIBRATE_CASES[case]
    _refused("calibrate", "planar-5x5", "--out", tmp_path / "q.yaml", *args, needles=(needle,))
    assert not (tmp_path / "q.yaml").exists()


def test_calibrations_too_long_are_refused_before_anything_flies(tmp_path):
    from windscout.flight.calibrate import MAX_CRUISE_TOTAL_S, MAX_LEGS

    calibrate = ["calibrate", "planar-5x5", "--out", tmp_path / "q.yaml"]
    eight = ",".join(str(v) for v in range(10, 18))
    _bounded([
        ([*calibrate, "--cruise-s", "1e9"], ("--cruise-s 1e+09: allowed 0 < value <= 120",)),
        ([*calibrate, "--headings", "1000000"], ("--headings 1000000: allowed 1..36",)),
        ([*calibrate, "--headings", "36", "--speeds", eight, "--levels", "0,0.5,1"],
         (f"= 1740 legs, more than the {MAX_LEGS}",)),
        ([*calibrate, "--headings", "10", "--cruise-s", "100"],
         (f"180 legs x --cruise-s 100 = 18000 s at full speed, more than the "
          f"{MAX_CRUISE_TOTAL_S:g} s",)),
    ])
    assert not (tmp_path / "q.yaml").exists()
    text = _help("calibrate")
    assert f"at most {MAX_LEGS} legs" in text and f"up to {MAX_CRUISE_TOTAL_S:g})" in text


CASES_PER_CLASS = {
    "S@D winds": len(S_AT_D) + 1,
    "mission files": len(MISSION_FILES) + 5,
    "GeoJSON fields": len(FIELDS) + 6 + 3 + 1,
    "fly backend, options, journal": len(FLY) + 1 + 1,
    "calibrate": len(CALIBRATE_CASES) + 4,
}
