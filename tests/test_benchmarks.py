"""The benchmarks still run: each script at its smallest size ends with a line of JSON whose
figures are positive (a benchmark broken by a change elsewhere fails here, not in `make
bench`). The timings themselves are never asserted."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

SMALLEST = {
    "bench_train": (["--episodes", "20", "--repeats", "1", "--reference-seconds", "0.05",
                     "--frozenlake-seconds", "0.05"], ["compiled_steps_per_s",
                                                       "reference_steps_per_s"]),
    "bench_env": (["--steps", "200", "--calls", "200", "--rounds", "1"],
                  ["cached_steps_per_s", "frozenlake_steps_per_s"]),
    "bench_vector": (["--batch", "8", "--ref-batch", "2", "--steps", "20", "--repeats", "1"],
                     []),
    "bench_perception": (["--layouts", "1", "--repeats", "1"], []),
    "bench_vision": (["--frames", "5"], []),
    # the M100 extracts of tests/data (flights 8 and 148 in fold A, 86 in B)
    "bench_energy": (["--log", *(str(ROOT / "tests" / "data" / "m100" / f) for f in
                                 ("8.csv", "flights.csv", "extract.parquet")),
                      "--base", "dji-m100"], []),
    "bench_battery_rate": (["--rates", "10", "--seeds", "1"], []),
    "bench_fit_recovery": (["--seeds", "1"], []),
    "bench_cli": (["--runs", "1"], []),
}


def _positive_numbers(doc) -> list[float]:
    if isinstance(doc, dict):
        return [v for x in doc.values() for v in _positive_numbers(x)]
    if isinstance(doc, list):
        return [v for x in doc for v in _positive_numbers(x)]
    return [float(doc)] if isinstance(doc, int | float) and not isinstance(doc, bool) else []


@pytest.mark.parametrize("name", sorted(SMALLEST))
def test_benchmark_runs_and_ends_with_json(name):
    args, keys = SMALLEST[name]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / f"{name}.py"), *args,
                           "--json"], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in keys:
        assert doc[key] > 0, key
    numbers = _positive_numbers(doc)
    assert numbers and all(math.isfinite(v) for v in numbers)
