"""How slow a battery stream can be: the lowest rate at which each phase's terms still fit.

    python benchmarks/bench_battery_rate.py [--rates 10,5,2,1,0.5,0.2] [--seeds 3] [--json]

The README's calibration set (`energy.synthetic.calibration_recipes`: five flights, 4-16 m/s,
flown with the test vehicle of `tests/flight_logs.py`) is written as MAVLink telemetry logs
with BATTERY_STATUS at each rate (position at 10 Hz, as on board), fitted with `energy fit`'s
code at the vehicle's tip speed, and each term set against the value the flights were made
with. Printed per phase (`energy.streams.PHASE_TERMS`): the worst error of its terms over the
noise seeds at each rate, and the floor, the lowest rate from which every faster rate keeps
them within 2 %; beside it the floor windscout states (`energy.streams.MIN_BATTERY_HZ`, what
`energy fit` warns below). The leg's row also gives the level-flight power curve's worst error
over the airspeeds flown. With --json the last line is the same as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = os.path.join(os.path.dirname(__file__), "..")
sys.path.insert(0, os.path.join(ROOT, "src"))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402
from tests import flight_logs as fl  # noqa: E402

from windscout.energy.check import prepare  # noqa: E402
from windscout.energy.fit import fit_profile  # noqa: E402
from windscout.energy.readers import read_logs  # noqa: E402
from windscout.energy.streams import MIN_BATTERY_HZ, PHASE_TERMS  # noqa: E402
from windscout.energy.synthetic import calibration_recipes, fly_recipe  # noqa: E402

TOLERANCE = 0.02


def _errors(rate: float, seed: int, flights, folder: Path, truth) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    paths = [fl.write_tlog(f, folder / f"r{rate:g}-s{seed}-{i}.tlog", rng,
                           rates={"battery": rate}) for i, f in enumerate(flights)]
    logs, _ = read_logs(paths)
    planned, _ = prepare(logs, need_power=True)
    fitted = fit_profile(planned, "fitted", fl.TRUTH_TERMS["mass_kg"],
                         fl.TRUTH_TERMS["battery_wh"],
                         tip_speed_mps=fl.TRUTH_TERMS["tip_speed_mps"]).profile
    out = {phase: max(abs(fitted.terms[t] / fl.TRUTH_TERMS[t] - 1.0) for t in terms)
           for phase, terms in PHASE_TERMS.items()}
    v = np.linspace(1.0, 20.0, 60)
    out["curve"] = float(np.max(np.abs(fitted.power_w(v) / truth.power_w(v) - 1.0)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", default="10,5,2,1,0.5,0.2")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    try:
        rates = sorted((float(x) for x in args.rates.split(",")), reverse=True)
    except ValueError:
        sys.exit(f"error: --rates {args.rates!r}: comma-separated rates in Hz")
    if not rates or min(rates) <= 0 or args.seeds < 1:
        sys.exit("error: --rates must be positive and --seeds at least 1")
    truth = fl.truth_profile()
    flights = [fly_recipe(truth, r, fl.WIND_MPS) for r in calibration_recipes()]
    t0 = time.perf_counter()
    worst: dict[float, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rate in rates:
            runs = [_errors(rate, seed, flights, Path(tmp), truth) for seed in range(args.seeds)]
            worst[rate] = {k: max(r[k] for r in runs) for k in runs[0]}
            print(f"  {rate:g} Hz done ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    floors = {}
    for phase in PHASE_TERMS:
        floor = None
        for rate in rates:  # fastest first: the floor is the last rate of the unbroken run
            if worst[rate][phase] > TOLERANCE:
                break
            floor = rate
        floors[phase] = floor
    head = "| phase | " + " | ".join(f"{r:g} Hz" for r in rates) + " | floor | stated |"
    print(head)
    print("|---|" + "---:|" * (len(rates) + 2))
    for phase in PHASE_TERMS:
        cells = [f"{100 * worst[r][phase]:.1f} %" for r in rates]
        floor = f"{floors[phase]:g} Hz" if floors[phase] else "none"
        print(f"| {phase} | " + " | ".join(cells) + f" | {floor} | {MIN_BATTERY_HZ[phase]:g} Hz |")
    print("| (curve) | " + " | ".join(f"{100 * worst[r]['curve']:.1f} %" for r in rates)
          + " | | |")
    agree = all(floors[p] is not None and floors[p] <= MIN_BATTERY_HZ[p] for p in PHASE_TERMS)
    print(f"stated floors {'hold' if agree else 'DO NOT hold'}: every phase within "
          f"{100 * TOLERANCE:g} % at its stated rate and above; {args.seeds} seeds, "
          f"{time.perf_counter() - t0:.0f} s")
    if args.json:
        print(json.dumps({"rates_hz": rates, "seeds": args.seeds, "tolerance": TOLERANCE,
                          "worst": {f"{r:g}": w for r, w in worst.items()},
                          "floors_hz": floors, "stated_hz": MIN_BATTERY_HZ,
                          "stated_hold": agree, "wall_s": time.perf_counter() - t0}))


if __name__ == "__main__":
    main()
