"""Frames per second of the vision pipeline (SPEC §3): segmentation + detection at 30 m with
0, 1 and 5 balls in view, and the scene/depth streams rendered for people.

    .venv/bin/python benchmarks/bench_vision.py [--frames N] [--json]

With --json the last line is a JSON object of the figures (frames per second).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import windscout.vision  # noqa: F401
except ImportError:  # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from windscout.vision import Balls, ColourDetector, NumpyRenderer, PinholeCamera

ALTITUDE_M = 30.0


def frames_per_second(step: Callable[[int], object], frames: int, repeats: int = 3) -> float:
    """Best of `repeats` runs of `frames` calls of step(i)."""
    step(0)  # warm-up
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for i in range(frames):
            step(i)
        best = min(best, time.perf_counter() - start)
    return frames / best


def balls_in_view(n: int, rng: np.random.Generator) -> Balls:
    """n balls, r = 0.3..0.5 m, spread over the central 50 m × 25 m of the 30 m footprint."""
    positions = rng.uniform([-25.0, -12.5], [25.0, 12.5], size=(n, 2))
    return Balls(positions, rng.uniform(0.3, 0.5, size=n))


def camera_path(frames: int) -> np.ndarray:
    """Camera positions (frames, 3): a slow eastward pass, so every frame differs slightly."""
    xyz = np.zeros((frames, 3))
    xyz[:, 0] = np.linspace(-0.5, 0.5, frames)
    xyz[:, 2] = ALTITUDE_M
    return xyz


def run(frames: int) -> dict[str, float]:
    camera = PinholeCamera()
    renderer = NumpyRenderer(camera)
    detector = ColourDetector(camera)
    rng = np.random.default_rng(0)
    path = camera_path(frames)
    figures: dict[str, float] = {}
    for n in (0, 1, 5):
        balls = balls_in_view(n, rng)
        found = len(detector.detect(renderer.segmentation(path[0], balls), path[0]))
        assert found == n, f"expected {n} detections, got {found}"
        figures[f"segment_detect_{n}_balls_fps"] = frames_per_second(
            lambda i, b=balls: detector.detect(renderer.segmentation(path[i], b), path[i]),
            frames,
        )
        figures[f"segment_only_{n}_balls_fps"] = frames_per_second(
            lambda i, b=balls: renderer.segmentation(path[i], b), frames
        )
    five = balls_in_view(5, rng)
    slow = min(frames, max(frames // 20, 10))  # the slow streams: a twentieth, >= 10
    figures["depth_5_balls_fps"] = frames_per_second(lambda i: renderer.depth(path[i], five), slow)
    figures["scene_5_balls_fps"] = frames_per_second(lambda i: renderer.scene(path[i], five), slow)
    figures["render_all_5_balls_fps"] = frames_per_second(
        lambda i: renderer.render(path[i], five), slow
    )
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000, help="frames per timed run")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON last")
    args = parser.parse_args()
    if args.frames < 1:
        parser.error("--frames must be >= 1")
    figures = run(args.frames)
    for name, fps in figures.items():
        print(f"{name:32s} {fps:10.0f} frames/s  ({1e6 / fps:8.1f} µs/frame)")
    if args.json:
        print(json.dumps({name: round(fps, 1) for name, fps in figures.items()}))


if __name__ == "__main__":
    main()
