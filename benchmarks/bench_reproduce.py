"""Wall time of `windscout reproduce` on this machine: quick and full, local and Ray backends.

    .venv/bin/python benchmarks/bench_reproduce.py [--quick-only] [--backends local,ray] [--json]

Each run starts from an empty results folder (nothing to resume), so the figure is the whole
pipeline: every cell trained and evaluated, every figure drawn, the report written.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

from windscout.experiments.reproduce import reproduce


def _time(quick: bool, backend: str) -> tuple[float, str]:
    folder = Path(tempfile.mkdtemp(prefix="windscout-bench-"))
    try:
        start = time.perf_counter()
        md, _, reports, _ = reproduce(folder, quick=quick, backend=backend)
        wall = time.perf_counter() - start
        failed = sum(len(r.failed) for r in reports.values())
        claims = [ln for ln in md.read_text().splitlines() if ln.startswith("| 4.")]
        return wall, f"{len(claims)} claims, {failed} failed cells"
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick-only", action="store_true", help="skip the full reproduction")
    parser.add_argument("--backends", default="local,ray", help="comma-separated backends")
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    args = parser.parse_args()
    results = {}
    for backend in args.backends.split(","):
        for quick in (True,) if args.quick_only else (True, False):
            label = f"{'quick' if quick else 'full'}_{backend}_s"
            wall, note = _time(quick, backend)
            results[label] = wall
            print(f"reproduce {'--quick' if quick else '(full)':8} backend {backend:5}: "
                  f"{wall:7.1f} s  ({note})")
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()
