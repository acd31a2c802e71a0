"""Build time of the perception table of one goal layout on exploration-630 (SPEC §3): the
batch (vision.batch: the balls' pixel boxes only, compiled) against the reference beside it
in the same run (`_build_table_reference`: the full-frame renderer and the detector on every
distinct pose), over several layouts; both tables must be bit-identical.

    .venv/bin/python benchmarks/bench_perception.py [--layouts N] [--repeats N] [--json]

The poses of the moves (`MovePoses`) do not depend on the goals: built once per model and
reported apart. With --json the last line is a JSON object of the figures (milliseconds).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

try:
    import windscout  # noqa: F401
except ImportError:  # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import windscout
from windscout.world import MovePerception, MovePoses, SurveyModel

SCENARIO = "exploration-630"


def _best_ms(build, repeats: int) -> tuple[float, tuple[np.ndarray, np.ndarray]]:
    best, table = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        table = build()
        best = min(best, time.perf_counter() - start)
    return best * 1e3, table


def run(layouts: int, repeats: int) -> dict[str, float]:
    model = SurveyModel(windscout.load_scenario(SCENARIO))
    start = time.perf_counter()
    poses = MovePoses(model.grid, model.cfg.camera.frames_per_move)
    poses_ms = (time.perf_counter() - start) * 1e3
    model.perception(0).table()  # warm-up: loads (or compiles) the numba kernel
    fast, reference = [], []
    for layout in range(layouts):
        balls = model.perception(layout).balls

        def fresh(balls=balls) -> MovePerception:
            return MovePerception(model.grid, model.renderer, model.detector, balls,
                                  model.cfg.camera.frames_per_move, move_poses=poses)

        fast_ms, table = _best_ms(lambda: fresh().table(), repeats)
        ref_ms, expected = _best_ms(lambda: fresh()._build_table_reference(), 1)
        assert all(np.array_equal(a, b) for a, b in zip(table, expected)), layout
        fast.append(fast_ms)
        reference.append(ref_ms)
        print(f"layout {layout:2d}: batch {fast_ms:7.1f} ms   reference {ref_ms:8.1f} ms   "
              f"{ref_ms / fast_ms:6.0f}x   ({len(table[1])} detections, identical)")
    return {
        "poses_once_ms": round(poses_ms, 1),
        "batch_median_ms": round(float(np.median(fast)), 2),
        "batch_max_ms": round(float(np.max(fast)), 2),
        "reference_median_ms": round(float(np.median(reference)), 1),
        "speedup_median": round(float(np.median(np.array(reference) / np.array(fast))), 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=10, help="goal layouts to build")
    parser.add_argument("--repeats", type=int, default=5, help="best of N builds (batch)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON last")
    args = parser.parse_args()
    if args.layouts < 1 or args.repeats < 1:
        parser.error("--layouts and --repeats must be >= 1")
    figures = run(args.layouts, args.repeats)
    print(f"{SCENARIO}: poses of the moves {figures['poses_once_ms']} ms once per model; "
          f"table per layout: batch median {figures['batch_median_ms']} ms "
          f"(max {figures['batch_max_ms']}), reference median "
          f"{figures['reference_median_ms']} ms, {figures['speedup_median']}x")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
