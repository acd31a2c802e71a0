"""The rotorpy backend's speed: milliseconds per 100 Hz step and the real-time factor.

    python benchmarks/bench_rotorpy.py [--seconds S] [--json]

Flies one straight leg of about S simulated seconds (default 10) at the scenario's 22 m/s in
the paper's wind (level 1, into the wind: the hardest leg) and, separately, a hover of S
seconds, with no frames. Columns: simulated seconds, wall seconds, wall and CPU ms per step
(CPU time is what the process got: on a shared machine wall time also counts waiting), the
real-time factor (simulated / wall seconds; above 1 is faster than real time) and, beside
them, the reference the issue measured for rotorpy (2 ms per step, 13 s per simulated
minute: a factor of 4.6) and the ratio. With --json the last line is {"rows": [...]}.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from windscout.config import load_scenario  # noqa: E402
from windscout.flight.rotorpy_backend import RotorpyBackend  # noqa: E402

REFERENCE_MS_PER_STEP = 2.0  # issue 11's measurement of rotorpy at 100 Hz


def run(kind: str, seconds: float) -> dict:
    cfg = load_scenario("planar-5x5")
    backend = RotorpyBackend(cfg, wind_level=1.0)
    start = np.array([500.0, 0.0, 30.0])
    backend.take_off(start)
    t0, c0 = time.perf_counter(), time.process_time()
    if kind == "hover":
        backend.hover(seconds)
    else:
        speed = cfg.uav.ground_speed_mps
        length = speed * max(seconds - 2 * 1.5 * speed / backend.accel_mps2, 0.0) + \
            1.5 * speed**2 / backend.accel_mps2
        backend.fly_leg((start - np.array([length, 0.0, 0.0]))[None, :], speed, (), 3600.0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = len(backend.last_leg.time_s) - 1
    sim = float(backend.last_leg.time_s[-1] - backend.last_leg.time_s[0])
    ms = 1e3 * wall / steps
    return {"case": kind, "sim_s": sim, "wall_s": wall, "cpu_s": cpu, "ms_per_step": ms,
            "cpu_ms_per_step": 1e3 * cpu / steps,
            "realtime_factor": sim / wall, "reference_ms_per_step": REFERENCE_MS_PER_STEP,
            "ratio": ms / REFERENCE_MS_PER_STEP}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = [run("upwind leg", args.seconds), run("hover", args.seconds)]
    print(f"{'case':<12}{'sim s':>8}{'wall s':>8}{'ms/step':>9}{'cpu ms':>8}{'RT factor':>11}"
          f"{'ref ms':>8}{'ratio':>7}")
    for r in rows:
        print(f"{r['case']:<12}{r['sim_s']:>8.1f}{r['wall_s']:>8.1f}{r['ms_per_step']:>9.2f}"
              f"{r['cpu_ms_per_step']:>8.2f}{r['realtime_factor']:>11.2f}"
              f"{r['reference_ms_per_step']:>8.1f}{r['ratio']:>7.2f}")
    if args.json:
        print(json.dumps({"rows": rows}))


if __name__ == "__main__":
    main()
