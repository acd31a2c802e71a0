"""The files `plan`, `score` and `fly mission` read from the user (GeoJSON fields, .plan and
.waypoints missions): read whole only when small enough, JSON parsed only when it nests no
deeper than a field or a mission ever does. Each reader raises its own error class.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from windscout.errors import WindscoutError

# A field or mission file (bytes). windscout's largest survey (2000 lanes, `sweep.MAX_LANES`)
# writes a mission.plan of about 3 MB; a field of MAX_FIELD_VERTICES positions is ~0.5 MB.
MAX_INPUT_BYTES = 16 * 2**20
# JSON nesting (objects and arrays): a GeoJSON MultiPolygon position is 7 deep, a .plan item
# inside a survey ComplexItem 7 (each further ComplexItem adds 3). Python's JSON reader
# overflows its stack near 1000.
MAX_JSON_DEPTH = 64

_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)


def read_input(path: str | Path, where: str, error: type[WindscoutError]) -> str:
    """The UTF-8 text of the input file `path`, its size checked before it is read; `where`
    names it in an `error`."""
    path = Path(path)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise error(f"{where}: no such file {path}") from None
    if path.is_dir():
        raise error(f"{where}: {path} is a folder; give the file")
    if size > MAX_INPUT_BYTES:
        raise error(f"{where}: {size:,} bytes, more than the {MAX_INPUT_BYTES:,} windscout reads "
                    "from a field or mission file")
    with open(path, "rb") as fh:  # at most one byte more: a device or pipe says size 0
        data = fh.read(MAX_INPUT_BYTES + 1)
    if len(data) > MAX_INPUT_BYTES:
        raise error(f"{where}: more than the {MAX_INPUT_BYTES:,} bytes windscout reads from a "
                    "field or mission file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{where}: not UTF-8 text (byte {exc.start}); give the JSON or text "
                    "file itself") from None


def json_depth(text: str) -> int:
    """How deep the arrays and objects of a JSON text nest (brackets inside strings do not
    count); counted without parsing, so a deep text is refused before the parser sees it."""
    bare = _JSON_STRING.sub('""', text).encode("utf-8", "replace")
    b = np.frombuffer(bare, np.uint8)
    opens = (b == ord("[")) | (b == ord("{"))
    at = np.flatnonzero(opens | (b == ord("]")) | (b == ord("}")))
    if not len(at):
        return 0
    step = np.where(opens[at], 1, -1).astype(np.int32)
    return int(np.cumsum(step).max())


def parse_json(text: str, where: str, error: type[WindscoutError]) -> Any:
    """The value of a JSON text, or an `error` naming `where`: malformed (line and column),
    or nested deeper than MAX_JSON_DEPTH."""
    depth = json_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise error(f"{where}: arrays and objects nested {depth} deep, more than the "
                    f"{MAX_JSON_DEPTH} windscout reads (a field or mission nests under 10)")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{where}: invalid JSON at line {exc.lineno} column {exc.colno}: "
                    f"{exc.msg}") from None
